"""The package against an independent reference formulation.

``reference_model.py`` writes the same physics in a different form (inertial
position and velocity, a quaternion and the body angular velocity, Newton and
Euler's rigid-body equations, the aerodynamics in vector form) in NumPy and
integrates it with SciPy's DOP853.  The package integrates its Euler-angle
equations with diffrax's Tsit5.  Nothing is shared but the conventions, so an
error in the package's equations of motion (a lost sign, a wrong frame, a
garbled γ'') shows up as a disagreement far above the tolerance.

The cases: both paper flights with both coefficient presets, and six seeded
random releases (random disc, air and coefficients too), solved by the package
in two vmapped calls (one per static ``spin_scale``, hence two compiles).
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import reference_model as ref

import frisbee_jax as fj

T_END = 1.0  # [s]: covers both of the paper's section-4 durations (0.5 s and 1.0 s)
DT = 0.02  # [s]: output grid
TOL = 1e-12  # rtol = atol of both integrators
N_RANDOM = 3  # random releases per spin-scale group (so 6 in all)
QUANTITIES = ("position", "velocity", "attitude", "omega")

# Agreement required between the two solutions, relative to the scale of each
# quantity (max(1, max |reference|)).  Both integrate at rtol = atol = 1e-12;
# over 1 s the fastest time scale is the spin (≤ 60 rad/s, tens of radians of
# phase), so the global error of either solver is expected at 1e-12 times a
# modest growth factor: measured ≤ 2e-11 on every case (fssh3 the worst).  1e-8
# leaves a factor of 500 for platform and library differences, while the
# subtlest plausible mistake, ω3 in place of γ' in the C_Rγ term, already
# changes these flights by 1e-4 to 7e-2 (measured), and a wrong sign or a
# swapped inertia by far more.
AGREEMENT = 1e-8


def _disc_dict(disc):
    return {
        k: float(getattr(disc, k)) for k in ("mass", "I_axial", "I_diametral", "diameter", "area")
    }


def _env_dict(env):
    return {k: float(getattr(env, k)) for k in ("air_density", "gravity")}


def _random_release(rng, spin_scale):
    """A random release: state, coefficient values, disc and environment (dicts).

    Speeds 5–14 m/s in varied directions, tilts up to ±0.45 rad, spins of either
    sign from 15 to 60 rad/s with a wobble of up to ±6 rad/s, and every
    coefficient nonzero with magnitudes around Table 1's.  The spin is fast
    enough to keep |θ| well below π/2 over 1 s (checked in the test).
    """
    phi, theta = rng.uniform(-0.45, 0.45, 2)
    gamma = rng.uniform(0.0, 2 * np.pi)
    speed = rng.uniform(5.0, 14.0)
    elevation, azimuth = rng.uniform(-0.3, 0.4), rng.uniform(-0.6, 0.6)
    v_N = speed * np.array(
        [
            np.cos(elevation) * np.cos(azimuth),
            np.cos(elevation) * np.sin(azimuth),
            np.sin(elevation),
        ]
    )
    u, v, w = (ref.rot_x(phi) @ ref.rot_y(theta)).T @ v_N
    phi_dot, theta_dot = rng.uniform(-6.0, 6.0, 2)
    gamma_dot = rng.choice([-1.0, 1.0]) * rng.uniform(15.0, 60.0)
    position = [rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(0.5, 2.0)]
    state = np.array([*position, u, v, w, phi, theta, gamma, phi_dot, theta_dot, gamma_dot])
    I_d = rng.uniform(0.001, 0.002)
    diameter = rng.uniform(0.2, 0.3)
    env = {"air_density": rng.uniform(1.0, 1.3), "gravity": rng.uniform(9.7, 9.9)}
    sigma = 1.0 if spin_scale == "none" else np.sqrt(diameter / env["gravity"])
    coefficients = {
        "C_lo": rng.uniform(-0.4, 0.4),
        "C_la": rng.uniform(0.3, 2.0),
        "C_do": rng.uniform(0.05, 0.9),
        "C_da": rng.uniform(0.1, 3.0),
        "C_Ma": rng.uniform(-0.2, 0.25),
        "C_Ma_dot": rng.uniform(0.005, 0.03),
        # C_Rγ σ γ' (the roll moment per q A d) up to ±0.12 as in Table 1 (0.11
        # for both flights); larger values roll the disc over within 1 s.
        "C_Rg": rng.uniform(-0.12, 0.12) / (sigma * abs(gamma_dot)),
        "C_Nr": rng.uniform(-3e-4, 3e-4),
    }
    disc = {
        "mass": rng.uniform(0.1, 0.2),
        "I_axial": I_d * rng.uniform(1.2, 1.6),
        "I_diametral": I_d,
        "diameter": diameter,
        "area": np.pi * diameter**2 / 4,
    }
    return state, coefficients, disc, env


def _cases(spin_scale, rng):
    """The paper's two flights with the preset of this spin scale, then random releases."""
    which = "table1" if spin_scale == "none" else "reconstructed"
    cases = []
    for name in fj.presets.FLIGHTS:
        flight = fj.paper_flight(name)
        coefficients = flight.coefficients(which)
        assert coefficients.spin_scale == spin_scale
        values = coefficients.as_dict()
        # The reference covers the paper's eight coefficients: any other term
        # of the package must be off in these presets.
        assert all(values[n] == 0.0 for n in values if n not in fj.aerodynamics.COEFFICIENT_NAMES)
        cases.append(
            (
                f"{name}-{which}",
                np.asarray(flight.state0.to_array()),
                {n: values[n] for n in fj.aerodynamics.COEFFICIENT_NAMES},
                _disc_dict(fj.Disc()),
                _env_dict(fj.Environment()),
            )
        )
    for i in range(N_RANDOM):
        cases.append((f"random{i}-{spin_scale}", *_random_release(rng, spin_scale)))
    return cases


