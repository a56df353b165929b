"""Solving a flight: :func:`simulate` and the :class:`Trajectory` it returns.

One call integrates one throw with a diffrax Runge–Kutta solver (Tsit5 by
default) and an adaptive PID step-size controller, in the singularity-free
internal form of ``dynamics.py``; the output is converted to the paper's
12-state as it is saved.  The solve ends at ``t_end``, or earlier at the
**ground** (``ground=True``): z = 0, located by a Newton root find on the dense
output, so the landing time and point are exact to ``root_tol`` and
differentiable (diffrax differentiates through the root find).  Every attitude
flies: zero spin, upside down, tumbling through θ = ±90°.

Nothing here raises on a failed solve: the result carries a status code per
throw (a :class:`Status`), so a vmapped batch reports each throw.
Python-side, concrete inputs are validated before tracing, and traced ones get the
status ``invalid_input``, both from the one table of rules in ``_checks.py``.
The solver settings are one :class:`~frisbee_jax.SolveSettings` (``settings.py``).
"""

import enum
import functools
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Bool, Float, Int

from . import _exported
from ._arrays import as_dtype
from ._checks import Inputs, check_inputs, check_output_times, invalid_input_mask
from .aerodynamics import Coefficients
from .dynamics import Z_HEIGHT, Model, to_internal, to_paper, vector_field
from .parameters import Disc, Environment
from .settings import ACCURATE, SolveSettings
from .state import ITHETA, IU, IZ, STATE_NAMES, State
from .tables import TableCoefficients
from .wind import AbstractWind

__all__ = ["simulate", "Trajectory", "Status", "STATUS_NAMES", "status_name", "output_times"]


class Status(enum.IntEnum):
    """How a solve ended: the value of :attr:`Trajectory.status` (an integer code,
    usable as one inside ``jit``), with its :attr:`label` (the name in the CSV and
    JSON outputs) and :attr:`message` (what it means, in a user's words).
    ``REACHED_T_END`` and ``LANDED`` are successes; the others are failures."""

    def __new__(cls, code: int, label: str, message: str):
        member = int.__new__(cls, code)
        member._value_ = code
        member.label = label
        member.message = message
        return member

    REACHED_T_END = 0, "reached_t_end", "the disc was still in the air at t_end"
    LANDED = 1, "landed", "the disc landed"
    MAX_STEPS = (
        2,
        "max_steps_reached",
        "the solver used its whole step budget (max_steps) before the flight ended: "
        "the release is probably implausible (a very fast spin or speed); "
        "otherwise raise max_steps or loosen rtol/atol",
    )
    DT_MIN = (
        3,
        "dt_min_reached",
        "the step size fell below its minimum: the flight is too stiff to solve",
    )
    SOLVER_FAILED = 4, "solver_failed", "the solver failed (a non-finite value in the flight)"
    INVALID_INPUT = (
        5,
        "invalid_input",
        "the inputs cannot describe a flight (a non-finite or non-physical value)",
    )

    @property
    def succeeded(self) -> bool:
        """Whether this is a success: ``REACHED_T_END`` or ``LANDED`` (as
        :attr:`Trajectory.succeeded`, for one code, in Python)."""
        return self in (Status.REACHED_T_END, Status.LANDED)

    @property
    def outcome_label(self) -> str:
        """The label of a throw's outcomes: ``"not_landed"`` for ``reached_t_end``
        (still in the air at ``t_end``), else :attr:`label`."""
        return "not_landed" if self is Status.REACHED_T_END else self.label

    @classmethod
    def from_label(cls, label: str) -> "Status":
        """The status of a :attr:`label` or an :attr:`outcome_label`."""
        for status in cls:
            if label in (status.label, status.outcome_label):
                return status
        raise ValueError(f"unknown status {label!r}")


# The members by name, as the modules that compare status arrays import them.
REACHED_T_END, LANDED, MAX_STEPS, DT_MIN, SOLVER_FAILED, INVALID_INPUT = Status

