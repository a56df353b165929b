"""Reflective markers on the disc: their inertial positions, synthetic tracking
data, and the file formats of tracked flights.

The paper tracked three small reflective markers on the top of the disc at
120 Hz and identified the coefficients by matching simulated to measured marker
positions (``fit.py``).  A marker is fixed in the body frame C at ``m_C``
[m]; at the state ``y`` its inertial position is

    p = r_cm + R_NC(φ, θ, γ) m_C,

with ``R_NC = R1(φ) R2(θ) R3(γ)`` (``frames.py``).  Unlike the flight itself, the
markers see the spin angle γ.

File formats:

* **flight CSV**, one file per flight: a header naming exactly the columns
  ``t,marker,x,y,z`` (any order) and one row per measured marker position:
  time [s], marker index (an integer 0 … n_markers − 1, the row of the marker
  file), inertial position [m] (z up).  Rows may come in any order across
  markers, but each marker's times must increase down the file.  A row with a
  NaN is dropped, with a warning giving the count.
* **marker JSON**: ``{"markers": [[x, y, z], …]}``, the body-frame (C)
  positions of the markers [m], at least one marker.
"""

import dataclasses
import json
import math
import os
import warnings

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from ._io import atomic_open, numeric_rows, read_csv_lines, read_json_file
from .aerodynamics import Coefficients
from .frames import R_NC
from .parameters import Disc, Environment
from .simulation import LANDED, REACHED_T_END, simulate, status_name
from .state import State

__all__ = [
    "DEFAULT_MARKERS",
    "FLIGHT_COLUMNS",
    "MarkerData",
    "default_markers",
    "marker_positions",
    "synthesize",
    "read_flight_csv",
    "write_flight_csv",
    "read_markers_json",
    "write_markers_json",
]

FLIGHT_COLUMNS: tuple[str, ...] = ("t", "marker", "x", "y", "z")
"""The columns of a flight CSV."""


def default_markers(
    n: int = 3, radius: float = 0.1, height: float = 0.01
) -> Float[np.ndarray, "n 3"]:
    """``n`` markers evenly spaced on a circle of ``radius`` [m] at ``height`` [m]
    above the centre of mass, marker 0 on the body axis c1 (body frame C)."""
    angles = 2 * np.pi * np.arange(n) / n
    return np.stack([radius * np.cos(angles), radius * np.sin(angles), np.full(n, height)], axis=1)


DEFAULT_MARKERS: np.ndarray = default_markers()
"""Three markers at radius 0.1 m, 120° apart, 0.01 m above the centre of mass [m, C]."""


@dataclasses.dataclass(frozen=True)
class MarkerData:
    """Measured (or synthetic) marker positions of one flight, one row per sample.

    Attributes:
        times: sample times [s], shape (n,).
        marker: marker index of each row, shape (n,), integers.
        xyz: inertial positions [m], shape (n, 3).
    """

    times: np.ndarray
    marker: np.ndarray
    xyz: np.ndarray

    def __post_init__(self):
        times = np.asarray(self.times, dtype=float).reshape(-1)
        marker = np.asarray(self.marker)
        xyz = np.asarray(self.xyz, dtype=float)
        if marker.size and not np.all(np.asarray(marker, dtype=float) == np.round(marker)):
            raise ValueError("marker indices must be integers")
        marker = marker.astype(np.int64).reshape(-1)
        if xyz.ndim != 2 or xyz.shape[1] != 3:
            raise ValueError(f"xyz must have shape (n, 3), got {xyz.shape}")
        if not (times.shape[0] == marker.shape[0] == xyz.shape[0]):
            raise ValueError(
                f"times, marker and xyz need one entry per row, got {times.shape[0]}, "
                f"{marker.shape[0]} and {xyz.shape[0]}"
            )
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "marker", marker)
        object.__setattr__(self, "xyz", xyz)

    def __len__(self) -> int:
        return self.times.shape[0]

    @property
    def n_markers(self) -> int:
        """One more than the largest marker index (0 without rows)."""
        return int(self.marker.max()) + 1 if len(self) else 0

    def positions(self, n_markers: int) -> tuple[np.ndarray, np.ndarray]:
        """The data as a grid: ``(unique_times (k,), xyz (k, n_markers, 3))`` with NaN
        where a marker was not measured at a time."""
        unique, index = np.unique(self.times, return_inverse=True)
        grid = np.full((unique.shape[0], n_markers, 3), np.nan)
        grid[index, self.marker] = self.xyz
        return unique, grid


