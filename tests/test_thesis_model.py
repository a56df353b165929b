"""The ``ultrastar`` presets against Hummel's 2003 thesis model, written in its own frame.

``thesis_field`` below is the model of the thesis' Appendix B ``discfltEOM.m``
(``CoefUsed = 1``, the linear coefficients), with the coefficients, disc and air of
its Appendix A ``simulate_flight.m``, as reproduced in the public repository
tomjmanuel/FrisbeeSim (files ``discfltEOM.m`` and ``simulate_flight_hummel.m``).
It is written from those equations, in the thesis' own axes and state, in NumPy,
and shares nothing with the package but the numbers it is given:

* N: x forward, y right, z **down**; gravity ``+m g n3``;
* the state ``(x, y, z, vx, vy, vz, φ, θ, φ', θ', γ', γ)`` with velocities in N;
* the non-spinning frame C, rows of ``T_c_N = [cθ sθsφ −sθcφ; 0 cφ sφ; sθ −cθsφ cθcφ]``,
  c3 through the underside of the disc; ω = (φ' cθ, θ', φ' sθ + γ') in C;
* α = atan(v·c3 / |v_p|) with v_p the velocity in the disc plane; lift
  ``C_L q A`` along ``−v̂ × ulat`` and drag ``C_D q A`` along ``−v̂``, with
  ``ulat = c3 × v̂_p`` (to the right), ``C_L = CLo + CLa α``,
  ``C_D = CDo + CDa (α − α_eq)²``, ``α_eq = −CLo/CLa``;
* moments ``q A d (sqrt(d/g) CRr r + CRp p) v̂_p`` (roll),
  ``q A d (CMo + CMa α + CMq q) ulat`` (pitch) and ``CNr r c3`` (spin, in N m), with
  the raw rates ``p = ω·v̂_p``, ``q = ω·ulat``, ``r = ω·c3`` [rad/s];
* Euler's equations in C solved for φ'', θ'', γ'' as the thesis writes them.

The package flies the same releases in its z-up frames.  The two are related by
the rotation by π about the forward axis: positions and velocities map as
(x, y, z) → (x, −y, −z), and the thesis' C frame is (b1, −b2, −b3) of the
package's B frame, so φ, θ, γ map to φ, −θ, −γ and their rates likewise.
"""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import euler_field
from scipy.integrate import solve_ivp

import frisbee_jax as fj
from frisbee_jax.aerodynamics import aero_body

# simulate_flight_hummel.m: the non-aerodynamic parameters ...
MASS, GRAVITY, AREA, RHO = 0.175, 9.7935, 0.057, 1.23
DIAMETER = 2.0 * math.sqrt(AREA / math.pi)
I_AXIAL, I_DIAMETRAL = 0.002352, 0.001219
# ... "THE seven COEFFICIENTS estimated from three flights" ...
SEVEN = {"CLo": 0.3331, "CLa": 1.9124, "CDo": 0.1769, "CDa": 0.685, "CMo": -0.0821,
         "CMa": 0.4338, "CRr": 0.00171}  # fmt: skip
# ... and "THE THREE ESTIMATED COEFFICIENTS": short (three) flights, long flight f2302.
THREE = {
    "ultrastar": {"CMq": -0.005, "CRp": -0.0055, "CNr": 0.0000071},
    "ultrastar-f2302": {"CMq": -1.44e-2, "CRp": -1.25e-2, "CNr": -3.41e-5},
}
PRESETS = tuple(THREE)

T_END = 4.0  # [s]: later than every landing below
TS = np.linspace(0.0, T_END, 81)  # [s]: the comparison grid
PACKAGE_TOL = 1e-10  # rtol = atol of the package's solve
REFERENCE_TOL = 1e-12  # rtol = atol of the reference's DOP853
# Agreement required, relative to the scale of each quantity (max(1, max |ref|)).
# Measured: landing points within 9e-12 m, positions 1e-11 m, angles 3e-11 rad,
# rates 2.3e-9 rad/s (of up to 60 rad/s), landing times 2e-12 s.  1e-8 leaves a wide
# margin for platforms and library versions, while any slip of the model (the
# previous preset's sqrt(d/g)-scaled dampings, a sign of a pitch term, the Table 2
# disc) moves these flights by 0.1 to 1 m.
AGREEMENT = 1e-8


