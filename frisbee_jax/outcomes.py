"""Flight outcomes as differentiable functions of the release and the model.

Every outcome is computed from a :class:`~frisbee_jax.Trajectory` whose end is
the exact, root-found landing, so derivatives include the change of the landing
time (diffrax differentiates through the event's root find).

Definitions (positions in N, z up; the release is at t = 0):

* ``t_land`` — time of landing [s] (``t_final``: the time the solve ended, ``t_end``
  if it did not land, or the time of a solver stop);
* ``x_land``, ``y_land`` — landing point [m];
* ``range`` — horizontal distance from the release point to the landing point [m];
* ``max_height`` — highest z of the centre of mass [m], from a cubic Hermite
  interpolant of z and z' between output times (error O(dt⁴), below 1e-8 m at
  the default dt = 0.02 s);
* ``lateral`` — signed horizontal distance of the landing point from the line of
  the release's horizontal velocity, positive to the left (+y for a throw along
  +x) [m];
* ``heading_change`` — change of the heading of the horizontal velocity from
  release to landing, positive counter-clockwise seen from above (a left turn)
  [rad]; accumulated over the output grid, so turns beyond ±π are counted;
* ``time_aloft`` — time in the air [s] (equal to ``t_land``, as the release is at t = 0).

A throw that has not landed by ``t_end`` keeps finite outcomes evaluated at
``t_end`` and the status ``reached_t_end``; a failed solve keeps its failure
status.  Never mix them with landed throws: check :attr:`Outcomes.landed`.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float, Int

from ._arrays import as_dtype
from ._atan2 import atan2
from ._checks import Inputs, check_inputs
from .dynamics import Z_HEIGHT_VELOCITY, Z_VXY, Z_XY
from .frames import T_NB
from .parameters import Disc, Environment
from .settings import ACCURATE
from .simulation import (
    Status,
    Trajectory,
    diffeqsolve,
    prepare,
    resolve_settings,
    solve_status,
)
from .state import IPHI, ITHETA, IX, IY, IZ, VELOCITY, State

__all__ = ["Outcomes", "OUTCOME_NAMES", "flight_outcomes", "outcomes"]


OUTCOME_NAMES: tuple[str, ...] = (
    "t_land", "x_land", "y_land", "range", "max_height", "lateral", "heading_change", "time_aloft",
)  # fmt: skip
"""The outcome fields of :class:`Outcomes`, in order."""


class Outcomes(eqx.Module):
    """Outcomes of one flight (see the module docstring for definitions and units).

    Attributes:
        t_land, x_land, y_land, range, max_height, lateral, heading_change,
        time_aloft: the outcomes [s, m, m, m, m, m, rad, s].
        status: the solver's :class:`~frisbee_jax.Status` code.
    """

    t_land: Float[Array, ""]
    x_land: Float[Array, ""]
    y_land: Float[Array, ""]
    range: Float[Array, ""]
    max_height: Float[Array, ""]
    lateral: Float[Array, ""]
    heading_change: Float[Array, ""]
    time_aloft: Float[Array, ""]
    status: Int[Array, ""]

    @property
    def landed(self) -> Bool[Array, ""]:
        """True where the disc reached the ground."""
        return self.status == Status.LANDED

    @property
    def status_label(self) -> str:
        """``"landed"``, ``"not_landed"`` or the solver's failure reason (unbatched)."""
        return outcome_status_label(self.status)

    def as_dict(self) -> dict[str, float]:
        """The outcomes as ``{name: float}`` (unbatched, concrete values only)."""
        return {n: float(getattr(self, n)) for n in OUTCOME_NAMES}


def outcomes_tree():
    """The tree structure of an :class:`Outcomes` (every field an array)."""
    return jax.tree.structure(Outcomes(**dict.fromkeys(OUTCOME_NAMES, 0.0), status=0))


def outcome_status_label(code) -> str:
    """``"landed"``, ``"not_landed"`` (reached ``t_end`` in the air) or the failure name:
    the :attr:`Status.outcome_label` of a code."""
    return Status(int(code)).outcome_label


def _safe_norm(x, y):
    r2 = x * x + y * y
    ok = r2 > 0
    return jnp.where(ok, jnp.sqrt(jnp.where(ok, r2, 1.0)), 0.0)


