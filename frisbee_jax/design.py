"""Throw design by gradient descent through the solver, with optax.

The design variables are :class:`~frisbee_jax.Throw` fields.  Each free field f
lives in bounds [lo, hi] through the smooth reparametrisation

    f = lo + (hi − lo) · sigmoid(z),   z ∈ ℝ,

so the optimiser works on unconstrained z and a bound is approached smoothly,
never by clipping a gradient to zero.  Fixed fields keep their values exactly.

:func:`design_throw` runs several random starts, each minimising
``objective.loss`` by jitted optax update steps: one compiled step of one start (its
flight, the loss and gradient, the update), which a pool of threads runs for the
live starts, as many at the same time as there are cores (``workers``).  A start
whose flight fails (did not land, hit a solver limit, or produced a non-finite
loss or gradient) is frozen at its last valid point and marked: the point that
failed is never reported; the best landed point it reached before may be.
Every ``prune_every`` steps the worse half of the live starts is dropped, down to
``prune_to`` starts (successive halving): a dropped start keeps its best point but
is no longer solved, so the steps get cheaper as the starts thin out.
It stops when no start is improving any more (none lowered its best loss by more
than ``tol`` relative over the last ``patience`` steps), when every start has
failed, or after ``steps`` steps, and says which (``DesignResult.stopped``).  The
result is re-simulated with :func:`~frisbee_jax.simulate` and checked against a
random search with the same number of simulations (the flights the gradient
descent solved) inside the same bounds.

Compilation: the update step is compiled once per problem *structure* — the
kind of objective and its options, the free and fixed field names, the solver
settings and the optimiser.  The model (coefficients, disc, environment), the
objective's numbers (a target point, a radius), the bounds, the fixed values,
the learning rate and the step budget are passed in as values, so changing them
does not recompile.  (A custom ``optimizer`` is part of the key by identity:
pass the same object to reuse the compilation.)

Default bounds (a strong human thrower): speed 5–30 m/s, launch angle, heading,
nose and roll within ±0.8 rad, spin −150 to 150 rad/s (either hand), release
height 0.5–2 m.
"""

import concurrent.futures
import functools
import math
import time
import warnings
from typing import NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optax
from jaxtyping import Float

from . import _defaults, _exported
from ._arrays import as_dtype
from ._text import SUMMARY_WIDTH, fill, number
from .aerodynamics import Coefficients
from .objectives import Objective
from .outcomes import Outcomes, flight_outcomes, outcome_status_label, outcomes_tree
from .parameters import Disc, Environment
from .settings import DESIGN, SolveSettings
from .simulation import LANDED, resolve_settings, simulate, trajectory_tree
from .state import State
from .throw import THROW_FIELDS, Throw

__all__ = ["DEFAULT_BOUNDS", "DESIGN_FIELDS", "DesignResult", "RandomSearchBest", "design_throw"]

DEFAULT_BOUNDS: dict[str, tuple[float, float]] = {
    "speed": (5.0, 30.0),
    "launch_angle": (-0.8, 0.8),
    "heading": (-0.8, 0.8),
    "nose": (-0.8, 0.8),
    "roll": (-0.8, 0.8),
    "spin": (-150.0, 150.0),
    "height": (0.5, 2.0),
}
"""Default bounds of the design variables [SI units]."""

DESIGN_FIELDS: tuple[str, ...] = tuple(DEFAULT_BOUNDS)
"""The Throw fields that are free by default."""


class _Model(NamedTuple):
    """What the compiled step takes as values (a pytree): the model, the fixed values
    of ``fixed_names``, the bounds of the free fields and the objective."""

    coefficients: Coefficients
    disc: Disc
    environment: Environment
    fixed_values: jax.Array  # [len(fixed_names)]
    lo: jax.Array  # [len(free)]
    hi: jax.Array  # [len(free)]
    objective: Objective


class RandomSearchBest(eqx.Module):
    """The best of the random releases :func:`design_throw` checks its optimum against.

    Attributes:
        value: the objective's value there, a 0-d array (natural units of the
            objective); NaN when no random release gave a valid flight.
        loss: the loss there, a 0-d array; NaN when none did.
        throw: that release, a :class:`~frisbee_jax.Throw` [SI units], or None when
            none did.
        n: how many random releases were simulated (static).
    """

    value: Float[np.ndarray, ""]
    loss: Float[np.ndarray, ""]
    throw: Throw | None
    n: int = eqx.field(static=True)

    def as_json(self) -> dict:
        """``{"value", "loss", "throw": {field: value}, "n"}``; ``None`` for the
        value, the loss and the throw when no random release gave a valid flight."""
        if self.throw is None:
            return {"value": None, "loss": None, "throw": None, "n": self.n}
        return {"value": float(self.value), "loss": float(self.loss),
                "throw": self.throw.as_dict(), "n": self.n}  # fmt: skip


