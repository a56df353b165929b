"""Analytic limits and sign conventions of the equations of motion (float64).

* No aerodynamics: the centre of mass flies the exact parabola, and the
  torque-free rigid body conserves its rotational kinetic energy and its
  inertial angular momentum, through a tumbling, wobbling motion.
* Spin-down only: ω3 decays exactly as exp(−C_Nr t / I_a).
* Signs of ``shared/conventions.md``: θ < 0 tilts the leading edge up; bffl8 (a
  right-handed backhand) spins clockwise seen from above; positive C_Mα' damps
  a wobble; lift is upward for a flat disc at positive α.
* ``vector_field`` and its Jacobians are finite where directions are undefined.

All flights below are one vmapped ``simulate`` call (one compile).
"""

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import frisbee_jax as fj
from tests.helpers import euler_field

T_END = 1.5  # [s]
DT = 0.005  # [s]: fine enough to resolve the ~0.15 s nutation period
TOL = 1e-12  # rtol = atol of the solver
DISC = fj.Disc()
ENV = fj.Environment()
M, I_A, I_D, G = (float(x) for x in (DISC.mass, DISC.I_axial, DISC.I_diametral, ENV.gravity))
C_NR_SPIN_DOWN = 1e-3  # [N m s]: e-folding time I_a / C_Nr ≈ 2 s


def _coefficients(**values):
    """The paper-model Coefficients with the given values, every other one zero."""
    return fj.Coefficients(*(float(values.get(n, 0.0)) for n in fj.aerodynamics.COEFFICIENT_NAMES))


# A tumbling release: φ', θ' comparable with γ', nutation of about 0.5 rad.
TUMBLE = [0.0, 0.5, 1.5, 6.0, 1.0, 2.0, 0.2, 0.1, 0.3, 5.0, -4.0, 10.0]
# A wobbling disc flying flat: nutation of about 0.2 rad at 43 rad/s (b3's
# precession rate I_a ω3 / I_d).
FLAT_WOBBLE = [0.0, 0.0, 1.5, 10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 3.0, -2.0, -30.0]
BFFL8 = fj.paper_flight("bffl8")
_sigma = float(np.sqrt(DISC.diameter / ENV.gravity))
# The reconstruction's σ = sqrt(d/g) folded into C_Rγ, so that all flights share
# spin_scale="none" and one compile (equivalence checked in a test below).
_bffl8_reconstructed = {**BFFL8.reconstructed.as_dict()}
_bffl8_reconstructed["C_Rg"] *= _sigma
_BFFL8_STATE = list(np.asarray(BFFL8.state0.to_array()))

CASES = {
    # No aerodynamics, tumbling: large φ', θ' compared with γ'.
    "tumble": (TUMBLE, fj.Coefficients.zero()),
    # No aerodynamics, a wobbling flat throw (also the undamped control).
    "wobble_free": (FLAT_WOBBLE, fj.Coefficients.zero()),
    "spin_down": (
        [1.0, -1.0, 2.0, 8.0, -1.0, 0.5, -0.1, 0.15, 1.0, 2.0, -1.0, -30.0],
        _coefficients(C_Nr=C_NR_SPIN_DOWN),
    ),
    "wobble_damped": (FLAT_WOBBLE, _coefficients(C_Ma_dot=0.025)),
    "wobble_antidamped": (FLAT_WOBBLE, _coefficients(C_Ma_dot=-0.001)),
    "bffl8_table1": (_BFFL8_STATE, _coefficients(**BFFL8.table1.as_dict())),
    "bffl8_reconstructed": (_BFFL8_STATE, _coefficients(**_bffl8_reconstructed)),
}
ZERO_AERO = ("tumble", "wobble_free")