def _inertial_velocity(ys):
    return jax.vmap(lambda y: T_NB(y[IPHI], y[ITHETA]) @ y[VELOCITY])(ys)


def _hermite_max(t0, t1, z0, z1, m0, m1):
    """Maximum over [t0, t1] of the cubic Hermite interpolant of (z, z')."""
    h = t1 - t0
    d = z0 - z1
    # p(s) = a s³ + b s² + c s + z0 on s ∈ [0, 1]; p'(s) = 3a s² + 2b s + c.
    a = 2 * d + h * (m0 + m1)
    b = -3 * d - h * (2 * m0 + m1)
    c = h * m0
    A, B = 3 * a, 2 * b
    disc = B * B - 4 * A * c
    sq = jnp.sqrt(jnp.where(disc > 0, disc, 0.0))
    quad = jnp.abs(A) > 1e-12 * (jnp.abs(B) + jnp.abs(c) + 1e-300)
    A_safe = jnp.where(quad, A, 1.0)
    B_safe = jnp.where(jnp.abs(B) > 0, B, 1.0)
    roots = jnp.stack(
        [
            jnp.where(quad, (-B + sq) / (2 * A_safe), -c / B_safe),
            jnp.where(quad, (-B - sq) / (2 * A_safe), -c / B_safe),
        ]
    )
    ok = (roots > 0) & (roots < 1) & ((disc >= 0) | ~quad) & (h > 0)
    s = jnp.where(ok, roots, 0.0)
    p = ((a * s + b) * s + c) * s + z0
    candidates = jnp.concatenate([jnp.stack([z0, z1]), jnp.where(ok, p, -jnp.inf)])
    return jnp.max(candidates)


def flight_outcomes(trajectory: Trajectory, state0: State | Float[Array, "12"]) -> Outcomes:
    """The outcomes of one solved flight.

    Args:
        trajectory: the result of :func:`~frisbee_jax.simulate` from ``state0``,
            with an output grid (``dt`` not ``None``) for ``max_height`` and
            ``heading_change``.
        state0: the release state.

    Returns:
        :class:`Outcomes`; differentiable with respect to everything the
        trajectory depends on.

    Raises:
        ValueError: for a trajectory without an output grid (``dt=None``).
    """
    if trajectory.ts.shape[0] == 0:
        raise ValueError(
            "flight_outcomes needs a trajectory with an output grid: simulate with dt "
            "(e.g. dt=0.02), not dt=None"
        )
    y0 = state0.to_array() if isinstance(state0, State) else jnp.asarray(state0)
    t_final, y_final = trajectory.t_final, trajectory.y_final
    # The grid up to the end of the flight, then the final (landing) row; rows past
    # the end are replaced by the final row, giving zero-length intervals.
    valid = jnp.isfinite(trajectory.ts) & (trajectory.ts <= t_final)
    ts = jnp.concatenate([jnp.where(valid, trajectory.ts, t_final), t_final[None]])
    ys = jnp.concatenate([jnp.where(valid[:, None], trajectory.ys, y_final), y_final[None]])
    vN = _inertial_velocity(ys)

    z, vz = ys[:, IZ], vN[:, 2]
    seg_max = jax.vmap(_hermite_max)(ts[:-1], ts[1:], z[:-1], z[1:], vz[:-1], vz[1:])
    max_height = jnp.maximum(jnp.max(seg_max), jnp.max(z))

    # Heading of the horizontal velocity, accumulated over the grid.
    vx, vy = vN[:, 0], vN[:, 1]
    cross = vx[:-1] * vy[1:] - vy[:-1] * vx[1:]
    dot = vx[:-1] * vx[1:] + vy[:-1] * vy[1:]
    moved = (cross != 0) | (dot != 0)
    dpsi = jnp.where(
        moved,
        atan2(jnp.where(moved, cross, 0.0), jnp.where(moved, dot, 1.0)),
        0.0,
    )
    heading_change = jnp.sum(dpsi)

    return _at_the_end(trajectory, y0, max_height, heading_change)


