"""The general aerodynamic model: the paper's model as its exact special case,
and each added term on its own."""

import dataclasses

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import frisbee_jax as fj
from frisbee_jax.aerodynamics import aero_quantities
from tests.helpers import euler_field

DISC, ENV = fj.Disc(), fj.Environment()


def _paper_aero(y, c, disc, env):
    """The paper's 8-coefficient model exactly as design/conventions.md states it, with
    explicit D-frame trigonometry (independent of the package's algebra)."""
    _, _, _, u, v, w, _, theta, _, phi_dot, theta_dot, gamma_dot = y
    s = jnp.hypot(u, v)
    V = jnp.sqrt(u**2 + v**2 + w**2)
    beta = jnp.arctan2(v, u)
    alpha = jnp.arctan2(-w, s)
    q = 0.5 * env.air_density * V**2
    A, d = disc.area, disc.diameter
    L = q * A * (c.C_lo + c.C_la * alpha)
    D = q * A * (c.C_do + c.C_da * alpha**2)
    F_D = jnp.stack(
        [L * jnp.sin(alpha) - D * jnp.cos(alpha), 0.0, L * jnp.cos(alpha) + D * jnp.sin(alpha)]
    )
    omega = jnp.stack([phi_dot * jnp.cos(theta), theta_dot, phi_dot * jnp.sin(theta) + gamma_dot])
    T2 = jnp.array(
        [[jnp.cos(beta), -jnp.sin(beta), 0.0], [jnp.sin(beta), jnp.cos(beta), 0.0], [0.0, 0.0, 1.0]]
    )
    d1, d2 = T2[:, 0], T2[:, 1]
    p_d, q_d = omega @ d1, omega @ d2
    sigma = jnp.sqrt(d / env.gravity) if c.spin_scale == "sqrt(d/g)" else 1.0
    M1 = q * A * d * (c.C_Rg * sigma * gamma_dot - c.C_Ma_dot * p_d)
    M2 = q * A * d * (c.C_Ma * alpha + c.C_Ma_dot * (-q_d))
    M3 = -c.C_Nr * omega[2]
    return T2 @ F_D, T2 @ jnp.stack([M1, M2, M3])


def _random_states(n, seed=0):
    rng = np.random.default_rng(seed)
    y = rng.normal(size=(n, 12))
    y[:, 3:6] *= 8.0
    y[:, 7] *= 0.5
    y[:, 9:11] *= 5.0
    y[:, 11] = rng.uniform(-60, 60, n)
    return jnp.asarray(y)