@pytest.fixture(scope="module")
def flights():
    """``{case: (ts, ys)}`` for every entry of CASES, from one vmapped solve."""
    names = list(CASES)
    y0 = jnp.asarray([CASES[n][0] for n in names])
    per_case = [CASES[n][1] for n in names]
    coefficients = jax.tree.map(lambda *xs: jnp.stack(xs), *per_case)

    def one(y0, coefficients):
        return fj.simulate(
            y0, coefficients, DISC, ENV, t_end=T_END, dt=DT, ground=False, rtol=TOL, atol=TOL
        )

    trajectories = jax.vmap(one)(y0, coefficients)
    statuses = [fj.simulation.status_name(s) for s in trajectories.status]
    assert statuses == ["reached_t_end"] * len(names), dict(zip(names, statuses, strict=True))
    return {
        n: (np.asarray(trajectories.ts[k]), np.asarray(trajectories.ys[k]))
        for k, n in enumerate(names)
    }


def _T(phi, theta):
    """``T = R1(φ) R2(θ)`` (B → N) for arrays of angles, shape (..., 3, 3)."""
    cp, sp, ct, st = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta)
    return np.stack(
        [
            np.stack([ct, 0 * ct, st], -1),
            np.stack([st * sp, cp, -ct * sp], -1),
            np.stack([-st * cp, sp, ct * cp], -1),
        ],
        -2,
    )


def _omega_B(ys):
    """``ω = (φ' cosθ, θ', φ' sinθ + γ')`` in B [rad/s], shape (n, 3)."""
    theta, phi_dot, theta_dot, gamma_dot = ys[:, 7], ys[:, 9], ys[:, 10], ys[:, 11]
    return np.stack([phi_dot * np.cos(theta), theta_dot, phi_dot * np.sin(theta) + gamma_dot], -1)


def _inertial_velocity(ys):
    return np.einsum("nij,nj->ni", _T(ys[:, 6], ys[:, 7]), ys[:, 3:6])


# --- no aerodynamics ------------------------------------------------------------


@pytest.mark.parametrize("case", [*ZERO_AERO, "spin_down"])
def test_zero_aero_parabola(flights, case):
    """Without aerodynamic force the centre of mass flies the exact parabola
    r0 + v_N t − g t² n3 / 2, whatever the disc's rotation does to B."""
    ts, ys = flights[case]
    v_N = _inertial_velocity(ys[:1])[0]
    expected = ys[0, :3] + ts[:, None] * v_N
    expected[:, 2] -= 0.5 * G * ts**2
    # Positions of a few metres integrated at rtol = atol = 1e-12 through a
    # rotating frame over 1.5 s: measured error ≤ 3e-12 m; 1e-9 leaves margin
    # while a wrong Coriolis term (ω_b × v) moves the disc by centimetres.
    np.testing.assert_allclose(ys[:, :3], expected, rtol=0, atol=1e-9)
    expected_velocity = np.broadcast_to(v_N, (ts.size, 3)).copy()
    expected_velocity[:, 2] -= G * ts
    np.testing.assert_allclose(_inertial_velocity(ys), expected_velocity, rtol=0, atol=1e-9)


@pytest.mark.parametrize("case", ZERO_AERO)
def test_zero_aero_conserves_energy_and_angular_momentum(flights, case):
    """A torque-free rigid body keeps ½(I_d(ω1² + ω2²) + I_a ω3²) and the inertial
    angular momentum T(φ, θ) I ω_B (I is the same in B and C by symmetry)."""
    _, ys = flights[case]
    omega = _omega_B(ys)
    # The motion really tumbles and wobbles: all three Euler rates vary.
    for j in (9, 10, 11):
        assert np.ptp(ys[:, j]) > 0.5, f"{fj.state.STATE_NAMES[j]} barely varies"
    assert np.max(np.abs(ys[:, 7])) < 1.2  # well inside the 1-2-3 set's range
    inertia = np.array([I_D, I_D, I_A])
    energy = 0.5 * np.sum(inertia * omega**2, axis=-1)
    momentum = np.einsum("nij,nj->ni", _T(ys[:, 6], ys[:, 7]), inertia * omega)
    # Relative drift at rtol = atol = 1e-12 over a few thousand steps: measured
    # ≤ 3e-12; 1e-9 still catches any wrong gyroscopic term (order-one drift).
    np.testing.assert_allclose(energy, energy[0], rtol=1e-9)
    np.testing.assert_allclose(
        momentum, np.broadcast_to(momentum[0], momentum.shape), rtol=0,
        atol=1e-9 * np.linalg.norm(momentum[0]),
    )  # fmt: skip


