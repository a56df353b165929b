"""Physical parameters: the disc and the air it flies through.

Both are `equinox.Module` pytrees whose fields are scalar arrays, so a batch of
discs or environments is just a vmap away.  Values are validated at the Python
boundary by :func:`frisbee_jax.simulate` (see ``_checks.py``).
"""

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

__all__ = ["Disc", "Environment"]


class Disc(eqx.Module):
    """Mass properties and size of an axisymmetric disc.

    The defaults are the paper's Table 2 (a 175 g Ultimate disc).

    Attributes:
        mass: mass m [kg].
        I_axial: moment of inertia about the symmetry axis, I_a [kg m²].
        I_diametral: moment of inertia about a diameter, I_d [kg m²].
        diameter: diameter d [m], the reference length of the moments.
        area: planform area A [m²], the reference area of forces and moments.
    """

    mass: Float[Array, ""] = eqx.field(default=0.175, converter=jnp.asarray)
    I_axial: Float[Array, ""] = eqx.field(default=0.00197, converter=jnp.asarray)
    I_diametral: Float[Array, ""] = eqx.field(default=0.00138, converter=jnp.asarray)
    diameter: Float[Array, ""] = eqx.field(default=0.269, converter=jnp.asarray)
    area: Float[Array, ""] = eqx.field(default=0.057, converter=jnp.asarray)


class Environment(eqx.Module):
    """The air and gravity.

    The defaults are the paper's Table 2.

    Attributes:
        air_density: ρ [kg/m³].
        gravity: g [m/s²], acting along −z.
    """

    air_density: Float[Array, ""] = eqx.field(default=1.23, converter=jnp.asarray)
    gravity: Float[Array, ""] = eqx.field(default=9.7935, converter=jnp.asarray)