def _release_thesis_common():
    """simulate_flight_hummel.m, "Common release conditions" in its "First set" x0:
    θ0 = 0.192, speed 14 m/s, flight-path angle 0.105, γ' = 50 rad/s, 1 m up."""
    theta0, speed0, beta0, gd = 0.192, 14.0, 0.105, 50.0
    vx, vz = speed0 * math.cos(beta0), -speed0 * math.sin(beta0)
    return np.array([0.001, 0.001, -1.0, vx, 0.0, vz, 0.0, theta0, 0.001, 0.001, gd, 0.0])


def _release_thesis_f2302():
    """simulate_flight_hummel.m, "the long flight f2302 estimated initial conditions"."""
    return np.array([-9.03e-01, -6.33e-01, -9.13e-01, 1.34e01, -4.11e-01, 1.12e-03,
                     -7.11e-02, 2.11e-01, -1.49e01, -1.48e00, 5.43e01, 5.03e00])  # fmt: skip


def _rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def thesis_from_package(y):
    """The thesis' state of the package's 12-state (module docstring)."""
    x, yy, z, u, v, w, phi, theta, gamma, phi_d, theta_d, gamma_d = np.asarray(y, float)
    v_N = _rot_x(phi) @ _rot_y(theta) @ np.array([u, v, w])
    return np.array([x, -yy, -z, v_N[0], -v_N[1], -v_N[2], phi, -theta,
                     phi_d, -theta_d, -gamma_d, -gamma])  # fmt: skip


def package_from_thesis(s):
    """The package's 12-state of the thesis' state (the inverse of the above)."""
    x, y, z, vx, vy, vz, phi, theta, phi_d, theta_d, gamma_d, gamma = np.asarray(s, float)
    phi, theta = phi, -theta
    u, v, w = (_rot_x(phi) @ _rot_y(theta)).T @ np.array([vx, -vy, -vz])
    return np.array([x, -y, -z, u, v, w, phi, theta, -gamma, phi_d, -theta_d, -gamma_d])


def _cross(a, b):
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def thesis_field(t, s, k):
    """The thesis' equations of motion (module docstring) for the coefficients ``k``."""
    vel = s[3:6]
    phi, theta, phi_d, theta_d, gamma_d = s[6], s[7], s[8], s[9], s[10]
    st, ct, sf, cf = math.sin(theta), math.cos(theta), math.sin(phi), math.cos(phi)
    T_c_N = np.array([[ct, st * sf, -st * cf], [0.0, cf, sf], [st, -ct * sf, ct * cf]])
    c3 = T_c_N[2]
    speed = math.sqrt(vel @ vel)
    v_c3 = vel @ c3
    v_p = vel - v_c3 * c3
    s_p = math.sqrt(v_p @ v_p)
    alpha = math.atan(v_c3 / s_p)
    qA = AREA * RHO * speed * speed / 2.0
    u_vel, u_p = vel / speed, v_p / s_p
    u_lat = _cross(c3, u_p)
    omega_N = T_c_N.T @ np.array([phi_d * ct, theta_d, phi_d * st + gamma_d])
    p, q, r = omega_N @ u_p, omega_N @ u_lat, omega_N @ c3

    C_L = k["CLo"] + k["CLa"] * alpha
    alpha_eq = -k["CLo"] / k["CLa"]
    C_D = k["CDo"] + k["CDa"] * (alpha - alpha_eq) ** 2
    C_M = k["CMo"] + k["CMa"] * alpha
    F = C_L * qA * (-_cross(u_vel, u_lat)) - C_D * qA * u_vel + np.array([0.0, 0.0, MASS * GRAVITY])
    M_roll = qA * DIAMETER * (math.sqrt(DIAMETER / GRAVITY) * k["CRr"] * r + k["CRp"] * p) * u_p
    M_pitch = qA * DIAMETER * (C_M + k["CMq"] * q) * u_lat
    M = T_c_N @ (M_roll + M_pitch) + np.array([0.0, 0.0, k["CNr"] * r])

    spin = phi_d * st + gamma_d
    phi_dd = (M[0] + 2.0 * I_DIAMETRAL * theta_d * phi_d * st - I_AXIAL * theta_d * spin) / (
        I_DIAMETRAL * ct
    )
    theta_dd = (M[1] + I_AXIAL * phi_d * ct * spin - I_DIAMETRAL * phi_d**2 * ct * st) / I_DIAMETRAL
    gamma_dd = (M[2] - I_AXIAL * (phi_dd * st + theta_d * phi_d * ct)) / I_AXIAL
    return np.array([*vel, *(F / MASS), phi_d, theta_d, phi_dd, theta_dd, gamma_dd, gamma_d])


