"""Tests of `simulate`: the ground event, batching, caching and statuses."""

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import frisbee_jax as fj
import frisbee_jax.simulation as simulation
from tests.helpers import assert_tree_allclose, euler_field

BFFL8 = fj.paper_flight("bffl8")


# The solution is an argument, not a constant of the program: one compilation serves
# every solve of the same shape (a closure over it compiled once per solve).
_height_at = jax.jit(lambda sol, t: sol.evaluate(t)[2])


def _landing_by_bisection(y0, coefficients, rtol, atol):
    """Landing time by bisection on the dense output of a solve without events."""
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(euler_field),
        diffrax.Tsit5(),
        t0=0.0,
        t1=10.0,
        dt0=None,
        y0=y0,
        args=(coefficients, fj.Disc(), fj.Environment()),
        saveat=diffrax.SaveAt(dense=True),
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol),
    )
    z_at = lambda t: _height_at(sol, t)  # noqa: E731
    lo, hi = 0.0, 10.0
    assert z_at(hi) < 0 < z_at(lo)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if z_at(mid) > 0:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-14:
            break
    return lo, np.asarray(sol.evaluate(lo))


@pytest.mark.parametrize("which", ["table1", "reconstructed"])
def test_landing_matches_dense_output_bisection(which):
    coefficients = BFFL8.coefficients(which)
    y0 = BFFL8.state0.to_array()
    traj = fj.simulate(y0, coefficients, rtol=1e-8, atol=1e-8)
    assert traj.status_name == "landed" and bool(traj.landed)
    t_bis, y_bis = _landing_by_bisection(y0, coefficients, 1e-8, 1e-8)
    # Both use the same solver steps, so the same interpolating polynomial in the
    # landing step: they can differ only by the root-finder and bisection
    # tolerances (1e-12 s and 1e-14 s), far inside the required 1e-9.
    assert abs(float(traj.t_final) - t_bis) < 1e-9
    np.testing.assert_allclose(np.asarray(traj.y_final)[:2], y_bis[:2], atol=1e-9)
    assert abs(float(traj.y_final[2])) < 1e-9


def test_trajectory_grid_and_rows():
    # The defaults (dt = 0.01 s, t_end = 20 s): the solve compiled for the landing test.
    traj = fj.simulate(BFFL8.state0, BFFL8.reconstructed)
    t_land = float(traj.t_final)
    ts = np.asarray(traj.ts)
    # The grid is every multiple of dt up to t_end = 20 s; past landing it is inf.
    assert ts.shape == (2001,)
    n_valid = int(np.floor(t_land / 0.01)) + 1
    np.testing.assert_allclose(ts[:n_valid], 0.01 * np.arange(n_valid), atol=1e-15)
    assert np.all(np.isinf(ts[n_valid:]))
    rows = traj.rows()
    assert rows.shape == (n_valid + 1, 13)
    assert rows[-1, 0] == t_land and abs(rows[-1, 3]) < 1e-9
    # The release, through the internal form and back: equal to round-off.
    np.testing.assert_allclose(rows[0, 1:], BFFL8.state0.to_array(), rtol=1e-15, atol=1e-15)


def test_reached_t_end_without_ground():
    traj = fj.simulate(BFFL8.state0, BFFL8.reconstructed, t_end=1.0, ground=False)
    assert traj.status_name == "reached_t_end" and not bool(traj.landed)
    assert float(traj.t_final) == 1.0
    # The last grid point is t_end itself: interpolated there, equal up to round-off.
    np.testing.assert_allclose(np.asarray(traj.ys[-1]), np.asarray(traj.y_final), atol=1e-12)
    assert traj.rows().shape == (101, 13)


def test_final_state_only():
    full = fj.simulate(BFFL8.state0, BFFL8.reconstructed)
    final = fj.simulate(BFFL8.state0, BFFL8.reconstructed, dt=None)
    assert final.ts.shape == (0,) and final.ys.shape == (0, 12)
    # Same steps, same root find: identical to round-off.
    np.testing.assert_allclose(np.asarray(final.y_final), np.asarray(full.y_final), atol=1e-12)