def _stack(modules):
    """One batched pytree from equal-structured Modules (every leaf gets axis 0)."""
    return jax.tree.map(lambda *xs: jnp.stack(xs), *modules)


def _simulate_batch(cases, spin_scale):
    """One vmapped (single-compile) package solve of every case of a group."""
    y0 = jnp.asarray(np.stack([case[1] for case in cases]))
    coefficients = _stack([fj.Coefficients(**case[2], spin_scale=spin_scale) for case in cases])
    disc = _stack([fj.Disc(**case[3]) for case in cases])
    env = _stack([fj.Environment(**case[4]) for case in cases])

    def one(y0, coefficients, disc, env):
        return fj.simulate(
            y0, coefficients, disc, env, t_end=T_END, dt=DT, ground=False, rtol=TOL, atol=TOL
        )

    return jax.vmap(one)(y0, coefficients, disc, env)


@pytest.fixture(scope="module", params=fj.aerodynamics.SPIN_SCALES)
def group(request):
    """Package and reference solutions of one spin-scale group of cases."""
    spin_scale = request.param
    rng = np.random.default_rng(20240611 + fj.aerodynamics.SPIN_SCALES.index(spin_scale))
    cases = _cases(spin_scale, rng)
    trajectories = _simulate_batch(cases, spin_scale)
    # The reference's own grid (the package's rows after a failed solve are inf).
    ts = np.linspace(0.0, T_END, round(T_END / DT) + 1)
    results = []
    for k, (label, y0, coefficients, disc, env) in enumerate(cases):
        status = fj.simulation.status_name(trajectories.status[k])
        assert status == "reached_t_end", f"{label}: the package's solve ended with {status}"
        np.testing.assert_allclose(trajectories.ts[k], ts, rtol=0, atol=1e-15)
        ys = np.asarray(trajectories.ys[k])
        reference = ref.solve(y0, ts, coefficients, disc, env, spin_scale, rtol=TOL, atol=TOL)
        results.append((label, int(trajectories.status[k]), ys, reference, disc, env))
    return results


def test_cases_are_valid_flights(group):
    for label, status, ys, *_ in group:
        # also checked in the fixture
        assert fj.simulation.status_name(status) == "reached_t_end", label
        assert ys.shape == (round(T_END / DT) + 1, 12), label
        # Well away from the Euler singularity (|θ| = π/2 ≈ 1.57), so that the
        # package's 1-2-3 equations are well conditioned over the whole flight.
        assert np.max(np.abs(ys[:, 7])) < 1.2, label


