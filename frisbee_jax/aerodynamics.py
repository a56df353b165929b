"""Aerodynamic forces and moments of the Hubbard & Hummel model.

Everything here is a pure function of one unbatched state; there is no solver
knowledge.  The derivation and every deviation from the printed paper are in
``design/equations.md``; the conventions are ``shared/conventions.md``.

With ``s = sqrt(u² + v²)``, ``V = |v|``, ``β = atan2(v, u)`` and the D frame
``d1 = (cos β, sin β, 0)_B``, ``d2 = d3 × d1``, ``d3 = b3``:

* angle of attack ``α = atan2(−w, s)`` (positive when the air meets the underside);
* ``q = ρ V² / 2``, ``C_l = C_lo + C_lα α``, ``C_d = C_do + C_dα α²``;
* lift ``L = q A C_l`` perpendicular to v in the d1–d3 plane, drag ``D = q A C_d``
  along −v, so that ``F_D = (L sin α − D cos α) d1 + (L cos α + D sin α) d3``;
* ``M1 = q A d (C_Rγ σ γ' − C_Mα' p_d)``, ``M2 = q A d (C_Mα α − C_Mα' q_d)``,
  ``M3 = −C_Nr ω3``, where ``p_d = ω·d1``, ``q_d = ω·d2`` and ``ω3 = φ' sin θ + γ'``
  (``−q_d`` is the nose-up pitch rate α' of the paper's C_Mα' α' term).

Because ``sin α = −w/V`` and ``cos α = s/V``, the force is evaluated as
``F_D = (ρ A V / 2) (−C_l w − C_d s, 0, C_l s − C_d w)``, which needs no
trigonometry of α and vanishes like V² (with a zero gradient) as V → 0.  Where
a direction is undefined (s = 0 or V = 0) a finite fallback is used (see
:func:`aero_quantities`) so that values and gradients stay finite.
"""

from typing import Literal

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from .parameters import Disc, Environment

__all__ = [
    "Coefficients",
    "SPIN_SCALES",
    "AeroQuantities",
    "aero_quantities",
    "aero_forces_moments",
]

SPIN_SCALES: tuple[str, ...] = ("none", "sqrt(d/g)")
"""Allowed values of :attr:`Coefficients.spin_scale`."""

COEFFICIENT_NAMES: tuple[str, ...] = (
    "C_lo", "C_la", "C_do", "C_da", "C_Ma", "C_Ma_dot", "C_Rg", "C_Nr",
)  # fmt: skip
"""The eight aerodynamic coefficients, in the order of the paper's Table 1."""

# Below this squared speed [m²/s²] a direction (β or α) is taken as undefined.
_TINY_SPEED2 = 1e-20


class Coefficients(eqx.Module):
    """The paper's eight aerodynamic coefficients (Table 1) and the spin scaling.

    Attributes:
        C_lo: lift coefficient at zero angle of attack, C_lo [-].
        C_la: lift slope, C_lα [1/rad].
        C_do: drag coefficient at zero angle of attack, C_do [-].
        C_da: quadratic drag coefficient, C_dα [1/rad²].
        C_Ma: pitching-moment slope, C_Mα [1/rad]; positive M2 is nose-down.
        C_Ma_dot: pitch and roll damping, the paper's C_Mα' [s]; positive damps.
        C_Rg: spin ("rolling Magnus") roll moment, C_Rγ [s].
        C_Nr: spin-down coefficient, C_Nr [N m s]; positive slows the spin.
        spin_scale: static model option for the spin rate in the C_Rγ term:
            ``"none"`` uses γ' as printed (σ = 1); ``"sqrt(d/g)"`` multiplies it by
            σ = sqrt(d/g) [s], the nondimensionalisation of Hummel's later work
            (part of the *hypothetical* section-4 reconstruction, see ``presets``).
    """

    C_lo: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    C_la: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    C_do: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    C_da: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    C_Ma: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    C_Ma_dot: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    C_Rg: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    C_Nr: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    spin_scale: Literal["none", "sqrt(d/g)"] = eqx.field(default="none", static=True)

    def __check_init__(self):
        if self.spin_scale not in SPIN_SCALES:
            raise ValueError(f"spin_scale must be one of {SPIN_SCALES}, got {self.spin_scale!r}")

    @classmethod
    def zero(cls, dtype=None) -> "Coefficients":
        """All coefficients zero: no aerodynamic force or moment (a ballistic disc)."""
        z = jnp.zeros((), dtype)
        return cls(*(z for _ in COEFFICIENT_NAMES))

    def as_dict(self) -> dict[str, float]:
        """The eight coefficients as ``{name: float}`` (concrete values only)."""
        return {n: float(getattr(self, n)) for n in COEFFICIENT_NAMES}