@pytest.mark.parametrize("flight", ["fssh3", "bffl8"])
@pytest.mark.parametrize("which", ["table1", "reconstructed"])
def test_general_code_is_the_paper_model_pointwise(flight, which):
    c = fj.paper_flight(flight).coefficients(which)
    assert c.is_paper_model
    for y in _random_states(20):
        F, M = fj.aerodynamics.aero_forces_moments(y, c, DISC, ENV)
        F_ref, M_ref = _paper_aero(y, c, DISC, ENV)
        # Same formula, different algebra: agreement to round-off.
        np.testing.assert_allclose(F, F_ref, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(M, M_ref, rtol=1e-12, atol=1e-13)


def _paper_vector_field(t, y, args):
    c, disc, env = args
    F_aero, M = _paper_aero(y, c, disc, env)
    # Reuse the package's Newton-Euler part by swapping in the reference aero:
    # zero-coefficient package field plus the reference force and moment.
    base = euler_field(t, y, (fj.Coefficients.zero(), disc, env))
    _, _, _, _, _, _, _, theta, _, _, _, _ = y
    m, I_a, I_d = disc.mass, disc.I_axial, disc.I_diametral
    phi_dd_extra = M[0] / (I_d * jnp.cos(theta))
    extra = jnp.zeros(12)
    extra = extra.at[3:6].set(F_aero / m)
    extra = extra.at[9].set(phi_dd_extra)
    extra = extra.at[10].set(M[1] / I_d)
    extra = extra.at[11].set(M[2] / I_a - phi_dd_extra * jnp.sin(theta))
    return base + extra


def test_general_model_with_zero_extras_gives_the_paper_trajectories():
    flight = fj.paper_flight("bffl8")
    for c in (flight.table1, flight.reconstructed):
        ours = fj.simulate(
            flight.state0, c, t_end=1.0, dt=0.05, ground=False, rtol=1e-12, atol=1e-12
        )
        ref = diffrax.diffeqsolve(
            diffrax.ODETerm(_paper_vector_field), diffrax.Tsit5(), 0.0, 1.0, None,
            flight.state0.to_array(), args=(c, DISC, ENV),
            saveat=diffrax.SaveAt(ts=fj.simulation.output_times(1.0, 0.05)),
            stepsize_controller=diffrax.PIDController(rtol=1e-12, atol=1e-12), max_steps=100_000,
        )  # fmt: skip
        # Both integrate the same equations at 1e-12; the states agree to ~1e-12
        # relative (positions are O(1) m, spin O(30) rad/s).
        np.testing.assert_allclose(ours.ys, ref.ys, rtol=1e-11, atol=1e-11)


def _with(c, **changes):
    return dataclasses.replace(c, **{k: jnp.asarray(v) for k, v in changes.items()})


def test_pitching_moment_at_zero_alpha():
    c = _with(fj.Coefficients.zero(), C_M0=0.08)
    y = jnp.zeros(12).at[3].set(10.0)  # flat, forward, alpha = 0, no rotation
    F, M = fj.aerodynamics.aero_forces_moments(y, c, DISC, ENV)
    qAd = 0.5 * 1.23 * 100.0 * DISC.area * DISC.diameter
    np.testing.assert_allclose(M, [0.0, qAd * 0.08, 0.0], atol=1e-14)  # about d2 = b2 here


def test_drag_minimum_at_the_zero_lift_angle():
    c = fj.Coefficients(0.3, 1.9, 0.1, 0.7, 0, 0, 0, 0, drag_min="zero_lift")
    alpha0 = float(c.alpha0)
    assert alpha0 == pytest.approx(-0.3 / 1.9, rel=1e-12)

    def drag(alpha):  # air-relative velocity at angle of attack alpha, V = 10 m/s
        u, w = 10 * jnp.cos(alpha), -10 * jnp.sin(alpha)
        F, _ = fj.aerodynamics.aero_forces_moments(
            jnp.zeros(12).at[3].set(u).at[5].set(w), c, DISC, ENV
        )
        v_hat = jnp.array([jnp.cos(alpha), 0.0, -jnp.sin(alpha)])
        return -F @ v_hat  # drag is the force component along -v

    alphas = jnp.linspace(-0.5, 0.3, 81)
    D = jax.vmap(drag)(alphas)
    assert float(alphas[int(jnp.argmin(D))]) == pytest.approx(alpha0, abs=0.01)
    q_A = 0.5 * 1.23 * 100 * float(DISC.area)
    assert float(drag(jnp.asarray(alpha0))) == pytest.approx(q_A * 0.1, rel=1e-12)


def test_spin_down_proportional_to_dynamic_pressure():
    c = fj.Coefficients(*([0.0] * 7), 1e-5, spin_down="dynamic_pressure")
    y = jnp.zeros(12).at[3].set(12.0).at[11].set(-50.0)
    _, M = fj.aerodynamics.aero_forces_moments(y, c, DISC, ENV)
    qAd = 0.5 * 1.23 * 144.0 * float(DISC.area * DISC.diameter)
    sigma = float(np.sqrt(DISC.diameter / ENV.gravity))
    assert float(M[2]) == pytest.approx(-qAd * 1e-5 * sigma * -50.0, rel=1e-12)
    assert float(M[2]) > 0  # opposes the (negative) spin


def test_separate_roll_and_pitch_damping():
    # Flying along b1 (beta = 0): d1 = b1 (roll axis), d2 = b2 (pitch axis).
    y = jnp.zeros(12).at[3].set(10.0).at[9].set(2.0).at[10].set(3.0)  # omega1 = 2, omega2 = 3
    qAd = 0.5 * 1.23 * 100.0 * DISC.area * DISC.diameter
    sigma = float(np.sqrt(DISC.diameter / ENV.gravity))
    _, M = fj.aerodynamics.aero_forces_moments(
        y, _with(fj.Coefficients.zero(), C_Rp=0.01), DISC, ENV
    )
    np.testing.assert_allclose(M, [-qAd * 0.01 * sigma * 2.0, 0.0, 0.0], atol=1e-14)
    _, M = fj.aerodynamics.aero_forces_moments(
        y, _with(fj.Coefficients.zero(), C_Mq=0.01), DISC, ENV
    )
    np.testing.assert_allclose(M, [0.0, -qAd * 0.01 * sigma * 3.0, 0.0], atol=1e-14)
    # At zero in-plane speed the roll/pitch distinction is undefined; the average
    # (isotropic) damping remains, finite.
    y0 = jnp.zeros(12).at[5].set(-10.0).at[9].set(2.0)
    _, M = fj.aerodynamics.aero_forces_moments(
        y0, _with(fj.Coefficients.zero(), C_Rp=0.01), DISC, ENV
    )
    np.testing.assert_allclose(M, [-qAd * 0.005 * sigma * 2.0, 0.0, 0.0], atol=1e-14)


def test_angle_of_attack_sign():
    # Air meeting the underside (w < 0 while moving forward) is a positive alpha.
    assert float(aero_quantities(10.0, 0.0, -1.0).alpha) == pytest.approx(np.arctan(0.1))
    assert float(aero_quantities(0.0, 0.0, -1.0).alpha) == pytest.approx(np.pi / 2)
