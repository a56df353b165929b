"""The equations of motion: a pure vector field ``f(t, y, args)`` for diffrax.

State ``y = (x, y, z, u, v, w, φ, θ, γ, φ', θ', γ')`` (see ``state.py``):
position in the inertial frame N (z up), velocity in the non-spinning frame B,
1-2-3 Euler angles and their rates.  With ``I = diag(I_d, I_d, I_a)``,
``ω_b = (φ' cos θ, θ', φ' sin θ)`` (the rate of B) and ``ω3 = φ' sin θ + γ'``,
Newton–Euler in B gives (derivation in ``design/equations.md``)::

    u' = F_b1/m − θ' w + φ' sinθ v
    v' = F_b2/m − φ' sinθ u + φ' cosθ w
    w' = F_b3/m − φ' cosθ v + θ' u
    φ'' = (M_b1 + 2 I_d φ' θ' sinθ − I_a θ' ω3) / (I_d cosθ)
    θ'' = (M_b2 − I_d φ'² sinθ cosθ + I_a φ' cosθ ω3) / I_d
    γ'' = M_b3 / I_a − φ'' sinθ − φ' θ' cosθ
    (x', y', z') = T(φ, θ) (u, v, w)

where F_b includes gravity ``m g (cosφ sinθ, −sinφ, −cosφ cosθ)``.  The Euler
set is singular at cos θ = 0; :func:`frisbee_jax.simulate` stops the solve
before that with the status ``euler_singularity``.
"""

import jax.numpy as jnp
from jaxtyping import Array, Float

from .aerodynamics import Coefficients, aero_forces_moments
from .parameters import Disc, Environment

__all__ = ["vector_field", "EULER_MARGIN"]

EULER_MARGIN = 1e-3
"""Where the 1-2-3 set is taken as singular: |cos θ| at or below this value
(θ within about 0.06° of ±90°)."""


def vector_field(
    t: Float[Array, ""],
    y: Float[Array, "12"],
    args: tuple[Coefficients, Disc, Environment],
) -> Float[Array, "12"]:
    """Time derivative of the 12-state.

    Args:
        t: time [s] (enters only through a time-dependent wind).
        y: the state vector.
        args: ``(coefficients, disc, environment)``.

    Returns:
        ``y'`` in the units of ``y`` per second.
    """
    coefficients, disc, env = args
    _, _, _, u, v, w, phi, theta, _, phi_dot, theta_dot, gamma_dot = y
    m, I_a, I_d, g = disc.mass, disc.I_axial, disc.I_diametral, env.gravity
    s_phi, c_phi = jnp.sin(phi), jnp.cos(phi)
    s_th, c_th = jnp.sin(theta), jnp.cos(theta)

    F_aero, M = aero_forces_moments(y, coefficients, disc, env, t)
    F = F_aero + m * g * jnp.stack([c_phi * s_th, -s_phi, -c_phi * c_th])

    omega3 = phi_dot * s_th + gamma_dot
    du = F[0] / m - theta_dot * w + phi_dot * s_th * v
    dv = F[1] / m - phi_dot * s_th * u + phi_dot * c_th * w
    dw = F[2] / m - phi_dot * c_th * v + theta_dot * u
    phi_dd = (M[0] + 2 * I_d * phi_dot * theta_dot * s_th - I_a * theta_dot * omega3) / (I_d * c_th)
    theta_dd = (M[1] - I_d * phi_dot**2 * s_th * c_th + I_a * phi_dot * c_th * omega3) / I_d
    gamma_dd = M[2] / I_a - phi_dd * s_th - phi_dot * theta_dot * c_th

    dx = u * c_th + w * s_th
    dy = u * s_th * s_phi + v * c_phi - w * c_th * s_phi
    dz = -u * s_th * c_phi + v * s_phi + w * c_th * c_phi
    return jnp.stack(
        [dx, dy, dz, du, dv, dw, phi_dot, theta_dot, gamma_dot, phi_dd, theta_dd, gamma_dd]
    )
