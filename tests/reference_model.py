"""An independent reference formulation of the Hubbard & Hummel Frisbee model.

This module shares no code with ``frisbee_jax``: it is NumPy and SciPy only, and
it describes the same physics in a different form, so that an error in the
package's Euler-angle equations of motion cannot be repeated here.

* State ``z = (r, v, q, Ω)``: inertial position ``r`` and velocity ``v`` (N
  components, z up), the unit quaternion ``q = (q0, q1, q2, q3)`` (scalar first)
  of the attitude of the body frame C in N, and the body angular velocity ``Ω``
  in C components.
* Newton's law in N, ``m v' = F_aero − m g n3``; Euler's rigid-body equations in
  C, ``I Ω' = M_C − Ω × I Ω`` with ``I = diag(I_d, I_d, I_a)``; quaternion
  kinematics ``q' = q ⊗ (0, Ω) / 2``.
* The aerodynamics in vector form (``shared/conventions.md``): with the disc axis
  ``b3 = R_NC e3``, the in-plane velocity direction ``d1 = (v − (v·b3) b3)/s``,
  ``d2 = b3 × d1``, the angle of attack ``α = atan2(−v·b3, s)``, lift
  ``q A C_l`` along ``v̂ × d2`` (perpendicular to v in the d1–b3 plane, upward
  for a flat disc) and drag ``q A C_d`` along ``−v̂``; moments
  ``M1 d1 + M2 d2 + M3 b3`` with ``M1 = q A d (C_Rγ σ γ' − C_Mα' ω·d1)``,
  ``M2 = q A d (C_Mα α − C_Mα' ω·d2)``, ``M3 = −C_Nr ω·b3``.
* The damping is written literally as ``−C_Mα' (ω·d1) d1 − C_Mα' (ω·d2) d2``;
  the package evaluates it as ``−C_Mα'`` times the in-plane part of ω, which is
  the same for s > 0.  This model needs s > 0 (d1 is undefined at s = 0).
* ``γ'`` (the spin relative to the non-spinning frame B) is not a state here; it
  is recovered from the attitude and ``ω``: B is spanned by ``b3``,
  ``b2 = (b3 × n1)/cos θ`` and ``b1 = b2 × b3``, with ``sin θ = b3·n1``; solving
  ``ω = φ' n1 + θ' b2 + γ' b3`` (each Euler rate about its own rotation axis)
  gives ``φ' = ω·b1 / cos θ`` and ``γ' = ω·b3 − φ' sin θ``.

The conversion of the package's 12-state (Euler angles and rates) to this state
and back to inertial observables is done here as well, from the definitions of
the frames only (``R_NC = R1(φ) R2(θ) R3(γ)``).
"""

import numpy as np
from scipy.integrate import solve_ivp

E1, E2, E3 = np.eye(3)


def cross(a, b):
    """``a × b`` of two 3-vectors (``np.cross`` is slow on small arrays)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def norm(a):
    """Euclidean norm of a 3-vector."""
    return np.sqrt(a @ a)


def rot_x(a):
    """Active rotation by ``a`` [rad] about the first axis."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a):
    """Active rotation by ``a`` [rad] about the second axis."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a):
    """Active rotation by ``a`` [rad] about the third axis."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def quat_mul(p, q):
    """Hamilton product ``p ⊗ q`` (scalar first)."""
    p0, pv = p[0], p[1:]
    q0, qv = q[0], q[1:]
    return np.concatenate([[p0 * q0 - pv @ qv], p0 * qv + q0 * pv + cross(pv, qv)])


def quat_about(axis, angle):
    """The unit quaternion of a rotation by ``angle`` [rad] about the unit ``axis``."""
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * np.asarray(axis, float)])


def quat_to_matrix(q):
    """Rotation matrix of the (normalised) quaternion ``q``: C components → N."""
    q0, q1, q2, q3 = q / norm(q)
    return np.array(
        [
            [1 - 2 * (q2 * q2 + q3 * q3), 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)],
            [2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1 * q1 + q3 * q3), 2 * (q2 * q3 - q0 * q1)],
            [2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1 * q1 + q2 * q2)],
        ]
    )


def attitude_matrix(phi, theta, gamma):
    """``R_NC = R1(φ) R2(θ) R3(γ)`` of the 1-2-3 Euler set."""
    return rot_x(phi) @ rot_y(theta) @ rot_z(gamma)


def omega_body_from_euler_rates(phi, theta, gamma, phi_dot, theta_dot, gamma_dot):
    """Body angular velocity Ω (C components) [rad/s] from the Euler angles and rates.

    Each rate is about its own rotation axis: ``ω = φ' n1 + θ' a2 + γ' c3``, with
    each axis expressed in C through the partial rotations (no use of the
    conventions' component formula).
    """
    R_NC = attitude_matrix(phi, theta, gamma)
    n1_C = R_NC.T @ E1
    a2_C = (rot_y(theta) @ rot_z(gamma)).T @ E2
    return phi_dot * n1_C + theta_dot * a2_C + gamma_dot * E3


def euler_spin_rates(R_NC, omega_N):
    """``(φ', γ')`` [rad/s] from the attitude and the inertial angular velocity.

    See the module docstring: B is rebuilt from ``b3`` and ``n1``.  Needs
    ``|θ| < π/2``.
    """
    b3 = R_NC[:, 2]
    sin_theta = b3 @ E1
    b2_scaled = cross(b3, E1)  # = cos θ b2
    cos_theta = norm(b2_scaled)
    b2 = b2_scaled / cos_theta
    b1 = cross(b2, b3)
    phi_dot = (omega_N @ b1) / cos_theta
    gamma_dot = omega_N @ b3 - phi_dot * sin_theta
    return phi_dot, gamma_dot


