"""Every file format of frisbee_jax, and the atomic writes they all use.

The library and the command line read and write files only through this module:

* **trajectory CSV** (``frisbee simulate --csv``): the header ``t`` and the 12
  :data:`~frisbee_jax.state.STATE_NAMES`, one row per output time (``Trajectory.rows()``,
  :func:`write_csv`); its JSON summary (:func:`trajectory_summary`).
* **states CSV** (``frisbee sweep --states``): a header naming the 12 state columns
  in any order, one release state per row (:func:`read_states_csv`).
* **sweep outputs** (``frisbee sweep --csv``): tables of numbers and labels
  (:func:`write_table`; the resumable writer of ``_resumable.py`` writes its rows with
  :func:`table_line`).
* **flight CSV**, one file per tracked flight: a header naming exactly the columns
  ``t,marker,x,y,z`` (any order) and one row per measured marker position: time [s],
  marker index (an integer 0 … n_markers − 1, the row of the marker file), inertial
  position [m] (z up).  Rows may come in any order across markers, but each marker's
  times must increase down the file.  A row with a NaN is dropped, with a warning
  giving the count (:func:`read_flight_csv`, :func:`write_flight_csv`).
* **marker JSON**: ``{"markers": [[x, y, z], …]}``, the body-frame (C) positions of
  the markers [m], at least one marker (:func:`read_markers_json`,
  :func:`write_markers_json`).
* **JSON** of results: strict JSON, non-finite numbers as ``null`` (:func:`json_safe`,
  :func:`write_json`).
* **synth record** (``frisbee synth --csv PATH`` writes ``PATH.json``, ``frisbee fit``
  reads it): what made a synthetic flight CSV, ``{"format": "frisbee synth record",
  "version": 1, "data", "model": {"disc", "coefficients", "flight", "flight_mode",
  "files", "label", "values"}, "environment": {"air_density", "gravity", "wind"},
  "release", "markers", "sampling", "solver"}`` (:func:`synth_record_path`,
  :func:`read_synth_record`, :func:`same_synth_setup`).

The disc and coefficients files are the format of ``discs.py``.

Every file is written atomically: the content goes to a temporary file in the
target directory, is flushed and fsynced, and then replaces the target with
``os.replace``.  A reader therefore sees the old file or the complete new one,
never a half-written one, and an error midway leaves the target untouched.
Parent directories are created as needed.  Numbers are written in full
(round-trip) precision: ``repr`` of a Python float.

Every CSV reader checks its header in one place (:func:`read_numeric_csv`): the
columns named exactly once each, in any order, every cell a number, and the
message of a bad file names the file, and for a bad cell its line and column.

This module knows nothing about physics; it converts between files and the
public objects of :mod:`frisbee_jax`.
"""

import contextlib
import csv
import dataclasses
import json
import math
import os
import tempfile
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import IO

import numpy as np
from jaxtyping import ArrayLike, Float

from .discs import coefficients_to_json
from .markers import MarkerData, check_markers
from .state import IX, IY, STATE_NAMES

__all__ = [
    "CSV_HEADER",
    "FLIGHT_COLUMNS",
    "atomic_open",
    "write_text",
    "write_csv",
    "write_json",
    "write_table",
    "table_line",
    "json_safe",
    "read_json_file",
    "read_numeric_csv",
    "read_states_csv",
    "read_flight_csv",
    "write_flight_csv",
    "read_markers_json",
    "write_markers_json",
    "trajectory_summary",
    "presets_summary",
    "SYNTH_RECORD_FORMAT",
    "SYNTH_RECORD_VERSION",
    "synth_record_path",
    "read_synth_record",
    "same_synth_setup",
    "synth_record",
    "synth_record_model",
    "synth_record_environment",
]

CSV_HEADER: tuple[str, ...] = ("t", *STATE_NAMES)
"""Columns of a trajectory CSV: the time [s] and the 12 state components."""