class DesignResult(eqx.Module):
    """The outcome of :func:`design_throw`: a pytree of arrays, in the package's own
    Modules where there is one (the designed :class:`~frisbee_jax.Throw`, its
    :class:`~frisbee_jax.State`, its :class:`~frisbee_jax.Outcomes`); names, status
    strings and counts are static fields.

    Attributes:
        value: the objective's value at the optimum, a 0-d array (natural units: m
            for ``Range``, m² for ``Target``, rad for ``Curve``, s for ``Hover``; for a
            combined objective, the loss); NaN when no start produced a valid flight.
        loss: the minimised loss at the optimum, a 0-d array; NaN likewise.
        throw: the designed release, a :class:`~frisbee_jax.Throw` [m/s, rad, rad/s,
            m]; None when no start produced a valid flight.
        state0: its 12-state, a :class:`~frisbee_jax.State` [m, m/s, rad, rad/s];
            None likewise.
        outcome: the :class:`~frisbee_jax.Outcomes` of the re-simulated flight [s, m,
            rad]; None likewise.
        report: the objective's diagnostics of that flight, ``{name: 0-d array}``
            (``miss_distance`` [m] for ``Target``, ``time_inside_exact`` [s] for
            ``Hover``; empty for the others and without a flight).
        history: best loss over all starts (frozen ones keep their best) after each
            step, shape (steps,).
        start_losses: final best loss of each start, shape (starts,) (inf for a start
            that never produced a valid flight).
        random_search_best: the :class:`RandomSearchBest` of the random search, or
            None without one.
        objective: the objective's name (static).
        status: ``"landed"`` when a valid optimum was found, else the reason (static).
        start_status: per start, ``"ok"`` or why it was frozen (static).
        steps: steps taken (static).
        stopped: why the descent stopped: converged, the step budget, or every start
            failed (static).
        seconds: wall time [s] (static).
    """

    value: Float[np.ndarray, ""]
    loss: Float[np.ndarray, ""]
    throw: Throw | None
    state0: State | None
    outcome: Outcomes | None
    report: dict[str, Float[np.ndarray, ""]]
    history: Float[np.ndarray, " steps"]
    start_losses: Float[np.ndarray, " starts"]
    random_search_best: RandomSearchBest | None
    objective: str = eqx.field(static=True)
    status: str = eqx.field(static=True)
    start_status: tuple[str, ...] = eqx.field(static=True)
    steps: int = eqx.field(static=True)
    stopped: str = eqx.field(static=True)
    seconds: float = eqx.field(static=True)

    def outcome_dict(self) -> dict[str, float]:
        """``{outcome: value}`` of the re-simulated flight, then the objective's
        report (as in the JSON); empty without a flight."""
        if self.outcome is None:
            return {}
        return {**self.outcome.as_dict(), **{k: float(v) for k, v in self.report.items()}}

    def summary_lines(self, objective: Objective, steps: int, width: int = SUMMARY_WIDTH):
        """The design as ``frisbee design`` and ``frisbee demo`` summarise it: the value
        (gradient descent of ``len(start_status)`` starts and at most ``steps`` steps)
        against the random search, why it stopped, the designed release, its landing,
        the objective's report and the status of the starts; lines of at most ``width``
        characters (the release and landing lines are filled)."""
        what, unit = objective.label, objective.unit
        rs = self.random_search_best
        if rs is None:
            rs_text = "- (no random search)"
        else:
            rs_text = f"{number(float(rs.value))} {unit} (best of {rs.n} random throws in the "
            rs_text += "same bounds)"
            if rs.throw is not None and math.isfinite(self.loss):
                better = "gradient descent" if self.loss < rs.loss else "the random search"
                rs_text += f"; {better} is better"
        lines = [
            f"{what:<12} {number(float(self.value))} {unit} (gradient descent: "
            f"{len(self.start_status)} starts, {self.steps} steps of at most {steps})",
            fill("random       ", rs_text, width=width),
            fill("stopped      ", self.stopped, width=width),
        ]
        if self.throw is not None:
            o = {k: number(v, ".4f") for k, v in self.outcome_dict().items()}
            landing = (
                f"t = {o['t_land']} s, x = {o['x_land']} m, y = {o['y_land']} m; range "
                f"{o['range']} m, max height {o['max_height']} m, heading change "
                f"{o['heading_change']} rad"
            )
            lines += [self.throw.summary_line(width), fill("landing      ", landing, width=width)]
            if "miss_distance" in o:
                lines.append(f"miss         {o['miss_distance']} m from the target")
            if "time_inside_exact" in o:
                lines.append(f"time inside  {o['time_inside_exact']} s (exact, from the output "
                             "grid; the objective's value is its smooth version)")  # fmt: skip
        failed = [s for s in self.start_status if s != "ok"]
        status = f"status       {self.status}; starts: {len(self.start_status) - len(failed)} ok"
        counts = {s: failed.count(s) for s in dict.fromkeys(failed)}
        return [*lines, status + "".join(f", {v} {k}" for k, v in counts.items())]

    def flight(self, coefficients, disc=None, environment=None, *, dt=0.01, **overrides):
        """The designed release re-simulated with the ground on, on an output grid of
        ``dt`` [s] (the figure's flight: the design's own grid is coarse) and the
        tolerances, ``t_end`` and step budget of :data:`~frisbee_jax.settings.DESIGN`
        unless ``overrides`` (``t_end``, ``rtol``, ... as for
        :func:`~frisbee_jax.simulate`) say otherwise.  None without a designed release."""
        if self.throw is None:
            return None
        return designed_flight(self.throw, coefficients, disc, environment, dt=dt, **overrides)

    def as_json(self) -> dict:
        """The JSON of ``frisbee design`` (numbers as floats, the non-finite ones
        included: :func:`~frisbee_jax.io.json_safe` makes them null); ``throw``,
        ``state0`` and ``outcome`` are empty when no start produced a valid flight."""
        rs = self.random_search_best
        return {
            "objective": self.objective,
            "value": float(self.value),
            "loss": float(self.loss),
            "throw": {} if self.throw is None else self.throw.as_dict(),
            "state0": {} if self.state0 is None else self.state0.as_dict(),
            "outcome": self.outcome_dict(),
            "random_search_best": None if rs is None else rs.as_json(),
            "history": [float(x) for x in self.history],
            "status": self.status,
            "start_losses": [float(x) for x in self.start_losses],
            "start_status": list(self.start_status),
            "steps": self.steps,
            "stopped": self.stopped,
            "seconds": self.seconds,
        }