def test_spin_down_is_exponential(flights):
    """With only C_Nr ≠ 0, I_a ω3' = −C_Nr ω3 exactly (the gyroscopic terms of an
    axisymmetric body have no axial component), so ω3 = ω3(0) exp(−C_Nr t / I_a)."""
    ts, ys = flights["spin_down"]
    omega3 = _omega_B(ys)[:, 2]
    expected = omega3[0] * np.exp(-C_NR_SPIN_DOWN * ts / I_A)
    assert expected[-1] / expected[0] < 0.5  # a real decay, not a constant
    # Solver tolerance 1e-12 relative (measured 2e-13); 1e-9 is generous and
    # far below the decay itself (a factor 2 over the flight).
    np.testing.assert_allclose(omega3, expected, rtol=1e-9)
    assert np.ptp(ys[:, 10]) > 0.5  # it wobbles meanwhile


# --- signs ----------------------------------------------------------------------


def _wobble_amplitude(ts, ys, start, stop):
    """Half the peak-to-peak range of φ' and of θ' over ``start <= t <= stop``."""
    window = (ts >= start) & (ts <= stop)
    return 0.5 * np.ptp(ys[window][:, [9, 10]], axis=0)


def test_positive_pitch_damping_damps_the_wobble(flights):
    """C_Mα' > 0 damps an initial wobble, C_Mα' = 0 keeps it (torque-free
    nutation), C_Mα' < 0 amplifies it."""
    window = 0.2  # [s], more than one nutation period (~0.15 s)

    def ratio(case):
        ts, ys = flights[case]
        return _wobble_amplitude(ts, ys, T_END - window, T_END) / _wobble_amplitude(
            ts, ys, 0.0, window
        )

    damped, free, antidamped = (
        ratio("wobble_damped"),
        ratio("wobble_free"),
        ratio("wobble_antidamped"),
    )
    # Measured: damped ≈ 2e-12 (the nutation decays at c/I_d ≈ 17 /s with
    # c = q A d C_Mα'), free within 0.2 % of 1 (torque-free nutation keeps its
    # amplitude; the 0.2 % is the sampling of a 0.15 s period at 5 ms; 2 % is
    # the tolerance), antidamped ≈ 5.
    assert np.all(damped < 0.01), damped
    np.testing.assert_allclose(free, 1.0, rtol=0.02)
    assert np.all(antidamped > 1.5), antidamped
    # The paper's bffl8 (C_Mα' = +0.025 s): its wobble decays (section 4: damped
    # within about 0.3 s), with the printed and the reconstructed coefficients
    # (measured ratios 0.14–0.16 and 0.006–0.015).
    for case in ("bffl8_table1", "bffl8_reconstructed"):
        assert np.all(ratio(case) < 0.3), (case, ratio(case))


def test_reconstructed_spin_scale_folds_into_C_Rg():
    """``spin_scale="sqrt(d/g)"`` equals σ·C_Rγ with σ = 1 (used for CASES)."""
    y = BFFL8.state0.to_array()
    scaled = euler_field(0.0, y, (BFFL8.reconstructed, DISC, ENV))
    folded = euler_field(0.0, y, (_coefficients(**_bffl8_reconstructed), DISC, ENV))
    np.testing.assert_allclose(folded, scaled, rtol=1e-14, atol=1e-14)
    assert BFFL8.reconstructed.spin_scale == "sqrt(d/g)"


