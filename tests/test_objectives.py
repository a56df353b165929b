"""Objectives: formulas, the hover region's exact time, parameters as values, bad
parameters.  Their gradients through the solve against central finite differences
are checked in test_outcomes.py, on the same solve as the outcomes'."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import frisbee_jax as fj
from frisbee_jax.outcomes import end_outcomes, flight_outcomes
from tests.helpers import OBJECTIVES

ULTRASTAR = fj.disc_preset("ultrastar")
FIELDS = ("speed", "launch_angle", "nose", "roll", "spin", "height")
P0 = np.array([14.0, 0.1, 0.05, -0.1, -60.0, 1.0])
TIGHT = dict(t_end=10.0, dt=0.02, ground=True, rtol=1e-12, atol=1e-12)
_TRAJECTORY_FIELDS = ("t_final", "y_final", "landed", "status", "n_steps")


def _flight(p):
    throw = fj.Throw(**dict(zip(FIELDS, p, strict=True)))
    y0 = throw.to_state().to_array()
    return fj.simulate(y0, ULTRASTAR.coefficients, ULTRASTAR.disc, **TIGHT), y0


@jax.jit  # one program: evaluated eagerly, every operation would compile on its own
def _values_and_losses(p):
    traj, y0 = _flight(p)
    values = {name: obj.value(traj, y0) for name, obj in OBJECTIVES.items()}
    losses = {name: obj.loss(traj, y0) for name, obj in OBJECTIVES.items()}
    # The same flight's end without its grid rows, as simulate(..., dt=None) gives it.
    no_rows = dict(ts=jnp.zeros((0,), traj.ts.dtype), ys=jnp.zeros((0, 12), traj.ys.dtype))
    bare = fj.Trajectory(**{**{f: getattr(traj, f) for f in _TRAJECTORY_FIELDS}, **no_rows})
    bare_losses = {name: obj.loss(bare, y0) for name, obj in OBJECTIVES.items() if not obj.grid}
    return flight_outcomes(traj, y0), values, losses, bare_losses, end_outcomes(bare, y0)


def test_formulas_from_the_outcomes():
    o, values, losses, _, _ = _values_and_losses(jnp.asarray(P0))
    x, y, t = float(o.x_land), float(o.y_land), float(o.t_land)
    values = {name: float(v) for name, v in values.items()}
    assert values["range"] == pytest.approx(float(o.range), rel=1e-14)
    target = (x - 15.0) ** 2 + (y + 4.0) ** 2 + 10.0 * (t - 2.0) ** 2
    assert values["target with flight time"] == pytest.approx(target, rel=1e-12)
    curve = -float(o.heading_change) - (30.0 - float(o.range)) ** 2
    assert values["curve with min range"] == pytest.approx(curve, rel=1e-12)
    assert values["constraint"] == pytest.approx(10.0 * (float(o.max_height) - 1.5) ** 2)
    combined = -float(o.range) + 0.5 * ((x - 15.0) ** 2 + (y + 4.0) ** 2)
    assert values["combined"] == pytest.approx(combined, rel=1e-12)
    # Signs: maximised objectives minimise -value, minimised ones the value itself.
    for name, obj in OBJECTIVES.items():
        sign = -1.0 if obj.sense == "max" else 1.0
        assert float(losses[name]) == pytest.approx(sign * values[name], rel=1e-14)
    assert OBJECTIVES["combined"].name == "1*range + 0.5*target"


def test_objectives_of_the_landing_alone_need_no_grid():
    # A design steps these objectives on flights without the output grid (diffrax only
    # interpolates the grid: the same steps and landing, decisions.md D24).  Here the
    # flight's own end without its grid rows: the same losses and landing outcomes.
    assert {n for n, o in OBJECTIVES.items() if not o.grid} == {
        "range", "target with flight time", "combined"
    }  # fmt: skip
    assert fj.Constraint("range", lower=20.0).grid is False
    assert (fj.Range() + fj.Hover(x=1.0, y=0.0, radius=1.0)).grid is True
    o, _, losses, bare_losses, end = _values_and_losses(jnp.asarray(P0))
    assert set(bare_losses) == {n for n, obj in OBJECTIVES.items() if not obj.grid}
    for name, bare in bare_losses.items():  # to rounding: XLA may fuse either way
        assert float(bare) == pytest.approx(float(losses[name]), rel=1e-13, abs=0.0), name
    assert int(end.status) == int(o.status) == fj.Status.LANDED
    for field in ("t_land", "x_land", "y_land", "range", "lateral", "time_aloft"):
        expected = float(getattr(o, field))
        assert float(getattr(end, field)) == pytest.approx(expected, rel=1e-13, abs=1e-14), field
    assert np.isnan(end.max_height) and np.isnan(end.heading_change)  # they need the grid


def _straight_line(speed, dt, y=1.0, z=1.5):
    """A disc moving along +x at constant y and height, sampled every dt [s] for 2 s."""
    t = np.arange(0.0, 2.0 + dt / 2, dt)
    ys = np.zeros((t.size, 12))
    ys[:, 0], ys[:, 1], ys[:, 2], ys[:, 3] = speed * t, y, z, speed
    return fj.Trajectory(
        ts=jnp.asarray(t), ys=jnp.asarray(ys), t_final=jnp.asarray(t[-1]),
        y_final=jnp.asarray(ys[-1]), landed=jnp.asarray(True), status=jnp.asarray(1),
        n_steps=jnp.asarray(1),
    )  # fmt: skip


def test_hover_exact_and_smooth_time_inside():
    # Along y = 1 through a circle of radius 2 about (10, 0): the chord is 2 sqrt(3) m.
    speed, chord = 10.0, 2 * np.sqrt(3.0)
    traj = _straight_line(speed, dt=0.001)
    y0 = traj.ys[0]
    hover = fj.Hover(x=10.0, y=0.0, radius=2.0, z_min=1.0)
    exact = hover.report(traj, y0)["time_inside_exact"]
    assert exact == pytest.approx(chord / speed, abs=1e-6)
    # The smooth objective tends to the exact time as the edges sharpen.
    sharp = fj.Hover(x=10.0, y=0.0, radius=2.0, z_min=1.0, eps_r=1e-3, eps_z=1e-3)
    assert float(sharp.value(traj, y0)) == pytest.approx(chord / speed, rel=1e-3)
    assert abs(float(hover.value(traj, y0)) - chord / speed) < 0.1 * chord / speed
    # Below z_min nothing counts.
    low = fj.Hover(x=10.0, y=0.0, radius=2.0, z_min=2.0, eps_z=1e-3)
    assert low.report(traj, y0)["time_inside_exact"] == 0.0
    assert float(low.value(traj, y0)) < 1e-6


def test_parameters_are_values_not_structure():
    # New targets reuse a compiled design step; only options change the structure.
    a, b = fj.Target(x=1.0, y=2.0), fj.Target(x=30.0, y=-5.0)
    assert jax.tree.structure(a) == jax.tree.structure(b)
    assert jax.tree.structure(a) != jax.tree.structure(fj.Target(1.0, 2.0, flight_time=2.0))
    assert jax.tree.structure(fj.Curve("left")) != jax.tree.structure(fj.Curve("right"))
    h = fj.Hover(x=1.0, y=2.0, radius=3.0)
    assert jax.tree.structure(h) == jax.tree.structure(fj.Hover(x=5.0, y=0.0, radius=1.0))
    # The numbers are float leaves (differentiable), a Python int included.
    assert all(jnp.issubdtype(leaf.dtype, jnp.floating) for leaf in jax.tree.leaves(h))
    assert float(fj.Target(x=3, y=4).x) == 3.0


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: fj.Curve("up"), "direction must be 'left' or 'right'"),
        (lambda: fj.Hover(1.0, 2.0, 0.0), "radius must be positive"),
        (lambda: fj.Hover(1.0, 2.0, 1.0, eps_z=0.0), "eps_z must be positive"),
        (lambda: fj.Hover(float("nan"), 2.0, 1.0), "x must be finite"),
        (lambda: fj.Target(1.0, 2.0, flight_time=-1.0), "flight_time must be positive"),
        (lambda: fj.Target(1.0, float("inf")), "y must be finite"),
        (lambda: fj.Target("ten", 2.0), "objective parameters must be numbers, got 'ten'"),
        (lambda: fj.Constraint("distance", upper=3.0), "unknown outcome 'distance'"),
        (lambda: fj.Constraint("range"), "needs a lower or an upper bound"),
        (lambda: fj.Constraint("range", lower=5.0, upper=3.0), "lower 5.0 exceeds upper 3.0"),
    ],
)
def test_bad_objectives(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_objectives_carry_label_unit_and_sense():
    # What each value measures, for summaries and figures, and which way is better.
    described = {
        "range": ("range", "m", "max"),
        "target with flight time": ("squared miss", "m^2", "min"),
        "curve with min range": ("heading change", "rad", "max"),
        "hover": ("time inside", "s", "max"),
        "constraint": ("max_height penalty", "", "min"),
        "combined": ("loss", "", "min"),
    }
    for name, (label, unit, sense) in described.items():
        obj = OBJECTIVES[name]
        assert (obj.label, obj.unit, obj.sense) == (label, unit, sense), name
        assert obj.value_label == (f"{label} [{unit}]" if unit else label)
        # value_of_loss undoes loss's sign: a maximised objective's loss is -value.
        assert obj.value_of_loss(2.5) == (-2.5 if sense == "max" else 2.5)
    # They are no part of the pytree: designing for a new target compiles nothing new.
    assert len(jax.tree.leaves(fj.Range())) == 0


def test_objective_is_abstract():
    with pytest.raises(TypeError, match="abstract"):
        fj.objectives.Objective()

    class NoUnit(fj.objectives.Objective):
        label = "something"
        sense = "max"

        def value(self, trajectory, y0):
            return 0.0

    with pytest.raises(TypeError, match="unit"):
        NoUnit()
