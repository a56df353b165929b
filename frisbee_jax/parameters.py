"""Physical parameters: the disc and the air it flies through.

Both are `equinox.Module` pytrees whose fields are scalar arrays, so a batch of
discs or environments is just a vmap away.  Values are validated at the Python
boundary by :func:`frisbee_jax.simulate` (see ``_checks.py``).
"""

import math

import equinox as eqx
from jaxtyping import Array, Float

from ._arrays import as_float
from .wind import ConstantWind

__all__ = ["Disc", "Environment", "air_density"]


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

    mass: Float[Array, ""] = eqx.field(default=0.175, converter=as_float)
    I_axial: Float[Array, ""] = eqx.field(default=0.00197, converter=as_float)
    I_diametral: Float[Array, ""] = eqx.field(default=0.00138, converter=as_float)
    diameter: Float[Array, ""] = eqx.field(default=0.269, converter=as_float)
    area: Float[Array, ""] = eqx.field(default=0.057, converter=as_float)


class Environment(eqx.Module):
    """The air and gravity.

    The defaults are the paper's Table 2, in still air.

    Attributes:
        air_density: ρ [kg/m³]; see :func:`air_density` to compute it from altitude,
            temperature and pressure.
        gravity: g [m/s²], acting along −z.
        wind: the wind field, a Module called as ``wind(position, t)`` that returns
            the air velocity [m/s] in N (``wind.py``); default: no wind.
    """

    air_density: Float[Array, ""] = eqx.field(default=1.23, converter=as_float)
    gravity: Float[Array, ""] = eqx.field(default=9.7935, converter=as_float)
    wind: eqx.Module = eqx.field(default_factory=ConstantWind)


# International Standard Atmosphere (ISO 2533) constants.
_R_DRY_AIR = 287.05287  # specific gas constant of dry air [J/(kg K)]
_P0 = 101_325.0  # sea-level pressure [Pa]
_T0 = 288.15  # sea-level temperature [K]
_LAPSE = 0.0065  # temperature lapse rate in the troposphere [K/m]
_G0 = 9.80665  # standard gravity [m/s²]


def air_density(
    altitude: float = 0.0, temperature: float | None = None, pressure: float | None = None
) -> float:
    """Dry-air density [kg/m³] from the ideal gas law, ``ρ = p / (R T)``.

    Args:
        altitude: height above sea level [m] (troposphere, below 11 km).
        temperature: air temperature [°C]; default: the standard atmosphere's
            temperature at ``altitude`` (15 °C at sea level, −6.5 °C per km).
        pressure: air pressure [Pa]; default: the standard atmosphere's pressure at
            ``altitude`` (barometric formula with the standard lapse rate).

    Returns:
        ρ [kg/m³] (1.225 at sea level in the standard atmosphere).

    Raises:
        ValueError: for an altitude outside [−500, 11000] m, a temperature at or below
            absolute zero, or a non-positive pressure.
    """
    if not (math.isfinite(altitude) and -500.0 <= altitude <= 11_000.0):
        raise ValueError(f"altitude = {altitude} m is outside the troposphere [-500, 11000] m")
    T_std = _T0 - _LAPSE * altitude
    T = T_std if temperature is None else temperature + 273.15
    if not (math.isfinite(T) and T > 0):
        raise ValueError(f"temperature = {temperature} °C is at or below absolute zero")
    if pressure is None:
        pressure = _P0 * (T_std / _T0) ** (_G0 / (_R_DRY_AIR * _LAPSE))
    if not (math.isfinite(pressure) and pressure > 0):
        raise ValueError(f"pressure = {pressure} Pa must be positive")
    return pressure / (_R_DRY_AIR * T)