def _safe_hypot(*xs: Float[Array, ""]) -> tuple[Float[Array, ""], Array]:
    """Euclidean norm with a zero (not NaN) gradient at the origin; also returns
    whether the norm is above the threshold at which directions are defined.
    Below that threshold (1e-10 m/s) the norm is taken as exactly zero."""
    r2 = sum(x * x for x in xs)
    ok = r2 > _TINY_SPEED2
    return jnp.where(ok, jnp.sqrt(jnp.where(ok, r2, 1.0)), 0.0), ok


class AeroQuantities(eqx.Module):
    """Air-relative kinematics of one state (all in the B/D frames).

    Attributes:
        speed: V = |v| [m/s].
        in_plane_speed: s = sqrt(u² + v²) [m/s].
        cos_beta, sin_beta: direction of d1 in the disc plane [-].
        alpha: angle of attack α [rad].
    """

    speed: Float[Array, ""]
    in_plane_speed: Float[Array, ""]
    cos_beta: Float[Array, ""]
    sin_beta: Float[Array, ""]
    alpha: Float[Array, ""]


def aero_quantities(u, v, w) -> AeroQuantities:
    """Speed, in-plane direction and angle of attack from the B-frame velocity [m/s].

    At s = 0 the in-plane direction d1 is undefined and ``cos_beta = sin_beta =
    0`` is returned, so that every term along d1 or d2 vanishes, as the disc's
    axial symmetry requires for air flowing along its axis.  At V = 0, α falls
    back to 0.  Both fallbacks are finite with finite (zero) gradients.
    """
    s, s_ok = _safe_hypot(u, v)
    V, V_ok = _safe_hypot(u, v, w)
    s_div = jnp.where(s_ok, s, 1.0)
    cos_beta = jnp.where(s_ok, u / s_div, 0.0)
    sin_beta = jnp.where(s_ok, v / s_div, 0.0)
    alpha = jnp.where(V_ok, jnp.arctan2(jnp.where(V_ok, -w, 0.0), jnp.where(V_ok, s, 1.0)), 0.0)
    return AeroQuantities(V, s, cos_beta, sin_beta, alpha)


def aero_forces_moments(
    state_vector: Float[Array, "12"],
    coefficients: Coefficients,
    disc: Disc,
    environment: Environment,
) -> tuple[Float[Array, "3"], Float[Array, "3"]]:
    """Aerodynamic force [N] and moment about the centre of mass [N m], in B.

    Args:
        state_vector: the 12-state ``(x, y, z, u, v, w, φ, θ, γ, φ', θ', γ')``.
        coefficients: the aerodynamic coefficients.
        disc: mass properties and size (only ``area`` and ``diameter`` are used).
        environment: air density (gravity enters only through ``spin_scale``).

    Returns:
        ``(F_B, M_B)``: force and moment components in the non-spinning frame B.
    """
    c = coefficients
    _, _, _, u, v, w, _, theta, _, phi_dot, theta_dot, gamma_dot = state_vector
    aq = aero_quantities(u, v, w)
    cb, sb, alpha, V, s = aq.cos_beta, aq.sin_beta, aq.alpha, aq.speed, aq.in_plane_speed
    rho, A, d = environment.air_density, disc.area, disc.diameter

    # Forces in D, written with sin α = −w/V and cos α = s/V (see module docstring).
    C_l = c.C_lo + c.C_la * alpha
    C_d = c.C_do + c.C_da * alpha**2
    k = 0.5 * rho * A * V
    F_d1 = k * (-C_l * w - C_d * s)
    F_d3 = k * (C_l * s - C_d * w)

    # Moments.  The damping term −C_Mα' (p_d d1 + q_d d2) is −C_Mα' times the
    # in-plane part of ω, whatever β is, so it is evaluated directly in B.
    omega1 = phi_dot * jnp.cos(theta)
    omega2 = theta_dot
    omega3 = phi_dot * jnp.sin(theta) + gamma_dot
    if c.spin_scale == "sqrt(d/g)":
        sigma = jnp.sqrt(d / environment.gravity)
    else:
        sigma = 1.0
    qAd = 0.5 * rho * V**2 * A * d
    M1 = qAd * c.C_Rg * sigma * gamma_dot  # about d1
    M2 = qAd * c.C_Ma * alpha  # about d2; positive is nose-down
    M_damp = -qAd * c.C_Ma_dot
    M3 = -c.C_Nr * omega3

    # T2 = R3(β) maps D components to B components.
    F_B = jnp.stack([F_d1 * cb, F_d1 * sb, F_d3])
    M_B = jnp.stack([M1 * cb - M2 * sb + M_damp * omega1, M1 * sb + M2 * cb + M_damp * omega2, M3])
    return F_B, M_B
