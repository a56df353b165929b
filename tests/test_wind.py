"""Wind: air-relative aerodynamics, Galilean invariance, the log profile, gradients."""

import dataclasses
import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import frisbee_jax as fj
from frisbee_jax.frames import T_NB

ULTRASTAR = fj.disc_preset("ultrastar")
THROW = fj.Throw(speed=12.0, launch_angle=0.1, nose=0.08, spin=-50.0, height=1.2)


def test_moving_with_the_wind_feels_no_aerodynamic_force():
    W = fj.ConstantWind(5.0, 0.7)
    env = fj.Environment(wind=W)
    # Flat disc (alpha = 0 is irrelevant: the air-relative velocity is zero).
    y = jnp.zeros(12).at[2].set(1.0).at[3].set(5.0 * np.cos(0.7)).at[4].set(5.0 * np.sin(0.7))
    F, M = fj.aerodynamics.aero_forces_moments(y, ULTRASTAR.coefficients, fj.Disc(), env)
    np.testing.assert_allclose(F, 0.0, atol=1e-15)
    np.testing.assert_allclose(M, 0.0, atol=1e-15)
    # Over a short flight only gravity acts at first: the air-relative speed g t
    # grows from zero, and the flat-plate drag it causes (C_d ~ 2.3 at alpha = 90
    # degrees) displaces the disc by rho A C_d g^2 t^4 / (24 m) = 2.3e-5 m after
    # 0.05 s; the parabola is followed to that bound, while in still air the disc
    # would lose ~ 1e-3 m to drag in the same time.
    traj = fj.simulate(y, ULTRASTAR.coefficients, environment=env, t_end=0.05, dt=0.05,
                       ground=False)  # fmt: skip
    t = 0.05
    expected = np.array([5 * np.cos(0.7) * t, 5 * np.sin(0.7) * t, 1.0 - 0.5 * 9.7935 * t**2])
    np.testing.assert_allclose(np.asarray(traj.y_final[:3]), expected, atol=3e-5)
    still = fj.simulate(y, ULTRASTAR.coefficients, t_end=0.05, dt=0.05, ground=False)
    assert np.linalg.norm(np.asarray(still.y_final[:2]) - expected[:2]) > 5e-4


def test_constant_wind_is_a_galilean_shift():
    # Zero moments: the attitude evolves torque-free in both frames of reference.
    c = dataclasses.replace(
        ULTRASTAR.coefficients,
        **{
            n: jnp.asarray(0.0)
            for n in ("C_Ma", "C_Ma_dot", "C_Rg", "C_Nr", "C_M0", "C_Rp", "C_Mq")
        },
    )
    W = jnp.array([3.0 * np.cos(2.0), 3.0 * np.sin(2.0), 0.0])
    y0 = THROW.to_state().to_array()
    still = fj.simulate(y0, c, t_end=1.0, dt=0.1, ground=False, rtol=1e-11, atol=1e-11)
    # Same air-relative release: inertial velocity + W, i.e. B components + T^T W.
    y0w = y0.at[3:6].add(T_NB(y0[6], y0[7]).T @ W)
    windy = fj.simulate(
        y0w, c, environment=fj.Environment(wind=fj.ConstantWind(3.0, 2.0)),
        t_end=1.0, dt=0.1, ground=False, rtol=1e-11, atol=1e-11,
    )  # fmt: skip
    shift = np.asarray(still.ts)[:, None] * np.asarray(W)[None, :]
    # Identical equations in the moving frame: agreement to the solver tolerance.
    np.testing.assert_allclose(np.asarray(windy.ys[:, :3]), np.asarray(still.ys[:, :3]) + shift,
                               atol=1e-9)  # fmt: skip
    np.testing.assert_allclose(np.asarray(windy.ys[:, 6:]), np.asarray(still.ys[:, 6:]), atol=1e-9)


