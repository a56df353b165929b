"""Air density from the standard atmosphere and the ideal gas law."""

import pytest

import frisbee_jax as fj


def test_standard_atmosphere():
    # ISO 2533 tables: 1.2250 kg/m^3 at sea level, 1.0066 at 2000 m, 0.9091 at
    # 3000 m; the tables use geopotential altitude, we take the given altitude as
    # geopotential too, which differs by < 2e-4 kg/m^3 here.
    assert fj.air_density() == pytest.approx(1.2250, abs=1e-4)
    assert fj.air_density(2000.0) == pytest.approx(1.0066, abs=2e-4)
    assert fj.air_density(3000.0) == pytest.approx(0.9091, abs=2e-4)


def test_temperature_and_pressure():
    # Ideal gas: rho = p / (R T) with R = 287.05 J/(kg K).
    assert fj.air_density(0.0, temperature=30.0) == pytest.approx(101325 / (287.05287 * 303.15))
    assert fj.air_density(0.0, temperature=15.0, pressure=90_000.0) == pytest.approx(
        90_000 / (287.05287 * 288.15)
    )
    assert fj.air_density(1600.0, temperature=35.0) < fj.air_density(1600.0)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"altitude": 20_000.0}, "altitude = 20000.0 m is outside the troposphere"),
        ({"temperature": -300.0}, "temperature = -300.0 °C is at or below absolute zero"),
        ({"pressure": -1.0}, "pressure = -1.0 Pa must be positive"),
    ],
)
def test_bad_air(kwargs, message):
    with pytest.raises(ValueError, match=message):
        fj.air_density(**kwargs)