def designed_flight(throw, coefficients, disc=None, environment=None, *, dt=0.01, **overrides):
    """``throw`` simulated as :meth:`DesignResult.flight` simulates a designed release:
    the ground on, an output grid of ``dt`` [s], and the tolerances, ``t_end`` and step
    budget of :data:`~frisbee_jax.settings.DESIGN` unless ``overrides`` say otherwise.
    Every release with the same model structure and settings runs one compiled solve
    (``frisbee demo`` compiles it on a stand-in release while its design runs)."""
    keep = ("t_end", "rtol", "atol", "max_steps")
    settings = {k: getattr(DESIGN, k) for k in keep} | overrides
    return simulate(throw.to_state().to_array(), coefficients, disc, environment, dt=dt,
                    ground=True, **settings)  # fmt: skip


def _check_design(free, fixed, bounds):
    unknown = [f for f in [*free, *fixed, *bounds] if f not in THROW_FIELDS]
    if unknown:
        raise ValueError(f"unknown Throw field(s) {', '.join(unknown)}; expected {THROW_FIELDS}")
    both = sorted(set(free) & set(fixed))
    if both:
        raise ValueError(f"field(s) {', '.join(both)} cannot be both free and fixed")
    if not free:
        raise ValueError("nothing to design: no free field")
    for f in free:
        if f not in bounds:
            raise ValueError(f"free field {f} needs bounds (no default for it)")
        lo, hi = bounds[f]
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(f"bounds of {f} must be finite with lo < hi, got {lo}:{hi}")


def _np_sigmoid(x):
    """σ(x) in NumPy, as ``jax.nn.sigmoid`` computes it; below x = −709, exp(−x)
    overflows to inf and σ is 0.0, its limit (no overflow warning)."""
    with np.errstate(over="ignore"):
        return 1.0 / (1.0 + np.exp(-x))


def _make_throw(z, free, fixed, lo, hi, xp=jnp):
    """The Throw with ``fixed`` values and free field i = lo_i + (hi_i − lo_i) σ(z_i);
    ``xp=np`` for concrete NumPy values (no JAX operation)."""
    sigmoid = jax.nn.sigmoid if xp is jnp else _np_sigmoid
    values = {name: xp.asarray(v, z.dtype) for name, v in fixed.items()}
    for i, name in enumerate(free):
        values[name] = lo[i] + (hi[i] - lo[i]) * sigmoid(z[i])
    return Throw(**values)


