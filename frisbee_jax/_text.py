"""Plain text of the results' summaries (the lines ``frisbee`` prints): the units of
the names and line filling.  Standard library only, so that the command line's
parsers and help can use it without importing JAX."""

import math
import textwrap
from types import MappingProxyType

SUMMARY_WIDTH = 100
"""The line width of the printed summaries."""

UNITS = MappingProxyType({
    "x": "m", "y": "m", "z": "m", "u": "m/s", "v": "m/s", "w": "m/s", "phi": "rad",
    "theta": "rad", "gamma": "rad", "phi_dot": "rad/s", "theta_dot": "rad/s",
    "gamma_dot": "rad/s",
    "speed": "m/s", "launch_angle": "rad", "heading": "rad", "nose": "rad", "roll": "rad",
    "spin": "rad/s", "height": "m", "spin_angle": "rad",
    "t_land": "s", "x_land": "m", "y_land": "m", "range": "m", "max_height": "m",
    "lateral": "m", "heading_change": "rad", "time_aloft": "s",
})  # fmt: skip
"""The SI unit of each state component, :class:`~frisbee_jax.Throw` field and outcome
(the names do not clash: a state's ``x`` and a throw's ``x`` are the same metres)."""


def fill(prefix: str, text: str, indent: int | None = None, width: int = 92) -> str:
    """``prefix + text``, filled to ``width`` with continuation lines indented by
    ``indent`` (default: the prefix's length)."""
    indent = len(prefix) if indent is None else indent
    return textwrap.fill(
        text, width, initial_indent=prefix, subsequent_indent=" " * indent, break_on_hyphens=False
    )


def number(x, spec: str = ".6g") -> str:
    """``x`` formatted by ``spec``, or ``-`` for None or a non-finite number."""
    return "-" if x is None or not math.isfinite(x) else format(x, spec)