def test_package_matches_reference(group):
    for label, _, ys, reference, *_ in group:
        package = ref.observables_from_euler_states(ys)
        for quantity in QUANTITIES:
            scale = max(1.0, float(np.max(np.abs(reference[quantity]))))
            error = float(np.max(np.abs(package[quantity] - reference[quantity])))
            assert error <= AGREEMENT * scale, f"{label} {quantity}: error {error:.3g}"


def test_cases_are_not_trivial(group):
    """The flights exercise the model: the aerodynamics change the motion by far
    more than the agreement tolerance (compared with a ballistic, torque-free
    rigid body through the reference model)."""
    for label, _, ys, reference, disc, env in group:
        ballistic = ref.solve(
            ys[0],
            np.linspace(0.0, T_END, ys.shape[0]),
            dict.fromkeys(fj.aerodynamics.COEFFICIENT_NAMES, 0.0),
            disc,
            env,
            "none",
            rtol=1e-9,
            atol=1e-9,
        )
        for quantity in ("position", "omega"):
            difference = np.max(np.abs(ballistic[quantity] - reference[quantity]))
            assert difference > 1e3 * AGREEMENT, f"{label} {quantity}"


# --- Euler kinematics ---------------------------------------------------------


def _R_NC_jnp(phi, theta, gamma):
    def rx(a):
        c, s = jnp.cos(a), jnp.sin(a)
        return jnp.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])

    def ry(a):
        c, s = jnp.cos(a), jnp.sin(a)
        return jnp.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])

    def rz(a):
        c, s = jnp.cos(a), jnp.sin(a)
        return jnp.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    return rx(phi) @ ry(theta) @ rz(gamma)


def _vee(S):
    return jnp.array([S[2, 1], S[0, 2], S[1, 0]])


EULER_SAMPLES = np.random.default_rng(7).uniform(
    [-3.0, -1.4, -np.pi, -20.0, -20.0, -60.0], [3.0, 1.4, np.pi, 20.0, 20.0, 60.0], (8, 6)
)


@jax.jit
def _angular_velocities(angles, rates):
    """Attitude R_NC, Ω from vee(R^T dR/dt) (dR/dt by jax.jacfwd), the skew
    matrix R^T dR/dt itself, and Ω from conventions.md's formula."""
    phi, theta, gamma = angles
    phi_dot, theta_dot, gamma_dot = rates
    R = _R_NC_jnp(phi, theta, gamma)
    dR = jax.jacfwd(lambda t: _R_NC_jnp(*(angles + t * rates)))(0.0)
    skew = R.T @ dR
    # conventions.md: ω = φ' cosθ b1 + θ' b2 + (φ' sinθ + γ') b3 (B components);
    # C is B rotated by γ about b3.
    omega_B = jnp.array([phi_dot * jnp.cos(theta), theta_dot, phi_dot * jnp.sin(theta) + gamma_dot])
    c, s = jnp.cos(gamma), jnp.sin(gamma)
    R3 = jnp.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return R, _vee(skew), skew, R3.T @ omega_B


@pytest.mark.parametrize("sample", EULER_SAMPLES)
def test_euler_kinematics(sample):
    """ω from (φ, θ, γ, rates) as in conventions.md equals the angular velocity of
    R_NC(t): Ω = vee(R^T dR/dt), with dR/dt from jax.jacfwd."""
    R, Omega_C, skew, Omega_conventions = _angular_velocities(
        jnp.asarray(sample[:3]), jnp.asarray(sample[3:])
    )
    # R^T dR/dt of a rotation is skew-symmetric (to rounding).
    np.testing.assert_allclose(skew, -skew.T, atol=1e-12)
    # Rates up to 60 rad/s: 1e-12 is a few ulps of the products.
    np.testing.assert_allclose(Omega_conventions, Omega_C, atol=1e-12)

    # The reference model's own conversions agree with the same derivative.
    np.testing.assert_allclose(ref.omega_body_from_euler_rates(*sample), Omega_C, atol=1e-12)
    R_np = ref.attitude_matrix(*sample[:3])
    np.testing.assert_allclose(R_np, R, atol=1e-15)
    phi_dot, gamma_dot = ref.euler_spin_rates(R_np, R_np @ np.asarray(Omega_C))
    # Dividing by cos θ ≥ cos 1.4 ≈ 0.17 costs a factor of a few in rounding.
    np.testing.assert_allclose([phi_dot, gamma_dot], sample[[3, 5]], atol=1e-11)


