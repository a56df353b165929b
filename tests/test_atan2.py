"""The vectorisable atan2 of the hot loop against numpy's (the C library's)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads

from frisbee_jax._atan2 import atan2


def _ulps(got, y, x, dtype):
    exact = np.arctan2(y.astype(np.float64), x.astype(np.float64))
    return np.abs(np.asarray(got, np.float64) - exact) / np.spacing(np.abs(exact).astype(dtype))


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_within_three_ulps_of_the_c_library_everywhere(dtype):
    rng = np.random.default_rng(0)
    n = 200_000
    span = 30 if dtype == np.float64 else 15
    magnitude = 10.0 ** rng.uniform(-span, span, (2, n))
    y, x = (magnitude * rng.choice([-1.0, 1.0], (2, n))).astype(dtype)
    near = rng.normal(size=(2, n)).astype(dtype)  # around the octant boundaries
    for yy, xx in ((y, x), tuple(near), (near[0], near[0] * dtype(1 + 1e-3))):
        got = jax.jit(atan2)(yy, xx)
        assert got.dtype == dtype
        assert np.max(_ulps(got, yy, xx, dtype)) <= 3.0


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_signed_zeros_and_axes_as_ieee(dtype):
    points = [(0.0, 0.0), (0.0, -0.0), (-0.0, -0.0), (-0.0, 1.0), (1.0, 0.0), (-1.0, 0.0),
              (0.0, -1.0), (-0.0, -1.0), (1.0, 1.0), (-2.0, -2.0), (3.0, -3.0)]  # fmt: skip
    y, x = np.array(points, dtype).T
    got = np.asarray(atan2(jnp.asarray(y), jnp.asarray(x)))
    want = np.arctan2(y, x)
    np.testing.assert_array_equal(np.signbit(got), np.signbit(want))
    np.testing.assert_allclose(got, want, rtol=4 * np.finfo(dtype).eps, atol=0)


@pytest.mark.skipif(not jax.config.jax_enable_x64, reason="float64 finite differences")
def test_derivative_is_the_exact_one():
    for y, x in ((0.3, -0.7), (-2.0, 0.1), (1e-3, 5.0), (4.0, 4.0)):
        args = (jnp.float64(y), jnp.float64(x))
        check_grads(atan2, args, order=2, modes=("fwd", "rev"), eps=1e-6)
        mine = jax.grad(atan2, argnums=(0, 1))(*args)
        theirs = jax.grad(jnp.arctan2, argnums=(0, 1))(*args)
        np.testing.assert_allclose(mine, theirs, rtol=1e-15)
