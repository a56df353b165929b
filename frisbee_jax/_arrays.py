"""Array conversion shared by the parameter Modules."""

import jax
import jax.numpy as jnp
import numpy as np


def as_float(x):
    """``x`` as a JAX array of a floating type.

    Python ints and integer arrays become JAX's default float type, so that a
    field written as ``spin=-60`` is differentiable (an integer leaf would get a
    ``float0`` gradient, silently empty).  A Python float stays weakly typed, as
    ``jnp.asarray`` makes it.

    Concrete values are placed with ``jax.device_put``, which runs no program:
    ``jnp.asarray`` of a Python or NumPy value compiles (or loads from the cache) a
    small program per dtype and shape, some 10 ms each in a fresh process, the
    command line's (design/decisions.md D34).
    """
    if isinstance(x, jax.Array):  # a JAX array, or a tracer
        return x if jnp.issubdtype(x.dtype, jnp.inexact) else x.astype(jnp.result_type(float))
    if type(x) is float:
        return jax.device_put(x)  # weakly typed, as jnp.asarray(x)
    a = np.asarray(x)
    if a.dtype.kind not in "biufc":  # strings, objects: as jnp.asarray would refuse them
        raise TypeError(f"{x!r} is not a number or an array of numbers")
    if not np.issubdtype(a.dtype, np.inexact):
        a = a.astype(jnp.result_type(float))
    return jax.device_put(a)


def as_dtype(x, dtype):
    """``x`` as a strongly typed JAX array of ``dtype``, as ``jnp.asarray(x, dtype)``.

    Concrete values that need a conversion (a Python number, a NumPy array, a weakly
    typed or other-typed JAX array) are converted in NumPy and placed with
    ``jax.device_put``, which compiles no program (``jnp.asarray`` compiles one
    ``convert_element_type`` or ``stage`` per dtype and shape, D34); tracers and
    arrays that already are ``dtype`` pass through ``jnp.asarray``.
    """
    if isinstance(x, jax.core.Tracer) or (
        isinstance(x, jax.Array) and x.dtype == dtype and not x.weak_type
    ):
        return jnp.asarray(x, dtype)
    a = np.asarray(x)
    if a.dtype.kind not in "biufc":
        return jnp.asarray(x, dtype)  # what jnp.asarray makes of it, an error included
    return jax.device_put(a.astype(dtype))