def end_outcomes(trajectory: Trajectory, state0) -> Outcomes:
    """The outcomes of a flight that need only its end (``t_final``, ``y_final``): the
    landing time and point, range, lateral, time aloft and status, equal to those of
    :func:`flight_outcomes`; ``max_height`` and ``heading_change`` (which need the
    output grid) are NaN.  For objectives of the landing alone, whose design steps then
    solve without an output grid (``Objective.grid``)."""
    y0 = state0.to_array() if isinstance(state0, State) else jnp.asarray(state0)
    nan = jnp.full((), jnp.nan, trajectory.t_final.dtype)
    return _at_the_end(trajectory, y0, nan, nan)


def _at_the_end(trajectory: Trajectory, y0, max_height, heading_change) -> Outcomes:
    """:func:`release_outcomes` of a flight from the release state ``y0`` to the end of
    ``trajectory``, with its apex and turn."""
    v0 = T_NB(y0[IPHI], y0[ITHETA]) @ y0[VELOCITY]
    xy = slice(IX, IY + 1)
    return release_outcomes(
        trajectory.y_final[xy], trajectory.t_final, y0[xy], v0[:2], max_height,
        heading_change, trajectory.status,
    )  # fmt: skip


def heading_turn(vx0, vy0, vx1, vy1):
    """The turn of the horizontal velocity from (vx0, vy0) to (vx1, vy1), in
    (−π, π] [rad], positive counter-clockwise; 0 where either is zero."""
    cross = vx0 * vy1 - vy0 * vx1
    dot = vx0 * vx1 + vy0 * vy1
    moved = (cross != 0) | (dot != 0)
    return jnp.where(moved, atan2(jnp.where(moved, cross, 0.0), jnp.where(moved, dot, 1.0)), 0.0)


def hermite_max(t0, t1, z0, z1, m0, m1):
    """Maximum over [t0, t1] of the cubic Hermite interpolant of (z, z')."""
    return _hermite_max(t0, t1, z0, z1, m0, m1)


def release_outcomes(xy_final, t_final, xy0, v0_xy, max_height, heading_change, status):
    """The :class:`Outcomes` of a flight from the release point ``xy0`` [m], its
    horizontal velocity ``v0_xy`` [m/s] in N, the end point ``xy_final`` [m] at
    ``t_final`` [s], and the accumulated apex and turn."""
    dx, dy = xy_final[0] - xy0[0], xy_final[1] - xy0[1]
    v0x, v0y = v0_xy[0], v0_xy[1]
    h0 = _safe_norm(v0x, v0y)
    h0_safe = jnp.where(h0 > 0, h0, 1.0)
    lateral = jnp.where(h0 > 0, (v0x * dy - v0y * dx) / h0_safe, 0.0)
    return Outcomes(
        t_land=t_final,
        x_land=xy_final[0],
        y_land=xy_final[1],
        range=_safe_norm(dx, dy),
        max_height=max_height,
        lateral=lateral,
        heading_change=heading_change,
        time_aloft=t_final,
        status=status,
    )


def _summary(t, z, model):
    """What the exact outcomes need of each step end: height and N velocity."""
    return z[Z_HEIGHT_VELOCITY]


@eqx.filter_jit
def _solve_outcomes(y0, coefficients, disc, environment, t_end, tolerances, settings, root_tol):
    import diffrax  # here, not at the top: a stored program runs without it (0.2 s)

    invalid, z0, model, t_end = prepare(y0, coefficients, disc, environment, t_end, True)
    saveat = diffrax.SaveAt(
        subs=[diffrax.SubSaveAt(steps=True, fn=_summary), diffrax.SubSaveAt(t1=True)]
    )
    sol = diffeqsolve(z0, model, t_end, saveat, settings, True, root_tol, tolerances)
    status, _ = solve_status(invalid, sol, True)
    t_final, z_final = sol.ts[1][0], sol.ys[1][0]
    # Every accepted step end, then the end of the flight; rows past it (inf) are
    # replaced by the final row, giving zero-length intervals.
    valid = jnp.isfinite(sol.ts[0]) & (sol.ts[0] <= t_final)
    ts = jnp.concatenate([jnp.zeros((1,), t_final.dtype), jnp.where(valid, sol.ts[0], t_final)])
    ss = jnp.where(valid[:, None], sol.ys[0], z_final[Z_HEIGHT_VELOCITY])
    ss = jnp.concatenate([z0[None, Z_HEIGHT_VELOCITY], ss])
    ts = jnp.concatenate([ts, t_final[None]])
    ss = jnp.concatenate([ss, z_final[None, Z_HEIGHT_VELOCITY]])
    z, vx, vy, vz = ss[:, 0], ss[:, 1], ss[:, 2], ss[:, 3]
    seg_max = jax.vmap(_hermite_max)(ts[:-1], ts[1:], z[:-1], z[1:], vz[:-1], vz[1:])
    turns = heading_turn(vx[:-1], vy[:-1], vx[1:], vy[1:])
    return release_outcomes(
        z_final[Z_XY], t_final, z0[Z_XY], z0[Z_VXY], jnp.max(seg_max), jnp.sum(turns), status
    )