def aero_force_moment(R_NC, v, omega_N, coefficients, disc, environment, spin_scale):
    """Aerodynamic force [N] and moment [N m], both in N components.

    Args:
        R_NC: attitude matrix (C components → N).
        v: inertial velocity of the centre of mass [m/s] (needs an in-plane part).
        omega_N: inertial angular velocity [rad/s], N components.
        coefficients: dict of ``C_lo, C_la, C_do, C_da, C_Ma, C_Ma_dot, C_Rg, C_Nr``.
        disc: dict of ``mass, I_axial, I_diametral, diameter, area``.
        environment: dict of ``air_density, gravity``.
        spin_scale: ``"none"`` (σ = 1) or ``"sqrt(d/g)"``.
    """
    c = coefficients
    rho, A, d = environment["air_density"], disc["area"], disc["diameter"]
    b3 = R_NC[:, 2]
    v_axial = v @ b3
    v_plane = v - v_axial * b3
    s = norm(v_plane)
    V = norm(v)
    d1 = v_plane / s
    d2 = cross(b3, d1)
    v_hat = v / V
    alpha = np.arctan2(-v_axial, s)
    q_dyn = 0.5 * rho * V * V
    C_l = c["C_lo"] + c["C_la"] * alpha
    C_d = c["C_do"] + c["C_da"] * alpha**2
    force = q_dyn * A * (C_l * cross(v_hat, d2) - C_d * v_hat)

    sigma = 1.0 if spin_scale == "none" else np.sqrt(d / environment["gravity"])
    _, gamma_dot = euler_spin_rates(R_NC, omega_N)
    qAd = q_dyn * A * d
    M1 = qAd * (c["C_Rg"] * sigma * gamma_dot - c["C_Ma_dot"] * (omega_N @ d1))
    M2 = qAd * (c["C_Ma"] * alpha - c["C_Ma_dot"] * (omega_N @ d2))
    M3 = -c["C_Nr"] * (omega_N @ b3)
    return force, M1 * d1 + M2 * d2 + M3 * b3


def rhs(t, z, coefficients, disc, environment, spin_scale):
    """``dz/dt`` of the state ``z = (r, v, q, Ω)``."""
    del t
    v, q, Omega = z[3:6], z[6:10], z[10:13]
    R_NC = quat_to_matrix(q)
    force, moment_N = aero_force_moment(
        R_NC, v, R_NC @ Omega, coefficients, disc, environment, spin_scale
    )
    m, g = disc["mass"], environment["gravity"]
    inertia = np.array([disc["I_diametral"], disc["I_diametral"], disc["I_axial"]])
    dv = force / m - g * E3
    dq = 0.5 * quat_mul(q, np.concatenate([[0.0], Omega]))
    dOmega = (R_NC.T @ moment_N - cross(Omega, inertia * Omega)) / inertia
    return np.concatenate([v, dv, dq, dOmega])


def initial_state(y0):
    """The reference state ``z`` of the package's 12-state ``y0``.

    ``y0 = (x, y, z, u, v, w, φ, θ, γ, φ', θ', γ')`` with ``(u, v, w)`` the
    velocity in B, ``T = R1(φ) R2(θ)`` mapping B to N.
    """
    x, y, z, u, v, w, phi, theta, gamma, phi_dot, theta_dot, gamma_dot = np.asarray(y0, float)
    v_N = rot_x(phi) @ rot_y(theta) @ np.array([u, v, w])
    q = quat_mul(quat_mul(quat_about(E1, phi), quat_about(E2, theta)), quat_about(E3, gamma))
    Omega = omega_body_from_euler_rates(phi, theta, gamma, phi_dot, theta_dot, gamma_dot)
    return np.concatenate([[x, y, z], v_N, q, Omega])


def solve(y0, ts, coefficients, disc, environment, spin_scale, rtol=1e-12, atol=1e-12):
    """Integrates the reference model with SciPy's DOP853 and returns observables.

    Returns:
        dict of arrays on ``ts``: ``position`` (n, 3) [m], ``velocity`` (n, 3)
        [m/s], ``attitude`` (n, 3, 3) (R_NC), ``omega`` (n, 3) [rad/s], the last
        three in N components.
    """
    ts = np.asarray(ts, float)
    sol = solve_ivp(
        rhs,
        (ts[0], ts[-1]),
        initial_state(y0),
        method="DOP853",
        t_eval=ts,
        rtol=rtol,
        atol=atol,
        args=(coefficients, disc, environment, spin_scale),
    )
    if not sol.success:
        raise RuntimeError(f"reference solve failed: {sol.message}")
    zs = sol.y.T
    attitude = np.stack([quat_to_matrix(z[6:10]) for z in zs])
    omega = np.einsum("nij,nj->ni", attitude, zs[:, 10:13])
    return {"position": zs[:, 0:3], "velocity": zs[:, 3:6], "attitude": attitude, "omega": omega}


def observables_from_euler_states(ys):
    """The observables of :func:`solve` from the package's 12-states ``ys`` (n, 12).

    Velocity ``T(φ, θ) (u, v, w)``, attitude ``R1(φ) R2(θ) R3(γ)`` and the
    inertial angular velocity ``R_NC Ω`` with Ω from the Euler rates.
    """
    ys = np.asarray(ys, float)
    out = {"position": ys[:, 0:3], "velocity": [], "attitude": [], "omega": []}
    for y in ys:
        phi, theta, gamma = y[6:9]
        R_NC = attitude_matrix(phi, theta, gamma)
        out["velocity"].append(rot_x(phi) @ rot_y(theta) @ y[3:6])
        out["attitude"].append(R_NC)
        out["omega"].append(R_NC @ omega_body_from_euler_rates(*y[6:12]))
    return {k: np.asarray(v) for k, v in out.items()}
