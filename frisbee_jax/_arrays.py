"""Array conversion shared by the parameter Modules."""

import jax.numpy as jnp


def as_float(x):
    """``x`` as a JAX array of a floating type.

    Python ints and integer arrays become JAX's default float type, so that a
    field written as ``spin=-60`` is differentiable (an integer leaf would get a
    ``float0`` gradient, silently empty).
    """
    a = jnp.asarray(x)
    if not jnp.issubdtype(a.dtype, jnp.inexact):
        a = a.astype(jnp.result_type(float))
    return a