def outcomes(
    state0,
    coefficients,
    disc=None,
    environment=None,
    *,
    settings=None,
    **overrides,
) -> Outcomes:
    """Simulates a throw to the ground and returns its exact :class:`Outcomes`.

    The apex and the turn are taken over every accepted solver step, not an
    output grid: ``max_height`` is the largest maximum of the cubic Hermite
    interpolants of (z, z') over the steps (closed-form root of z' = 0; error
    O(h⁴) of the step h, far below the solver's tolerance), and
    ``heading_change`` sums the turn of the horizontal velocity over each step,
    which is exact while a step turns by less than π.  The batched engine of
    :func:`~frisbee_jax.sweep` accumulates the same quantities step by step.

    Args:
        state0: release state (:class:`State`, :class:`~frisbee_jax.Throw` or 12-vector).
        coefficients, disc, environment: as for :func:`~frisbee_jax.simulate`.
        settings: a :class:`~frisbee_jax.SolveSettings` (default ``ACCURATE``;
            its ``dt`` is not used).
        **overrides: fields of the settings to replace (``t_end``, ``rtol``, …).

    Example (float64 on)::

        >>> import frisbee_jax as fj
        >>> preset = fj.disc_preset("ultrastar")
        >>> throw = fj.Throw(speed=14.0, launch_angle=0.1, nose=0.05, spin=-60.0, height=1.0)
        >>> o = fj.outcomes(throw, preset.coefficients, preset.disc)
        >>> o.status_label, round(float(o.range), 2), round(float(o.t_land), 3)
        ('landed', 18.19, 2.227)
    """
    inputs, settings = outcome_inputs(
        state0, coefficients, disc, environment, settings=settings, **overrides
    )
    root_tol = settings.root_tolerance(float(jnp.finfo(inputs.y0.dtype).eps))
    y0, coefficients, disc, environment, t_end, _, _ = inputs
    tolerances = settings.tolerances(inputs.y0.dtype)
    return _solve_outcomes(
        y0, coefficients, disc, environment, t_end, tolerances, settings.solve_key(), root_tol
    )


def outcome_inputs(
    state0, coefficients, disc=None, environment=None, *, settings=None, **overrides
):
    """The inputs of :func:`outcomes` with their defaults, as arrays of the state's
    float type, and its settings, after the input rules have been checked on every
    concrete value.

    Returns:
        ``(inputs, settings)``: an :class:`~frisbee_jax._checks.Inputs` (ground on)
        and the :class:`~frisbee_jax.SolveSettings`.

    Raises:
        ValueError: for a state that is not 12 long, bad settings, or a concrete
            value that breaks an input rule.
    """
    if hasattr(state0, "to_state"):
        state0 = state0.to_state()
    overrides.pop("dt", None)  # no output grid here
    settings, t_end = resolve_settings(settings, ACCURATE, **overrides)
    y0 = state0.to_array() if isinstance(state0, State) else jnp.asarray(state0)
    if y0.shape != (12,):
        raise ValueError(f"state0 must be a State or have shape (12,), got shape {y0.shape}")
    disc = Disc() if disc is None else disc
    environment = Environment() if environment is None else environment
    dtype = y0.dtype if jnp.issubdtype(y0.dtype, jnp.floating) else jnp.result_type(float)
    y0 = as_dtype(y0, dtype)
    coefficients, disc, environment, t_end = jax.tree.map(
        lambda x: as_dtype(x, dtype), (coefficients, disc, environment, t_end)
    )
    inputs = Inputs(y0, coefficients, disc, environment, t_end, ground=True)
    check_inputs(inputs)
    return inputs, settings
