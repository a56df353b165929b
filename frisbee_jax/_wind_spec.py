"""A wind as the command line writes it, ``SPEED,DIRECTION_DEG`` or
``SPEED,DIRECTION_DEG,log:REF_HEIGHT,ROUGHNESS``: its parsing and description,
in the standard library only (``frisbee --help`` builds its parsers without
JAX); :meth:`WindSpec.wind` makes the :mod:`frisbee_jax.wind` field.  The synth
record (:mod:`frisbee_jax.io`) stores a spec as its fields."""

import dataclasses
import math

WIND_FORMS = "SPEED,DIRECTION_DEG or SPEED,DIRECTION_DEG,log:REF_HEIGHT,ROUGHNESS"


def finite_number(text: str) -> float:
    """``text`` as a finite float; a ``ValueError`` (one line) otherwise."""
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise ValueError(f"{text!r} is not a finite number")
    return value


def named_number(name: str, text: str) -> float:
    """:func:`finite_number`, its message prefixed with ``name``."""
    try:
        return finite_number(text)
    except ValueError as e:
        raise ValueError(f"{name}: {e}") from None


@dataclasses.dataclass(frozen=True)
class WindSpec:
    speed: float  # [m/s], at ref_height for a log profile
    direction_deg: float  # heading the wind blows towards [deg]
    ref_height: float | None = None  # [m]; None: a constant wind
    roughness: float | None = None  # [m]

    def wind(self):
        """The wind field: a :class:`~frisbee_jax.ConstantWind` or a
        :class:`~frisbee_jax.LogWind` (imports JAX)."""
        from .wind import ConstantWind, LogWind

        direction = math.radians(self.direction_deg)
        if self.ref_height is None:
            return ConstantWind(self.speed, direction)
        return LogWind(
            ref_speed=self.speed,
            ref_height=self.ref_height,
            roughness=self.roughness,
            direction=direction,
        )

    def describe(self) -> str:
        where = f"towards {self.direction_deg:g} deg from +x"
        if self.ref_height is None:
            return f"constant {self.speed:g} m/s {where}"
        return (
            f"log profile {self.speed:g} m/s at {self.ref_height:g} m (roughness "
            f"{self.roughness:g} m) {where}"
        )

    def relative(self, heading: float, launch_angle: float) -> str:
        """The wind's components relative to a release's horizontal heading [rad]
        (for a human reader: ``; tailwind 1.00 m/s, crosswind from the left ...``),
        or ``""`` for no wind or a release too steep to have a heading."""
        if not (self.speed > 0 and math.isfinite(launch_angle) and abs(launch_angle) < 1.5):
            return ""
        relative = math.radians(self.direction_deg) - heading
        along, across = self.speed * math.cos(relative), self.speed * math.sin(relative)
        kind = "tailwind" if along >= 0 else "headwind"
        side = "" if abs(across) < 0.005 else " from the right" if across > 0 else " from the left"
        at = "" if self.ref_height is None else f" at {self.ref_height:g} m"
        return f"; {kind} {abs(along):.2f} m/s, crosswind{side} {abs(across):.2f} m/s{at}"


def parse_wind_spec(text: str) -> WindSpec:
    """The :class:`WindSpec` of ``text`` (:data:`WIND_FORMS`); a ``ValueError``
    (one line) for anything else, a negative speed, a roughness that is not
    positive or a reference height not above it."""
    parts = [p.strip() for p in text.split(",")]
    log = len(parts) == 4 and parts[2].startswith("log:")
    if len(parts) != 2 and not log:
        raise ValueError(f"expected {WIND_FORMS}, got {text!r}")
    if log:
        parts[2] = parts[2][len("log:") :]
    names = ("speed", "direction", "reference height", "roughness")
    values = [named_number(n, part) for n, part in zip(names, parts, strict=False)]
    if values[0] < 0:
        raise ValueError(f"speed must be >= 0, got {parts[0]!r}")
    if not log:
        return WindSpec(values[0], values[1])
    ref_height, roughness = values[2], values[3]
    if not roughness > 0:
        raise ValueError(f"roughness must be positive, got {parts[3]!r}")
    if not ref_height > roughness:
        raise ValueError(
            f"reference height {ref_height:g} m must exceed the roughness {roughness:g} m"
        )
    return WindSpec(values[0], values[1], ref_height, roughness)
