"""The README's times of the other commands: each run cold (an empty cache) and then warm.

Fresh processes, one after the other, each command with a cache directory of its own,
with the command line's own defaults and the environment of ``bench_startup.py``
(``JAX_*``, ``XLA_*``, ``EQX_*``, ``FRISBEE_*`` and ``PYTHONDONTWRITEBYTECODE``
removed).  ``frisbee fit`` reads the flight that ``frisbee synth`` wrote just before.
Not a target of its own: ``bench_startup.py`` (simulate) and ``bench_gradients.py``
(design) measure the targets; this script measures what the README states of the rest.

Usage: ``python benchmarks/bench_commands.py [--rounds 1]`` (about 1 min a round on
two idle cores).
"""

import argparse
import statistics
import tempfile
from pathlib import Path

from bench_startup import FRISBEE, environment, load, run


def commands(out: Path) -> dict[str, list[str]]:
    return {
        "sensitivity --of range": ["sensitivity", "--of", "range"],
        "sweep --vary speed=10:20:240 --t-end 3": [
            "sweep", "--vary", "speed=10:20:240", "--t-end", "3", "--csv",
            str(out / "sweep.csv"), "--quiet",
        ],
        "synth --markers default": ["synth", "--markers", "default", "--csv", str(out / "f.csv")],
        "fit --markers default (synth's flight)": [
            "fit", "--markers", "default", str(out / "f.csv"), "--quiet",
        ],
        "demo": ["demo", "--out", str(out / "demo")],
    }  # fmt: skip


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=1, help="rounds (default 1)")
    args = parser.parse_args()
    print("== The other commands, cold (empty cache) then warm (fresh processes)")
    print(f"   load average (1, 5, 15 min) before: {load()}", flush=True)
    times: dict[str, list[tuple[float, float]]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.rounds):
            out = Path(tmp) / f"out{r}"
            out.mkdir()
            for k, (name, argv) in enumerate(commands(out).items()):
                env = environment(FRISBEE_CACHE_DIR=str(Path(tmp) / f"cache{r}-{k}"))
                cold = run([str(FRISBEE), *argv], env)[1]
                warm = run([str(FRISBEE), *argv], env)[1]
                times.setdefault(name, []).append((cold, warm))
                print(f"   round {r + 1}: {name}: cold {cold:.2f} s, warm {warm:.2f} s; "
                      f"load {load()}", flush=True)  # fmt: skip
    print(f"   load average after: {load()}")
    print("\nmedians [s]: cold / warm")
    for name, rows in times.items():
        cold = statistics.median(c for c, _ in rows)
        warm = statistics.median(w for _, w in rows)
        print(f"   {name:42} {cold:6.2f} {warm:6.2f}")


if __name__ == "__main__":
    main()
