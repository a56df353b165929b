"""atan2 from elementwise arithmetic, for the solver's hot loop.

XLA's CPU backend lowers ``atan2`` to a call of the C library's scalar ``atan2``
for every element: in the batched engine that was 23 % of a float64 sweep's time
and 31 % of a float32 one's, the same cost in both types (design/decisions.md D33).
This is the same function built from divisions, multiplications and selections,
which XLA vectorises: Cephes' ``atan`` (S. L. Moshier, Cephes Math Library 2.8,
``atan.c``: the range reduction to |u| ≤ tan(π/8) and its degree-4/5 rational
``atan(u) = u + u³ P(u²)/Q(u²)``, peak relative error 2.6e-18 there) after the
octant reduction of ``atan2`` to a ratio in [0, 1].

Its value is within a few units in the last place of ``jnp.arctan2`` for finite
arguments in both float32 and float64 (``tests/test_atan2.py``), and its
derivative is the exact one, ``(x dy − y dx) / (x² + y²)``, as ``jnp.arctan2``'s.
At (0, 0) the value is 0 (callers that differentiate there guard the point).
"""

import jax
import jax.numpy as jnp
import numpy as np

__all__ = ["atan2"]

# Cephes atan.c: atan(u) = u + u^3 P(u^2) / Q(u^2), Q monic (leading 1 omitted).
_P = (
    -8.750608600031904122785e-1,
    -1.615753718733365076637e1,
    -7.500855792314704667340e1,
    -1.228866684490136173410e2,
    -6.485021904942025371773e1,
)
_Q = (
    2.485846490142306297962e1,
    1.650270098316988542046e2,
    4.328810604912902668951e2,
    4.853903996359136964868e2,
    1.945506571482613964425e2,
)
_MOREBITS = 6.123233995736765886130e-17  # π/2 − fl(π/2) in float64 (Cephes)
_TAN_PI_8 = 4.142135623730950488017e-1  # tan(π/8) = √2 − 1


def _atan_ratio(top, bottom):
    """atan(top / bottom) for 0 ≤ top ≤ bottom, with one division: above tan(π/8)
    as π/4 + atan u, u = (top − bottom) / (top + bottom)."""
    big = top > _TAN_PI_8 * bottom
    num = jnp.where(big, top - bottom, top)
    den = jnp.where(big, top + bottom, bottom)
    u = num / jnp.where(den > 0, den, 1.0)  # 0 at (0, 0)
    z = u * u
    p = _P[0]
    for c in _P[1:]:
        p = p * z + c
    q = z + _Q[0]
    for c in _Q[1:]:
        q = q * z + c
    r = u + u * (z * p / q)
    return jnp.where(big, (np.pi / 4 + 0.5 * _MOREBITS) + r, r)


@jax.custom_jvp
def atan2(y, x):
    """The angle of (x, y) in (−π, π] [rad], as ``jnp.arctan2(y, x)``, for finite
    ``y`` and ``x`` of one floating type (broadcast together)."""
    y, x = jnp.broadcast_arrays(y, x)
    ax, ay = jnp.abs(x), jnp.abs(y)
    swap = ay > ax
    r = _atan_ratio(jnp.where(swap, ax, ay), jnp.where(swap, ay, ax))
    r = jnp.where(swap, (np.pi / 2 - r) + _MOREBITS, r)  # |y| > |x|: π/2 − atan(|x|/|y|)
    r = jnp.where(jnp.signbit(x), (np.pi - r) + 2 * _MOREBITS, r)  # x < 0 (or −0)
    return jnp.where(jnp.signbit(y), -r, r)


@atan2.defjvp
def _atan2_jvp(primals, tangents):
    y, x = primals
    dy, dx = tangents
    return atan2(y, x), (x * dy - y * dx) / (x * x + y * y)
