"""Target 5: time to the first result of ``frisbee simulate`` in a fresh process.

Command: ``.venv/bin/frisbee simulate --flight bffl8 --coefficients reconstructed``.
Measured per run: the time to the first line on stdout (the summary is printed
once the solve is done) and the total process time.  Conditions:

* ``cold``: no persistent compilation cache (JAX's default);
* ``cache, first run``: an empty ``JAX_COMPILATION_CACHE_DIR`` (compiles and writes);
* ``warm``: the cache filled by one earlier run, without ``EQX_ON_ERROR``;
* ``warm, EQX_ON_ERROR=nan``: the same with equinox's runtime checks off (they are
  host callbacks, which JAX's persistent cache refuses to store);
* ``import frisbee_jax`` alone (``python -c``), for the floor.

The cache runs set ``JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS=0`` and
``JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES=0``.  Each condition is repeated
(default 3) and the median is reported; the number of cache files shows what
was stored.  Target: warm <= 40 % of cold.

Usage: ``python benchmarks/bench_startup.py [--repeats 3]``
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FRISBEE = ROOT / ".venv" / "bin" / "frisbee"
PYTHON = ROOT / ".venv" / "bin" / "python"
COMMAND = [str(FRISBEE), "simulate", "--flight", "bffl8", "--coefficients", "reconstructed"]


def run(cmd, env):
    """(seconds to the first stdout line, total seconds, CPU seconds, stdout)."""
    start = time.perf_counter()
    before = os.times()
    proc = subprocess.Popen(
        cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT
    )
    first_line = proc.stdout.readline()
    first = time.perf_counter() - start
    rest, err = proc.communicate()
    total = time.perf_counter() - start
    after = os.times()
    cpu = (after.children_user - before.children_user) + (
        after.children_system - before.children_system
    )
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed: {err[-2000:]}")
    return first, total, cpu, first_line + rest


def environment(cache_dir=None, eqx_nan=False):
    env = {k: v for k, v in os.environ.items() if not k.startswith(("JAX_", "EQX_", "XLA_"))}
    env["MPLBACKEND"] = "Agg"
    if cache_dir is not None:
        env["JAX_COMPILATION_CACHE_DIR"] = str(cache_dir)
        env["JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"] = "0"
        env["JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES"] = "0"
    if eqx_nan:
        env["EQX_ON_ERROR"] = "nan"
    return env


def cache_files(path):
    files = [p for p in Path(path).rglob("*") if p.is_file()]
    return len(files), sum(p.stat().st_size for p in files)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print("== Target 5: time to first result of 'frisbee simulate' (fresh processes)")
    print(f"   {' '.join(COMMAND[1:])}; {os.cpu_count()} cores, load {os.getloadavg()}")

    rows = {}  # name -> list of (first, total, cpu)
    outputs = {}

    def measure(name, cmd, env, repeats):
        rows.setdefault(name, [])
        for _ in range(repeats):
            first, total, cpu, out = run(cmd, env)
            rows[name].append((first, total, cpu))
            outputs.setdefault(name, out)
        print(f"   measured {name}: {[round(r[1], 2) for r in rows[name]]} s", flush=True)

    with tempfile.TemporaryDirectory() as tmp:
        plain_cache, nan_cache = Path(tmp) / "plain", Path(tmp) / "eqx_nan"
        # Interleave the conditions, one run each per round, so that load changes
        # hit all of them alike.
        for r in range(args.repeats):
            measure("import frisbee_jax", [str(PYTHON), "-c", "import frisbee_jax"],
                    environment(), 1)  # fmt: skip
            measure("cold (no cache)", COMMAND, environment(), 1)
            if r == 0:
                measure("cache, first run", COMMAND, environment(plain_cache), 1)
                measure("cache, first run, EQX_ON_ERROR=nan", COMMAND,
                        environment(nan_cache, eqx_nan=True), 1)  # fmt: skip
                print(
                    f"   cache files after the first run: plain {cache_files(plain_cache)}, "
                    f"EQX_ON_ERROR=nan {cache_files(nan_cache)} (count, bytes)"
                )
            measure("warm cache", COMMAND, environment(plain_cache), 1)
            measure("warm cache, EQX_ON_ERROR=nan", COMMAND,
                    environment(nan_cache, eqx_nan=True), 1)  # fmt: skip
        print(
            f"   cache files at the end: plain {cache_files(plain_cache)}, "
            f"EQX_ON_ERROR=nan {cache_files(nan_cache)}"
        )
    print(f"   load {os.getloadavg()}")
    same = outputs["cold (no cache)"] == outputs["warm cache, EQX_ON_ERROR=nan"]
    print(f"   stdout of EQX_ON_ERROR=nan identical to the default run: {same}")

    cold = statistics.median(r[0] for r in rows["cold (no cache)"])
    print("\nmedians [s]  (first line / total / child CPU), and first-line time / cold:")
    for name, rs in rows.items():
        first = statistics.median(r[0] for r in rs)
        total = statistics.median(r[1] for r in rs)
        cpu = statistics.median(r[2] for r in rs)
        raw = ", ".join(f"{r[0]:.2f}" for r in rs)
        print(
            f"   {name:36s} {first:7.2f} {total:7.2f} {cpu:7.2f}   {first / cold:6.0%}"
            f"   (first-line raw: {raw})"
        )
    for name in ("warm cache", "warm cache, EQX_ON_ERROR=nan"):
        frac = statistics.median(r[0] for r in rows[name]) / cold
        print(f"   {name}: {frac:.0%} of cold -> {'met' if frac <= 0.40 else 'NOT met'} (<= 40 %)")


if __name__ == "__main__":
    sys.exit(main())
