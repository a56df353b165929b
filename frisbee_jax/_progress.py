"""Progress bars on stderr for the long computations (sweep, design, fit, and the
commands that wrap them), built on ``tqdm``.

The library shows no progress unless asked (``progress=False`` is every default);
``progress=True`` shows a :class:`ProgressBar`, and a callable receives the
function's own progress arguments instead.  The command line turns the bars on
when stderr is a terminal and ``--quiet`` is not given.

A bar redraws itself at least once a second from a background thread, so the
elapsed time and the estimate of the time left keep moving while one long step
runs (the first step of a design compiles for 10-30 s).  Nothing here is
module-level state: each bar owns its thread, which ends with the bar.
"""

import os
import sys
import threading
import time

from tqdm import tqdm

__all__ = ["ProgressBar"]

REDRAW_SECONDS = 1.0
"""How often a bar redraws itself while its count does not move [s]."""
IDLE_SECONDS = 600.0
"""A bar whose count has not moved for this long stops redrawing itself [s] (so that
a bar its caller never closed, after an exception, does not redraw forever)."""
FALLBACK_COLUMNS, FALLBACK_LINES = 100, 24
"""The size assumed for a stream of unknown size."""


class ProgressBar:
    """A ``tqdm`` bar on stderr with a count, the elapsed time and an estimate of the
    time left, redrawn at least every :data:`REDRAW_SECONDS`.

    Args:
        total: the count when done (``None``: unknown, no estimate).
        desc: the label in front of the bar.
        unit: what is counted (``"throw"``, ``"step"``).
        file: the stream (default ``sys.stderr`` at the time of the call).

    Use as a context manager, or call :meth:`close`.
    """

    def __init__(self, total: int | None, desc: str, unit: str = "it", *, file=None):
        file = sys.stderr if file is None else file
        try:
            size = os.get_terminal_size(file.fileno())
        except (AttributeError, OSError, ValueError):
            size = os.terminal_size((0, 0))
        # A terminal of unknown size (0 x 0, e.g. a bare pseudo-terminal) would get no
        # bar at all from tqdm: give it a fixed size instead.
        if size.columns > 0 and size.lines > 0:
            size = {"dynamic_ncols": True}
        else:
            size = {"ncols": FALLBACK_COLUMNS, "nrows": FALLBACK_LINES}
        self._bar = tqdm(
            total=total,
            desc=desc,
            unit=unit,
            file=file,
            **size,
            mininterval=0.2,
            smoothing=0.1,
            leave=True,
        )
        self._closed = threading.Event()
        self._last_set = time.monotonic()
        self._thread = threading.Thread(target=self._redraw, daemon=True)
        self._thread.start()

    def _redraw(self) -> None:
        while not self._closed.wait(REDRAW_SECONDS):
            if time.monotonic() - self._last_set > IDLE_SECONDS:
                return
            self._bar.refresh()

    @property
    def n(self) -> int:
        """The count shown."""
        return int(self._bar.n)

    def set(self, n: int, postfix: str | None = None) -> None:
        """Shows the count ``n`` (absolute, not an increment) and an optional note."""
        if postfix is not None:
            self._bar.set_postfix_str(postfix, refresh=False)
        self._bar.update(n - self._bar.n)
        self._last_set = time.monotonic()

    def write(self, line: str) -> None:
        """Prints a line above the bar."""
        self._bar.write(line, file=self._bar.fp)

    def close(self) -> None:
        if not self._closed.is_set():
            self._closed.set()
            self._thread.join()
            self._bar.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()
