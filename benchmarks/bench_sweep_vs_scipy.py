"""Target 1: throughput of ``frisbee_jax.sweep`` against a per-throw SciPy loop.

Both sides integrate the same vector field (the SciPy side uses the NumPy port in
``_common.py``, checked against ``fj.vector_field`` to 1e-12 before timing) with
rtol = atol = 1e-6 to the ground (a terminal event), ultrastar disc, float64.

* JAX: ``fj.sweep`` on N (default 10,000) random throws, one device, default
  chunk size 1024, its default outputs (all outcomes on a dt = 0.02 s grid).
  Compiled first on one chunk; then timed chunk by chunk.
* SciPy: ``solve_ivp(method=RK45 | DOP853, events=ground)`` one throw at a time
  on the first K throws of the same set (K is a few hundred at most: a SciPy
  throw costs ~0.1–0.4 s), extrapolated per throw.  It computes the landing
  point only (less work than the sweep's outcomes), so the ratio is conservative.

Usage: ``python benchmarks/bench_sweep_vs_scipy.py [--n 10000] [--k-rk45 120] [--k-dop853 60]``
"""

import argparse
import time

from _common import (
    ATOL,
    RTOL,
    T_END,
    check_numpy_port,
    fj,
    fmt_times,
    header,
    load_line,
    median,
    np,
    numpy_parameters,
    numpy_vector_field,
    random_throws,
    release_states,
    ultrastar,
)
from scipy.integrate import solve_ivp


def scipy_loop(y0s, method, c, p):
    """Per-throw solve_ivp; returns ranges, per-throw wall and CPU times, nfev."""

    def ground(t, y, c, p):
        return y[2]

    ground.terminal = True
    ground.direction = -1
    ranges, walls, cpus, nfev = [], [], [], []
    for y0 in y0s:
        start, start_cpu = time.perf_counter(), time.process_time()
        sol = solve_ivp(
            numpy_vector_field, (0.0, T_END), y0, method=method, rtol=RTOL, atol=ATOL,
            events=ground, args=(c, p),
        )  # fmt: skip
        y_land = sol.y_events[0][0]
        ranges.append(np.hypot(y_land[0] - y0[0], y_land[1] - y0[1]))
        walls.append(time.perf_counter() - start)
        cpus.append(time.process_time() - start_cpu)
        nfev.append(sol.nfev)
        if sol.status != 1:
            raise RuntimeError(f"SciPy {method} did not land: {sol.message}")
    return np.array(ranges), np.array(walls), np.array(cpus), np.array(nfev)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10_000, help="throws in the JAX sweep")
    parser.add_argument("--chunk", type=int, default=1024, help="sweep chunk_size")
    parser.add_argument("--k-rk45", type=int, default=120, help="throws for SciPy RK45")
    parser.add_argument("--k-dop853", type=int, default=60, help="throws for SciPy DOP853")
    args = parser.parse_args()

    header("Target 1: sweep throughput vs a per-throw SciPy solve_ivp loop")
    coefficients, disc = ultrastar()
    environment = fj.Environment()
    worst = check_numpy_port(coefficients, disc, environment)
    print(f"   NumPy port vs fj.vector_field at 8 random states: max rel diff {worst:.2e}")

    throws = random_throws(args.n)
    y0s = release_states(throws)

    # --- JAX sweep -----------------------------------------------------------
    first = fj.Throw(**{f: getattr(throws, f)[: args.chunk] for f in fj.THROW_FIELDS})
    start = time.perf_counter()
    fj.sweep(first, coefficients, disc, chunk_size=args.chunk, progress=False)
    print(f"   sweep compile + first chunk: {time.perf_counter() - start:.1f} s", flush=True)

    chunk_walls = []
    last = [0.0]

    def progress(i, elapsed):
        chunk_walls.append(elapsed - last[0])
        last[0] = elapsed

    start_cpu = time.process_time()
    result = fj.sweep(throws, coefficients, disc, chunk_size=args.chunk, progress=progress)
    sweep_cpu = time.process_time() - start_cpu
    sweep_wall = result.seconds
    n_landed = int(result.landed.sum())
    print(
        f"   sweep: {args.n} throws in {result.n_chunks} chunks of {result.chunk_size} on "
        f"{result.n_devices} device(s); {n_landed} landed"
    )
    print(f"   sweep chunk wall times: {fmt_times(chunk_walls)}")
    print(f"   sweep total: wall {sweep_wall:.2f} s, CPU {sweep_cpu:.2f} s ({load_line()})")
    jax_rate_wall = args.n / sweep_wall
    jax_rate_cpu = args.n / sweep_cpu
    # Per-chunk median rate: robust to a load spike during one chunk (the last,
    # padded chunk is left out when there are several).
    full = chunk_walls[:-1] if len(chunk_walls) > 1 else chunk_walls
    jax_rate_median = result.chunk_size / median(full)

    # --- SciPy loop ----------------------------------------------------------
    c, p = numpy_parameters(coefficients, disc, environment)
    rows = []
    for method, k in (("RK45", args.k_rk45), ("DOP853", args.k_dop853)):
        if k <= 0:
            continue
        ranges, walls, cpus, nfev = scipy_loop(y0s[:k], method, c, p)
        diff = np.max(np.abs(ranges - result.outcomes["range"][:k]))
        print(
            f"   SciPy {method}: {k} throws, per throw wall {fmt_times(walls)}; "
            f"total wall {walls.sum():.2f} s, CPU {cpus.sum():.2f} s; "
            f"mean nfev {nfev.mean():.0f}; max |range - sweep range| {diff:.2e} m"
        )
        rows.append((method, k / walls.sum(), k / cpus.sum()))
    print(f"   {load_line()}")

    print("\nthroughput [throws/s] and ratio sweep / SciPy (target >= 200x):")
    print(f"   {'':24s} {'wall':>10s} {'CPU':>10s}")
    print(f"   {'sweep (total)':24s} {jax_rate_wall:10.1f} {jax_rate_cpu:10.1f}")
    print(f"   {'sweep (median chunk)':24s} {jax_rate_median:10.1f}")
    for method, rate_wall, rate_cpu in rows:
        print(f"   {'SciPy ' + method:24s} {rate_wall:10.2f} {rate_cpu:10.2f}")
    for method, rate_wall, rate_cpu in rows:
        ratio_wall, ratio_cpu = jax_rate_wall / rate_wall, jax_rate_cpu / rate_cpu
        verdict = "met" if min(ratio_wall, ratio_cpu) >= 200 else "NOT met"
        print(
            f"   ratio vs {method}: wall {ratio_wall:.1f}x, CPU {ratio_cpu:.1f}x "
            f"(median-chunk wall {jax_rate_median / rate_wall:.1f}x) -> {verdict}"
        )


if __name__ == "__main__":
    main()
