"""Reflective markers on the disc: their inertial positions, synthetic tracking
data, and the pose of the disc from measured markers.

The paper tracked three small reflective markers on the top of the disc at
120 Hz and identified the coefficients by matching simulated to measured marker
positions (``fit.py``).  A marker is fixed in the body frame C at ``m_C``
[m]; at the state ``y`` its inertial position is

    p = r_cm + R_NC(φ, θ, γ) m_C,

with ``R_NC = R1(φ) R2(θ) R3(γ)`` (``frames.py``).  Unlike the flight itself, the
markers see the spin angle γ.

The inverse, the pose (r_cm, R_NC) from measured positions, is the Kabsch
(orthogonal Procrustes) fit of the body-frame layout (:func:`marker_pose`), and
:func:`estimate_initial_state` turns the poses of a flight's first samples into a
12-state, the starting point of the fit.

The files of tracked flights (flight CSV, marker JSON) are read and written by
:mod:`frisbee_jax.io`.
"""

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from .aerodynamics import Coefficients
from .frames import R_NC, T_NB
from .parameters import Disc, Environment
from .simulation import Status, simulate
from .state import ANGLES, POSITION, State

__all__ = [
    "DEFAULT_MARKERS",
    "MarkerData",
    "check_markers",
    "default_markers",
    "estimate_initial_state",
    "marker_pose",
    "marker_positions",
    "synthesize",
]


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

    def sampling_lines(
        self, n_markers: int, n_times: int, rate: float, noise: float, seed: int, ground: bool
    ) -> list[str]:
        """The summary of synthetic data as ``frisbee synth`` prints it: the times kept
        of the ``n_times`` sampled at ``rate`` [Hz] with ``n_markers`` markers, the
        ``noise`` [m] and its ``seed``; a note when later times were left out (after
        the landing, with the ``ground`` on, or after a failed solve)."""
        n_kept = len(np.unique(self.times))
        lines = [
            f"samples      {n_kept} times at {rate:g} Hz x {n_markers} markers = "
            f"{len(self)} rows; noise {noise:g} m (seed {seed})"
        ]
        if n_kept < n_times:
            last = float(self.times.max()) if len(self) else math.nan
            why = "landed" if ground else "the solve stopped"
            lines.append(
                f"note         {why}: {n_times - n_kept} later times left out (last {last:g} s)"
            )
        return lines


def check_markers(markers) -> np.ndarray:
    """A marker layout as a float array of shape (n_markers, 3), n >= 1, finite
    [m, body frame C]; a ValueError otherwise."""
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
        states: 12-states ordered as :data:`~frisbee_jax.state.STATE_NAMES`, shape (12,)
            or (n_times, 12).
        markers: body-frame (C) marker positions [m], shape (n_markers, 3).

    Returns:
        Positions in N [m], shape (n_markers, 3) or (n_times, n_markers, 3).
    """
    return _marker_positions(states, markers)


# One compiled program on concrete values (``synthesize``, a user's script): eager, the
# vmapped rotation compiled some twenty programs, one per operation; under a trace
# (``fit``'s residuals) it is inlined.  The same for the rotation of the initial
# estimate.
_T_NB = jax.jit(T_NB)


@jax.jit
def _marker_positions(states, markers):
    states = jnp.asarray(states)
    markers = jnp.asarray(markers, states.dtype)

    def one(y):
        return y[POSITION] + markers @ R_NC(*y[ANGLES]).T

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
    m = check_markers(markers)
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
    status = Status(int(traj.status))
    if status not in (Status.LANDED, Status.REACHED_T_END):
        raise ValueError(
            f"the flight could not be simulated to the end of the record: "
            f"{status.label} at t = {float(traj.t_final):.4g} s"
        )
    ys = np.asarray(traj.ys)
    keep = np.all(np.isfinite(ys), axis=1)
    positions = np.asarray(marker_positions(ys[keep], m))  # (k, n_markers, 3)
    k, n_m = positions.shape[:2]
    rng = np.random.default_rng(seed)
    xyz = positions.reshape(-1, 3) + noise * rng.standard_normal((k * n_m, 3))
    return MarkerData(np.repeat(times[keep], n_m), np.tile(np.arange(n_m), k), xyz)


# -------------------------------------------------------------------- pose estimate


def marker_pose(
    markers: Float[ArrayLike, "m 3"], measured: Float[ArrayLike, "m 3"]
) -> tuple[Float[np.ndarray, "3"], Float[np.ndarray, "3 3"]]:
    """The rigid pose ``(r_cm, R_NC)`` minimising Σ |measured_i − r_cm − R_NC m_i|²
    (Kabsch: the SVD of the cross-covariance, with the sign that makes R_NC a
    rotation).

    Args:
        markers: body-frame (C) marker positions [m], shape (n_markers, 3).
        measured: their measured inertial positions [m], shape (n_markers, 3).

    Returns:
        The centre of mass in N [m] and the attitude (C → N), in NumPy float64.

    References:
        Kabsch, W., "A solution for the best rotation to relate two sets of
        vectors", Acta Crystallographica A32 (1976).
    """
    body, measured = np.asarray(markers, dtype=float), np.asarray(measured, dtype=float)
    mb, mm = body.mean(axis=0), measured.mean(axis=0)
    H = (body - mb).T @ (measured - mm)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Vt.T @ U.T)) or 1.0
    R = Vt.T @ np.diag([1.0, 1.0, d]) @ U.T
    return mm - R @ mb, R


def _slope_at(t: np.ndarray, t0: float, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Value and slope at t0 of a least-squares quadratic (linear for 2 points)."""
    degree = min(2, t.shape[0] - 1)
    V = np.vander(t - t0, degree + 1, increasing=True)
    coef, *_ = np.linalg.lstsq(V, values, rcond=None)
    return coef[0], coef[1]