def _releases(n, seed=0):
    rng = np.random.default_rng(seed)
    y0 = np.tile(BFFL8.state0.to_array(), (n, 1))
    y0[:, 3] += rng.uniform(-2, 2, n)  # u
    y0[:, 5] += rng.uniform(-0.5, 0.5, n)  # w
    y0[:, 6] += rng.uniform(-0.1, 0.1, n)  # phi
    y0[:, 11] += rng.uniform(-10, 10, n)  # gamma_dot
    return jnp.asarray(y0)


def test_vmap_equals_loop_and_no_recompile():
    coefficients = BFFL8.reconstructed
    batch = _releases(5)
    run = jax.vmap(lambda y: fj.simulate(y, coefficients, dt=0.05))
    batched = run(batch)
    looped = [fj.simulate(y, coefficients, dt=0.05) for y in batch]
    stacked = jax.tree.map(lambda *xs: jnp.stack(xs), *looped)
    # vmap and the loop do the same arithmetic per throw; adaptive steps may be
    # batched differently only through round-off, hence 1e-10.
    assert_tree_allclose(batched, stacked, rtol=1e-10, atol=1e-10)
    assert np.all(np.asarray(batched.status) == simulation.LANDED)

    # New values, same shapes: no new compilation of the solve.
    cache = simulation._solve._cached._cache_size()
    fj.simulate(batch[1] * 1.001, coefficients, dt=0.05)
    fj.simulate(
        batch[2], fj.Coefficients(*(0.9 * x for x in jax.tree.leaves(coefficients)),
        spin_scale="sqrt(d/g)"), dt=0.05,
    )  # fmt: skip
    assert simulation._solve._cached._cache_size() == cache
    run(batch * 1.001)
    assert simulation._solve._cached._cache_size() == cache
    # A new end time or grid step reaches the solve as values (SolveSettings.solve_key):
    # with the same number of output times, nothing compiles again.
    fj.simulate(batch[0], coefficients, dt=0.05, t_end=20.0 + 1e-9)
    fj.simulate(batch[0], coefficients, ts=jnp.linspace(0.0, 7.0, 401), t_end=7.0)
    assert simulation._solve._cached._cache_size() == cache


def test_batched_failure_is_reported_per_throw():
    batch = _releases(3)
    # Throw 1 is released below the ground; throw 2 gets a tiny step budget via a
    # separate call (max_steps is static); under vmap the bad input is a status.
    batch = batch.at[1, 2].set(-0.5)
    trajs = jax.vmap(lambda y: fj.simulate(y, BFFL8.reconstructed, dt=None))(batch)
    names = [fj.simulation.status_name(s) for s in trajs.status]
    assert names == ["landed", "invalid_input", "landed"]
    assert list(np.asarray(trajs.succeeded)) == [True, False, True]
    short = fj.simulate(batch[0], BFFL8.reconstructed, dt=None, max_steps=3)
    assert short.status_name == "max_steps_reached" and not bool(short.succeeded)


def test_tumbling_through_theta_90_flies_and_reports_a_rotation():
    # A ballistic disc tumbling end over end about b2 (no roll, no spin) passes
    # θ = −π/2, where the Euler-angle equations are singular.  Torque-free rotation
    # about a principal axis keeps ω constant, so R_NC(t) = R_NC(0) R_y(ω t):
    # the reported angles must rebuild that rotation through the whole tumble.
    omega = -40.0
    y0 = BFFL8.state0.to_array().at[6].set(0.0).at[8].set(0.0)
    y0 = y0.at[9].set(0.0).at[10].set(omega).at[11].set(0.0)
    traj = fj.simulate(
        y0, fj.Coefficients.zero(), t_end=0.2, dt=0.01, ground=False, rtol=1e-12, atol=1e-12
    )
    assert traj.status_name == "reached_t_end"
    ys = np.asarray(traj.ys)
    assert np.all(np.isfinite(ys))
    assert ys[0, 7] > -np.pi / 2 > ys[5, 7] - 1.0  # θ0 = −0.25; −0.65 rad later: past −π/2

    def R(phi, theta, gamma):
        return np.asarray(fj.frames.R_NC(phi, theta, gamma))

    for t, y in zip(np.asarray(traj.ts), ys, strict=True):
        expected = R(*np.asarray(y0[6:9])) @ np.asarray(fj.frames.R_y(omega * t))
        np.testing.assert_allclose(R(*y[6:9]), expected, atol=1e-9)