def _ground(t, s, k):
    return s[2]  # the height is -z: the thesis' z reaches 0 from below


_ground.terminal = True
_ground.direction = 1.0


def solve_thesis(s0, k, ts):
    """The thesis model from ``s0`` to the ground: (states on ``ts`` up to the
    landing, landing time, landing state)."""
    sol = solve_ivp(thesis_field, (0.0, T_END), s0, method="DOP853", t_eval=ts, args=(k,),
                    events=_ground, rtol=REFERENCE_TOL, atol=REFERENCE_TOL)  # fmt: skip
    assert sol.status == 1 and len(sol.t_events[0]) == 1, sol.message
    return sol.y.T, float(sol.t_events[0][0]), sol.y_events[0][0]


def _releases():
    """(label, thesis state): two releases of the thesis' file, and two of ours."""
    flat_rhbh = fj.Throw(speed=14.0, launch_angle=0.1, nose=0.05, spin=-60.0, height=1.0)
    forehand = fj.Throw(speed=12.0, launch_angle=0.15, heading=0.3, nose=0.1, roll=0.3,
                        spin=45.0, height=1.5, phi_dot=1.0, theta_dot=-2.0)  # fmt: skip
    return [
        ("thesis-common", _release_thesis_common()),
        ("thesis-f2302", _release_thesis_f2302()),
        ("flat-rhbh", thesis_from_package(flat_rhbh.to_state().to_array())),
        ("hyzer-rhfh", thesis_from_package(forehand.to_state().to_array())),
    ]


def _preset(name):
    p = fj.disc_preset(name)
    return p.coefficients, p.disc


def _coefficients(name):
    return {**SEVEN, **THREE[name]}


@pytest.fixture(scope="module")
def flights():
    """Every release with both presets: the package (one vmapped solve) and the
    thesis model, as ``{(preset, release): (package, reference)}`` of
    ``(grid states, landing time, landing state)`` in the thesis' variables."""
    cases = [(name, label, s0) for name in PRESETS for label, s0 in _releases()]
    ts = TS
    y0 = jnp.asarray(np.stack([package_from_thesis(s0) for _, _, s0 in cases]))
    models = [_preset(name) for name, _, _ in cases]
    coefficients = jax.tree.map(lambda *xs: jnp.stack(xs), *[m[0] for m in models])
    discs = jax.tree.map(lambda *xs: jnp.stack(xs), *[m[1] for m in models])

    def one(y0, coefficients, disc):
        return fj.simulate(y0, coefficients, disc, fj.Environment(), ts=ts, t_end=T_END,
                           rtol=PACKAGE_TOL, atol=PACKAGE_TOL)  # fmt: skip

    trajectories = jax.vmap(one)(y0, coefficients, discs)
    results = {}
    for i, (name, label, s0) in enumerate(cases):
        assert fj.simulation.status_name(trajectories.status[i]) == "landed", (name, label)
        reference = solve_thesis(s0, _coefficients(name), ts)
        n = reference[0].shape[0]
        ys = np.asarray(trajectories.ys[i])
        assert np.all(np.isfinite(ys[:n])) and not np.any(np.isfinite(ys[n:]))
        package = (
            np.stack([thesis_from_package(y) for y in ys[:n]]),
            float(trajectories.t_final[i]),
            thesis_from_package(trajectories.y_final[i]),
        )
        results[name, label] = (package, reference)
    return results


