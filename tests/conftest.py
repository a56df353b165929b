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
"""

import os
from pathlib import Path

os.environ.setdefault("EQX_ON_ERROR", "nan")
os.environ.setdefault(
    "JAX_COMPILATION_CACHE_DIR",
    str(Path(__file__).resolve().parent.parent / ".pytest_cache" / "jax"),
)
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0.2")

import jax  # noqa: E402  (after the environment above: JAX reads it on import)

# FRISBEE_TEST_X64=0 runs the suite in JAX's default float32 (meant for a core subset:
# tests that compare against float64 references at tight tolerances will fail).
X64 = os.environ.get("FRISBEE_TEST_X64", "1") != "0"
jax.config.update("jax_enable_x64", X64)
# No implicit promotions between array dtypes in the library (Python scalars stay weak).
jax.config.update("jax_numpy_dtype_promotion", "strict")