def design_throw(
    objective: Objective,
    coefficients,
    disc: Disc | None = None,
    environment: Environment | None = None,
    *,
    free=None,
    fixed: dict | None = None,
    bounds: dict | None = None,
    starts: int = 8,
    steps: int = 150,
    optimizer: optax.GradientTransformation | None = None,
    learning_rate: float = 0.1,
    tol: float = 1e-5,
    patience: int = 20,
    prune_every: int | None = _defaults.PRUNING["prune_every"],
    prune_to: int = _defaults.PRUNING["prune_to"],
    seed: int = 0,
    settings: SolveSettings | None = None,
    random_search: bool = True,
    progress=False,
    workers: int | None = None,
    **overrides,
) -> DesignResult:
    """Designs a release that minimises ``objective.loss`` by multi-start gradient descent.

    Args:
        objective: what to optimise (``objectives.py``).
        coefficients, disc, environment: the model.
        free: Throw fields to optimise (default :data:`DESIGN_FIELDS` minus ``fixed``).
        fixed: ``{field: value}`` held fixed; other non-free fields take the
            :class:`~frisbee_jax.Throw` defaults.
        bounds: ``{field: (lo, hi)}`` overriding :data:`DEFAULT_BOUNDS`.
        starts: number of random starts (each step of each is the same compiled program).
        steps: step budget.
        optimizer: any optax gradient transformation; default Adam (b2 = 0.9) with
            a cosine decay of ``learning_rate`` (in the unconstrained z) to 5 % of it
            over ``steps``.
        tol, patience: convergence test: stop once no live start has lowered its
            best loss by more than ``tol × |its best loss|`` over the last
            ``patience`` steps (default 1e-5 over 20 steps: e.g. under 0.4 mm on a
            40 m range).  Every live start counts, not only the best one, so that a
            start still descending towards a better optimum is not cut off.  Adam's
            best loss moves in stairs, with flat stretches of 10-21 steps on the way
            to a target: over 10 steps the three starts left by pruning stopped
            target designs with misses of up to 43 cm instead of 5 mm
            (design/decisions.md D27).
        prune_every, prune_to: every ``prune_every`` steps, drop the worse half of
            the live starts, ranked by their best loss, but keep at least
            ``prune_to`` (of ``n`` live starts the best ``max(ceil(n / 2), prune_to)``
            stay).  A dropped start keeps its best point, is no longer solved and is
            marked ``"pruned at step k"``.  ``prune_every=None`` keeps every start to
            the end.  The defaults run 8 starts for 10 steps, then 4 for 10, then 3:
            45 % of the flights of 8 starts for 100 steps, with the same designs on
            the objectives measured (design/decisions.md D21).
        seed: random seed of the starts and of the random search.
        settings: the solver settings (default :data:`~frisbee_jax.settings.DESIGN`:
            rtol = atol = 1e-6, the objectives on a 0.05 s grid (stepped without it where
            they need only the landing, ``Objective.grid``), a 4096-step budget,
            forward-mode derivatives).  Its ``adjoint`` picks how the gradient is
            taken: ``"forward"`` (``jax.jacfwd``, one tangent per free field) or
            ``"reverse"`` (``jax.value_and_grad`` with diffrax's checkpointing).
        **overrides: fields of the settings to replace (``dt``, ``t_end``, ``rtol``, …).
        random_search: also evaluate as many random releases as the gradient
            descent solved flights (``starts × steps taken`` without pruning), uniform
            in the same bounds, in chunks of ``starts`` with the same solver settings
            (the program that also re-simulates the optimum).
        progress: ``False`` (the default) for silence, ``True`` for a progress bar on
            stderr (steps done, the objective's best value, the time left of the step
            budget), or a callable ``progress(step, best_loss)`` called after each step.
        workers: how many threads solve the starts' flights at the same time (and the
            random search's chunks); default: the CPU cores this process may run on,
            at most ``starts``.  Each start's flights are the same computation
            whatever the number, so the result does not depend on it.

    Raises:
        ValueError: for unknown fields, a field both free and fixed, bad bounds,
            ``starts``, ``steps`` or ``workers`` below 1.
    """
    start_time = time.perf_counter()
    disc = Disc() if disc is None else disc
    environment = Environment() if environment is None else environment
    fixed = dict(fixed or {})
    bounds = {**DEFAULT_BOUNDS, **(bounds or {})}
    if free is None:
        free = tuple(f for f in DESIGN_FIELDS if f not in fixed)
    free = tuple(free)
    _check_design(free, fixed, bounds)
    if not (isinstance(tol, int | float) and math.isfinite(tol) and tol >= 0):
        raise ValueError(f"tol must be a finite number >= 0, got {tol!r}")
    counts = (("starts", starts), ("steps", steps), ("patience", patience), ("prune_to", prune_to))
    for name, n in counts:
        if not (isinstance(n, int | np.integer) and n >= 1):
            raise ValueError(f"{name} must be a positive integer, got {n!r}")
    if not (workers is None or (isinstance(workers, int | np.integer) and workers >= 1)):
        raise ValueError(f"workers must be a positive integer or None, got {workers!r}")
    if not (
        prune_every is None or (isinstance(prune_every, int | np.integer) and prune_every >= 1)
    ):
        raise ValueError(f"prune_every must be a positive integer or None, got {prune_every!r}")
    dtype = jnp.result_type(float)
    settings, _ = resolve_settings(settings, DESIGN, **overrides)
    if settings.dt is None:
        raise ValueError("design_throw needs an output grid for its objectives: dt, not None")
    default_optimizer = optimizer is None
    if default_optimizer:
        optimizer = _DEFAULT_OPTIMIZER
        schedule = optax.cosine_decay_schedule(float(learning_rate), max(int(steps), 1), 0.05)
    fixed_names = tuple(sorted(fixed))
    run_step, evaluate = _builders(
        jax.tree.structure(objective), objective.grid, free, fixed_names, settings, optimizer
    )
    # Concrete values placed with as_dtype and NumPy, not jnp: each eager jnp operation on
    # a new shape is a small program of its own (D34, D39).
    fixed_values = as_dtype(np.array([float(fixed[f]) for f in fixed_names]), dtype)
    lo = np.array([float(bounds[f][0]) for f in free])
    hi = np.array([float(bounds[f][1]) for f in free])
    model = _Model(coefficients, disc, environment, fixed_values.reshape(len(fixed_names)), lo,
                   hi, objective)  # fmt: skip
    model = jax.tree.map(lambda x: as_dtype(x, dtype), model)

    rng = np.random.default_rng(seed)
    u = rng.uniform(0.1, 0.9, size=(starts, len(free)))
    z0 = np.log(u / (1 - u)).astype(dtype)
    # Each start's state as arrays of its own (the step is compiled for one start).
    z = [as_dtype(z0[k], dtype) for k in range(starts)]
    # The optimiser's initial state (one program for every start) and the learning rate
    # of every step (the schedule in one program, read on the host).  The default
    # optimiser's go through the store of traced programs, so that a warm `frisbee
    # design` runs stored programs only and never starts JAX's lowering (D39, D41).
    init = jax.jit(optimizer.init)
    if default_optimizer:
        tree = jax.tree.structure(jax.eval_shape(optimizer.init, z[0]))
        opt_state = [_exported.call("design.init", init, (zk,), "default", tree) for zk in z]
    else:
        opt_state = [init(zk) for zk in z]
    rates = np.zeros(max(steps, 1), dtype)
    if default_optimizer:  # the learning rate in the state, in the dtype of the model
        counts = as_dtype(np.arange(len(rates)), dtype)
        rates = _exported.call(
            "design.rates", jax.jit(schedule), (counts,), float(learning_rate),
            jax.tree.structure(0),
        )  # fmt: skip
        rates = np.asarray(rates, dtype)
        lr0 = as_dtype(rates[0], dtype)
        opt_state = [_with_learning_rate(state, lr0) for state in opt_state]
    best_loss = [as_dtype(np.inf, dtype)] * starts
    best_z = list(z)
    bl = np.full(starts, np.inf)  # the best losses, on the host
    alive = np.ones(starts, bool)  # the starts the next step solves
    frozen_status = [None] * starts
    history, recent = [], []
    stopped = f"step budget: {steps} steps"
    show = _Progress(progress, steps, objective)
    pool = _Workers(_worker_count(workers, starts))
    n_taken = flights = 0
    try:
        search = None
        if random_search:  # its first chunk flies beside the first step
            search = _RandomSearch(evaluate, model, free, fixed, bounds, seed, starts, pool)
        for i in range(steps):
            lr = as_dtype(rates[i], dtype)
            live = [int(k) for k in np.flatnonzero(alive)]

            def one_step(k, lr=lr):
                return run_step(z[k], opt_state[k], best_loss[k], best_z[k], lr, model)

            ok_np = np.zeros(starts, bool)
            for k, out in zip(live, pool.map("step", one_step, live), strict=True):
                z[k], opt_state[k], best_loss[k], best_z[k], ok, status = out
                ok_np[k], bl[k] = bool(ok), float(best_loss[k])
                if not ok_np[k] and frozen_status[k] is None:
                    code = int(status)
                    why = "non-finite loss or gradient" if code == LANDED else None
                    frozen_status[k] = why or outcome_status_label(code)
            n_taken = i + 1
            flights += len(live)
            history.append(_best(bl))
            show(i + 1, history[-1])
            if not ok_np.any():
                stopped = f"every start failed (step {n_taken})"
                break
            if prune_every and n_taken % prune_every == 0:
                for k in _pruned(bl, ok_np, prune_to):
                    ok_np[k], frozen_status[k] = False, f"pruned at step {n_taken}"
            alive = ok_np
            recent.append(bl.copy())
            if len(recent) > patience:
                old = recent.pop(0)
                live_ok = ok_np & np.isfinite(bl)
                gains = (old[live_ok] - bl[live_ok]) / np.maximum(np.abs(bl[live_ok]), 1e-12)
                if live_ok.any() and np.all(np.where(np.isfinite(gains), gains, np.inf) <= tol):
                    stopped = (
                        f"converged: no start improved its best loss by more than {tol:g} "
                        f"(relative) over the last {patience} steps"
                    )
                    break
        rs = search.finish(flights) if search is not None else None
    finally:
        show.close()
        pool.close()
    start_status = [s if s is not None else "ok" for s in frozen_status]
    valid = np.isfinite(bl)
    if rs is not None:  # the random search's best as a Module (its Throw was checked)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rs_throw = None if rs["throw"] is None else Throw(**rs["throw"])
        rs = RandomSearchBest(value=np.asarray(math.nan if rs["value"] is None else rs["value"]),
                              loss=np.asarray(math.nan if rs["loss"] is None else rs["loss"]),
                              throw=rs_throw, n=rs["n"])  # fmt: skip
    if not valid.any():
        return DesignResult(
            value=np.asarray(math.nan), loss=np.asarray(math.nan), throw=None, state0=None,
            outcome=None, report={}, history=np.asarray(history, float),
            start_losses=np.full(starts, math.inf), random_search_best=rs,
            objective=objective.name, status="no start produced a valid flight",
            start_status=tuple(start_status), steps=n_taken, stopped=stopped,
            seconds=time.perf_counter() - start_time,
        )  # fmt: skip
    k = int(np.argmin(np.where(valid, bl, np.inf)))
    # From here on in NumPy where it can be: each JAX operation on a concrete array is
    # a small program of its own (about 40 ms each from the command line's cache).
    z_best = np.asarray(best_z[k])
    throw = _make_throw(z_best, free, fixed, lo, hi, xp=np)
    # The optimum re-simulated by the evaluation program (the same solve as
    # simulate with these settings: no compilation of its own), with its release
    # state and outcomes.
    evaluated = evaluate(as_dtype(np.broadcast_to(z_best, z0.shape), dtype), model)
    loss, value, traj, y0, outcome = jax.tree.map(lambda x: np.asarray(np.asarray(x)[0]), evaluated)
    report = objective.report(traj, y0)
    return DesignResult(
        value=np.asarray(float(value)),
        loss=np.asarray(float(loss)),
        throw=throw,
        state0=State.from_array(y0),
        outcome=outcome,
        report={name: np.asarray(float(v)) for name, v in report.items()},
        history=np.asarray(history, float),
        start_losses=np.array(
            [float(x) if v else math.inf for x, v in zip(bl, valid, strict=True)]
        ),
        random_search_best=rs,
        objective=objective.name,
        status=outcome_status_label(traj.status),
        start_status=tuple(start_status),
        steps=n_taken,
        stopped=stopped,
        seconds=time.perf_counter() - start_time,
    )


