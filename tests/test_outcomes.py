"""Outcomes: definitions, and every gradient against central finite differences."""

import importlib

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import frisbee_jax as fj
from frisbee_jax.outcomes import OUTCOME_NAMES, flight_outcomes
from tests.helpers import OBJECTIVES

ULTRASTAR = fj.disc_preset("ultrastar")
THROW = fj.Throw(speed=14.0, launch_angle=0.1, nose=0.05, roll=-0.1, spin=-60.0, height=1.0)
TIGHT = dict(rtol=1e-12, atol=1e-12, dt=0.02, t_end=10.0)


def test_outcome_definitions():
    o = fj.outcomes(THROW, ULTRASTAR.coefficients, rtol=1e-10, atol=1e-10)
    traj = fj.simulate(THROW.to_state(), ULTRASTAR.coefficients, dt=0.02, rtol=1e-10, atol=1e-10)
    rows = traj.rows()
    assert o.status_label == "landed" and bool(o.landed)
    # Two programs (XLA may contract their arithmetic differently): equal to round-off.
    assert float(o.t_land) == float(o.time_aloft)
    assert float(o.t_land) == pytest.approx(float(traj.t_final), rel=1e-13)
    assert float(o.x_land) == pytest.approx(rows[-1, 1], abs=1e-9)
    assert float(o.range) == pytest.approx(np.hypot(rows[-1, 1], rows[-1, 2]), abs=1e-9)
    # The Hermite-refined maximum on the 20 ms grid vs a 0.06 ms grid around the top
    # (which itself misses the top by at most g dt^2 / 8 ~ 5e-9 m); as many points as
    # the 20 ms grid, so that the solve compiled for it is reused.
    t_top = rows[np.argmax(rows[:, 3]), 0]
    fine = fj.simulate(THROW.to_state(), ULTRASTAR.coefficients, t_end=t_top + 0.03,
                       ts=jnp.linspace(t_top - 0.03, t_top + 0.03, traj.ts.shape[0]),
                       rtol=1e-10, atol=1e-10)  # fmt: skip
    z_top = float(np.max(np.asarray(fine.ys[:, 2])))
    assert float(o.max_height) == pytest.approx(z_top, abs=1e-7)
    assert float(o.max_height) > rows[:, 3].max()  # strictly above the coarse grid's best
    # Release along +x: the lateral deviation is the landing y.
    assert float(o.lateral) == pytest.approx(rows[-1, 2], abs=1e-9)
    v_end = rows[-1]
    from frisbee_jax.frames import T_NB

    vN = np.asarray(T_NB(v_end[7], v_end[8])) @ v_end[4:7]
    assert float(o.heading_change) == pytest.approx(np.arctan2(vN[1], vN[0]), abs=1e-9)


def test_heading_change_counts_full_turns():
    # A tight, slow spiral: pure lift towards the centre would be needed; instead,
    # check the accumulation on a synthetic trajectory turning 1.5 revolutions.
    n = 200
    t = np.linspace(0, 1, n)
    ang = 3 * np.pi * t
    ys = np.zeros((n, 12))
    ys[:, 3], ys[:, 4], ys[:, 2] = np.cos(ang), np.sin(ang), 1.0 - t  # B = N at phi = theta = 0
    traj = fj.Trajectory(
        ts=jnp.asarray(t), ys=jnp.asarray(ys), t_final=jnp.asarray(1.0),
        y_final=jnp.asarray(ys[-1]), landed=jnp.asarray(True), status=jnp.asarray(1),
        n_steps=jnp.asarray(1),
    )  # fmt: skip
    o = flight_outcomes(traj, jnp.asarray(ys[0]))
    assert float(o.heading_change) == pytest.approx(3 * np.pi, rel=1e-12)


def _parameters():
    """The flat parameter vector: 12 initial states, 11 coefficients, 2 wind values."""
    s = THROW.to_state().to_array()
    c = jnp.stack(
        [getattr(ULTRASTAR.coefficients, n) for n in fj.aerodynamics.ALL_COEFFICIENT_NAMES]
    )
    return jnp.concatenate([s, c, jnp.array([2.0, 2.5])])  # wind speed [m/s], direction [rad]


# The objectives of throw design are checked here too, on the same solve: one
# forward-mode trace for both (design and sensitivity differentiate in forward mode;
# the reverse mode is checked against it in test_reverse_mode_equals_forward_mode).
OUTPUTS = list(OUTCOME_NAMES) + [f"objective {name}" for name in OBJECTIVES]


def _all_outcomes(p):
    """Every outcome and every objective's loss: fj.outcomes is simulate (ground on)
    then flight_outcomes, spelled out so the objectives can share the trajectory."""
    c = fj.Coefficients(*p[12:23], **ULTRASTAR.coefficients.options())
    env = fj.Environment(wind=fj.LogWind(ref_speed=p[23], direction=p[24]))
    traj = fj.simulate(p[:12], c, ULTRASTAR.disc, env, ground=True, adjoint="forward", **TIGHT)
    o = flight_outcomes(traj, p[:12])
    values = [getattr(o, n) for n in OUTCOME_NAMES]
    values += [objective.loss(traj, p[:12]) for objective in OBJECTIVES.values()]
    return jnp.stack(values)


