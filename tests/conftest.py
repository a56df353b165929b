"""Test configuration: float64 for the whole suite (physics and gradient checks), strict
dtype promotion, and one persistent compilation cache shared by every process of a run.

The suite compiles the same solves in several processes: the two pytest-xdist
workers, each notebook's kernel and the command-line subprocesses.  JAX's
persistent cache (``JAX_COMPILATION_CACHE_DIR``, read by JAX when it is imported,
and inherited by every child process through the environment) lets the second
of them load the executable instead of compiling it again, and a rerun of the
suite start warm.  It lives in ``.pytest_cache/jax`` (ignored by git).  Equinox's
runtime checks are host callbacks unless ``EQX_ON_ERROR=nan``, and JAX refuses to
cache programs with host callbacks, so the suite runs with ``nan`` (the library's
solves report failures as status codes, never through those checks).  The
command-line tests of the cache itself run in a cleaned environment
(``tests/test_cli_startup.py``).  Set ``JAX_COMPILATION_CACHE_DIR`` yourself to
put the cache elsewhere.

The suite is bound by XLA's compile time, not by run time: most tests compile a few
solves and run each once.  XLA's CPU fusion emitters compile these programs 1.5-2x
slower than its older loop emitter, so the suite (and every child process, through
``XLA_FLAGS``) runs with ``--xla_cpu_use_fusion_emitters=false``; measured on
tests/test_simulation.py and tests/test_wind.py from an empty cache, 224 s and
194 s against 323 s and 364 s (interleaved runs, load about 5).  It also compiles
with LLVM's optimisation level 0 (``--xla_backend_optimization_level=0``): a
program's XLA compile takes a third less (the landing solve: 2.6-2.8 s against
4.0-4.4 s) and runs about 1.4x slower (11-13 ms against 8 ms), and the suite spends
far more time compiling than running; measured from an empty cache on an idle
machine, ``-m "not slow"`` took 145-148 s against 172 s and the whole suite 310 s
against 344 s.  The numbers agree to round-off (the suite's tolerances are
unchanged; the two checks that compared two programs bit for bit compare them to
1e-13).
"""

import gc
import os
from pathlib import Path

import pytest

os.environ.setdefault("EQX_ON_ERROR", "nan")
os.environ.setdefault(
    "JAX_COMPILATION_CACHE_DIR",
    str(Path(__file__).resolve().parent.parent / ".pytest_cache" / "jax"),
)
# Every compiled program is stored, however quick its compile, as in the command line
# (frisbee_jax/cli/_cache.py).  The suite compiles about 900 programs in under 0.2 s
# each (eager operations on new shapes, small jitted helpers: 16 s of a serial run
# with a warm cache), and a stored one loads in a few milliseconds.  Measured on
# -m "not slow" (one run each, 2026-12-17, load about 2): from an empty cache 149 s
# with a 0.2 s threshold against 136 s with none; warm 97 s against 91 s.
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0")
COMPILE_FLAGS = {"--xla_cpu_use_fusion_emitters": "false", "--xla_backend_optimization_level": "0"}
for _flag, _value in COMPILE_FLAGS.items():
    if _flag not in os.environ.get("XLA_FLAGS", ""):
        os.environ["XLA_FLAGS"] = f"{os.environ.get('XLA_FLAGS', '')} {_flag}={_value}".strip()
# Loops compiled as single kernels, as in the command line (design/decisions.md D28), so
# that the suite runs the programs users run.  From an empty cache it made no difference
# to the time (tests/test_sweep.py, test_outcomes.py and test_design.py: 46 against 47 s).
from frisbee_jax.cli import WHOLE_LOOP_KERNELS, with_backend_option  # noqa: E402

os.environ["XLA_FLAGS"] = with_backend_option(os.environ["XLA_FLAGS"], *WHOLE_LOOP_KERNELS)

import jax  # noqa: E402  (after the environment above: JAX reads it on import)

# FRISBEE_TEST_X64=0 runs the suite in JAX's default float32 (meant for a core subset:
# tests that compare against float64 references at tight tolerances will fail).
X64 = os.environ.get("FRISBEE_TEST_X64", "1") != "0"
jax.config.update("jax_enable_x64", X64)
# No implicit promotions between array dtypes in the library (Python scalars stay weak).
jax.config.update("jax_numpy_dtype_promotion", "strict")

import diffrax  # noqa: E402, F401  (imported before the gc.freeze below)

import frisbee_jax.design  # noqa: E402, F401
import frisbee_jax.fit  # noqa: E402, F401

# The suite traces hundreds of solves, each allocating millions of short-lived
# objects; with Python's default thresholds the cyclic collector walked the
# modules' objects again and again.  As in the command line (frisbee_jax/cli,
# design/decisions.md D26) it runs after every 100,000 net allocations, and the
# objects of the imported libraries are frozen out of its scans: tests/test_outcomes.py
# and tests/test_fit.py took 35-38 s against 37-42 s with the threshold alone and
# 32-36 s with the freeze as well (interleaved, warm compilation cache).
gc.set_threshold(100_000, 50, 100)
gc.freeze()


# --- distribution over the pytest-xdist workers (pyproject: --dist loadgroup) -------
#
# Each test file is one work unit, so that its tests share their compiled solves in
# one process (what --dist loadfile did), except the notebook runs: one unit each, so
# that the six notebooks (a third of the suite's work) spread over the workers instead
# of queueing on one.  Units start in the order of the items, longest first: the
# notebooks and the files listed in LONGEST_FIRST, then the rest in file order.
# LONGEST_FIRST ranks the files by their measured time (2026-12-17, junit XML): the
# tests of -m "not slow" from an empty cache plus the slow ones from a full run.  On
# those times the two workers' shares of -m "not slow" come out at 130 and 130 s,
# against 126 and 134 s in the order before.
LONGEST_FIRST = (
    "test_notebooks.py",
    "test_sweep.py",
    "test_tables.py",
    "test_cli_fit.py",
    "test_exported.py",
    "test_outcomes.py",
    "test_simulation.py",
    "test_cli_sweep_resume.py",
    "test_fit.py",
    "test_cli_simulate.py",
    "test_design.py",
    "test_dynamics.py",
    "test_thesis_model.py",
    "test_cli_design.py",
    "test_cli_demo.py",
    "test_wind.py",
    "test_cli_startup.py",
)
NOTEBOOKS_LONGEST_FIRST = (
    "03_throw_design.ipynb",
    "02_sensitivity_and_sweeps.ipynb",
    "05_discs_and_wind.ipynb",
    "04_coefficient_identification.ipynb",
)


def pytest_collection_modifyitems(config, items):
    def unit(item):
        path = item.nodeid.split("::")[0]
        if item.originalname == "test_notebook_runs":
            return item.nodeid
        return path

    def rank(item):
        name = item.nodeid.split("::")[0].rsplit("/", 1)[-1]
        if item.originalname == "test_notebook_runs":
            return (0, _rank(item.nodeid.rsplit("[", 1)[-1].rstrip("]"), NOTEBOOKS_LONGEST_FIRST))
        return (1, _rank(name, LONGEST_FIRST))

    for item in items:
        item.add_marker(pytest.mark.xdist_group(unit(item)))
    items.sort(key=rank)  # stable: the order within a file is kept


def _rank(name: str, order: tuple[str, ...]) -> int:
    return order.index(name) if name in order else len(order)