def test_negative_theta_tilts_the_leading_edge_up():
    """With θ < 0 a velocity along b1 climbs: b1 = T e1 has z component −sinθ > 0."""
    theta, u = -0.2, 10.0
    y = jnp.asarray([0, 0, 1, u, 0, 0, 0, theta, 0, 0, 0, 0], dtype=float)
    dy = euler_field(0.0, y, (fj.Coefficients.zero(), DISC, ENV))
    np.testing.assert_allclose(dy[:3], [u * np.cos(theta), 0.0, -u * np.sin(theta)], rtol=1e-14)
    assert dy[2] > 0
    # Flying horizontally with the leading edge up, the air meets the underside:
    # w = v_N · b3 < 0, a positive angle of attack, so positive lift pushes up.
    v_B = _T(0.0, theta).T @ np.array([u, 0.0, 0.0])
    assert v_B[2] < 0
    lift_only = _coefficients(C_lo=0.3)
    F_B, _ = fj.aerodynamics.aero_forces_moments(
        jnp.asarray([0, 0, 1, *v_B, 0, theta, 0, 0, 0, 0], dtype=float), lift_only, DISC, ENV
    )
    F_N = _T(0.0, theta) @ np.asarray(F_B)
    assert F_N[2] > 0 and abs(F_N[0]) < 1e-12  # lift ⊥ v (v is along n1 here)


def test_bffl8_backhand_spins_clockwise_seen_from_above():
    """The paper's bffl8 is a right-handed backhand: ω3 < 0 with the disc's b3
    pointing up, so the spin is clockwise seen from above."""
    s = BFFL8.state0
    omega3 = float(s.phi_dot * np.sin(s.theta) + s.gamma_dot)
    b3_N = _T(float(s.phi), float(s.theta))[:, 2]
    omega_N = _T(float(s.phi), float(s.theta)) @ _omega_B(np.asarray(s.to_array())[None])[0]
    assert omega3 < 0 and b3_N[2] > 0.9 and omega_N[2] < 0
    # A positive C_Nr slows this spin: the axial moment opposes ω3.
    _, M_B = fj.aerodynamics.aero_forces_moments(s.to_array(), _coefficients(C_Nr=1e-4), DISC, ENV)
    np.testing.assert_allclose(M_B[2], -1e-4 * omega3, rtol=1e-14)


@pytest.mark.parametrize("alpha", [0.05, 0.2, 0.5])
def test_lift_is_upward_at_positive_alpha(alpha):
    """A flat disc (φ = θ = 0) moving forward with α > 0 (w = −V sinα): lift is
    along +z, of size q A C_l, and drag along −v."""
    V = 12.0
    u, w = V * np.cos(alpha), -V * np.sin(alpha)
    y = jnp.asarray([0, 0, 1, u, 0, w, 0, 0, 0.7, 0, 0, -20], dtype=float)
    q_A = 0.5 * float(ENV.air_density) * V**2 * float(DISC.area)
    lift = _coefficients(C_la=1.5)
    F, _ = fj.aerodynamics.aero_forces_moments(y, lift, DISC, ENV)
    # Lift is perpendicular to v in the d1–b3 plane: q A C_l (sinα, 0, cosα).
    expected = q_A * 1.5 * alpha * np.array([np.sin(alpha), 0.0, np.cos(alpha)])
    np.testing.assert_allclose(F, expected, rtol=1e-12)
    assert F[2] > 0
    drag = _coefficients(C_do=0.1)
    F, _ = fj.aerodynamics.aero_forces_moments(y, drag, DISC, ENV)
    np.testing.assert_allclose(F, -q_A * 0.1 * np.array([u, 0, w]) / V, rtol=1e-12)
    # Through the equations of motion: w' exceeds the gravity-only −g.
    dy = euler_field(0.0, y, (lift, DISC, ENV))
    assert dy[5] > -G


# --- finiteness where directions are undefined ------------------------------------

