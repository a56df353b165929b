"""Prototype: a sweep loop that refills finished lanes, against vmapped diffeqsolve.

``fj.sweep`` vmaps ``diffeqsolve`` over a chunk: the chunk's ``while_loop`` runs
until its slowest throw lands, so most lanes idle for most of the loop (lane
efficiency ~0.3 at chunk size 1024 for this spread of throws).  This prototype
keeps L lanes busy instead: one ``lax.while_loop`` over the whole batch, each
iteration one Tsit5 step of every lane (``diffrax.Tsit5().step`` and
``diffrax.PIDController.adapt_step_size``, the same pieces and hence the same
steps as ``diffeqsolve``); a lane whose throw lands (z changes sign over an
accepted step; landing time by Newton on the step's dense interpolant, as
diffrax's ``Event`` does) writes its result and loads the next throw.  Initial
step sizes and first-stage values of all throws are computed up front, batched.

Only the ground event is handled (no Euler-margin stop; a throw that reaches it
would show as not landed), and only range and landing time are produced; the
comparison is with ``_common.local_solve`` (final state only), same lanes.

Usage: ``python benchmarks/bench_lane_refill.py [--n 8192] [--lanes 1024] [--float32]``
"""

import argparse

from _common import (
    ATOL,
    RTOL,
    T_END,
    compare,
    diffrax,
    fj,
    fmt_times,
    header,
    jax,
    jnp,
    load_line,
    local_solve,
    median,
    np,
    random_throws,
    release_states,
    tree_cast,
    ultrastar,
)
from diffrax._term import WrapTerm  # private: to mirror diffeqsolve exactly

MAX_STEPS = 10_000
NEWTON_ITERATIONS = 8