def test_presets_hold_the_thesis_disc_and_air():
    env = fj.Environment()
    assert (float(env.air_density), float(env.gravity)) == (RHO, GRAVITY)
    for name in PRESETS:
        disc = fj.disc_preset(name).disc
        assert (float(disc.mass), float(disc.I_axial), float(disc.I_diametral)) == (
            MASS, I_AXIAL, I_DIAMETRAL,
        )  # fmt: skip
        assert float(disc.area) == AREA and float(disc.diameter) == pytest.approx(DIAMETER, 1e-15)


def test_vector_field_is_the_thesis_field():
    """Pointwise, at every release and at a tilted, wobbling state: the package's
    12-state field, carried into the thesis' variables, is the thesis' field."""
    states = [s for _, s in _releases()]
    states.append(np.array([1.0, 2.0, -1.5, 9.0, 2.0, 1.5, 0.4, -0.3, 3.0, -4.0, 40.0, 1.0]))

    @jax.jit
    def field(y, coefficients, disc):
        dy = euler_field(0.0, y, (coefficients, disc, fj.Environment()))
        return jax.jvp(_thesis_from_package_jnp, (y,), (dy,))[1]

    for name in PRESETS:
        coefficients, disc = _preset(name)
        for s in states:
            ds = field(jnp.asarray(package_from_thesis(s)), coefficients, disc)
            expected = thesis_field(0.0, s, _coefficients(name))
            scale = np.maximum(1.0, np.abs(expected))
            np.testing.assert_array_less(np.abs(np.asarray(ds) - expected) / scale, 1e-12)


def _thesis_from_package_jnp(y):
    """:func:`thesis_from_package` in JAX, to carry derivatives across."""
    x, yy, z, u, v, w, phi, theta, gamma, phi_d, theta_d, gamma_d = y
    cf, sf, ct, st = jnp.cos(phi), jnp.sin(phi), jnp.cos(theta), jnp.sin(theta)
    v_N = jnp.stack([ct * u + st * w, sf * st * u + cf * v - sf * ct * w,
                     -cf * st * u + sf * v + cf * ct * w])  # fmt: skip
    return jnp.stack([x, -yy, -z, v_N[0], -v_N[1], -v_N[2], phi, -theta,
                      phi_d, -theta_d, -gamma_d, -gamma])  # fmt: skip


def test_flights_match_the_thesis_model(flights):
    """Landing times, landing states and the whole flights agree to 1e-8."""
    for (name, label), (package, reference) in flights.items():
        (ys, t_land, y_land), (ys_ref, t_ref, y_ref) = package, reference
        assert abs(t_land - t_ref) <= AGREEMENT * max(1.0, t_ref), (name, label)
        # Positions [m], velocities [m/s], φ and θ, rates [rad/s], γ [rad].
        for part in (slice(0, 3), slice(3, 6), slice(6, 8), slice(8, 11), slice(11, 12)):
            scale = max(1.0, float(np.max(np.abs(ys_ref[:, part]))))
            error = max(float(np.max(np.abs(ys[:, part] - ys_ref[:, part]))),
                        float(np.max(np.abs(y_land[part] - y_ref[part]))))  # fmt: skip
            assert error <= AGREEMENT * scale, (name, label, part, error)
        # The landing point itself.
        assert np.max(np.abs(y_land[:2] - y_ref[:2])) <= AGREEMENT, (name, label)