@pytest.mark.slow
def test_every_outcome_and_objective_gradient_matches_finite_differences():
    p = _parameters()
    J = np.asarray(jax.jit(jax.jacfwd(_all_outcomes))(p))
    f = jax.jit(_all_outcomes)
    assert np.all(np.isfinite(J))
    # The objectives' penalties and region are active here (nonzero derivatives).
    values = np.asarray(f(p))
    assert np.all(np.abs(values[len(OUTCOME_NAMES) :]) > 1e-3), values
    names = (
        list(fj.state.STATE_NAMES)
        + list(fj.aerodynamics.ALL_COEFFICIENT_NAMES)
        + ["wind_speed", "wind_dir"]
    )
    for k, name in enumerate(names):
        # Step: relative 1e-5 (absolute for parameters near zero, scaled to their
        # effect); with 1e-12 solves, the truncation error ~h^2 and the noise
        # ~1e-12/h are both below 1e-7 of the derivative.
        typical = {"C_Nr": 1e-5, "C_Rg": 1e-3, "C_Ma_dot": 1e-1}.get(name, 1e-2)
        scale = max(abs(float(p[k])), typical)
        h = 1e-5 * scale
        fd = (np.asarray(f(p.at[k].add(h))) - np.asarray(f(p.at[k].add(-h)))) / (2 * h)
        for i, output in enumerate(OUTPUTS):
            # Relative 1e-5 for all, heading_change included.  (A wind profile
            # with a kink that the flight crosses, as the earlier LogWind had at
            # z = z0, broke this for heading_change by 1.4e-4: D16.)  An absolute
            # floor for derivatives that vanish.
            floor = 1e-6 * max(1.0, np.max(np.abs(J[i])) * scale) / scale
            assert abs(J[i, k] - fd[i]) <= 1e-5 * abs(fd[i]) + floor, (
                output,
                name,
                J[i, k],
                fd[i],
            )


EDGES = {
    "zero in-plane speed": jnp.zeros(12).at[2].set(1.5).at[5].set(-2.0).at[11].set(-40.0),
    "zero spin": THROW.to_state().to_array().at[11].set(0.0),
    "grazing landing": THROW.to_state().to_array().at[2].set(0.05).at[5].set(0.0),
}


def _range(y, adjoint):
    return fj.outcomes(y, ULTRASTAR.coefficients, adjoint=adjoint).range


# Slow: a reverse-mode and a forward-mode gradient of the outcomes, each traced (4 s) and
# compiled, 15.7 s of a run from an empty cache (2026-12-18), the longest test of -m "not
# slow" before it was marked.
@pytest.mark.slow
def test_reverse_mode_equals_forward_mode_and_no_nan_gradients_at_edges():
    """The exact outcomes' gradient, by both adjoints (one compilation each, over the
    edge cases and an ordinary throw at once): finite, and the same."""
    ys = jnp.stack([THROW.to_state().to_array(), *EDGES.values()])
    rev = np.asarray(jax.jit(jax.vmap(jax.grad(lambda y: _range(y, "reverse"))))(ys))
    fwd = np.asarray(jax.jit(jax.vmap(jax.jacfwd(lambda y: _range(y, "forward"))))(ys))
    for name, g_rev, g_fwd in zip(["ordinary", *EDGES], rev, fwd, strict=True):
        assert np.all(np.isfinite(g_rev)) and np.all(np.isfinite(g_fwd)), name
        np.testing.assert_allclose(g_rev, g_fwd, rtol=1e-9, atol=1e-9 * np.abs(g_fwd).max())


def test_outcomes_need_an_output_grid():
    # What simulate(..., dt=None) returns (tests/test_simulation.py): no grid rows.
    y0 = THROW.to_state().to_array()
    traj = fj.Trajectory(ts=jnp.zeros(0), ys=jnp.zeros((0, 12)), t_final=jnp.asarray(0.1),
                         y_final=y0, landed=jnp.asarray(False), status=jnp.asarray(0),
                         n_steps=jnp.asarray(10))  # fmt: skip
    with pytest.raises(ValueError, match="needs a trajectory with an output grid"):
        flight_outcomes(traj, THROW.to_state())


def test_a_new_tolerance_reuses_the_compiled_solve(monkeypatch):
    """rtol and atol reach the compiled solve as values (SolveSettings.solve_key): a
    new tolerance neither traces nor compiles the solve again."""
    outcomes_module = importlib.import_module("frisbee_jax.outcomes")  # not fj.outcomes
    traces = []
    solve = outcomes_module.diffeqsolve
    monkeypatch.setattr(outcomes_module, "diffeqsolve", lambda *a: traces.append(1) or solve(*a))
    run = lambda **kw: fj.outcomes(THROW, ULTRASTAR.coefficients, **kw)  # noqa: E731
    loose = run(rtol=1e-6, atol=1e-6)  # traced here unless an earlier test compiled it
    traces.clear()
    tight = run(rtol=1e-10, atol=1e-10)
    assert traces == []
    assert int(loose.status) == int(tight.status) == fj.Status.LANDED
    assert abs(float(loose.range) - float(tight.range)) < 1e-4  # both converged
    assert float(loose.range) != float(tight.range)  # and each used its own tolerance
