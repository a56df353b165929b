"""Solving a flight: :func:`simulate` and the :class:`Trajectory` it returns.

One call integrates one throw with diffrax's ``Tsit5`` and an adaptive PID
step-size controller.  The solve ends at ``t_end``, or earlier at an event:

* **ground** (``ground=True``): z = 0, located by a Newton root find on the
  dense output, so the landing time and point are exact to ``root_tol`` and
  differentiable (diffrax differentiates through the root find);
* **Euler singularity**: |cos θ| falls to :data:`EULER_MARGIN`, where the 1-2-3
  set degenerates; the solve stops with the status ``euler_singularity``
  instead of producing NaNs.

Nothing here raises on a failed solve: the result carries a status code per
throw (see :data:`STATUS_NAMES`), so a vmapped batch reports each throw.
Python-side, concrete inputs are validated before tracing (``_checks.py``).
"""

import math

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import optimistix as optx
from jaxtyping import Array, ArrayLike, Bool, Float, Int

from ._checks import check_inputs, check_output_times, invalid_input_mask
from .aerodynamics import Coefficients
from .dynamics import EULER_MARGIN, vector_field
from .parameters import Disc, Environment
from .state import State

__all__ = ["simulate", "Trajectory", "STATUS_NAMES", "status_name", "output_times"]

STATUS_NAMES: tuple[str, ...] = (
    "reached_t_end",
    "landed",
    "euler_singularity",
    "max_steps_reached",
    "dt_min_reached",
    "solver_failed",
    "invalid_input",
)
"""Meaning of :attr:`Trajectory.status`: index → name.  ``reached_t_end`` and
``landed`` are successes; the others are failures."""

REACHED_T_END, LANDED, EULER_SINGULARITY, MAX_STEPS, DT_MIN, SOLVER_FAILED, INVALID_INPUT = range(7)


def status_name(code) -> str:
    """The name of a status code (a Python int or a concrete scalar array)."""
    return STATUS_NAMES[int(code)]


class Trajectory(eqx.Module):
    """The solution of one flight.

    Attributes:
        ts: the requested output times [s], shape (n,); entries after the end of
            the flight are ``inf``.
        ys: the states at ``ts``, shape (n, 12) ordered as ``STATE_NAMES``; rows
            after the end of the flight are ``inf``.
        t_final: time at which the solve ended [s]: the exact landing time, the
            time of an Euler-singularity stop, or ``t_end``.
        y_final: the state at ``t_final``, shape (12,).
        landed: whether the disc reached the ground (z = 0).
        status: index into :data:`STATUS_NAMES`.
        n_steps: number of accepted solver steps.
    """

    ts: Float[Array, " n"]
    ys: Float[Array, "n 12"]
    t_final: Float[Array, ""]
    y_final: Float[Array, "12"]
    landed: Bool[Array, ""]
    status: Int[Array, ""]
    n_steps: Int[Array, ""]

    @property
    def succeeded(self) -> Bool[Array, ""]:
        """True where the solve reached ``t_end`` or the ground."""
        return (self.status == REACHED_T_END) | (self.status == LANDED)

    @property
    def status_name(self) -> str:
        """The status as a string (one unbatched, concrete trajectory)."""
        return status_name(self.status)

    @property
    def final_state(self) -> State:
        """:attr:`y_final` as a named :class:`State`."""
        return State.from_array(self.y_final)

    def rows(self):
        """The output as a NumPy array of rows ``(t, *state)``: each grid time up
        to the end of the flight, then, when the disc landed (or the solve
        stopped early), a last row at :attr:`t_final`.  Concrete, unbatched only.
        """
        import numpy as np

        ts, ys = np.asarray(self.ts), np.asarray(self.ys)
        t_final = float(self.t_final)
        keep = np.isfinite(ts) & (ts <= t_final)
        rows = np.column_stack([ts[keep], ys[keep]])
        ended_early = int(self.status) != REACHED_T_END
        if ended_early and (rows.shape[0] == 0 or rows[-1, 0] < t_final):
            last = np.concatenate([[t_final], np.asarray(self.y_final)])
            rows = np.vstack([rows, last[None]])
        return rows


# Event values are returned in JAX's default float type: diffrax compares them in a
# lax.cond against a Python 0.0, which has that type (float64 under x64 even when
# the state is float32).
def _event_value(x):
    return jnp.asarray(x, jnp.result_type(float))


def _ground(t, y, args, **kwargs):
    return _event_value(y[2])


