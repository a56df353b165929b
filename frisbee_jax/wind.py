"""Wind fields ``W(x, y, z, t)``: the velocity of the air in the inertial frame N.

A wind field is an `equinox.Module` with ``__call__(position, t) -> W`` where
``position = (x, y, z)`` [m] in N and ``W`` is the air velocity [m/s] in N.  The
aerodynamics use the air-relative velocity ``v − W`` (``dynamics.py``).  Any
Module with that call signature can be passed as ``Environment.wind``.

Directions: ``direction`` is the heading the wind blows **towards** [rad],
measured in the horizontal plane from +x towards +y (counter-clockwise seen from
above).  With a throw along +x: a tailwind has direction 0, a headwind π, a wind
from the right (blowing towards +y, the thrower's left) π/2.
"""

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from ._arrays import as_float

__all__ = ["ConstantWind", "LogWind"]


def _horizontal(speed, direction):
    return jnp.stack(
        [speed * jnp.cos(direction), speed * jnp.sin(direction), jnp.zeros_like(speed)]
    )


class ConstantWind(eqx.Module):
    """A uniform, steady, horizontal wind.

    Attributes:
        speed: wind speed [m/s].
        direction: heading the wind blows towards [rad] (see the module docstring).
    """

    speed: Float[Array, ""] = eqx.field(default=0.0, converter=as_float)
    direction: Float[Array, ""] = eqx.field(default=0.0, converter=as_float)

    def __call__(self, position: Float[Array, "3"], t: Float[Array, ""]) -> Float[Array, "3"]:
        """Air velocity [m/s] in N at ``position`` [m] and time ``t`` [s]."""
        del position, t
        return _horizontal(self.speed, self.direction)


class LogWind(eqx.Module):
    """A neutral atmospheric boundary layer: the logarithmic wind profile

        W(z) = ref_speed · ln(z / roughness) / ln(ref_height / roughness)   for z > roughness,

    and zero at and below the roughness length (the profile's own zero).

    Attributes:
        ref_speed: wind speed at the reference height [m/s].
        ref_height: reference height [m] (10 m is the meteorological standard).
        roughness: aerodynamic roughness length z0 [m] (≈ 0.03 for short grass).
        direction: heading the wind blows towards [rad].
    """

    ref_speed: Float[Array, ""] = eqx.field(converter=as_float)
    ref_height: Float[Array, ""] = eqx.field(default=10.0, converter=as_float)
    roughness: Float[Array, ""] = eqx.field(default=0.03, converter=as_float)
    direction: Float[Array, ""] = eqx.field(default=0.0, converter=as_float)

    def speed_at(self, z: Float[Array, ""]) -> Float[Array, ""]:
        """Wind speed [m/s] at height ``z`` [m]."""
        above = z > self.roughness
        ratio = jnp.where(above, z, self.ref_height) / self.roughness  # safe log argument
        profile = jnp.log(ratio) / jnp.log(self.ref_height / self.roughness)
        return jnp.where(above, self.ref_speed * profile, 0.0)

    def __call__(self, position: Float[Array, "3"], t: Float[Array, ""]) -> Float[Array, "3"]:
        """Air velocity [m/s] in N at ``position`` [m] and time ``t`` [s]."""
        del t
        return _horizontal(self.speed_at(position[2]), self.direction)