FLIGHT_COLUMNS: tuple[str, ...] = ("t", "marker", "x", "y", "z")
"""The columns of a flight CSV."""


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike, mode: str = "w") -> Iterator[IO]:
    """Opens a temporary file that replaces ``path`` when the block ends cleanly.

    Args:
        path: the target file; its parent directories are created.
        mode: ``"w"`` (text, UTF-8, ``\\n`` line endings) or ``"wb"``.

    If the block raises, the temporary file is removed and ``path`` is left as
    it was.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode must be 'w' or 'wb', got {mode!r}")
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as e:  # name the user's path, not a parent or a temporary file
        raise OSError(e.errno, e.strerror, str(path)) from None
    try:
        text = {"encoding": "utf-8", "newline": "\n"} if mode == "w" else {}
        with os.fdopen(fd, mode, **text) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        # mkstemp creates the file with mode 0600; give it the usual permissions.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except OSError as e:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise OSError(e.errno, e.strerror, str(path)) from None
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_text(path: str | os.PathLike, text: str) -> None:
    """Writes ``text`` to ``path`` atomically."""
    with atomic_open(path) as f:
        f.write(text)


def _number(x) -> str:
    # repr of a Python float is the shortest string that round-trips exactly.
    return repr(float(x))


def write_csv(
    path: str | os.PathLike, rows: np.ndarray, header: Sequence[str] = CSV_HEADER
) -> None:
    """Writes a 2-D array of numbers as CSV with full (round-trip) precision.

    Args:
        path: target file.
        rows: array of shape ``(n, len(header))``, e.g. ``Trajectory.rows()``.
        header: the column names.
    """
    rows = np.asarray(rows, dtype=float)
    if rows.ndim != 2 or rows.shape[1] != len(header):
        raise ValueError(f"rows must have shape (n, {len(header)}), got {rows.shape}")
    lines = [",".join(header)]
    lines += [",".join(_number(x) for x in row) for row in rows]
    write_text(path, "\n".join(lines) + "\n")


def write_json(path: str | os.PathLike, obj) -> None:
    """Writes ``obj`` as indented, strict JSON (no NaN or Infinity)."""
    write_text(path, json.dumps(obj, indent=2, allow_nan=False) + "\n")


def _cell(x) -> str:
    if isinstance(x, str):
        if any(c in x for c in ',"\n\r'):
            raise ValueError(f"a label may not contain a comma, quote or line break: {x!r}")
        return x
    return _number(x)


def table_line(row) -> str:
    """One CSV line (without its line break) of numbers and labels: a ``str`` as it is
    (it must not contain a comma, quote or line break), anything else as a float in
    full (round-trip) precision (``nan`` and ``inf`` as such)."""
    return ",".join(_cell(x) for x in row)


def write_table(path: str | os.PathLike, header: Sequence[str], rows) -> None:
    """Writes rows of numbers and labels as CSV; numbers in full (round-trip) precision.

    Args:
        path: target file.
        header: the column names.
        rows: an iterable of sequences of ``len(header)`` values, each written as
            :func:`table_line` says.
    """
    lines = [",".join(header)]
    for row in rows:
        if len(row) != len(header):
            raise ValueError(f"a row has {len(row)} values, the header {len(header)}")
        lines.append(table_line(row))
    write_text(path, "\n".join(lines) + "\n")


def json_safe(obj):
    """``obj`` with every non-finite float replaced by ``None`` (JSON null), in nested
    dicts, lists and tuples."""
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_safe(v) for v in obj]
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    return obj


def read_json_file(path: str | os.PathLike, where: str):
    """The parsed JSON of a file; an unreadable file or malformed JSON is a one-line
    ValueError naming ``where`` (e.g. ``"marker file 'm.json'"``)."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        reason = e.strerror if isinstance(e, OSError) and e.strerror else str(e)
        raise ValueError(f"cannot read {where}: {reason}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise ValueError(f"{where} is not valid JSON: {e}") from None


def read_csv_lines(path: str | os.PathLike) -> list[tuple[int, list[str]]]:
    """The non-blank rows of a CSV file, as ``(line number, cells)``."""
    with open(path, newline="", encoding="utf-8") as f:
        return [
            (i, row) for i, row in enumerate(csv.reader(f), start=1) if any(map(str.strip, row))
        ]


def _check_header(header: list[str], columns: Sequence[str], where: str) -> None:
    """A ValueError naming ``where`` unless ``header`` names each of ``columns``
    exactly once (in any order)."""
    repeated = sorted({h for h in header if header.count(h) > 1})
    missing = [c for c in columns if c not in header]
    unknown = [h for h in header if h not in columns]
    if repeated or missing or unknown:
        problems = []
        if missing:
            problems.append("missing column(s) " + ", ".join(missing))
        if unknown:
            problems.append("unknown column(s) " + ", ".join(map(repr, unknown)))
        if repeated:
            problems.append("repeated column(s) " + ", ".join(repeated))
        raise ValueError(
            f"{where}: {'; '.join(problems)}; the header must name exactly "
            f"{','.join(columns)} (any order)"
        )


def read_numeric_csv(
    path: str | os.PathLike, columns: Sequence[str], where: str
) -> tuple[np.ndarray, np.ndarray]:
    """The numbers of a CSV file whose header names ``columns`` in any order.

    Blank lines are skipped; ``nan`` and ``inf`` are read as such (the caller decides
    what they mean).

    Args:
        path: the file.
        columns: the column names, each exactly once.
        where: how messages name the file (e.g. ``"states file 'x.csv'"``).

    Returns:
        ``(values, line numbers)``: an array of shape ``(n, len(columns))``, n >= 1,
        columns ordered as ``columns``, and the file line of each row, shape (n,).

    Raises:
        ValueError: for an empty file, a missing, unknown or repeated column, a row
            of the wrong length, a cell that is not a number (the line and column are
            named), or a header without rows.
        OSError: when the file cannot be read.
    """
    lines = read_csv_lines(path)
    if not lines:
        raise ValueError(f"{where} is empty; it needs a header naming the columns "
                         + ",".join(columns))  # fmt: skip
    header = [h.strip() for h in lines[0][1]]
    _check_header(header, columns, where)
    order = [header.index(c) for c in columns]
    values, linenos = [], []
    for lineno, row in lines[1:]:
        if len(row) != len(header):
            raise ValueError(f"{where} line {lineno}: {len(row)} values, expected {len(header)}")
        cells = []
        for j in order:
            try:
                cells.append(float(row[j]))
            except ValueError:
                raise ValueError(
                    f"{where} line {lineno}, column {header[j]}: {row[j].strip()!r} is not a number"
                ) from None
        values.append(cells)
        linenos.append(lineno)
    if not values:
        raise ValueError(f"{where} has a header but no rows")
    return np.asarray(values, dtype=float), np.asarray(linenos)


def _where(path) -> str:
    return repr(str(path))


# ---------------------------------------------------------------------- states CSV


def read_states_csv(path: str | os.PathLike) -> np.ndarray:
    """Reads release states from a CSV file with a header naming the 12 state columns.

    The header must name exactly the :data:`STATE_NAMES`, in any order (a trajectory
    CSV without its ``t`` column qualifies).  Every cell is a number; ``nan`` (and
    ``inf``) are read as such, so that such a row can be reported rather than dropped.
    Blank lines are skipped.

    Returns:
        An array of shape ``(n, 12)``, n >= 1, columns ordered as ``STATE_NAMES``.

    Raises:
        ValueError: for a missing, unknown or repeated column, a row of the wrong
            length, a cell that is not a number, or a file without rows; the message
            names the file and, for a bad cell, the line and column.
        OSError: when the file cannot be read.
    """
    states, _ = read_numeric_csv(path, STATE_NAMES, f"states file {_where(path)}")
    return states


def _json_float(x) -> float | None:
    # JSON has no NaN or Infinity: a non-finite value (a failed solve) becomes null.
    x = float(x)
    return x if math.isfinite(x) else None


def trajectory_summary(trajectory) -> dict:
    """The JSON summary of one concrete, unbatched :class:`Trajectory`.

    Returns:
        ``{"landed": bool, "landing": {"t", "x", "y"} or None,
        "final_state": {name: float for the 12 STATE_NAMES}, "status": str}``;
        non-finite numbers (possible after a failed solve) are ``None``.
    """
    y_final = np.asarray(trajectory.y_final, dtype=float)
    landed = bool(trajectory.landed)
    landing = None
    if landed:
        landing = {
            "t": _json_float(trajectory.t_final),
            "x": _json_float(y_final[IX]),
            "y": _json_float(y_final[IY]),
        }
    return {
        "landed": landed,
        "landing": landing,
        "final_state": {name: _json_float(v) for name, v in zip(STATE_NAMES, y_final, strict=True)},
        "status": trajectory.status_name,
    }


def presets_summary(presets) -> dict:
    """The JSON form of disc presets (:class:`DiscPreset`), keyed by name.

    Returns:
        ``{name: {"source": str, "notes": str, "coefficients": {...}}}`` where each
        ``"coefficients"`` object is a complete coefficients file (the general set
        with its options, :func:`coefficients_to_json`).
    """
    return {
        p.name: {
            "source": p.source,
            "notes": p.notes,
            "coefficients": coefficients_to_json(p.coefficients),
        }
        for p in presets
    }


# ---------------------------------------------------------------- tracked flights


def read_flight_csv(path: str | os.PathLike, n_markers: int) -> MarkerData:
    """Reads one flight CSV (format in the module docstring).

    Args:
        path: the file.
        n_markers: number of markers (rows of the marker file); indices must lie
            in ``0 … n_markers − 1``.

    Returns:
        The :class:`~frisbee_jax.markers.MarkerData`, rows in file order (NaN rows dropped).

    Raises:
        ValueError: one message naming the problem: missing or unknown columns
            (named), a cell that is not a number, marker indices that are not
            integers in range (named), a row of the wrong length, a value that is
            not finite (±inf), a marker whose time does not increase (the line is
            named), or no rows left.
        OSError: when the file cannot be read.
    """
    where = f"flight file {_where(path)}"
    data, linenos = read_numeric_csv(path, FLIGHT_COLUMNS, where)
    nan = np.any(np.isnan(data), axis=1)
    if nan.any():
        warnings.warn(
            f"{where}: dropped {int(nan.sum())} row(s) with NaN", UserWarning, stacklevel=2
        )
        data, linenos = data[~nan], linenos[~nan]
    if data.shape[0] == 0:
        raise ValueError(f"{where} has no rows left after dropping rows with NaN")
    if not np.all(np.isfinite(data)):
        bad = int(linenos[np.argmax(~np.all(np.isfinite(data), axis=1))])
        raise ValueError(f"{where} line {bad}: values must be finite (or NaN to drop the row)")
    t, marker, xyz = data[:, 0], data[:, 1], data[:, 2:]
    bad = (marker != np.round(marker)) | (marker < 0) | (marker >= n_markers)
    if bad.any():
        shown = sorted({float(v) for v in marker[bad]})
        shown = ", ".join(str(int(v)) if v == int(v) else repr(v) for v in shown)
        raise ValueError(
            f"{where}: unknown marker index(es) {shown}; expected integers 0 to {n_markers - 1} "
            f"({n_markers} marker(s))"
        )
    marker = marker.astype(np.int64)
    for k in range(n_markers):
        rows = np.flatnonzero(marker == k)
        steps = np.diff(t[rows])
        if np.any(steps <= 0):
            j = int(np.argmax(steps <= 0))
            prev, i = rows[j], rows[j + 1]
            raise ValueError(
                f"{where} line {int(linenos[i])}: time of marker {k} does not increase "
                f"(t = {float(t[i])!r} after {float(t[prev])!r} on line {int(linenos[prev])})"
            )
    return MarkerData(t, marker, xyz)


def write_flight_csv(path: str | os.PathLike, data: MarkerData) -> None:
    """Writes a flight CSV atomically, with numbers in full (round-trip) precision."""
    lines = [",".join(FLIGHT_COLUMNS)]
    for t, k, p in zip(data.times, data.marker, data.xyz, strict=True):
        lines.append(f"{float(t)!r},{int(k)},{float(p[0])!r},{float(p[1])!r},{float(p[2])!r}")
    write_text(path, "\n".join(lines) + "\n")


def read_markers_json(path: str | os.PathLike) -> np.ndarray:
    """Reads a marker file ``{"markers": [[x, y, z], …]}`` [m, body frame C].

    Returns:
        An array of shape (n_markers, 3).

    Raises:
        ValueError: for an unreadable file, malformed JSON, a missing
            ``"markers"`` key, or markers that are not a non-empty list of three
            finite numbers each.
    """
    where = f"marker file {_where(path)}"
    obj = read_json_file(path, where)
    if not isinstance(obj, dict) or "markers" not in obj:
        raise ValueError(f'{where} must hold an object with the key "markers"')
    unknown = [k for k in obj if k != "markers"]
    if unknown:
        raise ValueError(f"{where} has unknown key(s) {', '.join(map(repr, unknown))}")
    rows = obj["markers"]

    def is_number(v):
        return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)

    if (
        not isinstance(rows, list)
        or not rows
        or not all(isinstance(r, list) and len(r) == 3 and all(map(is_number, r)) for r in rows)
    ):
        raise ValueError(
            f'{where}: "markers" must be a non-empty list of [x, y, z] triples of finite '
            "numbers [m]"
        )
    return np.asarray(rows, dtype=float)