def _euler_margin(side):
    """Event function, positive while |cos θ| > EULER_MARGIN on the side of ±π/2
    where the flight started (``side`` = sign of cos θ0).  It uses the signed
    cos θ, so a step that jumps across cos θ = 0 still changes its sign; a test
    on |cos θ| alone could be stepped over."""

    def cond(t, y, args, **kwargs):
        return _event_value(side * jnp.cos(y[7]) - EULER_MARGIN)

    return cond


@eqx.filter_jit
def _solve(
    y0, coefficients, disc, environment, t_end, ts, ground, rtol, atol, max_steps, root_tol, adjoint
):
    invalid = invalid_input_mask(y0, coefficients, disc, environment, t_end, ground)
    invalid |= ~jnp.all(jnp.isfinite(ts))
    # An invalid throw is integrated from a harmless placeholder (so that nothing
    # non-finite enters the solver) and reported with the status invalid_input.
    placeholder = jnp.zeros_like(y0).at[2].set(1.0).at[3].set(1.0)
    y0 = jnp.where(invalid, placeholder, y0)
    safe = lambda x, ok: jnp.where(invalid, ok, x)  # noqa: E731
    disc = jax.tree.map(lambda x: safe(x, 1.0), disc)
    environment = jax.tree.map(lambda x: safe(x, 1.0), environment)
    coefficients = jax.tree.map(lambda x: safe(x, 0.0), coefficients)
    # A bad t_end is replaced too; the output times are kept inside [0, t_end] so
    # that nothing inside the solve can raise for a bad throw.
    t_end = jnp.where(jnp.isfinite(t_end) & (t_end > 0), t_end, 1.0)
    ts = jnp.clip(jnp.where(jnp.isfinite(ts), ts, 0.0), 0.0, t_end)

    side = jnp.where(jnp.cos(y0[7]) >= 0, 1.0, -1.0).astype(y0.dtype)
    conds = (_ground, _euler_margin(side)) if ground else (_euler_margin(side),)
    event = diffrax.Event(conds, root_finder=optx.Newton(rtol=root_tol, atol=root_tol))
    # Separate sub-saves: with one SaveAt(ts=..., t1=True), an event puts the
    # final value right after the last saved grid time, not at the end.
    if ts.shape[0] > 0:
        saveat = diffrax.SaveAt(subs=[diffrax.SubSaveAt(ts=ts), diffrax.SubSaveAt(t1=True)])
    else:
        saveat = diffrax.SaveAt(subs=[diffrax.SubSaveAt(t1=True)])
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(vector_field),
        diffrax.Tsit5(),
        t0=jnp.zeros_like(t_end),
        t1=t_end,
        dt0=None,
        y0=y0,
        args=(coefficients, disc, environment),
        saveat=saveat,
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol),
        event=event,
        max_steps=max_steps,
        adjoint=diffrax.ForwardMode()
        if adjoint == "forward"
        else diffrax.RecursiveCheckpointAdjoint(),
        throw=False,
    )
    final_ts, final_ys = sol.ts[-1], sol.ys[-1]
    grid_ts, grid_ys = (
        (sol.ts[0], sol.ys[0]) if ts.shape[0] > 0 else (ts, jnp.zeros((0, 12), ts.dtype))
    )
    res = sol.result
    by_event = res == diffrax.RESULTS.event_occurred
    landed = by_event & sol.event_mask[0] if ground else jnp.asarray(False)
    singular = by_event & sol.event_mask[-1]
    status = jnp.select(
        [
            invalid,
            landed,
            singular,
            res == diffrax.RESULTS.successful,
            res == diffrax.RESULTS.max_steps_reached,
            res == diffrax.RESULTS.dt_min_reached,
        ],
        [INVALID_INPUT, LANDED, EULER_SINGULARITY, REACHED_T_END, MAX_STEPS, DT_MIN],
        default=SOLVER_FAILED,
    )
    return Trajectory(
        ts=grid_ts,
        ys=grid_ys,
        t_final=final_ts[0],
        y_final=final_ys[0],
        landed=landed,
        status=status,
        n_steps=sol.stats["num_steps"],
    )


def _as_vector(state0) -> Float[Array, "12"]:
    if isinstance(state0, State):
        return state0.to_array()
    y0 = jnp.asarray(state0)
    if y0.shape != (12,):
        raise ValueError(f"state0 must be a State or have shape (12,), got shape {y0.shape}")
    return y0


