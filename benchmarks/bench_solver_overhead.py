"""Target 2: solver overhead of the sweep over its vector-field evaluations.

overhead = (time of one sweep chunk) / (number of vector-field evaluations x time of
one batched vector-field evaluation, jitted and vmapped over the same chunk size).

Evaluations are counted from diffrax's statistics of the same solve
(``_common.local_solve``, the settings of ``simulate``): Tsit5 has 7 stages with
FSAL, so an attempted step (accepted or rejected) costs 6 evaluations, plus 1 per
solve (the first stage of the first step).  (``diffeqsolve`` hands the controller
a ``WrapTerm``, for which ``PIDController.init`` skips its initial-step heuristic
and its 2 evaluations: every solve starts with dt0 = 0.01 s.)  A vmapped adaptive
solve is one ``while_loop`` over the batch: every lane runs until the slowest
lane is done, so the chunk executes ``6 max(steps) + 1`` batched evaluations,
while the useful work is ``sum(6 steps + 1)`` lane evaluations.  Both ratios are printed:

* overhead vs max-lane count: the cost of diffrax's stepping machinery (the target);
* overhead vs lane-sum count: that, times the max-lane (vmap) penalty.

One vector-field evaluation is timed two ways: one jitted call (includes the
dispatch of a call from Python, ~tens of µs) and amortised inside a
``lax.fori_loop`` of 200 dependent evaluations (what a solver loop pays).

Usage: ``python benchmarks/bench_solver_overhead.py [--chunk 1024] [--repeats 3]``
"""

import argparse

from _common import (
    compare,
    fj,
    fmt_times,
    header,
    jax,
    jnp,
    load_line,
    local_solve,
    median,
    random_throws,
    release_states,
    tree_cast,
    ultrastar,
)

VF_LOOP = 200


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--chunk", type=int, default=1024)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    n = args.chunk

    header(f"Target 2: solver overhead, one chunk of {n} throws")
    coefficients, disc = ultrastar()
    environment = fj.Environment()
    model = tree_cast((coefficients, disc, environment), jnp.float64)
    throws = random_throws(n)
    y0 = jnp.asarray(release_states(throws))
    grid = fj.output_times(30.0, 0.02)

    def stats(y, m):
        sol = local_solve(y, *m)
        return (
            sol.stats["num_steps"],
            sol.stats["num_accepted_steps"],
            sol.stats["num_rejected_steps"],
            sol.ys[-1][0],
        )

    solve_t1 = jax.jit(jax.vmap(lambda y, m: local_solve(y, *m).ys[-1][0], in_axes=(0, None)))
    solve_grid = jax.jit(
        jax.vmap(lambda y, m: local_solve(y, *m, ts=grid).ys[-1][0], in_axes=(0, None))
    )
    vf = jax.vmap(fj.vector_field, in_axes=(None, 0, None))
    vf_once = jax.jit(lambda y, m: vf(jnp.zeros(()), y, m))

    @jax.jit
    def vf_loop(y, m):
        t = jnp.zeros(())
        return jax.lax.fori_loop(0, VF_LOOP, lambda i, yy: yy + 1e-9 * vf(t, yy, m), y)

    steps, accepted, rejected, _ = (
        jax.device_get(x) for x in jax.jit(jax.vmap(stats, in_axes=(0, None)))(y0, model)
    )
    lane_sum_evals = int((6 * steps + 1).sum())
    max_lane_evals = int(6 * steps.max() + 1)  # batched evaluations the while loop runs
    print(
        f"   steps per throw: mean {steps.mean():.0f}, max {steps.max()}, "
        f"accepted mean {accepted.mean():.0f}, rejected mean {rejected.mean():.1f}"
    )
    print(
        f"   vector-field evaluations: lane-sum {lane_sum_evals} "
        f"(= {lane_sum_evals / n:.1f} batched-equivalents), max-lane {max_lane_evals} batched; "
        f"max-lane penalty {max_lane_evals * n / lane_sum_evals:.2f}x"
    )

    def sweep_chunk():
        return fj.sweep(throws, coefficients, disc, chunk_size=n, progress=False).status

    fns = {
        "fj.sweep chunk (grid + outcomes)": sweep_chunk,
        "solve only, t1 save": lambda: solve_t1(y0, model),
        "solve + dt=0.02 grid save": lambda: solve_grid(y0, model),
        "vf: one jitted call": lambda: vf_once(y0, model),
        f"vf: fori_loop of {VF_LOOP}": lambda: vf_loop(y0, model),
    }
    repeats = {k: args.repeats for k in fns}
    wall, cpu, _ = compare(fns, repeats=args.repeats)
    # The vector field is cheap: time it more often for a stable median.
    more_wall, more_cpu, _ = compare(
        {k: fns[k] for k in list(fns)[-2:]}, repeats=20, warmup=0, verbose=False
    )
    for k in more_wall:
        wall[k] += more_wall[k]
        cpu[k] += more_cpu[k]
        repeats[k] += 20
    print(f"   {load_line()}")
    print("\nraw times:")
    for k in fns:
        print(f"   {k:34s} wall {fmt_times(wall[k])}")
        print(f"   {'':34s} CPU  {fmt_times(cpu[k])}")

    t_vf = {
        "amortised": median(cpu[f"vf: fori_loop of {VF_LOOP}"]) / VF_LOOP,
        "one call": median(cpu["vf: one jitted call"]),
    }
    print(
        f"\none batched vf evaluation ({n} lanes), CPU: amortised {t_vf['amortised'] * 1e6:.1f} µs "
        f"({t_vf['amortised'] / n * 1e9:.0f} ns per lane), one call {t_vf['one call'] * 1e6:.1f} µs"
    )
    print("\noverhead = CPU time / (evaluations x batched vf time)   (target <= 3)")
    print(f"   {'':34s} {'max-lane':>18s} {'lane-sum':>18s}")
    print(f"   {'':34s} {'amort.':>8s} {'1 call':>9s} {'amort.':>8s} {'1 call':>9s}")
    for k in list(fns)[:3]:
        t = median(cpu[k])
        cells = []
        for evals in (max_lane_evals, lane_sum_evals / n):
            for how in ("amortised", "one call"):
                cells.append(t / (evals * t_vf[how]))
        verdict = "met" if cells[0] <= 3 else "NOT met"
        print(
            f"   {k:34s} {cells[0]:8.2f} {cells[1]:9.2f} {cells[2]:8.2f} {cells[3]:9.2f}"
            f"   (max-lane, amortised: {verdict})"
        )


if __name__ == "__main__":
    main()