def refill_sweep(y0s, model, lanes, rtol=RTOL, atol=ATOL, t_end=T_END):
    """(range, t_land, attempted steps) of every throw of ``y0s`` (N, 12)."""
    n = y0s.shape[0]
    dtype = y0s.dtype
    terms = diffrax.ODETerm(fj.vector_field)
    solver = diffrax.Tsit5()
    controller = diffrax.PIDController(rtol=rtol, atol=atol)
    error_order = solver.error_order(terms)
    t0 = jnp.zeros((), dtype)
    t1 = jnp.asarray(t_end, dtype)

    # Per throw, up front: the first step end and controller state, and f(0, y0).
    # diffeqsolve passes the controller a WrapTerm, for which PIDController.init
    # skips its initial-step heuristic and starts with dt0 = 0.01 s; do the same.
    def init_one(y0):
        tnext, ctrl = controller.init(
            WrapTerm(terms, jnp.asarray(1)), t0, t1, y0, None, model, solver.func, error_order
        )
        return tnext, ctrl, fj.vector_field(t0, y0, model)

    tnext0, ctrl0, f00 = jax.vmap(init_one)(y0s)

    def lane_state(idx):
        """Fresh lane state for throw(s) ``idx``."""
        take = lambda x: x[idx]  # noqa: E731
        solver_state = (jnp.zeros(idx.shape, bool), f00[idx])  # FSAL value known
        return (
            jnp.zeros(idx.shape, dtype), y0s[idx], tnext0[idx],
            jax.tree.map(take, ctrl0), solver_state, jnp.zeros(idx.shape, jnp.int32),
        )  # fmt: skip

    def step_one(t, y, tnext, ctrl, solver_state):
        y1, y_error, dense_info, new_solver_state, _ = solver.step(
            terms, t, tnext, y, model, solver_state, False
        )
        keep, next_t0, next_t1, _, new_ctrl, _ = controller.adapt_step_size(
            t, tnext, y, y1, model, y_error, error_order, ctrl
        )
        next_t1 = jnp.minimum(next_t1, t1)
        landed = keep & (y1[2] <= 0) & (y[2] > 0)

        # Newton on z of the dense interpolant over [t, tnext], from the secant guess.
        interp = solver.interpolation_cls(t0=t, t1=tnext, **dense_info)

        def z_and_slope(tau):
            return jax.jvp(lambda s: interp.evaluate(s)[2], (tau,), (jnp.ones_like(tau),))

        guess = t + (tnext - t) * y[2] / jnp.where(landed, y[2] - y1[2], 1.0)

        def newton(_, tau):
            z, dz = z_and_slope(tau)
            return jnp.clip(tau - z / jnp.where(dz != 0, dz, 1.0), t, tnext)

        t_land = jax.lax.fori_loop(0, NEWTON_ITERATIONS, newton, jnp.where(landed, guess, tnext))
        y_land = interp.evaluate(t_land)
        keep_tree = lambda a, b: jax.tree.map(lambda u, v: jnp.where(keep, u, v), a, b)  # noqa: E731
        return (
            jnp.where(keep, y1, y), next_t0, next_t1, new_ctrl,
            keep_tree(new_solver_state, solver_state), landed, t_land, y_land,
        )  # fmt: skip

    step_all = jax.vmap(step_one)

    def cond(carry):
        return jnp.any(carry[6] >= 0)

    def body(carry):
        t, y, tnext, ctrl, solver_state, steps, idx, ptr, out = carry
        y, t, tnext, ctrl, solver_state, landed, t_land, y_land = step_all(
            t, y, tnext, ctrl, solver_state
        )
        steps = steps + 1
        active = idx >= 0
        done = active & (landed | (steps >= MAX_STEPS) | (t >= t1))
        y_release = y0s[jnp.maximum(idx, 0)]
        rng = jnp.hypot(y_land[:, 0] - y_release[:, 0], y_land[:, 1] - y_release[:, 1])
        where = jnp.where(done, idx, n)  # n: dropped
        out = (
            out[0].at[where].set(jnp.where(landed, rng, jnp.nan), mode="drop"),
            out[1].at[where].set(jnp.where(landed, t_land, jnp.nan), mode="drop"),
            out[2].at[where].set(steps, mode="drop"),
        )
        # Refill: the k-th finished lane takes throw ptr + k.
        new_idx = jnp.where(done, ptr + jnp.cumsum(done, dtype=jnp.int32) - 1, idx)
        ptr = ptr + jnp.sum(done, dtype=jnp.int32)
        fresh = lane_state(jnp.clip(new_idx, 0, n - 1))
        pick = lambda a, b: jax.tree.map(  # noqa: E731
            lambda u, v: jnp.where(done.reshape(done.shape + (1,) * (u.ndim - 1)), u, v), a, b
        )
        t, y, tnext, ctrl, solver_state, steps = pick(
            fresh, (t, y, tnext, ctrl, solver_state, steps)
        )
        idx = jnp.where(done, jnp.where(new_idx < n, new_idx, -1), idx)
        return t, y, tnext, ctrl, solver_state, steps, idx, ptr, out

    first = jnp.arange(lanes, dtype=jnp.int32) % n
    idx0 = jnp.where(jnp.arange(lanes) < n, first, -1).astype(jnp.int32)
    out0 = (jnp.full(n, jnp.nan, dtype), jnp.full(n, jnp.nan, dtype), jnp.zeros(n, jnp.int32))
    carry = (*lane_state(first), idx0, jnp.asarray(min(lanes, n), jnp.int32), out0)
    return jax.lax.while_loop(cond, body, carry)[-1]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=8192)
    parser.add_argument("--lanes", type=int, default=1024)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument(
        "--float32", action="store_true", help="also time the refill loop in float32"
    )
    args = parser.parse_args()
    header(f"lane refill prototype: {args.n} throws, {args.lanes} lanes")
    coefficients, disc = ultrastar()
    model = tree_cast((coefficients, disc, fj.Environment()), jnp.float64)
    y0s = jnp.asarray(release_states(random_throws(args.n)))

    refill = jax.jit(lambda y, m: refill_sweep(y, m, args.lanes))

    def one(y, m):
        sol = local_solve(y, *m)
        yf = sol.ys[-1][0]
        return jnp.hypot(yf[0] - y[0], yf[1] - y[1]), sol.ts[-1][0], sol.stats["num_steps"]

    chunked = jax.jit(jax.vmap(one, in_axes=(0, None)))

    def vmapped_chunks():
        outs = [chunked(y0s[i : i + args.lanes], model) for i in range(0, args.n, args.lanes)]
        return tuple(jnp.concatenate(o) for o in zip(*outs, strict=True))

    fns = {
        f"vmapped diffeqsolve, chunks of {args.lanes}": vmapped_chunks,
        f"lane refill, {args.lanes} lanes": lambda: refill(y0s, model),
    }
    if args.float32:
        y0s_32, model_32 = y0s.astype(jnp.float32), tree_cast(model, jnp.float32)
        fns[f"lane refill, {args.lanes} lanes, float32"] = lambda: refill(y0s_32, model_32)
    wall, cpu, results = compare(fns, repeats=args.repeats)
    print(f"   {load_line()}")
    names = list(fns)
    (r_ref, t_ref, s_ref), (r_new, t_new, s_new) = (jax.device_get(results[k]) for k in names[:2])
    steps_equal = np.mean(s_ref == s_new)
    print(f"   same attempted step count for {steps_equal:.1%} of throws")
    print(
        f"   max |range difference| {np.nanmax(np.abs(r_new - r_ref)):.2e} m, "
        f"max |t_land difference| {np.nanmax(np.abs(t_new - t_ref)):.2e} s, "
        f"not landed {int(np.isnan(r_new).sum())}"
    )
    s = s_ref
    chunks = s[: len(s) // args.lanes * args.lanes].reshape(-1, args.lanes)
    print(
        f"   lane efficiency of the vmapped chunks: "
        f"{chunks.sum() / (chunks.max(axis=1).sum() * args.lanes):.2f}"
    )
    print("\nraw times:")
    for k in fns:
        print(f"   {k:38s} wall {fmt_times(wall[k])}; CPU {fmt_times(cpu[k])}")
    base, new = median(cpu[names[0]]), median(cpu[names[1]])
    wall_ratio = median(wall[names[0]]) / median(wall[names[1]])
    print(
        f"\nthroughput [throws per CPU second]: vmapped {args.n / base:.1f}, "
        f"refill {args.n / new:.1f} -> refill speed-up {base / new:.2f}x (wall {wall_ratio:.2f}x)"
    )
    if args.float32:
        r32 = np.asarray(results[names[2]][0], np.float64)
        t32 = median(cpu[names[2]])
        print(
            f"   refill float32: {args.n / t32:.1f} throws per CPU second, {base / t32:.2f}x the "
            f"vmapped float64 solve; max |range - float64| {np.nanmax(np.abs(r32 - r_ref)):.1e} m"
        )


if __name__ == "__main__":
    main()
