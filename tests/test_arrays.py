"""The array converters of the parameter Modules and the solves (frisbee_jax/_arrays.py):
the values, dtypes and weak types of jnp.asarray, without its small compiled programs."""

import logging

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from frisbee_jax._arrays import as_dtype, as_float

VALUES = [1.5, 2, True, np.float32(1.0), np.float64(2.0), np.int32(3), np.array([1, 2]),
          [1.0, 2.0], [1, 2], np.ones(3, np.float32), jnp.asarray(1.0), jnp.asarray(3),
          jnp.ones(2, jnp.float32)]  # fmt: skip


def _old_as_float(x):
    a = jnp.asarray(x)
    return a if jnp.issubdtype(a.dtype, jnp.inexact) else a.astype(jnp.result_type(float))


def _same(a, b):
    return a.dtype == b.dtype and a.weak_type == b.weak_type and np.array_equal(a, b)


@pytest.mark.parametrize("x", VALUES, ids=repr)
def test_as_float_is_jnp_asarray_made_float(x):
    assert _same(as_float(x), _old_as_float(x))


@pytest.mark.parametrize("x", VALUES, ids=repr)
@pytest.mark.parametrize("dtype", [jnp.float32, jnp.float64])
def test_as_dtype_is_jnp_asarray_with_a_dtype(x, dtype):
    if dtype == jnp.float64 and not jax.config.jax_enable_x64:
        pytest.skip("float64 needs x64")
    assert _same(as_dtype(x, dtype), jnp.asarray(x, dtype))


def test_non_numbers_are_refused_as_by_jnp_asarray():
    with pytest.raises(TypeError):
        as_float("ten")
    with pytest.raises(ValueError, match="could not convert"):  # as jnp.asarray(x, dtype)
        as_dtype("ten", jnp.float32)


def test_concrete_values_compile_no_program(caplog):
    values = [0.25, 7, np.arange(5.0) / 7, jnp.asarray(0.5), jnp.asarray(3)]  # new shapes too
    with jax.log_compiles(), caplog.at_level(logging.WARNING):
        placed = [as_float(v) for v in values] + [as_dtype(v, jnp.float32) for v in values]
        jax.block_until_ready(placed)
    assert not [r for r in caplog.records if "Compiling" in r.getMessage()]
    # Under a trace they are ordinary conversions.
    assert jax.jit(lambda t: as_dtype(t, jnp.float32))(jnp.asarray(2.0)).dtype == jnp.float32