def output_times(t_end: float, dt: float) -> Float[Array, " n"]:
    """The regular output grid ``0, dt, 2 dt, …`` up to and including ``t_end`` [s]."""
    n = math.floor(t_end / dt * (1 + 1e-12)) + 1
    # Clipped so that round-off in n * dt never puts a point past t_end.
    return jnp.minimum(jnp.arange(n) * jnp.asarray(dt), t_end)


def simulate(
    state0: State | Float[ArrayLike, "12"],
    coefficients: Coefficients,
    disc: Disc | None = None,
    environment: Environment | None = None,
    *,
    t_end: float = 10.0,
    dt: float | None = 0.01,
    ts: Float[ArrayLike, " n"] | None = None,
    ground: bool = True,
    rtol: float = 1e-8,
    atol: float = 1e-8,
    max_steps: int = 10_000,
    root_tol: float | None = None,
    adjoint: str = "reverse",
) -> Trajectory:
    """Simulates one flight of the Hubbard & Hummel model.

    Args:
        state0: release state (a :class:`State` or a 12-vector ordered as
            :data:`STATE_NAMES`).
        coefficients: aerodynamic coefficients.
        disc: mass properties and size; defaults to the paper's Table 2 disc.
        environment: air density and gravity; defaults to the paper's Table 2.
        t_end: latest end time [s] (a concrete number or a traced scalar).
        dt: spacing of the regular output grid [s]; ``None`` for none (only the
            final state).  Ignored when ``ts`` is given.
        ts: explicit output times [s] in ``[0, t_end]``, increasing.
        ground: stop at z = 0 (exact landing via a root find).  The paper's
            section-4 flights run with ``ground=False``.
        rtol, atol: relative and absolute tolerances of the step-size controller.
        max_steps: step budget; exceeding it gives the status ``max_steps_reached``.
        root_tol: tolerance of the Newton root find of the landing time [s];
            default ``max(1e-12, 100 ε)`` for the state's float type (1e-12 in
            float64, about 1e-5 in float32).
        adjoint: how derivatives are taken through the solve: ``"reverse"``
            (diffrax's ``RecursiveCheckpointAdjoint``: ``jax.grad``/``jacrev``, the
            right choice for a scalar of many inputs) or ``"forward"``
            (``ForwardMode``: ``jax.jvp``/``jacfwd``, cheaper for few inputs and
            needed by forward-mode least squares).

    Returns:
        A :class:`Trajectory`.  Solver failures are reported in its ``status``,
        never raised; a call under ``jax.vmap`` reports one status per throw.

    Raises:
        ValueError: for concrete inputs that cannot describe a flight: a
            non-finite state or parameter, a non-positive mass, inertia, diameter,
            area, density or gravity, θ within :data:`EULER_MARGIN` of ±π/2, a
            release at or below the ground with ``ground=True``, or a bad grid.
            Traced inputs (under ``jit``/``vmap``) get the status
            ``invalid_input`` instead.
    """
    disc = Disc() if disc is None else disc
    environment = Environment() if environment is None else environment
    if not isinstance(coefficients, Coefficients):
        raise TypeError(f"coefficients must be a Coefficients, got {type(coefficients).__name__}")
    y0 = _as_vector(state0)
    # One dtype for everything, from the state (float64 when x64 is on), and no
    # weak types: otherwise equal calls could compile twice.
    dtype = y0.dtype if jnp.issubdtype(y0.dtype, jnp.floating) else jnp.result_type(float)
    y0 = jnp.asarray(y0, dtype)
    coefficients, disc, environment = jax.tree.map(
        lambda x: jnp.asarray(x, dtype), (coefficients, disc, environment)
    )
    check_inputs(y0, coefficients, disc, environment, t_end, ground)
    if ts is None:
        if dt is None:
            ts = jnp.zeros((0,), y0.dtype)
        else:
            if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
                raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
            if not isinstance(t_end, (int, float)):
                raise ValueError("a traced t_end needs explicit output times: pass ts (or dt=None)")
            ts = output_times(float(t_end), float(dt))
    ts = jnp.asarray(ts, dtype=y0.dtype)
    check_output_times(ts, t_end)
    if root_tol is None:
        root_tol = max(1e-12, 100 * float(jnp.finfo(dtype).eps))
    t_end = jnp.asarray(t_end, dtype=y0.dtype)
    if adjoint not in ("reverse", "forward"):
        raise ValueError(f"adjoint must be 'reverse' or 'forward', got {adjoint!r}")
    return _solve(
        y0, coefficients, disc, environment, t_end, ts,
        bool(ground), float(rtol), float(atol), int(max_steps), float(root_tol), adjoint,
    )  # fmt: skip
