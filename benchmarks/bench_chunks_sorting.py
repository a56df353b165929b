"""Throughput of the public ``fj.sweep``: chunk size, and grouping similar throws.

A vmapped adaptive solve runs every lane of a chunk to the step count of its
slowest lane.  The step count of a throw is set mostly by its spin (the nutation
frequency, ~ (I_a / I_d) |ω3|, must be resolved) times its flight time, so
chunks of similar throws waste less.  Two parts (each one run of this script):

* ``--part chunks``: the same N throws (default 4096) swept with
  ``chunk_size`` 256, 1024 and 4096, in random order;
* ``--part sorting``: chunk size 1024, the throws in random order, sorted by
  |spin| (free), and sorted by |spin| x the flight time of a cheap pilot sweep
  (rtol = atol = 1e-3, its time counted), results put back in input order.

Each sweep is compiled on one chunk first.  For each run: wall and CPU time,
throws per CPU second, and, from the step counts of a separate statistics pass
(``_common.local_solve``, the same steps), the lane efficiency
sum(steps) / sum over chunks of (chunk size x max steps in the chunk).

Usage: ``python benchmarks/bench_chunks_sorting.py --part chunks|sorting [--n 4096]``
"""

import argparse
import time

from _common import (
    fj,
    fmt_times,
    header,
    jax,
    jnp,
    load_line,
    local_solve,
    np,
    random_throws,
    release_states,
    tree_cast,
    ultrastar,
)


def subset(throws, index):
    return fj.Throw(**{f: np.asarray(getattr(throws, f))[index] for f in fj.THROW_FIELDS})


def step_counts(y0s, model, chunk=1024):
    f = jax.jit(jax.vmap(lambda y, m: local_solve(y, *m).stats["num_steps"], in_axes=(0, None)))
    n = len(y0s)
    padded = np.concatenate([y0s, np.repeat(y0s[:1], -n % chunk, axis=0)])
    out = [np.asarray(f(jnp.asarray(padded[i : i + chunk]), model)) for i in range(0, n, chunk)]
    return np.concatenate(out)[:n]


def lane_efficiency(steps, chunk):
    n = len(steps)
    padded = np.concatenate([steps, np.repeat(steps[:1], -n % chunk)])
    per_chunk_max = padded.reshape(-1, chunk).max(axis=1)
    return steps.sum() / (per_chunk_max.sum() * chunk)


def timed_sweep(throws, coefficients, disc, chunk, **kwargs):
    first = subset(throws, np.arange(min(chunk, len(throws.speed))))
    start = time.perf_counter()
    fj.sweep(first, coefficients, disc, chunk_size=chunk, progress=False, **kwargs)
    compile_s = time.perf_counter() - start
    chunk_walls, last = [], [0.0]

    def progress(i, elapsed):
        chunk_walls.append(elapsed - last[0])
        last[0] = elapsed

    start_cpu = time.process_time()
    result = fj.sweep(throws, coefficients, disc, chunk_size=chunk, progress=progress, **kwargs)
    return result, time.process_time() - start_cpu, compile_s, chunk_walls


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", choices=("chunks", "sorting"), required=True)
    parser.add_argument("--n", type=int, default=4096)
    args = parser.parse_args()
    header(f"sweep throughput: {args.part}, {args.n} throws")
    coefficients, disc = ultrastar()
    throws = random_throws(args.n)
    y0s = release_states(throws)
    model = tree_cast((coefficients, disc, fj.Environment()), jnp.float64)
    start = time.process_time()
    steps = step_counts(y0s, model)
    print(
        f"   statistics pass: steps mean {steps.mean():.0f}, median {np.median(steps):.0f}, "
        f"max {steps.max()} ({time.process_time() - start:.0f} s CPU)",
        flush=True,
    )

    rows = []
    if args.part == "chunks":
        for chunk in (256, 1024, 4096):
            result, cpu, compile_s, walls = timed_sweep(throws, coefficients, disc, chunk)
            rows.append((f"chunk {chunk}, random order", result.seconds, cpu, compile_s, walls,
                         lane_efficiency(steps, chunk)))  # fmt: skip
            print(f"   done chunk {chunk} ({load_line()})", flush=True)
    else:
        chunk = 1024
        spin = np.abs(np.asarray(throws.spin))
        result, cpu, compile_s, walls = timed_sweep(throws, coefficients, disc, chunk)
        reference = result.outcomes["range"]
        rows.append(("random order", result.seconds, cpu, compile_s, walls,
                     lane_efficiency(steps, chunk)))  # fmt: skip

        order = np.argsort(spin)
        result, cpu, compile_s, walls = timed_sweep(
            subset(throws, order), coefficients, disc, chunk
        )
        back = np.empty_like(result.outcomes["range"])
        back[order] = result.outcomes["range"]
        assert np.allclose(back, reference, rtol=0, atol=1e-9), "sorted sweep differs"
        rows.append(("sorted by |spin|", result.seconds, cpu, compile_s, walls,
                     lane_efficiency(steps[order], chunk)))  # fmt: skip

        pilot, pilot_cpu, pilot_compile, _ = timed_sweep(
            throws, coefficients, disc, chunk, rtol=1e-3, atol=1e-3
        )
        order = np.argsort(spin * pilot.outcomes["t_land"])
        result, cpu, compile_s, walls = timed_sweep(
            subset(throws, order), coefficients, disc, chunk
        )
        back[order] = result.outcomes["range"]
        assert np.allclose(back, reference, rtol=0, atol=1e-9), "sorted sweep differs"
        rows.append(
            ("pilot (rtol 1e-3) alone", pilot.seconds, pilot_cpu, pilot_compile, [], np.nan)
        )
        total_wall, total_cpu = result.seconds + pilot.seconds, cpu + pilot_cpu
        efficiency = lane_efficiency(steps[order], chunk)
        rows.append(("sorted by |spin| x pilot t_land, incl. pilot", total_wall, total_cpu,
                     compile_s, walls, efficiency))  # fmt: skip
        order = np.argsort(steps)
        rows.append(("(oracle: sorted by true steps, not run)", np.nan, np.nan, 0.0, [],
                     lane_efficiency(steps[order], chunk)))  # fmt: skip

    print(f"   {load_line()}")
    print("\nraw chunk wall times:")
    for name, _, _, compile_s, walls, _ in rows:
        if walls:
            print(f"   {name:46s} {fmt_times(walls)}; compile+first chunk {compile_s:.1f} s")
    base_cpu = rows[0][2]
    print(
        "\nrun                                            wall [s]  CPU [s]  throws/CPU-s"
        "  speed-up (CPU)  lane efficiency"
    )
    for name, wall, cpu, _, _, eff in rows:
        print(
            f"   {name:46s} {wall:8.1f} {cpu:8.1f} {args.n / cpu:12.1f} {base_cpu / cpu:14.2f}x"
            f" {eff:16.2f}"
        )


if __name__ == "__main__":
    main()
