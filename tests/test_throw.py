"""Throw <-> 12-state: exact round trip and the documented signs."""

import jax.numpy as jnp
import numpy as np
import pytest

import frisbee_jax as fj
from frisbee_jax.aerodynamics import aero_quantities
from frisbee_jax.frames import T_NB


def _random_throws(n, seed=1):
    rng = np.random.default_rng(seed)
    return [
        fj.Throw(
            speed=rng.uniform(3, 30),
            launch_angle=rng.uniform(-0.6, 0.8),
            heading=rng.uniform(-3, 3),
            nose=rng.uniform(-0.5, 0.5),
            roll=rng.uniform(-0.8, 0.8),
            spin=rng.uniform(-120, 120),
            height=rng.uniform(0.5, 2),
            x=rng.normal(),
            y=rng.normal(),
            phi_dot=rng.normal(),
            theta_dot=rng.normal(),
            spin_angle=rng.uniform(-3, 3),
        )  # fmt: skip
        for _ in range(n)
    ]


def test_round_trip():
    for throw in _random_throws(25):
        back = fj.Throw.from_state(throw.to_state())
        for name in fj.throw.THROW_FIELDS:
            # Exact up to a few ulps of trigonometry.
            assert float(getattr(back, name)) == pytest.approx(
                float(getattr(throw, name)), abs=1e-12
            ), name
        again = fj.Throw.from_state(back.to_state()).to_state()
        np.testing.assert_allclose(again.to_array(), throw.to_state().to_array(), atol=1e-12)


def test_state_to_throw_to_state_for_the_paper_flights():
    for name in fj.presets.FLIGHTS:
        s = fj.paper_flight(name).state0
        np.testing.assert_allclose(fj.Throw.from_state(s).to_state().to_array(), s.to_array(),
                                   atol=1e-12)  # fmt: skip


def _axis(state):
    return np.asarray(T_NB(state.phi, state.theta))[:, 2]  # b3 in N


def test_signs():
    flat = fj.Throw(speed=10.0, launch_angle=0.2, nose=0.1, roll=0.0, spin=-60.0)
    s = flat.to_state()
    v_N = np.asarray(T_NB(s.phi, s.theta) @ jnp.stack([s.u, s.v, s.w]))
    assert np.arctan2(v_N[2], np.hypot(v_N[0], v_N[1])) == pytest.approx(0.2)
    assert float(aero_quantities(s.u, s.v, s.w).alpha) == pytest.approx(0.1)  # nose = alpha
    # Nose-up release: theta < 0 tilts the leading edge up (design/conventions.md).
    assert float(s.theta) == pytest.approx(-0.3)
    # Spin < 0 is clockwise from above: omega3 < 0, a right-hand backhand.
    assert float(s.phi_dot * jnp.sin(s.theta) + s.gamma_dot) == -60.0
    # roll > 0: the right edge (towards -y for a throw along +x) goes down, so the
    # disc axis tilts towards -y; that is phi > 0 in the 1-2-3 set.
    anhyzer = fj.Throw(speed=10.0, launch_angle=0.0, nose=0.0, roll=0.3).to_state()
    assert _axis(anhyzer)[1] == pytest.approx(-np.sin(0.3))
    assert float(anhyzer.phi) == pytest.approx(0.3)
    # heading > 0 turns the throw towards +y (the thrower's left).
    left = fj.Throw(speed=10.0, launch_angle=0.0, nose=0.0, heading=0.5).to_state()
    v_N = np.asarray(T_NB(left.phi, left.theta) @ jnp.stack([left.u, left.v, left.w]))
    np.testing.assert_allclose(v_N, [10 * np.cos(0.5), 10 * np.sin(0.5), 0.0], atol=1e-12)


def test_the_paper_throws_are_right_hand_backhands():
    for name in fj.presets.FLIGHTS:
        throw = fj.Throw.from_state(fj.paper_flight(name).state0)
        assert float(throw.spin) < 0


def test_to_state_is_differentiable():
    # Forward and reverse mode of the conversion against central differences, in every
    # field at once (the derivatives through the solve are checked in test_outcomes.py).
    from jax.test_util import check_grads

    def state(values):
        return (
            fj.Throw(**dict(zip(fj.throw.THROW_FIELDS, values, strict=True))).to_state().to_array()
        )

    throw = _random_throws(1, seed=3)[0]
    values = jnp.asarray([float(getattr(throw, f)) for f in fj.throw.THROW_FIELDS])
    check_grads(state, (values,), order=2, modes=("fwd", "rev"), eps=1e-6, atol=1e-6, rtol=1e-6)


def test_implausible_speeds_are_an_error_or_a_warning():
    with pytest.raises(ValueError, match=r"speed = -14.0 m/s must be a finite number >= 0"):
        fj.Throw(speed=-14.0)
    with pytest.raises(ValueError, match="must be a finite number"):
        fj.Throw(speed=float("nan"))
    with pytest.warns(UserWarning, match="above 60 m/s"):
        fj.Throw(speed=1e6)
    fj.Throw(speed=0.0)  # a drop is a throw


def test_summary_line_shows_the_main_fields_and_the_others_off_their_defaults():
    # The release line of the frisbee summaries: speed ... height always, x ... only
    # when not at its default, filled to the width asked.
    line = fj.Throw(speed=20.0, spin=-80.0).summary_line()
    assert line.startswith("release      speed 20 m/s, launch_angle 0.1 rad")
    text = " ".join(line.split())
    assert "spin -80 rad/s" in text and text.endswith("height 1 m") and "x " not in text
    narrow = fj.Throw(y=2.0, spin_angle=0.5).summary_line(width=40)
    assert narrow.endswith("y 2 m, spin_angle 0.5 rad")
    rows = narrow.splitlines()
    assert all(len(r) <= 40 for r in rows) and all(r.startswith(" " * 13) for r in rows[1:])


def test_grid_of_throws():
    """Throw.grid: every combination in C order (the first field slowest), the fixed
    fields in every throw, the columns the varied then the fixed fields."""
    varied = {"speed": np.array([10.0, 12.0]), "roll": np.array([0, 1, 2.0])}
    throws, columns = fj.Throw.grid(varied, {"spin": -50.0})
    assert list(columns) == ["speed", "roll", "spin"]
    assert columns["speed"].tolist() == [10.0] * 3 + [12.0] * 3
    assert columns["roll"].tolist() == [0.0, 1.0, 2.0] * 2
    assert columns["spin"].tolist() == [-50.0] * 6
    assert throws.speed.shape == (6,) and float(throws.spin) == -50.0
    np.testing.assert_array_equal(throws.roll, columns["roll"])
    with pytest.raises(ValueError):
        fj.Throw.grid({"speed": np.array([-1.0])})