def test_log_profile():
    wind = fj.LogWind(ref_speed=6.0, ref_height=10.0, roughness=0.03, direction=np.pi)
    assert float(wind.speed_at(10.0)) == pytest.approx(6.0, rel=1e-12)
    displaced = 6.0 * np.log1p(1 / 0.03) / np.log1p(10 / 0.03)
    assert float(wind.speed_at(1.0)) == pytest.approx(displaced)
    # Far above z0 it is the standard law ln(z / z0) to within 1 %.
    standard = 6.0 * np.log(1 / 0.03) / np.log(10 / 0.03)
    assert float(wind.speed_at(1.0)) == pytest.approx(standard, rel=1e-2)
    assert float(wind.speed_at(0.0)) == 0.0  # zero at the ground
    # Smooth through the ground: value and slope continuous, no kink at z0.
    slope = jax.vmap(jax.grad(wind.speed_at))(jnp.array([-1e-6, 1e-6, 0.03 - 1e-6, 0.03 + 1e-6]))
    np.testing.assert_allclose(slope[0], slope[1], rtol=1e-4)
    np.testing.assert_allclose(slope[2], slope[3], rtol=1e-4)
    # Constant (and finite) deep below the ground.
    assert float(wind.speed_at(-5.0)) == float(wind.speed_at(-0.02))
    assert np.isfinite(float(wind.speed_at(-5.0)))
    W = wind(jnp.array([0.0, 0.0, 1.0]), 0.0)
    np.testing.assert_allclose(W, [-float(wind.speed_at(1.0)), 0.0, 0.0], atol=1e-12)  # headwind
    g = jax.grad(lambda z: wind.speed_at(z))(0.01)
    assert np.isfinite(float(g))


@functools.partial(jax.jit, static_argnums=1)  # one program for the value and the differences
def _landing_x(speed, wind_kind):
    if wind_kind == "constant":
        env = fj.Environment(wind=fj.ConstantWind(speed, np.pi))
    else:
        env = fj.Environment(wind=fj.LogWind(ref_speed=speed, direction=np.pi))
    return fj.simulate(THROW.to_state(), ULTRASTAR.coefficients, environment=env, dt=None,
                       rtol=1e-11, atol=1e-11, adjoint="forward").y_final[0]  # fmt: skip


@pytest.mark.parametrize("wind_kind", ["constant", "log"])
def test_gradient_with_respect_to_wind_speed(wind_kind):
    speed = 3.0
    g = float(jax.jacfwd(_landing_x)(speed, wind_kind))  # forward mode: the cheaper compile
    h = 1e-4
    fd = (float(_landing_x(speed + h, wind_kind)) - float(_landing_x(speed - h, wind_kind))) / (
        2 * h
    )
    # Central differences at h = 1e-4 with 1e-11 solves: error ~1e-7 relative.
    assert g == pytest.approx(fd, rel=1e-5)
    assert np.isfinite(g) and g != 0.0


def test_nonfinite_wind_is_an_error():
    env = fj.Environment(wind=fj.ConstantWind(np.nan, 0.0))
    with pytest.raises(ValueError, match=r"wind\.speed = nan is not finite"):
        fj.simulate(THROW.to_state(), ULTRASTAR.coefficients, environment=env)


def test_wind_spec_parses_and_describes_the_command_line_form():
    """The jax-free --wind spec: constant or log profile, its one-line errors, its
    description and its components relative to a release heading."""
    from frisbee_jax._wind_spec import WindSpec, parse_wind_spec

    assert parse_wind_spec("3, 90") == WindSpec(3.0, 90.0)
    log = parse_wind_spec("4,180,log:10,0.03")
    assert log == WindSpec(4.0, 180.0, 10.0, 0.03)
    assert isinstance(log.wind(), fj.LogWind) and isinstance(WindSpec(1, 0).wind(), fj.ConstantWind)
    assert WindSpec(3, 90).describe() == "constant 3 m/s towards 90 deg from +x"
    assert log.describe() == "log profile 4 m/s at 10 m (roughness 0.03 m) towards 180 deg from +x"
    assert WindSpec(2, 0).relative(0.0, 0.1) == "; tailwind 2.00 m/s, crosswind 0.00 m/s"
    assert log.relative(0.0, 0.1) == "; headwind 4.00 m/s, crosswind 0.00 m/s at 10 m"
    assert WindSpec(2, 90).relative(0.0, 0.1).endswith("crosswind from the right 2.00 m/s")
    assert WindSpec(0, 0).relative(0.0, 0.1) == WindSpec(2, 0).relative(0.0, 1.6) == ""
    bad = {
        "3": "expected SPEED,DIRECTION_DEG or",
        "x,0": "speed: 'x' is not a number",
        "1,inf": "direction: 'inf' is not a finite number",
        "-1,0": "speed must be >= 0, got '-1'",
        "1,0,log:10,0": "roughness must be positive, got '0'",
        "1,0,log:0.01,0.03": "reference height 0.01 m must exceed the roughness 0.03 m",
    }
    for text, message in bad.items():
        with pytest.raises(ValueError, match=message):
            parse_wind_spec(text)
