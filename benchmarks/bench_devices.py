"""Target 4: sweep throughput with 2 CPU devices against 1.

Each configuration runs in a fresh subprocess (XLA reads its flags at start-up):

* ``1 device`` / ``2 devices``: ``--xla_force_host_platform_device_count=1|2``; the
  sweep shards every chunk over the devices with ``NamedSharding``;
* the same pair with XLA's intra-op thread pool off
  (``--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1``), to see
  whether one device already used both cores.

Each child compiles on one chunk, then times ``fj.sweep`` over N throws (same
seeded throws, chunk size 1024: 2 devices get 512 lanes each, which also lowers
the max-lane penalty a little).  Wall time is what scaling is about; the CPU time
of the child shows how many cores it kept busy.  On a machine shared with other
jobs, 2 devices can only help as far as a second core is free: the load average
is printed before and after each child.

Usage: ``python benchmarks/bench_devices.py [--threads default|off] [--n 10000]``
(one pair per run, to stay near 5 minutes on the loaded machine).
"""

import argparse
import json
import os
import subprocess
import sys
import time

THREAD_FLAGS = "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"


def child(n, chunk):
    from _common import fj, random_throws, ultrastar

    coefficients, disc = ultrastar()
    throws = random_throws(n)
    first = fj.Throw(**{f: getattr(throws, f)[:chunk] for f in fj.THROW_FIELDS})
    start = time.perf_counter()
    fj.sweep(first, coefficients, disc, chunk_size=chunk, progress=False)
    compile_s = time.perf_counter() - start
    start_cpu = time.process_time()
    result = fj.sweep(throws, coefficients, disc, chunk_size=chunk, progress=False)
    cpu = time.process_time() - start_cpu
    print(
        json.dumps(
            {
                "n": n,
                "n_devices": result.n_devices,
                "wall": result.seconds,
                "cpu": cpu,
                "compile_and_first_chunk": compile_s,
                "landed": int(result.landed.sum()),
                "range_sum": float(result.outcomes["range"].sum()),
            }
        )
    )


def run_child(devices, extra_flags, n, chunk):
    env = dict(os.environ)
    env["XLA_FLAGS"] = f"--xla_force_host_platform_device_count={devices} {extra_flags}".strip()
    load_before = os.getloadavg()[0]
    out = subprocess.run(
        [sys.executable, __file__, "--child", "--n", str(n), "--chunk", str(chunk)],
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    if out.returncode != 0:
        raise RuntimeError(f"child failed ({env['XLA_FLAGS']}):\n{out.stderr[-3000:]}")
    line = [s for s in out.stdout.splitlines() if s.startswith("{")][-1]
    res = json.loads(line)
    res["load"] = (load_before, os.getloadavg()[0])
    res["flags"] = env["XLA_FLAGS"]
    return res


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10_000)
    parser.add_argument("--threads", choices=("default", "off"), default="default")
    parser.add_argument("--chunk", type=int, default=1024)
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.n, args.chunk)
        return

    print("== Target 4: sweep scaling, 2 CPU devices vs 1 (fresh subprocess each)")
    print(f"   {os.cpu_count()} cores; load average {os.getloadavg()}")
    flags = THREAD_FLAGS if args.threads == "off" else ""
    configs = [(1, flags, args.n), (2, flags, args.n)]
    results = []
    for devices, flags, n in configs:
        res = run_child(devices, flags, n, args.chunk)
        results.append(res)
        print(
            f"   {res['flags']}\n"
            f"      {res['n_devices']} device(s), {res['n']} throws ({res['landed']} landed): "
            f"wall {res['wall']:.2f} s, CPU {res['cpu']:.2f} s "
            f"(cpu/wall {res['cpu'] / res['wall']:.2f}), {res['n'] / res['wall']:.1f} throws/s; "
            f"compile+first chunk {res['compile_and_first_chunk']:.1f} s; "
            f"load {res['load'][0]:.2f} -> {res['load'][1]:.2f}; "
            f"sum of ranges {res['range_sum']:.6f} m",
            flush=True,
        )
    print("\nthroughput ratio 2 devices / 1 device (target >= 1.7):")
    for i in range(0, len(results), 2):
        one, two = results[i], results[i + 1]
        ratio = (two["n"] / two["wall"]) / (one["n"] / one["wall"])
        same = abs(one["range_sum"] - two["range_sum"]) <= 1e-6 * abs(one["range_sum"])
        label = "intra-op threads off" if args.threads == "off" else "default threads"
        print(
            f"   {label:22s} {ratio:.2f}x  ({'met' if ratio >= 1.7 else 'NOT met'}; "
            f"same ranges: {same})"
        )


if __name__ == "__main__":
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    main()