EDGE_STATES = {
    # α = +90°: falling flat, no in-plane speed (u = v = 0, w < 0).
    "alpha=+90deg": [0, 0, 1, 0, 0, -3.0, 0.1, -0.2, 0.5, 2.0, -1.0, -30.0],
    # α = −90°: rising flat (w > 0).
    "alpha=-90deg": [0, 0, 1, 0, 0, 3.0, 0.1, -0.2, 0.5, 2.0, -1.0, -30.0],
    "V=0": [0, 0, 1, 0, 0, 0, 0.1, -0.2, 0.5, 2.0, -1.0, -30.0],
    "V=0,no_rotation": [0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0],
    "zero_spin": [0, 0, 1, 10.0, -1.0, -2.0, 0.1, -0.2, 0.5, 0, 0, 0],
    # ω3 = φ' sinθ + γ' = 0 with γ' ≠ 0.
    "zero_omega3": [0, 0, 1, 10.0, -1.0, -2.0, 0.1, -0.2, 0.5, 2.0, 1.0, 2.0 * np.sin(0.2)],
    "tiny_in_plane_speed": [0, 0, 1, 1e-9, -1e-9, -3.0, 0.1, -0.2, 0.5, 2.0, -1.0, -30.0],
}
EDGE_COEFFICIENTS = {
    "fssh3_table1": fj.paper_flight("fssh3").table1,
    "bffl8_reconstructed": BFFL8.reconstructed,
}


@jax.jit
def _field_and_jacobians(y, coefficients):
    args = (coefficients, DISC, ENV)
    f = euler_field(0.0, y, args)
    d_state = jax.jacfwd(euler_field, argnums=1)(0.0, y, args)
    d_args = jax.jacfwd(euler_field, argnums=2)(0.0, y, args)
    return f, d_state, d_args


@pytest.mark.parametrize("coefficients", EDGE_COEFFICIENTS.values(), ids=EDGE_COEFFICIENTS.keys())
@pytest.mark.parametrize("state", EDGE_STATES.values(), ids=EDGE_STATES.keys())
def test_vector_field_finite_at_edges(state, coefficients):
    f, d_state, d_args = _field_and_jacobians(jnp.asarray(state, dtype=float), coefficients)
    assert np.all(np.isfinite(f))
    assert np.all(np.isfinite(d_state))
    for leaf in jax.tree.leaves(d_args):
        assert np.all(np.isfinite(leaf))


@pytest.mark.parametrize("w", [-3.0, 3.0])
def test_axial_flow_gives_pure_drag(w):
    """At α = ±90° (u = v = 0) the aerodynamic force is drag along the axis only,
    −q A C_d sign(w) b3 with C_d = C_do + C_dα (π/2)²; in-plane terms vanish by
    the disc's axial symmetry."""
    c = BFFL8.reconstructed
    y = jnp.asarray([0, 0, 1, 0, 0, w, 0.1, -0.2, 0.5, 2.0, -1.0, -30.0])
    F, _ = fj.aerodynamics.aero_forces_moments(y, c, DISC, ENV)
    C_d = float(c.C_do) + float(c.C_da) * (np.pi / 2) ** 2
    q_A = 0.5 * float(ENV.air_density) * w**2 * float(DISC.area)
    np.testing.assert_allclose(F, [0.0, 0.0, -np.sign(w) * q_A * C_d], rtol=1e-14, atol=1e-14)


def _euler_equations(y, coefficients, disc, env, t):
    """The paper's 12-state equations of motion (design/equations.md §4), written out
    in NumPy from the aerodynamic force and moment in B."""
    F_aero, M = (np.asarray(a) for a in fj.aerodynamics.aero_forces_moments(
        jnp.asarray(y), coefficients, disc, env, t))  # fmt: skip
    _, _, _, u, v, w, phi, theta, _, phi_dot, theta_dot, gamma_dot = y
    m, I_a, I_d = float(disc.mass), float(disc.I_axial), float(disc.I_diametral)
    g = float(env.gravity)
    sp, cp, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    F = F_aero + m * g * np.array([cp * st, -sp, -cp * ct])
    omega3 = phi_dot * st + gamma_dot
    phi_dd = (M[0] + 2 * I_d * phi_dot * theta_dot * st - I_a * theta_dot * omega3) / (I_d * ct)
    return np.array(
        [
            u * ct + w * st,
            u * st * sp + v * cp - w * ct * sp,
            -u * st * cp + v * sp + w * ct * cp,
            F[0] / m - theta_dot * w + phi_dot * st * v,
            F[1] / m - phi_dot * st * u + phi_dot * ct * w,
            F[2] / m - phi_dot * ct * v + theta_dot * u,
            phi_dot,
            theta_dot,
            gamma_dot,
            phi_dd,
            (M[1] - I_d * phi_dot**2 * st * ct + I_a * phi_dot * ct * omega3) / I_d,
            M[2] / I_a - phi_dd * st - phi_dot * theta_dot * ct,
        ]
    )