def write_markers_json(path: str | os.PathLike, markers: Float[ArrayLike, "m 3"]) -> None:
    """Writes a marker file atomically."""
    m = check_markers(markers)
    write_text(path, json.dumps({"markers": m.tolist()}, indent=2) + "\n")


# ---------------------------------------------------------------------------
# The synth record

SYNTH_RECORD_FORMAT = "frisbee synth record"
SYNTH_RECORD_VERSION = 1
_WIND_KEYS = ("speed", "direction_deg", "ref_height", "roughness")  # ref_height, roughness: log


def synth_record_path(csv: str | os.PathLike) -> Path:
    """The synth record of the flight CSV ``csv``: ``csv`` with ``.json`` appended."""
    csv = Path(csv)
    return csv.with_name(csv.name + ".json")


def read_synth_record(csv: str | os.PathLike) -> dict | None:
    """The synth record beside the flight CSV ``csv`` (:func:`synth_record_path`), or
    None when there is none.

    Raises:
        ValueError: one line naming the record, for a file that cannot be read, is
            not a synth record, has another version or lacks what a fit needs (the
            model's keys, a finite air density and gravity, a wind of the keys
            ``speed``, ``direction_deg`` and optionally ``ref_height``, ``roughness``).
    """
    path = synth_record_path(csv)
    if not path.exists():
        return None
    where = f"synth record {str(path)!r}"
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise ValueError(f"cannot read {where}: {e}") from None
    if not (isinstance(record, dict) and record.get("format") == SYNTH_RECORD_FORMAT):
        raise ValueError(f"{where} is not a record of 'frisbee synth'; move it away to fit {csv}")
    if record.get("version") != SYNTH_RECORD_VERSION:
        raise ValueError(
            f"{where} has version {record.get('version')!r}; expected {SYNTH_RECORD_VERSION}"
        )
    try:
        model, env = record["model"], record["environment"]
        for key in ("disc", "coefficients", "flight", "flight_mode", "values"):
            model[key]  # noqa: B018 (a KeyError names the missing key)
        for key in ("air_density", "gravity"):
            if not math.isfinite(float(env[key])):
                raise ValueError(f"environment {key} is not finite")
        wind = env.get("wind")
        if wind is not None and not (set(_WIND_KEYS[:2]) <= set(wind) <= set(_WIND_KEYS)):
            raise ValueError(f"wind needs {', '.join(_WIND_KEYS[:2])} (and at most "
                             f"{', '.join(_WIND_KEYS[2:])}), got {', '.join(wind)}")  # fmt: skip
    except (KeyError, TypeError, ValueError) as e:
        raise ValueError(f"{where} is malformed ({e}); move it away to fit {csv}") from None
    return record