def _best(best_loss) -> float:
    """The lowest of the starts' best losses (inf when none is finite)."""
    finite = np.isfinite(best_loss)
    return float(np.min(best_loss[finite])) if finite.any() else math.inf


def _pruned(best_loss, alive, prune_to: int) -> list[int]:
    """The starts that a pruning round drops: of the ``n`` live starts with a finite
    best loss, all but the best ``max(ceil(n / 2), prune_to)`` (ties by start index)."""
    live = np.flatnonzero(alive & np.isfinite(best_loss))
    ranked = live[np.argsort(best_loss[live], kind="stable")]
    return [int(k) for k in ranked[max((len(ranked) + 1) // 2, prune_to) :]]


class _RandomSearch:
    """The best of ``n`` uniformly random releases in the bounds, flown by the design's
    evaluation program in chunks of ``chunk`` (one compilation whatever ``n``; the last
    chunk padded).

    The first chunk is always part of it (a design solves at least ``starts = chunk``
    flights), so it is flown at once, on a worker thread, while the design's first step
    runs alone on the calling thread; :meth:`finish` flies the rest once ``n`` is known.
    The releases are drawn chunk by chunk from one generator: the values of one draw of
    all ``n`` (NumPy's generators fill arrays in order).
    """

    def __init__(self, evaluate, model, free, fixed, bounds, seed: int, chunk: int, pool):
        self._evaluate, self._model, self._chunk, self._pool = evaluate, model, chunk, pool
        self._free, self._fixed, self._bounds = free, fixed, bounds
        self._rng = np.random.default_rng(seed + 1)
        self._u = self._draw(chunk)
        self._first = pool.submit("evaluate", self._fly, self._u)

    def _draw(self, rows: int):
        return self._rng.uniform(1e-6, 1 - 1e-6, size=(rows, len(self._free)))

    def _fly(self, u):
        """Loss and value of the releases ``u`` (at most a chunk), padded to a chunk."""
        zs = np.log(u / (1 - u)).astype(self._model.lo.dtype)
        zs = np.concatenate([zs, np.repeat(zs[:1], self._chunk - len(zs), axis=0)])
        lo, va, *_ = self._evaluate(jax.device_put(zs), self._model)
        return np.asarray(lo)[: len(u)], np.asarray(va)[: len(u)]

    def finish(self, n: int) -> dict:
        """The best of the first ``n`` releases, as a dict for :class:`RandomSearchBest`."""
        rest = self._draw(max(n - self._chunk, 0))
        size = self._chunk
        done = [self._first.result()]
        done += self._pool.map(
            "evaluate", self._fly, [rest[i : i + size] for i in range(0, len(rest), size)]
        )
        u = np.concatenate([self._u, rest])[:n]
        losses = np.concatenate([lo for lo, _ in done])[:n]
        values = np.concatenate([va for _, va in done])[:n]
        if not np.isfinite(losses).any():
            return {"value": None, "loss": None, "throw": None, "n": n}
        k = int(np.argmin(losses))
        drawn = {}
        for i, name in enumerate(self._free):
            lo, hi = self._bounds[name]
            drawn[name] = lo + (hi - lo) * float(u[k, i])
        throw = Throw(**{name: float(v) for name, v in self._fixed.items()}, **drawn)
        return {"value": float(values[k]), "loss": float(losses[k]), "throw": throw.as_dict(),
                "n": n}  # fmt: skip


# b2 = 0.9 instead of Adam's 0.999: through the sigmoid reparametrisation the
# gradients shrink by orders of magnitude as a start nears an optimum close to a
# bound, and a long second-moment memory then stalls the steps (measured: the
# drag-free range optimum is reached to 6e-10 with b2 = 0.9, 2e-4 with 0.999).  The
# learning rate is a hyperparameter set every step from the cosine schedule, so that
# neither it nor the step budget is part of the compiled step.
_DEFAULT_OPTIMIZER = optax.inject_hyperparams(optax.adam)(learning_rate=0.1, b2=0.9)


def _with_learning_rate(opt_state, lr):
    return opt_state._replace(hyperparams={**opt_state.hyperparams, "learning_rate": lr})


@functools.lru_cache(maxsize=16)
def _builders(objective_structure, grid, free, fixed_names, settings, optimizer):
    """The jitted, vmapped update step and evaluation of one design problem.  Cached by
    structure, so designs with new values (model, objective numbers, bounds, fixed
    values, learning rate, step budget) do not recompile."""
    # objective_structure: a key only (of this cache and of the store's entries); the
    # objective itself comes in with the model.  grid: whether its value reads the
    # output grid (Objective.grid).
    default_optimizer = optimizer is _DEFAULT_OPTIMIZER
    # An objective of the landing alone (range, target) is stepped on flights without
    # the output grid: the same solve and the same landing (the grid's points are
    # interpolated, never stepped to), without saving ~100 grid rows with their
    # tangents, 7-12 % of a forward-mode step (design/decisions.md D24).  The
    # evaluation keeps the grid, for the outcomes and the report of the optimum.
    step_settings = settings if grid else settings.replace(dt=None)

    def flight(z, model, settings=settings):
        fixed = dict(zip(fixed_names, model.fixed_values, strict=True))
        throw = _make_throw(z, free, fixed, model.lo, model.hi)
        y0 = throw.to_state().to_array()
        traj = simulate(
            y0, model.coefficients, model.disc, model.environment, settings=settings, ground=True
        )
        return traj, y0

    def loss_fn(z, model):
        traj, y0 = flight(z, model, step_settings)
        return model.objective.loss(traj, y0), traj.status

    if settings.adjoint == "forward":
        # Forward mode over the few free fields (jacfwd: one tangent each), measured
        # cheaper to compile than the checkpointed reverse pass (design/decisions.md).
        def value_and_grad(z, model):
            def with_value(z):
                loss, status = loss_fn(z, model)
                return loss, (loss, status)

            grad, aux = jax.jacfwd(with_value, has_aux=True)(z)
            return aux, grad
    else:
        value_and_grad = jax.value_and_grad(loss_fn, has_aux=True)

    def step(z, opt_state, best_loss, best_z, lr, model):
        """One optax step of one start: its flight, the loss and gradient, the update."""
        (loss, status), grad = value_and_grad(z, model)
        if default_optimizer:
            opt_state = _with_learning_rate(opt_state, lr)
        ok = (status == LANDED) & jnp.isfinite(loss) & jnp.all(jnp.isfinite(grad))
        grad = jnp.where(ok, grad, 0.0)
        # optax's Adam raises its betas to the int32 step count (``b1 ** count``), a
        # promotion that JAX's strict mode refuses: the optimizer runs under standard.
        with jax.numpy_dtype_promotion("standard"):
            updates, new_state = optimizer.update(grad, opt_state, z)
        new_z = jnp.where(ok, optax.apply_updates(z, updates), z)
        new_state = jax.tree.map(lambda a, b: jnp.where(ok, a, b), new_state, opt_state)
        better = ok & (loss < best_loss)
        return (
            new_z,
            new_state,
            jnp.where(better, loss, best_loss),
            jnp.where(better, z, best_z),
            ok,
            status,
        )

    def evaluate(z, model):
        traj, y0 = flight(z, model)
        objective = model.objective
        loss = objective.loss(traj, y0)
        ok = (traj.status == LANDED) & jnp.isfinite(loss)
        value = jnp.where(ok, objective.value(traj, y0), jnp.nan)
        # The release state and the outcomes too, for the re-simulated optimum: in this
        # program, not in one of their own (a separate program cost a warm design 0.1-0.2 s
        # to trace and load; op by op they were about 60 small compilations).
        return jnp.where(ok, loss, jnp.inf), value, traj, y0, flight_outcomes(traj, y0)

    # A step is compiled for one start, and the live starts are solved by a pool of
    # threads (_Workers), one start per call: not vmapped, because a vmapped solve
    # runs every start to the step count of its slowest, and the starts of a design
    # differ by up to 10x in solver steps (D15c); not one program looping over the
    # starts, because the threads run the calls of one compiled program at the same
    # time, one per core (D22).  A pruned or failed start is not solved at all.
    def evaluate_all(z, model):
        return jax.lax.map(lambda zi: evaluate(zi, model), z)

    step, evaluate_all = jax.jit(step), jax.jit(evaluate_all)
    if not default_optimizer:  # no stable key for the caller's optimizer: traced as usual
        return step, evaluate_all
    # Through the store of traced programs when the command line set one up
    # (_exported.py): a later `frisbee design` runs these without tracing them.
    key = (str(objective_structure), grid, free, fixed_names, settings)
    leaf = jax.tree.structure(0)
    evaluated = jax.tree_util.treedef_tuple((leaf, leaf, trajectory_tree(), leaf, outcomes_tree()))

    def run_step(z, opt_state, best_loss, best_z, lr, model):
        args = (z, opt_state, best_loss, best_z, lr, model)
        out = jax.tree.structure((z, opt_state, best_loss, best_z, lr, lr))
        return _exported.call("design.step", step, args, key, out)

    def run_evaluate(z, model):
        return _exported.call("design.evaluate", evaluate_all, (z, model), key, evaluated)

    return run_step, run_evaluate


def _worker_count(workers: int | None, starts: int) -> int:
    """``workers``, or the CPU cores this process may run on; at most ``starts``."""
    return max(1, min(int(_defaults.cores() if workers is None else workers), starts))


class _Workers:
    """Calls of compiled programs on a pool of threads, one call per thread at a time.

    XLA releases Python's lock while a program runs, so the threads' calls run at the
    same time, on as many cores (measured: two starts' forward-mode steps on two
    threads take the time of one, where one thread's asynchronous dispatches of the
    same calls run one after another: design/decisions.md D22).  The first call of
    each program runs alone on the calling thread, so that it is traced and compiled
    once, before any thread calls it.
    """

    def __init__(self, n: int):
        self._pool = concurrent.futures.ThreadPoolExecutor(n) if n > 1 else None
        self._warm: set[str] = set()

    def map(self, name: str, fn, items) -> list:
        """``[fn(x) for x in items]``, in order; ``name`` names the program ``fn`` runs."""
        items = list(items)
        if self._pool is None or not items:
            return [fn(x) for x in items]
        first = []
        if name not in self._warm:
            first, items = [fn(items[0])], items[1:]
            self._warm.add(name)
        return first + list(self._pool.map(fn, items))

    def submit(self, name: str, fn, x) -> concurrent.futures.Future:
        """``fn(x)`` on a thread of the pool (at once, on the calling thread, without
        one), as the first call of the program ``name``: wait for it before the next."""
        self._warm.add(name)
        if self._pool is not None:
            return self._pool.submit(fn, x)
        done = concurrent.futures.Future()
        done.set_result(fn(x))
        return done

    def close(self) -> None:
        """Waits for the calls under way (at most one per thread), drops the rest."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)


class _Progress:
    """The ``progress`` of :func:`design_throw` as a callable ``(step, best)`` with a
    ``close()``: nothing, a tqdm bar on stderr (``True``), or the caller's callable."""

    def __init__(self, enabled, steps: int, objective: Objective):
        self._call, self._bar, self._objective = None, None, objective
        if callable(enabled):
            self._call = enabled
        elif enabled:
            from ._progress import ProgressBar

            self._bar = ProgressBar(steps, "design", "step")
            self._bar.set(0, "the first step compiles")

    def __call__(self, i: int, best: float) -> None:
        if self._call is not None:
            self._call(i, best)
        elif self._bar is not None:
            o = self._objective
            self._bar.set(i, f"best {o.value_label} {number(o.value_of_loss(best))}")

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