def test_float32_works():
    y0 = BFFL8.state0.to_array().astype(jnp.float32)
    c = jax.tree.map(lambda x: jnp.asarray(x, jnp.float32), BFFL8.reconstructed)
    disc = jax.tree.map(lambda x: jnp.asarray(x, jnp.float32), fj.Disc())
    env = jax.tree.map(lambda x: jnp.asarray(x, jnp.float32), fj.Environment())
    traj32 = fj.simulate(y0, c, disc, env, dt=None, rtol=1e-5, atol=1e-5)
    traj64 = fj.simulate(BFFL8.state0, BFFL8.reconstructed, dt=None)
    assert traj32.y_final.dtype == jnp.float32 and traj32.status_name == "landed"
    # float32 round-off and the looser tolerance move the landing by ~mm.
    np.testing.assert_allclose(np.asarray(traj32.y_final[:2]), np.asarray(traj64.y_final[:2]),
                               atol=5e-3)  # fmt: skip


def test_summary_lines_describe_the_flight_from_its_release():
    # The lines of 'frisbee simulate': the status, the landing point, the travel and
    # drop from the release, the spin (the Euler rate and omega3) and the final angles.
    y0 = np.array([0.0, 0, 1, 14, 0, 0, 0, 0, 0, 0, 0, -60])
    yf = np.array([15.0, -3, 0, 5, 0, 0, 0.5, -0.5, 9, 0, 0, -60.5])
    traj = fj.Trajectory(ts=np.zeros(1), ys=np.zeros((1, 12)), t_final=np.asarray(2.0),
                         y_final=yf, landed=np.asarray(True), status=np.asarray(1),
                         n_steps=np.asarray(693))  # fmt: skip
    lines = traj.summary_lines(y0)
    assert lines[0] == f"status       {traj.status_name} at t = 2 s (693 solver steps)"
    assert lines[1:4] == [
        "landing      x = 15.0000 m, y = -3.0000 m",
        "x travel     15.0000 m (y drift -3.0000 m)",
        "drop         1.0000 m (z 1.0000 -> 0.0000 m)",
    ]
    assert lines[4].endswith("(spin rate omega3 -60 -> -60.5 rad/s)")
    assert lines[5] == "final angles phi = 0.5000 rad, theta = -0.5000 rad"


def test_grids_of_one_size_class_share_the_compiled_solve(monkeypatch):
    """The output grid is padded to a power of two (simulation.grid_size): a new
    duration or spacing in the same size class neither traces nor compiles again, and
    the rows are those of the grid asked for."""
    assert [simulation.grid_size(n) for n in (0, 1, 16, 17, 100, 2001)] == [
        0, 16, 16, 32, 128, 2048,
    ]  # fmt: skip
    traces = []
    solve = simulation.diffeqsolve
    monkeypatch.setattr(simulation, "diffeqsolve", lambda *a: traces.append(1) or solve(*a))
    flight = fj.paper_flight("bffl8")
    run = lambda t_end: fj.simulate(  # noqa: E731
        flight.state0, flight.reconstructed, t_end=t_end, dt=0.1, ground=False
    )
    long = run(1.5)  # 16 rows: traced here unless an earlier test compiled it
    traces.clear()
    short = run(1.0)  # 11 rows, padded to 16
    assert traces == []
    assert short.ts.shape == (11,) and short.ys.shape == (11, 12)
    np.testing.assert_array_equal(short.ts, long.ts[:11])
    # The same steps up to 1.0 s (only the last step is clipped to each end time).
    np.testing.assert_allclose(short.ys, long.ys[:11], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(short.y_final, short.ys[-1], rtol=1e-12, atol=1e-12)