def same_synth_setup(a: dict, b: dict) -> bool:
    """Whether two synth records have the same model and environment."""
    keys = ("disc", "coefficients", "flight", "flight_mode", "values")
    return {k: a["model"][k] for k in keys} == {k: b["model"][k] for k in keys} and (
        a["environment"] == b["environment"]
    )


def synth_record(
    csv: str | os.PathLike, *, disc: str | None, coefficients: str | None, flight: str,
    flight_mode: bool, model, environment, wind, release_label: str, state0, markers,
    sampling: dict, solver: dict,
) -> dict:  # fmt: skip
    """The synth record of the flight CSV ``csv`` (:func:`read_synth_record` reads it):
    the model as the specs that chose it (``disc``, ``coefficients``, ``flight``,
    ``flight_mode``; a spec that names an existing file also as its absolute path),
    its label and values (``model``: a :class:`~frisbee_jax.discs.ModelChoice`), so
    that a fit rebuilds the same model and can check that the values still agree;
    the environment (``wind``: its :class:`~frisbee_jax._wind_spec.WindSpec` or
    None), the release, the markers, the ``sampling`` and the ``solver`` settings."""
    files = {}
    for option, spec in (("disc", disc), ("coefficients", coefficients)):
        if spec is not None and Path(spec).exists():
            files[option] = str(Path(spec).resolve())
    return {
        "format": SYNTH_RECORD_FORMAT,
        "version": SYNTH_RECORD_VERSION,
        "data": Path(csv).name,
        "model": {
            "disc": disc, "coefficients": coefficients, "flight": flight,
            "flight_mode": flight_mode, "files": files, "label": model.label,
            "values": model.coefficients.as_dict(),
        },
        "environment": {
            "air_density": float(environment.air_density), "gravity": float(environment.gravity),
            "wind": None if wind is None else dataclasses.asdict(wind),
        },
        "release": {
            "label": release_label,
            "state0": dict(zip(STATE_NAMES, map(float, state0), strict=True)),
        },
        "markers": [[float(v) for v in row] for row in markers],
        "sampling": sampling,
        "solver": solver,
    }  # fmt: skip


def synth_record_model(record: dict) -> tuple[str | None, str | None, str, bool]:
    """The specs that chose a synth record's model: ``(disc, coefficients, flight,
    flight_mode)``, for :func:`frisbee_jax.discs.choose_model`; a recorded file is
    looked for as given, then where it was when the record was written."""
    model = record["model"]
    specs = []
    for option in ("disc", "coefficients"):
        spec = model[option]
        if spec is not None and not Path(spec).exists() and option in model.get("files", {}):
            spec = model["files"][option]
        specs.append(spec)
    return specs[0], specs[1], model["flight"], bool(model["flight_mode"])


def synth_record_environment(record: dict):
    """The :class:`~frisbee_jax.Environment` of a synth record."""
    from ._wind_spec import WindSpec
    from .parameters import Environment

    env = record["environment"]
    wind = {} if env.get("wind") is None else {"wind": WindSpec(**env["wind"]).wind()}
    return Environment(air_density=env["air_density"], gravity=env["gravity"], **wind)