def test_euler_kinematics_detects_a_wrong_formula():
    """The check above can fail: the paper's ω with the b3 term's sign of φ' sinθ
    flipped disagrees with the derivative of R_NC at a generic attitude."""
    sample = EULER_SAMPLES[0]
    _, Omega_C, _, Omega_conventions = _angular_velocities(
        jnp.asarray(sample[:3]), jnp.asarray(sample[3:])
    )
    phi_dot, theta = sample[3], sample[1]
    wrong = np.asarray(Omega_conventions) - 2 * phi_dot * np.sin(theta) * np.eye(3)[2]
    assert np.max(np.abs(wrong - np.asarray(Omega_C))) > 1e-3


# Attitudes the Euler-angle equations could not fly: no spin, a disc tumbling end
# over end through θ = ±π/2, and upside-down releases (one on the cos θ < 0
# branch of the reported Euler set).  C_Rγ is zero here: its γ' (the paper's Euler
# rate) is itself undefined where cos θ = 0, in the reference as in the package.
_ATTITUDE_COEFFICIENTS = {
    **{n: v for n, v in fj.paper_flight("bffl8").reconstructed.as_dict().items()
       if n in fj.aerodynamics.COEFFICIENT_NAMES},
    "C_Rg": 0.0,
}  # fmt: skip
_BFFL8_STATE = np.asarray(fj.paper_flight("bffl8").state0.to_array())
ATTITUDE_CASES = {
    "zero_spin": _BFFL8_STATE * np.r_[np.ones(9), 0.0, 0.0, 0.0],
    "tumble_through_theta_90": np.r_[_BFFL8_STATE[:9], 0.0, -40.0, -5.0],
    "upside_down_roll": np.r_[_BFFL8_STATE[:6], np.pi, 0.1, 0.0, 1.0, -2.0, -40.0],
    "upside_down_theta": np.r_[_BFFL8_STATE[:6], 0.2, np.pi - 0.15, 0.5, 1.0, 2.0, 40.0],
}


@pytest.fixture(scope="module")
def attitude_group():
    """Package and reference solutions of the attitude cases (one vmapped solve)."""
    cases = [
        (label, y0, _ATTITUDE_COEFFICIENTS, _disc_dict(fj.Disc()), _env_dict(fj.Environment()))
        for label, y0 in ATTITUDE_CASES.items()
    ]
    trajectories = _simulate_batch(cases, "none")
    ts = np.linspace(0.0, T_END, round(T_END / DT) + 1)
    out = []
    for k, (label, y0, coefficients, disc, env) in enumerate(cases):
        assert fj.simulation.status_name(trajectories.status[k]) == "reached_t_end", label
        reference = ref.solve(y0, ts, coefficients, disc, env, "none", rtol=TOL, atol=TOL)
        out.append((label, np.asarray(trajectories.ys[k]), reference))
    return out


def test_new_attitudes_match_reference(attitude_group):
    for label, ys, reference in attitude_group:
        package = ref.observables_from_euler_states(ys)
        for quantity in QUANTITIES:
            scale = max(1.0, float(np.max(np.abs(reference[quantity]))))
            error = float(np.max(np.abs(package[quantity] - reference[quantity])))
            assert error <= AGREEMENT * scale, f"{label} {quantity}: error {error:.3g}"


def test_new_attitudes_reach_what_they_claim(attitude_group):
    """The cases do fly the attitudes they are named for (from the reference)."""
    axes = {label: reference["attitude"][:, :, 2] for label, _, reference in attitude_group}
    # The axis b3 passes within 10° of the horizontal n1 (θ = ±90°) while tumbling.
    assert np.max(np.abs(axes["tumble_through_theta_90"][:, 0])) > np.cos(np.radians(10))
    for label in ("upside_down_roll", "upside_down_theta"):
        assert axes[label][0, 2] < -0.9, label  # b3 points down at the release
    ys = {label: ys for label, ys, _ in attitude_group}
    assert np.all(np.cos(ys["upside_down_theta"][:, 7]) < 0)  # reported on its branch
    np.testing.assert_allclose(ys["upside_down_theta"][0], ATTITUDE_CASES["upside_down_theta"],
                               atol=1e-14)  # fmt: skip