@pytest.mark.parametrize(
    "coefficients",
    [BFFL8.table1, BFFL8.reconstructed, fj.disc_preset("ultrastar").coefficients],
    ids=["bffl8_table1", "bffl8_reconstructed", "ultrastar"],
)
def test_internal_form_is_the_euler_angle_model(coefficients):
    """The internal (quaternion, no-twist frame) field pulled back to the 12-state
    equals the paper's Euler-angle equations: the same model (equations.md §6.1)."""
    rng = np.random.default_rng(3)
    winds = [fj.ConstantWind(), fj.ConstantWind(3.0, 1.0), fj.LogWind(4.0, direction=2.0)]
    for wind in winds:
        env = fj.Environment(wind=wind)
        for _ in range(3):
            y = rng.normal(size=12) * 3
            y[2], y[7] = abs(y[2]) + 0.5, rng.uniform(-1.3, 1.3)
            expected = _euler_equations(y, coefficients, DISC, env, 0.3)
            got = euler_field(0.3, jnp.asarray(y), (coefficients, DISC, env))
            # Two algebraic routes to the same numbers: round-off only.
            np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)


def test_internal_field_needs_no_euler_angles():
    """The internal field is finite with finite Jacobians where the Euler set is
    singular (disc axis along n1, θ = −π/2), and the quaternion's norm is kept by
    the kinematics alone (design/equations.md §6.1)."""
    from frisbee_jax import dynamics, simulation

    c = BFFL8.reconstructed
    y = BFFL8.state0.to_array()
    z = dynamics.to_internal(y.at[7].set(-np.pi / 2))
    model = dynamics.Model(c, DISC, ENV)
    f, jac = dynamics.vector_field(0.0, z, model), jax.jacfwd(dynamics.vector_field, 1)
    assert np.all(np.isfinite(f)) and np.all(np.isfinite(jac(0.0, z, model)))
    # ψ' = ω3 and (q·q)' = 0 exactly in the field.
    assert float(f[13]) == float(z[12])
    assert abs(float(2 * z[6:10] @ f[6:10])) < 1e-12
    # Along a whole flight (2 s of a spinning, wobbling bffl8) the norm drifts only
    # by the integration error.
    settings = fj.SolveSettings(rtol=1e-10, atol=1e-10, t_end=2.0)
    z0 = dynamics.to_internal(y)
    sol = simulation.diffeqsolve(
        z0, model, jnp.asarray(2.0), diffrax.SaveAt(t1=True), settings, False, 1e-12,
        settings.tolerances(z0.dtype),
    )  # fmt: skip
    drift = abs(float(sol.ys[0, 6:10] @ sol.ys[0, 6:10]) - 1.0)
    assert drift < 1e-10, drift


def test_named_internal_positions():
    """The named positions of the internal state (dynamics.Z_*) are the order of the
    module docstring and of to_internal: r, v in N, q, ω, ψ, 14 in all."""
    from frisbee_jax import dynamics as d

    parts = (d.Z_POSITION, d.Z_VELOCITY, d.Z_QUATERNION, d.Z_OMEGA, slice(d.Z_PSI, d.Z_PSI + 1))
    assert [i for s in parts for i in range(d.N_INTERNAL)[s]] == list(range(d.N_INTERNAL))
    y = BFFL8.state0.to_array()
    z = np.asarray(d.to_internal(y))
    assert z[d.Z_HEIGHT] == y[2] and np.array_equal(z[d.Z_XY], y[:2])
    assert np.array_equal(z[d.Z_VXY], z[[d.Z_VX, d.Z_VY]])
    assert np.array_equal(z[d.Z_HEIGHT_VELOCITY], z[[d.Z_HEIGHT, d.Z_VX, d.Z_VY, d.Z_VZ]])
    assert z[d.Z_PSI] == y[8]  # ψ = γ at release