def test_flights_are_not_trivial(flights):
    """The releases fly (1.4 to 4 s) and the two damping sets fly them differently by
    far more than the agreement: the comparison tests the dampings."""
    for label, _ in _releases():
        short = flights["ultrastar", label][1]
        long = flights["ultrastar-f2302", label][1]
        assert 1.0 < short[1] < T_END and 1.0 < long[1] < T_END, label
        assert np.max(np.abs(short[2][:2] - long[2][:2])) > 0.05, label


def test_spin_follows_the_spin_down_moment_exactly(flights):
    """The spin obeys I_a ω3' = CNr ω3 (no dynamic pressure): ω3(t) = ω3(0) exp(CNr
    t / I_a) in the thesis' axes.  The thesis' short-flight CNr (+7.1e-6) spins the
    disc **up**, by 0.3 % per second; the long flight's (−3.41e-5) slows it."""
    for (name, label), (package, _) in flights.items():
        ys, t_land, y_land = package
        t = TS[: ys.shape[0]]
        spin = ys[:, 8] * np.sin(ys[:, 7]) + ys[:, 10]  # r = ω·c3 = φ' sin θ + γ'
        expected = spin[0] * np.exp(THREE[name]["CNr"] * t / I_AXIAL)
        np.testing.assert_allclose(spin, expected, rtol=1e-9)
        change = spin[-1] / spin[0] - 1.0
        assert (change > 0) if name == "ultrastar" else (change < 0), (name, label)


def test_damping_scale_none_is_the_rate_in_rad_per_s():
    """``damping_scale="none"`` is the sqrt(d/g) form with the coefficients divided
    by sqrt(d/g), pointwise in aero_body."""
    coefficients, disc = _preset("ultrastar")
    env = fj.Environment()
    tau = math.sqrt(float(disc.diameter) / float(env.gravity))
    scaled = _replace(coefficients, C_Rp=coefficients.C_Rp / tau,
                         C_Mq=coefficients.C_Mq / tau, damping_scale="sqrt(d/g)")  # fmt: skip
    rng = np.random.default_rng(7)
    for _ in range(5):
        v_air, omega = rng.normal(size=3) * 8.0, rng.normal(size=3) * 5.0
        a = aero_body(jnp.asarray(v_air), jnp.asarray(omega), omega[2], coefficients, disc, env)
        b = aero_body(jnp.asarray(v_air), jnp.asarray(omega), omega[2], scaled, disc, env)
        np.testing.assert_allclose(np.asarray(a[1]), np.asarray(b[1]), rtol=1e-13, atol=1e-15)


def _replace(coefficients, **changes):
    """``coefficients`` with some values or options changed."""
    values = {**coefficients.as_dict(), **coefficients.options()}
    return fj.Coefficients(**{**values, **changes})


def test_gravity_check_follows_damping_scale():
    # On rates in rad/s the dampings need no g; on sqrt(d/g)-scaled rates they do.
    y0 = fj.Throw().to_state().to_array()
    raw = fj.Coefficients(0.3, 1.9, 0.18, 0.7, -0.4, 0.0, 0.0, 0.0, C_Rp=0.005,
                          damping_scale="none")  # fmt: skip
    flat = fj.Environment(gravity=0.0)
    traj = fj.simulate(y0, raw, environment=flat, t_end=0.2, dt=None, ground=False)
    assert fj.simulation.status_name(traj.status) == "reached_t_end"
    with pytest.raises(ValueError, match="C_Rp \\(on the rate scaled by sqrt\\(d/g\\)"):
        fj.simulate(y0, _replace(raw, damping_scale="sqrt(d/g)"), environment=flat,
                    t_end=0.2, dt=None, ground=False)  # fmt: skip
    statuses = jax.vmap(
        lambda c: fj.simulate(y0, c, environment=flat, t_end=0.2, dt=None, ground=False).status
    )
    for c, expected in ((raw, "reached_t_end"), (_replace(raw, damping_scale="sqrt(d/g)"),
                                                 "invalid_input")):  # fmt: skip
        batch = jax.tree.map(lambda x: jnp.stack([x, x]), c)
        assert [fj.simulation.status_name(s) for s in statuses(batch)] == [expected] * 2
