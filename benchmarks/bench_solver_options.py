"""Throughput options of the solve itself: float32, PID settings, dtmax, solver.

All variants solve the same chunk of random throws (default 512) vmapped, with the
settings of ``simulate`` (``_common.local_solve``: ground and Euler events, Newton
root find, final state only) and change one thing each:

* ``float32``: every input cast to float32 (x64 stays on; the solve follows the
  dtype of the state); the root-find tolerance follows (100 ε ≈ 1.2e-5 s);
* ``PID p/i``: ``PIDController(pcoeff=p, icoeff=i)`` (default: p = 0, i = 1);
* ``dtmax=0.05``: a step cap (the steps are already ~4 ms, so it should not bind);
* ``Dopri5`` / ``Dopri8``: other explicit RK pairs at the same tolerances.

Reported: CPU time per throw (medians of round-robin repeats), mean and max
steps, and the range error against a tight reference (Dopri8, rtol = atol = 1e-10),
so that a faster variant that is less accurate shows it.

Usage: ``python benchmarks/bench_solver_options.py [--n 512] [--repeats 2]``
"""

import argparse

from _common import (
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


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=512)
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    header(f"Solver options, one vmapped chunk of {args.n} throws")
    coefficients, disc = ultrastar()
    environment = fj.Environment()
    y0_64 = release_states(random_throws(args.n))

    def solver_fn(dtype, **kwargs):
        model = tree_cast((coefficients, disc, environment), dtype)
        y0 = jnp.asarray(y0_64, dtype)

        def one(y, m):
            sol = local_solve(y, *m, **kwargs)
            y_final = sol.ys[-1][0]
            rng = jnp.hypot(y_final[0] - y[0], y_final[1] - y[1])
            return rng, sol.stats["num_steps"], sol.result == diffrax.RESULTS.event_occurred

        f = jax.jit(jax.vmap(one, in_axes=(0, None)))
        return lambda: f(y0, model)

    pid = diffrax.PIDController
    tol = {"rtol": 1e-6, "atol": 1e-6}
    variants = {
        "Tsit5 float64 (baseline)": solver_fn(jnp.float64),
        "Tsit5 float32": solver_fn(jnp.float32),
        "PID p=0.3 i=0.3": solver_fn(jnp.float64, controller=pid(**tol, pcoeff=0.3, icoeff=0.3)),
        "PID p=0.4 i=0.3": solver_fn(jnp.float64, controller=pid(**tol, pcoeff=0.4, icoeff=0.3)),
        "dtmax=0.05": solver_fn(jnp.float64, controller=pid(**tol, dtmax=0.05)),
        "Dopri5": solver_fn(jnp.float64, solver=diffrax.Dopri5()),
        "Dopri8": solver_fn(jnp.float64, solver=diffrax.Dopri8()),
    }
    reference = solver_fn(jnp.float64, solver=diffrax.Dopri8(), rtol=1e-10, atol=1e-10)
    ref_range, ref_steps, _ = jax.device_get(reference())
    print(f"   reference (Dopri8, 1e-10): mean steps {ref_steps.mean():.0f}", flush=True)

    wall, cpu, results = compare(variants, repeats=args.repeats)
    print(f"   {load_line()}")
    base = median(cpu["Tsit5 float64 (baseline)"])
    base_range = np.asarray(results["Tsit5 float64 (baseline)"][0])
    print("\nraw times:")
    for name in variants:
        print(f"   {name:26s} wall {fmt_times(wall[name])}; CPU {fmt_times(cpu[name])}")
    print(
        "\nvariant                     CPU ms/throw  speed-up  steps mean/max  landed"
        "   |range - ref| max / median [m]   |range - float64 baseline| max [m]"
    )
    for name in variants:
        rng, steps, landed = (np.asarray(x) for x in results[name])
        err = np.abs(rng.astype(np.float64) - ref_range)
        diff = np.max(np.abs(rng.astype(np.float64) - base_range))
        t = median(cpu[name])
        print(
            f"   {name:26s} {t / args.n * 1e3:10.2f} {base / t:9.2f}x  "
            f"{steps.mean():6.0f}/{steps.max():5d}"
            f"  {landed.sum():4d}/{args.n}   {err.max():.1e} / {np.median(err):.1e}"
            f"                  {diff:.1e}"
        )


if __name__ == "__main__":
    main()
