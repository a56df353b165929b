"""The batched flight engine: many throws to the ground, lanes refilled as throws land.

A vmapped ``diffeqsolve`` runs every throw of a batch to the step count of its
slowest throw.  Here a fixed number of *lanes* each fly one throw; one
``lax.while_loop`` takes one step of every lane per iteration with diffrax's own
pieces (the solver's ``step``, the ``PIDController``'s ``adapt_step_size``, the
same wrapped term and end-time clipping as ``diffeqsolve``, so each throw takes
the steps ``diffeqsolve`` takes), and a lane whose throw has ended loads the next
throw of the block at once (the block's throws in order of decreasing spin, D31).
The solver steps all lanes at once, as one state of shape (14, lanes) with times of
shape (1, lanes) (its arithmetic is elementwise in both, so each lane gets its own
step); the controller runs lane by lane.  Every leaf a lane carries has the lanes
as its last axis, the layout in which the solver's stage buffer needs no
transposition (design/decisions.md D29).  In the iterations where some throws end,
their records are written and their lanes refilled on those lanes only, gathered (up
to 8 in an iteration; the rare others take their last step again in the next one):
most such iterations have one or two landings among hundreds of lanes.  A landed
throw's record is its last step, with the step's dense output; the landings are
refined after the loop, on every throw at once (D32).

The outcomes are accumulated per lane on every accepted step, exactly as
:func:`~frisbee_jax.outcomes` computes them from the saved steps of one solve:

* landing: the sign change of z over an accepted step, the landing time by
  Newton's method on the step's dense interpolant (the root find of diffrax's
  ``Event``), the landing point from the interpolant (after the loop, from the
  step's record);
* ``max_height``: the largest maximum of the cubic Hermite interpolants of
  (z, z') over the steps (closed form), the last one ending at the landing;
* ``heading_change``: the sum of the turns of the horizontal velocity over the
  steps;
* ``range``, ``lateral``, ``time_aloft`` and the status from the release and
  the landing.

Nothing here is differentiated (``lax.while_loop`` has no reverse mode); the
differentiable per-throw path is :func:`~frisbee_jax.outcomes`, and the tests
hold the two equal.  The caller (:func:`~frisbee_jax.sweep`) cuts a batch into
blocks and shards each block over devices; this module flies one block on one
device.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .dynamics import (
    Z_HEIGHT,
    Z_OMEGA3,
    Z_VX,
    Z_VXY,
    Z_VY,
    Z_VZ,
    Z_XY,
    vector_field,
    vector_field_parts,
)
from .outcomes import OUTCOME_NAMES, Outcomes, heading_turn, hermite_max, release_outcomes
from .settings import SolveSettings
from .simulation import Status, prepare

__all__ = ["fly_block", "BlockResult"]

_NEWTON_ITERATIONS = 8
_FEW_LANES = 8  # finished throws written, lanes refilled, on a gathered few lanes at a time
_TRACKED = Z_VZ + 1  # r and v, the first six components: all that the outcomes read


class BlockResult(eqx.Module):
    """Outcomes of a block of throws, one entry per throw.

    Attributes:
        outcomes: :class:`~frisbee_jax.Outcomes` with arrays of shape (N,); NaN in
            every outcome of a throw that did not land.
        n_steps: attempted solver steps per throw.
        lane_steps: lane-iterations of the loop (lanes × iterations), shape (1,):
            the lane efficiency of the block is ``n_steps.sum() / lane_steps``.
    """

    outcomes: Outcomes
    n_steps: jax.Array
    lane_steps: jax.Array


class _Lane(eqx.Module):
    """What the lanes carry: their throws' solver states, outcome accumulators and
    models, every leaf with the lane axis last (``z``: (14, lanes))."""

    t: jax.Array
    z: jax.Array
    tnext: jax.Array
    controller_state: object
    fsal: jax.Array  # the field at (t, z): what an FSAL solver carries between steps
    steps: jax.Array
    z_max: jax.Array
    turn: jax.Array
    model: object


def _per_lane(fn):
    """``fn`` of one lane, mapped over the lanes (the last axis of every leaf)."""
    return jax.vmap(fn, in_axes=-1, out_axes=-1)


def _lanes_field(t, z, model):
    """The vector field of every lane at once: ``t`` (1, lanes), ``z`` (14, lanes); its
    parts joined with the lanes last (design/decisions.md D30)."""
    return jnp.concatenate(_per_lane(vector_field_parts)(t[0], z, model), axis=0)


def _clip_floor(t1: float, dtype) -> float:
    """``t1`` less 100 ULPs: where diffeqsolve rounds the next step end to t1."""
    x = np.asarray(t1, dtype)
    for _ in range(100):
        x = np.nextafter(x, -np.inf, dtype=dtype)
    return float(x)


def fly_block(
    y0s, coefficients, disc, environment, axes, settings: SolveSettings, lanes: int, live=None
):
    """Flies every live throw of a block to the ground (traced; call under ``jit``).

    Args:
        y0s: release 12-states, shape (N, 12).
        coefficients, disc, environment: the model; leaves batched along axis 0
            where ``axes`` says so (a pytree of ``0``/``None`` over the triple).
        axes: the vmap axes of ``(coefficients, disc, environment)``.
        settings: the solver settings (``t_end``, tolerances, ``max_steps``, …).
        lanes: number of lanes (throws in flight at once).
        live: which throws to fly, shape (N,) (default: all).  The others are
            never loaded into a lane: 0 steps, and their results are meaningless (the
            padding of a sweep's last chunk).  A throw with invalid input is not
            flown either: 0 steps, status ``invalid_input`` and NaN outcomes.

    Returns:
        A :class:`BlockResult`.
    """
    # Imported here, not at the top: a stored block program runs without diffrax (0.2 s).
    import diffrax
    from diffrax._term import WrapTerm  # private: to step exactly as diffeqsolve does

    n = y0s.shape[0]
    lanes = min(lanes, n)
    dtype = y0s.dtype
    solver = settings.diffrax_solver()
    controller = diffrax.PIDController(rtol=settings.rtol, atol=settings.atol)
    # One lane's term (the controller's and the interpolation's), and every lane's at
    # once for the solver's step (times (1, lanes), states (14, lanes)): one step of
    # all lanes is then the solver's own arithmetic on arrays with the lanes last, the
    # layout in which its stage buffer needs no transposition (D29).
    term = WrapTerm(diffrax.ODETerm(vector_field), jnp.asarray(1))
    lanes_term = WrapTerm(diffrax.ODETerm(_lanes_field), jnp.asarray(1))
    error_order = solver.error_order(term)
    t1 = jnp.asarray(settings.t_end, dtype)
    t1_floor = jnp.asarray(_clip_floor(settings.t_end, dtype), dtype)
    zero = jnp.zeros((), dtype)

    # Per throw, up front and batched: validation, internal release, first step.
    def init_one(y0, model_parts):
        invalid, z0, model, _ = prepare(y0, *model_parts, t1, True)
        tnext, ctrl = controller.init(term, zero, t1, z0, None, model, solver.func, error_order)
        tnext = jnp.minimum(tnext, t1)
        # Every solver of SOLVERS is FSAL: its state is (first step?, the field at the
        # step's start), and its first step evaluates the field at the release.  That
        # is done here instead: the same number, and no lane's first step makes every
        # lane evaluate its first stage (diffrax reduces the flag over the lanes).
        fsal = vector_field(zero, z0, model)
        steps = jnp.zeros((), jnp.int32)
        lane = _Lane(zero, z0, tnext, ctrl, fsal, steps, z0[Z_HEIGHT], zero, model)
        return invalid, lane

    invalid, fresh = jax.vmap(init_one, in_axes=(0, axes), out_axes=(0, -1))(
        y0s, (coefficients, disc, environment)
    )
    # An invalid throw is reported as such and never flown (its placeholder flight
    # would only take a lane's steps).
    live = ~invalid if live is None else live & ~invalid
    # The queue of throws: the live ones, fastest spin first, then the rest, which no
    # lane takes.  A throw's steps grow with its spin (the nutation they resolve), so
    # the longest flights start first and the short ones fill the lanes at the end of
    # the block (lane efficiency 0.926 -> 0.983, 20,000 throws 1.05-1.2x faster; D31).
    # The order changes no throw's result: each lane's arithmetic is its own.
    spin = jnp.abs(fresh.z[Z_OMEGA3])
    queue = jnp.lexsort((-spin, ~live)).astype(jnp.int32)
    n_live = jnp.sum(live, dtype=jnp.int32)

    def adapt_one(lane: _Lane, z1, z_error, fsal1):
        """One lane's step, accepted or rejected by the controller, as if it did not
        land (the landing is refined below, only in the iterations where some lane
        landed)."""
        t, z, tnext = lane.t, lane.z, lane.tnext
        keep, t_new, tnext_new, _, ctrl, ctrl_result = controller.adapt_step_size(
            t, tnext, z, z1, lane.model, z_error, error_order, lane.controller_state
        )
        t_new = jnp.minimum(t_new, t1)
        tnext_new = jnp.where(
            tnext_new > t1_floor, jnp.where(keep, t1, t_new + 0.5 * (t1 - t_new)), tnext_new
        )
        landed = keep & (jnp.sign(z1[Z_HEIGHT]) != jnp.sign(z[Z_HEIGHT]))
        apex = hermite_max(t, tnext, z[Z_HEIGHT], z1[Z_HEIGHT], z[Z_VZ], z1[Z_VZ])
        turn = heading_turn(z[Z_VX], z[Z_VY], z1[Z_VX], z1[Z_VY])
        new = eqx.tree_at(
            lambda ln: (ln.t, ln.z, ln.tnext, ln.controller_state, ln.fsal, ln.steps,
                        ln.z_max, ln.turn),
            lane,
            (
                jnp.where(keep, t_new, t),
                jnp.where(keep, z1, z),
                tnext_new,
                ctrl,
                jnp.where(keep, fsal1, lane.fsal),
                lane.steps + 1,
                jnp.where(keep, jnp.maximum(lane.z_max, apex), lane.z_max),
                jnp.where(keep, lane.turn + turn, lane.turn),
            ),
        )  # fmt: skip
        return new, landed, ctrl_result != diffrax.RESULTS.successful

    def step_lanes(lane: _Lane):
        """One step of every lane: the solver on all lanes at once, the controller
        and the accumulators lane by lane."""
        solver_state = (jnp.asarray(False), lane.fsal)  # (first step?, the field at t)
        z1, z_error, dense_info, solver_state, solver_result = solver.step(
            lanes_term, lane.t[None], lane.tnext[None], lane.z, lane.model, solver_state, False
        )
        fsal1 = solver_state[1]
        new, landed, failed = _per_lane(adapt_one)(lane, z1, z_error, fsal1)
        failed |= solver_result != diffrax.RESULTS.successful
        return new, landed, failed, (lane, z1, dense_info)

    # Lanes are the last axis of every leaf.
    take = lambda tree, i: jax.tree.map(lambda x: x[..., i], tree)  # noqa: E731
    put = lambda tree, i, part: jax.tree.map(  # noqa: E731
        lambda x, p: x.at[..., i].set(p, mode="drop"), tree, part
    )
    few = min(_FEW_LANES, lanes)

    def record(new: _Lane, before, landed, status, pick):
        """What a finished lane leaves for its throw, of the lanes ``pick`` selects (a
        function of an array with the lanes last).  A landed lane leaves its last step
        as it began, with the step's end and dense output (of r and v only): its
        landing is refined after the loop."""
        lane, _, dense_info = before
        on = pick(landed)
        choose = lambda a, b: jnp.where(on, pick(a), pick(b))  # noqa: E731
        return {
            "t": choose(lane.t, new.t),
            "t_step_end": pick(lane.tnext),
            "z": choose(lane.z[:_TRACKED], new.z[:_TRACKED]),
            "z_step_end": pick(new.z[Z_HEIGHT]),
            "z_max": choose(lane.z_max, new.z_max),
            "turn": choose(lane.turn, new.turn),
            "status": pick(status),
            "steps": pick(new.steps),
            # Every leaf of the dense output has the state axis second to last.
            "dense": jax.tree.map(lambda x: pick(x[..., :_TRACKED, :]), dense_info),
        }

    def land_one(end):
        """The end of a throw from its record ``end``: where its last step crossed
        z = 0, the landing by Newton on z of the step's dense interpolant from the
        secant guess (the flight ends there); else the record's end as it is."""
        t, tnext, z, z1 = end["t"], end["t_step_end"], end["z"], end["z_step_end"]
        interp = solver.interpolation_cls(t0=t, t1=tnext, **end["dense"])

        def newton(_, tau):
            height, slope = jax.jvp(
                lambda s: interp.evaluate(s)[Z_HEIGHT], (tau,), (jnp.ones_like(tau),)
            )
            return jnp.clip(tau - height / jnp.where(slope != 0, slope, 1.0), t, tnext)

        landed = end["status"] == Status.LANDED
        secant = t + (tnext - t) * z[Z_HEIGHT] / jnp.where(landed, z[Z_HEIGHT] - z1, 1.0)
        t_land = jax.lax.fori_loop(0, _NEWTON_ITERATIONS, newton, jnp.where(landed, secant, tnext))
        z_land = interp.evaluate(t_land)
        apex = hermite_max(t, t_land, z[Z_HEIGHT], z_land[Z_HEIGHT], z[Z_VZ], z_land[Z_VZ])
        turn = heading_turn(z[Z_VX], z[Z_VY], z_land[Z_VX], z_land[Z_VY])
        choose = lambda a, b: jnp.where(landed, a, b)  # noqa: E731
        return (
            choose(t_land, t),
            choose(z_land[Z_XY], z[Z_XY]),
            choose(jnp.maximum(end["z_max"], apex), end["z_max"]),
            choose(end["turn"] + turn, end["turn"]),
        )

    def cond(carry):
        return jnp.any(carry[1] >= 0)

    def body(carry):
        lane, idx, ptr, out, iterations = carry
        active = idx >= 0
        lane, landed, failed, before = step_lanes(lane)
        ended_in_air = (lane.t >= t1) & ~landed
        out_of_steps = lane.steps >= settings.max_steps
        done = active & (landed | ended_in_air | out_of_steps | failed)
        status = jnp.select(
            [landed, ended_in_air, failed, out_of_steps],
            [Status.LANDED, Status.REACHED_T_END, Status.DT_MIN, Status.MAX_STEPS],
            default=Status.SOLVER_FAILED,
        ).astype(jnp.int32)

        # At most `few` finished lanes are written and refilled in an iteration; the
        # rare others are put back as they were before the step, which they take again
        # in the next iteration (the same step: a lane's arithmetic is its own).
        rank = jnp.cumsum(done, dtype=jnp.int32) - 1
        deferred = done & (rank >= few)
        done = done & ~deferred
        which = jnp.nonzero(done, size=few, fill_value=lanes)[0]  # lanes: none
        i = jnp.minimum(which, lanes - 1)

        def finish(lane, idx, ptr):
            """The finished throws' records (and where they go); their lanes refilled:
            the k-th lane to finish takes throw ptr + k (or goes idle when none is
            left)."""
            part = record(lane, before, landed, status, lambda x: x[..., i])
            target = jnp.where(which < lanes, idx[i], n).astype(jnp.int32)  # n: dropped
            position = ptr + rank  # in the queue
            source = queue[jnp.clip(position, 0, n - 1)]
            lane = put(lane, which, take(fresh, source[i]))
            lane = jax.tree.map(lambda u, v: jnp.where(deferred, u, v), before[0], lane)
            idx = jnp.where(done, jnp.where(position < n_live, source, -1), idx)
            return lane, idx, ptr + jnp.sum(done, dtype=jnp.int32), target, part

        def nothing(lane, idx, ptr):
            # A record of `few` lanes, from that of every lane (no second trace of finish).
            part = jax.tree.map(lambda x: jnp.zeros(x.shape[:-1] + (few,), x.dtype), shapes)
            return lane, idx, ptr, jnp.full(few, n, jnp.int32), part

        # In most iterations no throw finishes, and in most of the others one or two
        # of hundreds of lanes.  The records are written outside the cond: written in
        # it, XLA copied every record in every iteration.
        lane, idx, ptr, target, part = jax.lax.cond(jnp.any(done), finish, nothing, lane, idx, ptr)
        out = tuple(o.at[target].set(p, mode="drop") for o, p in zip(out, rows(part), strict=True))
        return lane, idx, ptr, out, iterations + 1

    position = jnp.arange(lanes, dtype=jnp.int32)
    first = jnp.where(position < n_live, queue[position], -1)

    def every_record(lane):
        new, landed, _, before = step_lanes(lane)
        return record(new, before, landed, jnp.zeros(lanes, jnp.int32), lambda x: x)

    # The throws' records, one row each, in one array per dtype (each written with one
    # scatter of whole rows, not one per leaf).
    shapes = jax.eval_shape(every_record, take(fresh, queue[position]))
    kinds = [jnp.dtype(x.dtype) for x in jax.tree.leaves(shapes)]
    kinds = sorted(set(kinds), key=str)

    def rows(part):
        """A record of k lanes (leaves (..., k)) as one (k, width) array per dtype."""
        leaves = jax.tree.leaves(part)
        return tuple(
            jnp.concatenate([x.reshape(-1, x.shape[-1]) for x in leaves if x.dtype == kind]).T
            for kind in kinds
        )

    def unrows(packed):
        """The records of ``rows``, every leaf with the throws first."""
        leaves, cursor = [], {kind: 0 for kind in kinds}
        for x in jax.tree.leaves(shapes):
            kind, size = jnp.dtype(x.dtype), int(np.prod(x.shape[:-1], dtype=int))
            block = packed[kinds.index(kind)][:, cursor[kind] : cursor[kind] + size]
            leaves.append(block.reshape((n,) + x.shape[:-1]))
            cursor[kind] += size
        return jax.tree.unflatten(jax.tree.structure(shapes), leaves)

    out0 = tuple(jnp.zeros((n, r.shape[1]), r.dtype) for r in jax.eval_shape(rows, shapes))
    carry = (
        take(fresh, queue[position]),
        first,
        jnp.asarray(lanes, jnp.int32),
        out0,
        jnp.asarray(0),
    )
    _, _, _, out, iterations = jax.lax.while_loop(cond, body, carry)
    # The landings, refined on every throw at once (a landed throw's record is its last
    # step; the others' are their ends): no iteration of the loop waits for them.
    records = unrows(out)
    t_final, xy_final, z_max, turn = jax.vmap(land_one)(records)

    status = jnp.where(invalid, Status.INVALID_INPUT, records["status"])
    o = jax.vmap(release_outcomes)(
        xy_final, t_final, fresh.z.T[:, Z_XY], fresh.z.T[:, Z_VXY], z_max, turn, status
    )
    # A throw that did not land has no outcomes: NaN, never a plausible number.
    nan_unless_landed = lambda x: jnp.where(status == Status.LANDED, x, jnp.nan)  # noqa: E731
    outcomes = Outcomes(
        **{name: nan_unless_landed(getattr(o, name)) for name in OUTCOME_NAMES}, status=status
    )
    return BlockResult(outcomes, records["steps"], (iterations * lanes)[None])
