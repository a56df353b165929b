"""Bad input gets a clear error naming the value; edge cases stay finite."""

import dataclasses
import math
import re
import string

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import frisbee_jax as fj
from frisbee_jax._checks import RULES, Inputs, check_inputs, invalid_input_mask, rule_error

BFFL8 = fj.paper_flight("bffl8")
Y0 = BFFL8.state0.to_array()
C = BFFL8.reconstructed


@pytest.mark.parametrize(
    "index, value, message",
    [
        (5, math.nan, "initial state w = nan is not finite"),
        (0, math.inf, "initial state x = inf is not finite"),
        (2, 0.0, "initial z = 0 m is at or below the ground"),
        (2, -0.3, "initial z = -0.3 m is at or below the ground"),
    ],
)
def test_bad_state(index, value, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        fj.simulate(Y0.at[index].set(value), C)


def test_release_below_ground_is_fine_without_ground():
    # The paper's flights run through z = 0; with the ground off z < 0 is allowed.
    traj = fj.simulate(Y0.at[2].set(-0.3), C, t_end=0.1, dt=None, ground=False)
    assert traj.status_name == "reached_t_end"


@pytest.mark.parametrize(
    "field, value", [("mass", 0.0), ("I_axial", -1e-3), ("I_diametral", 0.0),
                     ("diameter", -0.2), ("area", math.nan)]
)  # fmt: skip
def test_bad_disc(field, value):
    disc = fj.Disc(**{field: value})
    with pytest.raises(ValueError, match=f"disc {field} = {value} must be positive and finite"):
        fj.simulate(Y0, C, disc)


def test_impossible_inertia():
    with pytest.raises(ValueError, match="I_axial = 0.01 exceeds 2 \\* I_diametral"):
        fj.simulate(Y0, C, fj.Disc(I_axial=0.01))


@pytest.mark.parametrize("rho", [0.0, -1.2, math.inf])
def test_bad_density(rho):
    with pytest.raises(ValueError, match=f"air_density = {rho} kg/m\\^3 must be positive"):
        fj.simulate(Y0, C, environment=fj.Environment(air_density=rho))


def test_bad_gravity_and_coefficients_and_time():
    with pytest.raises(ValueError, match="gravity = -9.8 m/s\\^2 must be non-negative"):
        fj.simulate(Y0, C, environment=fj.Environment(gravity=-9.8))
    with pytest.raises(ValueError, match="spin_scale 'sqrt\\(d/g\\)' needs gravity > 0"):
        fj.simulate(Y0, C, environment=fj.Environment(gravity=0.0))
    bad = fj.Coefficients(*([0.1] * 7), math.nan)
    with pytest.raises(ValueError, match="coefficient C_Nr = nan is not finite"):
        fj.simulate(Y0, bad)
    with pytest.raises(ValueError, match="t_end = -1.0 s must be positive"):
        fj.simulate(Y0, C, t_end=-1.0, dt=None)
    with pytest.raises(ValueError, match="dt must be a positive number of seconds or None, got 0"):
        fj.simulate(Y0, C, dt=0)
    with pytest.raises(ValueError, match="state0 must be a State or have shape \\(12,\\)"):
        fj.simulate(Y0[:11], C)
    with pytest.raises(TypeError, match="coefficients must be a Coefficients"):
        fj.simulate(Y0, {"C_lo": 0.1})


def test_traced_bad_input_is_a_status_not_a_nan():
    # A release at θ = π/2 (disc on edge, facing x) is a legitimate throw: it flies.
    trajs = jax.vmap(lambda y: fj.simulate(y, C, dt=None))(
        jnp.stack([Y0, Y0.at[5].set(jnp.nan), Y0.at[7].set(jnp.pi / 2), Y0.at[2].set(-1.0)])
    )
    names = [fj.simulation.status_name(s) for s in trajs.status]
    assert names == ["landed", "invalid_input", "landed", "invalid_input"]
    assert np.all(np.isfinite(np.asarray(trajs.y_final)))


@jax.jit
def _edge_gradient(y0, c):
    weights = jnp.linspace(0.5, 1.5, 12)  # every component of the final state counts

    def final(y0, c):
        traj = fj.simulate(y0, c, t_end=0.3, dt=None, ground=False, adjoint="forward")
        return jnp.dot(weights, traj.y_final)

    return jax.jacfwd(final, argnums=(0, 1))(y0, c)


@pytest.mark.parametrize(
    "name, y0",
    [
        # Released at rest: V = 0 at t = 0, then a vertical fall with s = 0 throughout.
        ("at rest", jnp.zeros(12).at[2].set(1.0)),
        # Falling flat, straight down, spinning: s = 0, alpha = +90 degrees.
        ("flat fall", jnp.zeros(12).at[2].set(1.0).at[5].set(-3.0).at[11].set(-30.0)),
        # Edge-on: alpha = 0 with w = 0 and no spin.
        ("no spin", Y0.at[5].set(0.0).at[11].set(0.0).at[9].set(0.0)),
        # Rising vertically: alpha = -90 degrees.
        ("alpha -90", jnp.zeros(12).at[2].set(1.0).at[5].set(5.0)),
    ],
)
def test_edge_cases_have_finite_states_and_gradients(name, y0):
    traj = fj.simulate(y0, C, t_end=0.3, dt=None, ground=False)
    assert traj.status_name == "reached_t_end", name
    assert np.all(np.isfinite(np.asarray(traj.y_final))), name
    # Forward mode, one compiled program for the four cases (reverse mode at these
    # edges is checked against forward mode in test_outcomes.py).
    g_state, g_coef = _edge_gradient(y0, C)
    assert np.all(np.isfinite(np.asarray(g_state))), name
    assert all(np.all(np.isfinite(np.asarray(x))) for x in jax.tree.leaves(g_coef)), name


def test_flat_fall_stays_on_the_axis():
    # Air along the axis of a symmetric disc gives no in-plane force: it falls straight.
    y0 = jnp.zeros(12).at[2].set(1.0).at[5].set(-3.0).at[11].set(-30.0)
    y1 = fj.simulate(y0, C, t_end=0.3, dt=None, ground=False).y_final
    np.testing.assert_allclose(np.asarray(y1)[[0, 1, 3, 4]], 0.0, atol=1e-12)


def test_output_grid_ends_exactly_at_t_end():
    # 0.3 / 0.1 is not exact in binary: the grid must still end at t_end, not past it.
    ts = fj.simulation.output_times(0.3, 0.1)
    assert ts.shape == (4,) and float(ts[-1]) == 0.3


def test_bad_output_times():
    with pytest.raises(ValueError, match="must lie in \\[0, t_end = 1.0\\]"):
        fj.simulate(Y0, C, t_end=1.0, ts=jnp.array([0.0, 2.0]))
    with pytest.raises(ValueError, match="non-decreasing"):
        fj.simulate(Y0, C, t_end=1.0, ts=jnp.array([0.5, 0.2]))
    with pytest.raises(ValueError, match="must be 1-D"):
        fj.simulate(Y0, C, t_end=1.0, ts=jnp.zeros((2, 2)))


def test_traced_nonfinite_coefficient_does_not_burn_the_step_budget():
    def run(c_nr):
        c = fj.Coefficients(*(jax.tree.leaves(C)[:7]), c_nr, spin_scale=C.spin_scale)
        return fj.simulate(Y0, c, dt=None)

    traj = jax.jit(run)(jnp.nan)
    assert traj.status_name == "invalid_input"
    assert int(traj.n_steps) < 10  # a placeholder flight, not max_steps of NaNs


# --- the rule table: one predicate, a concrete and a traced form -------------------

LINEAR = dataclasses.replace(
    C, spin_scale="none", spin_down="paper", drag_min="zero_alpha", damping_scale="none"
)
GOOD = Inputs(Y0, LINEAR, fj.Disc(), fj.Environment(), jnp.asarray(1.0), jnp.array([0.0, 0.5]),
              ground=True)  # fmt: skip
G0 = fj.Environment(gravity=0.0)

# For each rule: inputs that break it (and no rule checked before it).
BROKEN = {
    "state_finite": GOOD._replace(y0=Y0.at[5].set(jnp.nan)),
    "release_above_ground": GOOD._replace(y0=Y0.at[2].set(-0.5)),
    "coefficient_finite": GOOD._replace(coefficients=dataclasses.replace(LINEAR, C_Nr=jnp.inf)),
    "zero_lift_needs_lift_slope": GOOD._replace(
        coefficients=dataclasses.replace(LINEAR, C_la=0.0, drag_min="zero_lift")
    ),
    "disc_positive": GOOD._replace(disc=fj.Disc(diameter=-0.2)),
    "disc_inertia": GOOD._replace(disc=fj.Disc(I_axial=0.01)),
    "air_density_positive": GOOD._replace(environment=fj.Environment(air_density=0.0)),
    "gravity_non_negative": GOOD._replace(environment=fj.Environment(gravity=-9.8)),
    "table_roll_needs_gravity": GOOD._replace(
        coefficients=dataclasses.replace(fj.disc_preset("potts-crowther").coefficients, C_Rr=0.01),
        environment=G0,
    ),
    "spin_scale_needs_gravity": GOOD._replace(coefficients=C, environment=G0),
    "spin_down_needs_gravity": GOOD._replace(
        coefficients=dataclasses.replace(LINEAR, spin_down="dynamic_pressure"), environment=G0
    ),
    "damping_needs_gravity": GOOD._replace(
        coefficients=dataclasses.replace(LINEAR, damping_scale="sqrt(d/g)", C_Mq=-0.01),
        environment=G0,
    ),
    "wind_finite": GOOD._replace(environment=fj.Environment(wind=fj.LogWind(ref_speed=jnp.nan))),
    "t_end_positive": GOOD._replace(t_end=jnp.asarray(-1.0)),
    "output_times_finite": GOOD._replace(ts=jnp.array([0.0, jnp.inf])),
}


def _pattern(template: str) -> str:
    """A regex of the messages a rule's template gives: its text, any field values."""
    parts = string.Formatter().parse(template)
    return "".join(
        re.escape(text) + (".+?" if field is not None else "") for text, field, *_ in parts
    )


def test_every_rule_has_a_breaking_case():
    assert list(BROKEN) == [rule.name for rule in RULES]


def test_good_inputs_break_no_rule():
    check_inputs(GOOD)
    assert not bool(eqx.filter_jit(invalid_input_mask)(GOOD))


@pytest.mark.parametrize("rule", RULES, ids=lambda rule: rule.name)
def test_concrete_and_traced_forms_of_a_rule_agree(rule):
    inputs = BROKEN[rule.name]
    with pytest.raises(ValueError) as info:
        check_inputs(inputs)
    assert re.fullmatch(_pattern(rule.message), str(info.value)), str(info.value)
    # Traced (arrays are traced by filter_jit; the options and `ground` stay static).
    assert bool(eqx.filter_jit(invalid_input_mask)(inputs))


# The broken cases that differ from GOOD in values only (same options, same tree).
SAME_TREE = [
    "state_finite", "release_above_ground", "coefficient_finite", "disc_positive",
    "disc_inertia", "air_density_positive", "gravity_non_negative", "t_end_positive",
    "output_times_finite",
]  # fmt: skip


def test_vmapped_mask_flags_each_throw():
    cases = [GOOD, *(BROKEN[name] for name in SAME_TREE), GOOD]
    arrays = [jax.tree.map(jnp.asarray, c._replace(ground=None)) for c in cases]
    batch = jax.tree.map(lambda *xs: jnp.stack(xs), *arrays)
    mask = jax.vmap(lambda i: invalid_input_mask(i._replace(ground=True)))(batch)
    np.testing.assert_array_equal(mask, [False, *([True] * len(SAME_TREE)), False])


def test_a_program_computes_the_mask_once():
    # Each leaf replaced where the mask holds, as `simulation.prepare` does: XLA fuses
    # the mask into each selection, and a mask of scalar operations was computed in
    # every one of them (design/decisions.md D37).  The rules' is-finite tests are
    # vector operations, one per rule that tests finiteness, whatever the consumers.
    def placeholders(inputs):
        bad = invalid_input_mask(inputs)
        return [jnp.where(bad, jnp.ones_like(x), x) for x in jax.tree.leaves(inputs)]

    inputs = GOOD._replace(y0=tuple(Y0), ground=None)  # each state variable a leaf
    program = jax.jit(lambda i: placeholders(i._replace(ground=True)))
    hlo = program.lower(inputs).compile().as_text()
    n_leaves = len(jax.tree.leaves(inputs))
    assert n_leaves > 30
    assert hlo.count("is-finite(") <= len(RULES) < n_leaves


def test_rule_error_for_the_cli():
    assert rule_error("release_above_ground", z=1.0) is None
    assert rule_error("release_above_ground", z=0.0) == (
        "initial z = 0 m is at or below the ground; release above z = 0"
    )


# --- the status enumeration --------------------------------------------------------


def test_each_status_has_a_label_and_a_message():
    assert [int(s) for s in fj.Status] == list(range(len(fj.Status)))
    assert tuple(s.label for s in fj.Status) == fj.simulation.STATUS_NAMES  # the CSV/JSON names
    for status in fj.Status:
        assert status.label and status.message.strip() and "\n" not in status.message
        assert fj.Status.from_label(status.label) is status
        assert fj.Status.from_label(status.outcome_label) is status
        assert fj.simulation.status_name(status) == status.label
    assert fj.Status.REACHED_T_END.outcome_label == "not_landed"
    # The two successes, in Python as in Trajectory.succeeded.
    assert [s for s in fj.Status if s.succeeded] == [fj.Status.REACHED_T_END, fj.Status.LANDED]
    for status in fj.Status:
        traj = fj.Trajectory(ts=jnp.zeros(0), ys=jnp.zeros((0, 12)), t_final=jnp.asarray(0.0),
                             y_final=jnp.zeros(12), landed=jnp.asarray(False),
                             status=jnp.asarray(int(status)), n_steps=jnp.asarray(0))  # fmt: skip
        assert bool(traj.succeeded) is status.succeeded
    with pytest.raises(ValueError, match="unknown status 'flying'"):
        fj.Status.from_label("flying")


def test_status_codes_are_integers_inside_jit():
    pick = jax.jit(lambda ok: jnp.where(ok, fj.Status.LANDED, fj.Status.INVALID_INPUT))
    assert int(pick(True)) == 1 and fj.Status(int(pick(False))) is fj.Status.INVALID_INPUT