STATUS_NAMES: tuple[str, ...] = tuple(status.label for status in Status)
"""The :attr:`Status.label` of each code, in code order."""


def status_name(code) -> str:
    """The label of a status code (a Python int or a concrete scalar array)."""
    return Status(int(code)).label


class Trajectory(eqx.Module):
    """The solution of one flight.

    Attributes:
        ts: the requested output times [s], shape (n,); entries after the end of
            the flight are ``inf``.
        ys: the states at ``ts``, shape (n, 12) ordered as ``STATE_NAMES``; rows
            after the end of the flight are ``inf``.
        t_final: time at which the solve ended [s]: the exact landing time, the
            time of a solver stop, or ``t_end``.
        y_final: the state at ``t_final``, shape (12,).
        landed: whether the disc reached the ground (z = 0).
        status: the :class:`Status` code.
        n_steps: number of solver steps (attempted).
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
        return (self.status == Status.REACHED_T_END) | (self.status == Status.LANDED)

    @property
    def status_name(self) -> str:
        """The status as a string (one unbatched, concrete trajectory)."""
        return status_name(self.status)

    @property
    def final_state(self) -> State:
        """:attr:`y_final` as a named :class:`State`."""
        return State.from_array(self.y_final)

    def summary_lines(self, state0) -> list[str]:
        """The flight from the release state ``state0`` (12,) to its end, as the lines
        of ``frisbee simulate``'s summary: the status, the landing (or final) point, the
        travel, the drop, the spin and the final angles.  Concrete, unbatched only."""
        s0, sf = (dict(zip(STATE_NAMES, np.asarray(y, float).tolist(), strict=True))
                  for y in (state0, self.y_final))  # fmt: skip

        def omega3(s):  # the spin rate about the disc axis, phi' sin(theta) + gamma'
            return s["phi_dot"] * math.sin(s["theta"]) + s["gamma_dot"]

        if bool(self.landed):
            end = f"landing      x = {sf['x']:.4f} m, y = {sf['y']:.4f} m"
        else:
            end = f"final point  x = {sf['x']:.4f} m, y = {sf['y']:.4f} m, z = {sf['z']:.4f} m"
        return [
            f"status       {self.status_name} at t = {float(self.t_final):.4g} s "
            f"({int(self.n_steps)} solver steps)",
            end,
            f"x travel     {sf['x'] - s0['x']:.4f} m (y drift {sf['y'] - s0['y']:.4f} m)",
            f"drop         {s0['z'] - sf['z']:.4f} m (z {s0['z']:.4f} -> {sf['z']:.4f} m)",
            f"spin         gamma_dot {s0['gamma_dot']:.4g} -> {sf['gamma_dot']:.4g} rad/s "
            f"(spin rate omega3 {omega3(s0):.4g} -> {omega3(sf):.4g} rad/s)",
            f"final angles phi = {sf['phi']:.4f} rad, theta = {sf['theta']:.4f} rad",
        ]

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
        ended_early = int(self.status) != Status.REACHED_T_END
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
    return _event_value(y[Z_HEIGHT])  # y: the internal state


def prepare(y0, coefficients, disc, environment, t_end, ground):
    """The traced preamble shared by every solve: the invalid-input mask, and
    harmless placeholders for an invalid throw (so that nothing non-finite enters
    the solver), the branch of the reported Euler set, and the internal state.

    Returns ``(invalid, z0, model, t_end)``.
    """
    invalid = invalid_input_mask(Inputs(y0, coefficients, disc, environment, t_end, ground=ground))
    placeholder = jnp.zeros_like(y0).at[IZ].set(1.0).at[IU].set(1.0)
    y0 = jnp.where(invalid, placeholder, y0)
    safe = lambda x, ok: jnp.where(invalid, ok, x)  # noqa: E731
    disc = jax.tree.map(lambda x: safe(x, 1.0), disc)
    environment = jax.tree.map(lambda x: safe(x, 1.0), environment)
    coefficients = jax.tree.map(lambda x: safe(x, 0.0), coefficients)
    t_end = jnp.where(invalid_input_mask(Inputs(t_end=t_end)), 1.0, t_end)
    branch = jnp.where(jnp.cos(y0[ITHETA]) >= 0, 1.0, -1.0).astype(y0.dtype)
    if isinstance(environment.wind, AbstractWind):  # constants of the wind, computed once
        environment = eqx.tree_at(lambda e: e.wind, environment, environment.wind.prepared())
    return invalid, to_internal(y0), Model(coefficients, disc, environment, branch), t_end


def solve_status(invalid, sol, ground):
    """``(status, landed)`` of a diffrax solution of :func:`diffeqsolve`."""
    import diffrax

    res = sol.result
    landed = (res == diffrax.RESULTS.event_occurred) if ground else jnp.asarray(False)
    status = jnp.select(
        [
            invalid,
            landed,
            res == diffrax.RESULTS.successful,
            res == diffrax.RESULTS.max_steps_reached,
            res == diffrax.RESULTS.dt_min_reached,
        ],
        [
            Status.INVALID_INPUT,
            Status.LANDED,
            Status.REACHED_T_END,
            Status.MAX_STEPS,
            Status.DT_MIN,
        ],
        default=Status.SOLVER_FAILED,
    )
    return status, landed


def diffeqsolve(
    z0, model, t_end, saveat, settings: SolveSettings, ground: bool, root_tol, tolerances
):
    """diffrax's ``diffeqsolve`` of the internal field with the ground event;
    ``tolerances``: the step-size controller's ``(rtol, atol)``, an array (a value of
    the compiled solve, :meth:`SolveSettings.solve_key`)."""
    import diffrax
    import optimistix as optx

    event = None
    if ground:
        event = diffrax.Event(_ground, root_finder=optx.Newton(rtol=root_tol, atol=root_tol))
    return diffrax.diffeqsolve(
        diffrax.ODETerm(vector_field),
        settings.diffrax_solver(),
        t0=jnp.zeros_like(t_end),
        t1=t_end,
        dt0=None,
        y0=z0,
        args=model,
        saveat=saveat,
        stepsize_controller=diffrax.PIDController(rtol=tolerances[0], atol=tolerances[1]),
        event=event,
        max_steps=settings.max_steps,
        adjoint=settings.diffrax_adjoint(),
        throw=False,
    )


def _paper(t, z, model):
    return to_paper(z, model.branch)


@eqx.filter_jit
def _solve(y0, coefficients, disc, environment, t_end, ts, tolerances, ground, settings, root_tol):
    import diffrax

    invalid, z0, model, t_end = prepare(y0, coefficients, disc, environment, t_end, ground)
    invalid |= invalid_input_mask(Inputs(ts=ts))
    # The output times are kept inside [0, t_end] so that nothing inside the
    # solve can raise for a bad throw.
    ts = jnp.clip(jnp.where(jnp.isfinite(ts), ts, 0.0), 0.0, t_end)
    # Separate sub-saves: with one SaveAt(ts=..., t1=True), an event puts the
    # final value right after the last saved grid time, not at the end.
    final = diffrax.SubSaveAt(t1=True, fn=_paper)
    if ts.shape[0] > 0:
        saveat = diffrax.SaveAt(subs=[diffrax.SubSaveAt(ts=ts, fn=_paper), final])
    else:
        saveat = diffrax.SaveAt(subs=[final])
    sol = diffeqsolve(z0, model, t_end, saveat, settings, ground, root_tol, tolerances)
    final_ts, final_ys = sol.ts[-1], sol.ys[-1]
    grid_ts, grid_ys = (
        (sol.ts[0], sol.ys[0]) if ts.shape[0] > 0 else (ts, jnp.zeros((0, 12), ts.dtype))
    )
    status, landed = solve_status(invalid, sol, ground)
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
    y0 = state0 if isinstance(state0, jax.Array) else as_dtype(state0, np.asarray(state0).dtype)
    if y0.shape != (12,):
        raise ValueError(f"state0 must be a State or have shape (12,), got shape {y0.shape}")
    return y0


def output_times(t_end: float, dt: float) -> Float[Array, " n"]:
    """The regular output grid ``0, dt, 2 dt, …`` up to and including ``t_end`` [s]."""
    n = math.floor(t_end / dt * (1 + 1e-12)) + 1
    # Clipped so that round-off in n * dt never puts a point past t_end.  In NumPy:
    # concrete numbers, and no small programs compiled for them.
    grid = np.minimum(np.arange(n) * float(dt), t_end).astype(jnp.result_type(float))
    return jax.device_put(grid)


def resolve_settings(settings: SolveSettings | None, default: SolveSettings, **overrides):
    """``settings`` (or ``default``) with the keyword overrides applied; a traced
    ``t_end`` is returned separately, as it cannot be part of the static settings.

    Returns ``(settings, t_end)`` with ``t_end`` a number or a traced scalar.
    """
    settings = default if settings is None else settings
    if not isinstance(settings, SolveSettings):
        raise TypeError(f"settings must be a SolveSettings, got {type(settings).__name__}")
    t_end = overrides.pop("t_end", None)
    if t_end is not None and not isinstance(t_end, jax.core.Tracer):
        t_end = float(t_end)
        check_inputs(Inputs(t_end=t_end))
        settings, t_end = settings.replace(t_end=t_end), None
    settings = settings.replace(**overrides)
    return settings, (settings.t_end if t_end is None else t_end)


def simulate(
    state0: State | Float[ArrayLike, "12"],
    coefficients: Coefficients,
    disc: Disc | None = None,
    environment: Environment | None = None,
    *,
    settings: SolveSettings | None = None,
    ts: Float[ArrayLike, " n"] | None = None,
    ground: bool = True,
    **overrides,
) -> Trajectory:
    """Simulates one flight of the Hubbard & Hummel model.

    Args:
        state0: release state (a :class:`State` or a 12-vector ordered as
            :data:`STATE_NAMES`).
        coefficients: aerodynamic coefficients.
        disc: mass properties and size; defaults to the paper's Table 2 disc.
        environment: air density and gravity; defaults to the paper's Table 2.
        settings: solver, tolerances, output grid ``dt``, ``t_end``, step budget,
            root tolerance and adjoint; default :data:`~frisbee_jax.settings.ACCURATE`.
        ts: explicit output times [s] in ``[0, t_end]``, increasing (instead of
            the regular grid of ``settings.dt``).
        ground: stop at z = 0 (exact landing via a root find).  The paper's
            section-4 flights run with ``ground=False``.
        **overrides: any field of :class:`SolveSettings` (``t_end``, ``dt``,
            ``rtol``, ``atol``, ``max_steps``, ``root_tol``, ``adjoint``,
            ``solver``), replacing that field of ``settings``.  ``t_end`` may be a
            traced scalar (then pass ``ts`` or ``dt=None``).

    Returns:
        A :class:`Trajectory`.  Solver failures are reported in its ``status``,
        never raised; a call under ``jax.vmap`` reports one status per throw.

    Raises:
        ValueError: for concrete inputs that cannot describe a flight: a
            non-finite state or parameter, a non-positive mass, inertia, diameter,
            area, density or gravity, a release at or below the ground with
            ``ground=True``, or a bad grid.  Traced inputs (under ``jit``/``vmap``)
            get the status ``invalid_input`` instead.

    Example (float64 on): the paper's bffl8 flight with its section-4 coefficients::

        >>> import frisbee_jax as fj
        >>> flight = fj.paper_flight("bffl8")
        >>> traj = fj.simulate(flight.state0, flight.reconstructed, t_end=flight.duration,
        ...                    ground=False)
        >>> traj.status_name, round(float(traj.final_state.x), 2)
        ('reached_t_end', 5.3)
    """
    settings, t_end = resolve_settings(settings, ACCURATE, **overrides)
    disc = Disc() if disc is None else disc
    environment = Environment() if environment is None else environment
    if not isinstance(coefficients, Coefficients | TableCoefficients):
        raise TypeError(
            "coefficients must be a Coefficients or TableCoefficients, "
            f"got {type(coefficients).__name__}"
        )
    y0 = _as_vector(state0)
    # One dtype for everything, from the state (float64 when x64 is on), and no
    # weak types: otherwise equal calls could compile twice.
    dtype = y0.dtype if jnp.issubdtype(y0.dtype, jnp.floating) else jnp.result_type(float)
    y0 = as_dtype(y0, dtype)
    coefficients, disc, environment = jax.tree.map(
        lambda x: as_dtype(x, dtype), (coefficients, disc, environment)
    )
    check_inputs(Inputs(y0, coefficients, disc, environment, t_end, ground=ground))
    if ts is None:
        if settings.dt is None:
            ts = jnp.zeros((0,), y0.dtype)
        else:
            if isinstance(t_end, jax.core.Tracer):
                raise ValueError("a traced t_end needs explicit output times: pass ts (or dt=None)")
            ts = output_times(float(t_end), settings.dt)
    ts = jnp.asarray(ts, dtype=y0.dtype)
    check_output_times(ts, t_end)
    root_tol = settings.root_tolerance(float(jnp.finfo(dtype).eps))
    t_end = as_dtype(t_end, y0.dtype)
    # The grid is padded to a size shared by many grids (its last time repeated), so
    # that a new end time or spacing reuses the compiled solve; the rows are cut after.
    n = ts.shape[0]
    ts = _padded(ts, grid_size(n))
    # Through the store of traced programs when the command line set one up
    # (_exported.py): a later process runs this solve without tracing it.
    static = (bool(ground), settings.solve_key(), root_tol)
    trajectory = _exported.call(
        "simulation._solve", lambda *args: _solve(*args, *static),
        (y0, coefficients, disc, environment, t_end, ts, settings.tolerances(dtype)), static,
        trajectory_tree(),
    )  # fmt: skip
    if ts.shape[0] == n:
        return trajectory
    return eqx.tree_at(
        lambda t: (t.ts, t.ys), trajectory, (_rows(trajectory.ts, n), _rows(trajectory.ys, n))
    )


def grid_size(n: int) -> int:
    """The size of the compiled output grid of ``n`` output times: ``n`` rounded up to
    a power of two (at least 16; 0 stays 0).  Grids of 9 to 16 times share one
    program, 17 to 32 the next, …, so that the durations and spacings a user or a test
    suite tries compile a few solves, not one each (design/decisions.md D36)."""
    return 0 if n == 0 else max(16, 1 << (n - 1).bit_length())


def _padded(ts, size: int):
    """``ts`` with its last time repeated up to ``size`` entries (diffrax saves at
    non-decreasing times; the repeats are cut from the result)."""
    n = ts.shape[0]
    if size == n:
        return ts
    if isinstance(ts, jax.core.Tracer):
        return jnp.concatenate([ts, jnp.broadcast_to(ts[-1], (size - n,))])
    t = np.asarray(ts)
    return jax.device_put(np.concatenate([t, np.full(size - n, t[-1], t.dtype)]))


def _rows(x, n: int):
    """The first ``n`` rows of ``x`` (concrete: cut in NumPy, no program compiled)."""
    if isinstance(x, jax.core.Tracer):
        return x[:n]
    return jax.device_put(np.asarray(x)[:n])


@functools.cache
def trajectory_tree():
    """The tree structure of a :class:`Trajectory` (every field an array), built once."""
    z = np.zeros(())
    return jax.tree.structure(
        Trajectory(ts=z, ys=z, t_final=z, y_final=z, landed=z, status=z, n_steps=z)
    )