def estimate_initial_state(
    data: MarkerData, markers, n_samples: int = 5
) -> tuple[np.ndarray, float]:
    """A starting 12-state from the first samples of a tracked flight.

    At each of the first ``n_samples`` times at which every marker was measured,
    the pose (centre of mass r, attitude R_NC) is the least-squares rigid fit of
    the body-frame layout to the measured positions (:func:`marker_pose`).  From
    R_NC = R1(φ) R2(θ) R3(γ): θ = asin R[0,2], φ = atan2(−R[1,2], R[2,2]) (the disc
    normal, i.e. the plane through the markers) and γ = atan2(−R[0,1], R[0,0])
    (where the markers are around the axis).  Positions and (unwrapped) angles are
    fitted with a quadratic in time; its value and slope at the first time give
    r, the inertial velocity (then (u, v, w) = T(φ, θ)ᵀ v_N, ``frames.T_NB``) and
    φ', θ', γ'.

    Args:
        data: the flight.
        markers: body-frame marker positions [m], shape (n_markers, 3); at least
            three, not on one line.
        n_samples: how many early samples to use (at least 2).

    Returns:
        ``(state, t0)``: the 12-state at ``t0`` as a NumPy array, the flight's first
        time [s].  (u, v, w) go through ``T_NB`` in JAX's default precision (float32
        without x64, the precision the fit then runs in).

    Raises:
        ValueError: for fewer than two times with every marker measured, or a
            marker layout that does not fix the attitude.
    """
    m = check_markers(markers)
    if m.shape[0] < 3 or np.linalg.matrix_rank(m - m.mean(axis=0), tol=1e-9) < 2:
        raise ValueError("the attitude needs at least three markers that are not on one line")
    times, grid = data.positions(m.shape[0])
    complete = np.all(np.isfinite(grid), axis=(1, 2))
    if complete.sum() < 2:
        raise ValueError(
            "estimating the initial state needs at least two times at which every marker "
            f"was measured, found {int(complete.sum())}"
        )
    idx = np.flatnonzero(complete)[: max(2, n_samples)]
    t0 = float(times[0])
    poses = [marker_pose(m, grid[i]) for i in idx]
    r = np.stack([p[0] for p in poses])
    R = np.stack([p[1] for p in poses])
    theta = np.arcsin(np.clip(R[:, 0, 2], -1.0, 1.0))
    phi = np.unwrap(np.arctan2(-R[:, 1, 2], R[:, 2, 2]))
    gamma = np.unwrap(np.arctan2(-R[:, 0, 1], R[:, 0, 0]))
    # The quadratic is in t − t0, so it gives the state at the flight's first time
    # even when not every marker was seen then (extrapolating a little).
    value, slope = _slope_at(times[idx], t0, np.column_stack([r, phi, theta, gamma]))
    position, angles = value[:3], value[3:]
    v_N, rates = slope[:3], slope[3:]
    T = np.asarray(_T_NB(angles[0], angles[1]), dtype=float)
    uvw = T.T @ v_N
    return np.concatenate([position, uvw, angles, rates]), t0