def _as_markers(markers) -> np.ndarray:
    m = np.asarray(markers, dtype=float)
    if m.ndim != 2 or m.shape[1] != 3 or m.shape[0] == 0:
        raise ValueError(f"markers must have shape (n_markers, 3) with n >= 1, got {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ValueError("marker positions must be finite")
    return m


def marker_positions(
    states: Float[ArrayLike, "*n 12"], markers: Float[ArrayLike, "m 3"]
) -> Float[Array, "*n m 3"]:
    """Inertial positions of body-fixed markers, ``r_cm + R_NC(φ, θ, γ) m_C``.

    Args:
        states: 12-states ordered as :data:`~frisbee_jax.STATE_NAMES`, shape (12,)
            or (n_times, 12).
        markers: body-frame (C) marker positions [m], shape (n_markers, 3).

    Returns:
        Positions in N [m], shape (n_markers, 3) or (n_times, n_markers, 3).
    """
    states = jnp.asarray(states)
    markers = jnp.asarray(markers, states.dtype)

    def one(y):
        return y[:3] + markers @ R_NC(y[6], y[7], y[8]).T

    if states.ndim == 1:
        return one(states)
    return jax.vmap(one)(states.reshape(-1, 12)).reshape(*states.shape[:-1], *markers.shape)


def synthesize(
    state0: State | Float[ArrayLike, "12"],
    coefficients: Coefficients,
    disc: Disc | None = None,
    environment: Environment | None = None,
    markers: Float[ArrayLike, "m 3"] = DEFAULT_MARKERS,
    *,
    rate: float = 120.0,
    duration: float = 1.0,
    noise: float = 0.001,
    seed: int = 0,
    ground: bool = False,
    rtol: float = 1e-8,
    atol: float = 1e-8,
    max_steps: int = 10_000,
) -> MarkerData:
    """Synthetic tracking data: simulated marker positions plus Gaussian noise.

    Args:
        state0: release state at t = 0.
        coefficients, disc, environment: the model (``None``: Table 2 defaults).
        markers: body-frame marker positions [m], shape (n_markers, 3).
        rate: sampling rate [Hz]; samples at ``k / rate`` for ``k / rate <= duration``.
        duration: length of the record [s].
        noise: standard deviation of the noise on each coordinate [m] (0 for none).
        seed: seed of the noise (NumPy's default generator).
        ground: stop at the ground; samples after landing are left out.
        rtol, atol, max_steps: simulation settings (use those of the fit to make
            noise-free data that the fit reproduces exactly).

    Returns:
        A :class:`MarkerData` ordered by time, then marker.

    Raises:
        ValueError: for a bad rate, duration, noise or marker layout, and when the
            solver stops before the end of the record for any reason other than
            the landing (the Euler singularity, the step budget, a bad release):
            the message names the reason and the time.
    """
    m = _as_markers(markers)
    if not (rate > 0 and math.isfinite(rate)):
        raise ValueError(f"rate must be a positive number of Hz, got {rate!r}")
    if not (duration > 0 and math.isfinite(duration)):
        raise ValueError(f"duration must be a positive number of seconds, got {duration!r}")
    if not (noise >= 0 and math.isfinite(noise)):
        raise ValueError(f"noise must be a non-negative number of metres, got {noise!r}")
    n = math.floor(duration * rate * (1 + 1e-12)) + 1
    times = np.arange(n) / rate
    traj = simulate(
        state0, coefficients, disc, environment, t_end=float(times[-1]), ts=times,
        ground=ground, rtol=rtol, atol=atol, max_steps=max_steps,
    )  # fmt: skip
    status = int(traj.status)
    if status not in (LANDED, REACHED_T_END):
        raise ValueError(
            f"the flight could not be simulated to the end of the record: "
            f"{status_name(status)} at t = {float(traj.t_final):.4g} s"
        )
    ys = np.asarray(traj.ys)
    keep = np.all(np.isfinite(ys), axis=1)
    positions = np.asarray(marker_positions(ys[keep], m))  # (k, n_markers, 3)
    k, n_m = positions.shape[:2]
    rng = np.random.default_rng(seed)
    xyz = positions.reshape(-1, 3) + noise * rng.standard_normal((k * n_m, 3))
    return MarkerData(np.repeat(times[keep], n_m), np.tile(np.arange(n_m), k), xyz)


# ---------------------------------------------------------------------------- files


def _where(path) -> str:
    return repr(str(path))


def read_flight_csv(path: str | os.PathLike, n_markers: int) -> MarkerData:
    """Reads one flight CSV (format in the module docstring).

    Args:
        path: the file.
        n_markers: number of markers (rows of the marker file); indices must lie
            in ``0 … n_markers − 1``.

    Returns:
        The :class:`MarkerData`, rows in file order (NaN rows dropped).

    Raises:
        ValueError: one message naming the problem: missing or unknown columns
            (named), a cell that is not a number, marker indices that are not
            integers in range (named), a row of the wrong length, a value that is
            not finite (±inf), a marker whose time does not increase (the line is
            named), or no rows left.
        OSError: when the file cannot be read.
    """
    where = f"flight file {_where(path)}"
    lines = read_csv_lines(path)
    if not lines:
        raise ValueError(f"{where} is empty; it needs the header {','.join(FLIGHT_COLUMNS)}")
    header = [h.strip() for h in lines[0][1]]
    repeated = sorted({h for h in header if header.count(h) > 1})
    missing = [c for c in FLIGHT_COLUMNS if c not in header]
    unknown = [h for h in header if h not in FLIGHT_COLUMNS]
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
            f"{','.join(FLIGHT_COLUMNS)}"
        )
    order = [header.index(c) for c in FLIGHT_COLUMNS]
    values, linenos = numeric_rows(lines[1:], header, order, where)
    if not values:
        raise ValueError(f"{where} has a header but no rows")
    data = np.asarray(values, dtype=float)
    linenos = np.asarray(linenos)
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
    """Writes a flight CSV atomically (temporary file, then ``os.replace``), with
    numbers in full (round-trip) precision."""
    lines = [",".join(FLIGHT_COLUMNS)]
    for t, k, p in zip(data.times, data.marker, data.xyz, strict=True):
        lines.append(f"{float(t)!r},{int(k)},{float(p[0])!r},{float(p[1])!r},{float(p[2])!r}")
    with atomic_open(path) as f:
        f.write("\n".join(lines) + "\n")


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
    m = _as_markers(markers)
    with atomic_open(path) as f:
        f.write(json.dumps({"markers": m.tolist()}, indent=2) + "\n")
