"""Aerodynamic forces and moments of the Hubbard & Hummel model.

Everything here is a pure function of one unbatched state; there is no solver
knowledge.  The derivation and every deviation from the printed paper are in
``design/equations.md``; the conventions are ``design/conventions.md``.

With ``s = sqrt(u² + v²)``, ``V = |v|``, ``β = atan2(v, u)`` and the D frame
``d1 = (cos β, sin β, 0)_B``, ``d2 = d3 × d1``, ``d3 = b3``:

* angle of attack ``α = atan2(−w, s)`` (positive when the air meets the underside);
* ``q = ρ V² / 2``, ``C_l = C_lo + C_lα α``, ``C_d = C_do + C_dα α²``;
* lift ``L = q A C_l`` perpendicular to v in the d1–d3 plane, drag ``D = q A C_d``
  along −v, so that ``F_D = (L sin α − D cos α) d1 + (L cos α + D sin α) d3``;
* ``M1 = q A d (C_Rγ σ γ' − C_Mα' p_d)``, ``M2 = q A d (C_Mα α − C_Mα' q_d)``,
  ``M3 = −C_Nr ω3``, where ``p_d = ω·d1``, ``q_d = ω·d2`` and ``ω3 = φ' sin θ + γ'``
  (``−q_d`` is the nose-up pitch rate α' of the paper's C_Mα' α' term).

The general model (``design/aerodynamics.md``) adds, with τ = sqrt(d/g):
``C_d = C_do + C_dα (α − α0)²`` (option), ``+ q A d C_M0`` in M2, the extra
dampings ``− q A d κ (C_Rp p_d)`` in M1 and ``− q A d κ (C_Mq q_d)`` in M2, with
κ = τ (on nondimensional rates) or κ = 1 (on the rates in rad/s, as in Hummel's
2003 thesis code; option ``damping_scale``), and the spin-down
``M3 = −q A d C_Nr τ ω3`` (option).  All velocities are relative to the air:
``v − W`` with the wind W of the environment.

Because ``sin α = −w/V`` and ``cos α = s/V``, the force is evaluated as
``F_D = (ρ A V / 2) (−C_l w − C_d s, 0, C_l s − C_d w)``, which needs no
trigonometry of α and vanishes like V² (with a zero gradient) as V → 0.  Where
a direction is undefined (s = 0 or V = 0) a finite fallback is used (see
:func:`aero_quantities`) so that values and gradients stay finite.
"""

from typing import Literal

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from ._arrays import as_float
from ._atan2 import atan2
from .frames import T_NB
from .parameters import Disc, Environment

__all__ = [
    "Coefficients",
    "SPIN_SCALES",
    "OPTIONS",
    "COEFFICIENT_NAMES",
    "GENERAL_COEFFICIENT_NAMES",
    "ALL_COEFFICIENT_NAMES",
    "AeroQuantities",
    "aero_quantities",
    "aero_body",
    "aero_forces_moments",
]

SPIN_SCALES: tuple[str, ...] = ("none", "sqrt(d/g)")
"""Allowed values of :attr:`Coefficients.spin_scale`."""

OPTIONS: dict[str, tuple[str, ...]] = {
    "spin_scale": SPIN_SCALES,
    "spin_down": ("paper", "dynamic_pressure"),
    "drag_min": ("zero_alpha", "zero_lift"),
    "magnus_rate": ("gamma_dot", "omega3"),
    "damping_scale": ("sqrt(d/g)", "none"),
}
"""The static model options of :class:`Coefficients` and their allowed values
(the first of each is the default)."""

COEFFICIENT_NAMES: tuple[str, ...] = (
    "C_lo", "C_la", "C_do", "C_da", "C_Ma", "C_Ma_dot", "C_Rg", "C_Nr",
)  # fmt: skip
"""The paper's eight aerodynamic coefficients, in the order of its Table 1."""

GENERAL_COEFFICIENT_NAMES: tuple[str, ...] = ("C_M0", "C_Rp", "C_Mq")
"""The terms the general model adds to the paper's (zero in the paper's model)."""

ALL_COEFFICIENT_NAMES: tuple[str, ...] = COEFFICIENT_NAMES + GENERAL_COEFFICIENT_NAMES
"""All coefficients, in field order."""

# Below this squared speed [m²/s²] a direction (β or α) is taken as undefined.
_TINY_SPEED2 = 1e-20


class Coefficients(eqx.Module):
    """Aerodynamic coefficients: the paper's eight (Table 1) and the general terms.

    With every general term at its default (zero, ``spin_down="paper"``,
    ``drag_min="zero_alpha"``, ``magnus_rate="gamma_dot"``; ``damping_scale``
    then multiplies zeros) this is exactly the paper's model.  The general
    terms are those of Hummel's later work on the same disc (``design/aerodynamics.md``).
    Signs follow our frames: M2 is about d2 (pointing left), so **positive M2 is
    nose-down**; M1 is about d1 (forward), positive rolls the right edge down.

    Attributes:
        C_lo: lift coefficient at zero angle of attack, C_lo [-].
        C_la: lift slope, C_lα [1/rad].
        C_do: drag coefficient at the drag minimum, C_do [-].
        C_da: quadratic drag coefficient, C_dα [1/rad²].
        C_Ma: pitching-moment slope, C_Mα [1/rad] (positive: nose-down with α).
        C_Ma_dot: the paper's shared pitch and roll damping C_Mα' [s]; positive damps.
        C_Rg: spin ("rolling Magnus") roll moment, C_Rγ [s, or - with σ = sqrt(d/g)].
        C_Nr: spin-down coefficient; positive slows the spin.  [N m s] with
            ``spin_down="paper"``, [-] with ``spin_down="dynamic_pressure"``.
        C_M0: pitching moment at zero angle of attack [-] (positive: nose-down).
        C_Rp: additional roll damping; positive damps.  [-] on the
            nondimensional roll rate ``sqrt(d/g) p_d`` (``damping_scale=
            "sqrt(d/g)"``), [s] on the roll rate ``p_d`` in rad/s (``"none"``).
        C_Mq: additional pitch damping; positive damps.  [-] on the
            nondimensional pitch rate ``sqrt(d/g) q_d`` (``"sqrt(d/g)"``), [s] on
            the pitch rate ``q_d`` in rad/s (``"none"``).
        spin_scale: static; the spin rate in the C_Rγ term is multiplied by σ:
            ``"none"`` (σ = 1, as printed) or ``"sqrt(d/g)"`` (σ = sqrt(d/g) [s], the
            nondimensionalisation of Hummel's later work, and part of the
            *hypothetical* section-4 reconstruction, see ``presets``).
        spin_down: static; ``"paper"``: M3 = −C_Nr ω3 [N m], no dynamic pressure
            (also the form of Hummel's 2003 thesis code); ``"dynamic_pressure"``:
            M3 = −q A d C_Nr sqrt(d/g) ω3.
        drag_min: static; ``"zero_alpha"``: C_d = C_do + C_dα α² (as printed);
            ``"zero_lift"``: C_d = C_do + C_dα (α − α0)² with α0 = −C_lo/C_lα, the
            zero-lift angle, where Potts and Crowther's data put the drag minimum.
        magnus_rate: static; the spin rate of the C_Rγ term: ``"gamma_dot"`` uses
            the Euler rate γ' as the paper prints it; ``"omega3"`` uses the spin
            ω3 = φ' sin θ + γ'.  γ' depends on how the 1-2-3 frame is oriented
            (φ' sin θ is part of the spin), so with ``"gamma_dot"`` a throw rotated
            about the vertical flies slightly differently; ``"omega3"`` is
            invariant and is what the general presets use.
        damping_scale: static; the rates of the C_Rp and C_Mq dampings are
            multiplied by κ: ``"sqrt(d/g)"`` (κ = sqrt(d/g) [s], nondimensional
            rates) or ``"none"`` (κ = 1, the rates in rad/s, as Hummel's 2003
            thesis code writes its C_Rp and C_Mq terms).  It does not touch the
            paper's C_Mα', which always acts on the rates in rad/s.
    """

    C_lo: Float[Array, ""] = eqx.field(converter=as_float)
    C_la: Float[Array, ""] = eqx.field(converter=as_float)
    C_do: Float[Array, ""] = eqx.field(converter=as_float)
    C_da: Float[Array, ""] = eqx.field(converter=as_float)
    C_Ma: Float[Array, ""] = eqx.field(converter=as_float)
    C_Ma_dot: Float[Array, ""] = eqx.field(converter=as_float)
    C_Rg: Float[Array, ""] = eqx.field(converter=as_float)
    C_Nr: Float[Array, ""] = eqx.field(converter=as_float)
    C_M0: Float[Array, ""] = eqx.field(default=0.0, converter=as_float)
    C_Rp: Float[Array, ""] = eqx.field(default=0.0, converter=as_float)
    C_Mq: Float[Array, ""] = eqx.field(default=0.0, converter=as_float)
    spin_scale: Literal["none", "sqrt(d/g)"] = eqx.field(default="none", static=True)
    spin_down: Literal["paper", "dynamic_pressure"] = eqx.field(default="paper", static=True)
    drag_min: Literal["zero_alpha", "zero_lift"] = eqx.field(default="zero_alpha", static=True)
    magnus_rate: Literal["gamma_dot", "omega3"] = eqx.field(default="gamma_dot", static=True)
    damping_scale: Literal["sqrt(d/g)", "none"] = eqx.field(default="sqrt(d/g)", static=True)

    def __check_init__(self):
        for name, allowed in OPTIONS.items():
            if getattr(self, name) not in allowed:
                raise ValueError(
                    f"{name} must be one of {', '.join(map(repr, allowed))}, "
                    f"got {getattr(self, name)!r}"
                )

    @classmethod
    def zero(cls, dtype=None) -> "Coefficients":
        """All coefficients zero: no aerodynamic force or moment (a ballistic disc)."""
        z = jnp.zeros((), dtype)
        return cls(*(z for _ in ALL_COEFFICIENT_NAMES))

    @property
    def is_paper_model(self) -> bool:
        """Whether the general terms are off (concrete values only): the paper's model."""
        return (
            self.spin_down == "paper"
            and self.drag_min == "zero_alpha"
            and self.magnus_rate == "gamma_dot"
            and all(float(getattr(self, n)) == 0.0 for n in GENERAL_COEFFICIENT_NAMES)
        )

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """The differentiable parameters: :data:`ALL_COEFFICIENT_NAMES`."""
        return ALL_COEFFICIENT_NAMES

    @property
    def alpha0(self) -> Float[Array, ""]:
        """Zero-lift angle of attack α0 = −C_lo / C_lα [rad]."""
        return -self.C_lo / self.C_la

    def coefficients_at(self, alpha) -> dict[str, Float[Array, "..."]]:
        """``{"C_L", "C_D", "C_M"}`` at the angles ``alpha`` [rad], in the convention
        of the wind-tunnel tables (``tables.py``): C_M is **nose-up**, so it is
        ``−(C_M0 + C_Mα α)`` of our nose-down M2.  For plots and comparisons."""
        a = jnp.asarray(alpha, dtype=jnp.result_type(float))
        a_drag = a - self.alpha0 if self.drag_min == "zero_lift" else a
        return {
            "C_L": self.C_lo + self.C_la * a,
            "C_D": self.C_do + self.C_da * a_drag**2,
            "C_M": -(self.C_M0 + self.C_Ma * a),
        }

    def as_dict(self) -> dict[str, float]:
        """All eleven coefficients as ``{name: float}`` (concrete values only)."""
        return {n: float(getattr(self, n)) for n in ALL_COEFFICIENT_NAMES}

    def options(self) -> dict[str, str]:
        """The static model options as ``{name: value}``."""
        return {n: getattr(self, n) for n in OPTIONS}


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
    alpha = jnp.where(V_ok, atan2(jnp.where(V_ok, -w, 0.0), jnp.where(V_ok, s, 1.0)), 0.0)
    return AeroQuantities(V, s, cos_beta, sin_beta, alpha)


def aero_body(
    v_air: Float[Array, "3"],
    omega: Float[Array, "3"],
    magnus_spin: Float[Array, ""],
    coefficients: Coefficients,
    disc: Disc,
    environment: Environment,
) -> tuple[Float[Array, "3"], Float[Array, "3"]]:
    """Aerodynamic force [N] and moment about the centre of mass [N m].

    Works in any frame whose third axis is the disc axis b3 (the paper's B, or
    the engine's no-twist frame E): the disc's axial symmetry makes the result
    the same function of the components in either.

    Args:
        v_air: the air-relative velocity of the centre of mass [m/s].
        omega: the disc's angular velocity [rad/s] (third component: the spin ω3).
        magnus_spin: the spin rate of the C_Rγ term [rad/s]: ω3, or the paper's
            Euler rate γ' (``magnus_rate``).
        coefficients: the aerodynamic coefficients (a :class:`Coefficients`, or a
            table disc's ``TableCoefficients``, which evaluates itself).
        disc: mass properties and size (only ``area`` and ``diameter`` are used).
        environment: air density, and gravity (which enters only the
            nondimensional rates ``sqrt(d/g) ω`` of the options that use them).

    Returns:
        ``(F, M)``: force and moment components in the frame of the inputs.
    """
    if not isinstance(coefficients, Coefficients):  # a table disc (tables.py)
        return coefficients.forces_moments(v_air, omega, disc, environment)
    c = coefficients
    u, v, w = v_air[0], v_air[1], v_air[2]
    aq = aero_quantities(u, v, w)
    # Computed once: XLA's CPU fusion would otherwise recompute the atan2 and the
    # square roots inside every fusion that consumes them (measured: 7 atan2 and 16
    # sqrt per evaluation without the barrier).
    cb, sb, alpha, V, s = jax.lax.optimization_barrier(
        (aq.cos_beta, aq.sin_beta, aq.alpha, aq.speed, aq.in_plane_speed)
    )
    rho, A, d = environment.air_density, disc.area, disc.diameter

    # Forces in D, written with sin α = −w/V and cos α = s/V (see module docstring).
    C_l = c.C_lo + c.C_la * alpha
    alpha_drag = alpha - c.alpha0 if c.drag_min == "zero_lift" else alpha
    C_d = c.C_do + c.C_da * alpha_drag**2
    k = 0.5 * rho * A * V
    F_d1 = k * (-C_l * w - C_d * s)
    F_d3 = k * (C_l * s - C_d * w)

    omega1, omega2, omega3 = omega[0], omega[1], omega[2]
    qAd = 0.5 * rho * V**2 * A * d
    # Hummel's nondimensional time scale [s].  Without gravity it is undefined; the
    # input checks then require every term that uses it to be zero, and the
    # placeholder g = 1 only keeps those zero terms from becoming 0 · inf.
    g = environment.gravity
    sigma = jnp.sqrt(d / jnp.where(g > 0, g, 1.0))
    spin_sigma = sigma if c.spin_scale == "sqrt(d/g)" else 1.0
    damp_sigma = sigma if c.damping_scale == "sqrt(d/g)" else 1.0
    M1 = qAd * c.C_Rg * spin_sigma * magnus_spin  # about d1
    M2 = qAd * (c.C_M0 + c.C_Ma * alpha)  # about d2; positive is nose-down

    # Damping: −qAd (k_roll p_d d1 + k_pitch q_d d2), with k_roll = C_Mα' + κ C_Rp
    # and k_pitch = C_Mα' + κ C_Mq (κ = σ or 1, damping_scale).  Split into an
    # isotropic part, −qAd k_iso ω_inplane (independent of β, so defined even at
    # s = 0), and an anisotropic part along (p_d d1 − q_d d2), which needs d1 and
    # vanishes where d1 is undefined.
    k_iso = c.C_Ma_dot + 0.5 * damp_sigma * (c.C_Rp + c.C_Mq)
    k_aniso = 0.5 * damp_sigma * (c.C_Rp - c.C_Mq)
    p_d = omega1 * cb + omega2 * sb
    q_d = -omega1 * sb + omega2 * cb
    damp1 = -qAd * (k_iso * omega1 + k_aniso * (p_d * cb + q_d * sb))
    damp2 = -qAd * (k_iso * omega2 + k_aniso * (p_d * sb - q_d * cb))

    if c.spin_down == "dynamic_pressure":
        M3 = -qAd * c.C_Nr * sigma * omega3
    else:
        M3 = -c.C_Nr * omega3

    # T2 = R3(β) maps D components to those of the input frame.
    F = jnp.stack([F_d1 * cb, F_d1 * sb, F_d3])
    M = jnp.stack([M1 * cb - M2 * sb + damp1, M1 * sb + M2 * cb + damp2, M3])
    return F, M


def aero_forces_moments(
    state_vector: Float[Array, "12"],
    coefficients: Coefficients,
    disc: Disc,
    environment: Environment,
    t: Float[Array, ""] = 0.0,
) -> tuple[Float[Array, "3"], Float[Array, "3"]]:
    """Aerodynamic force [N] and moment about the centre of mass [N m], in B, of
    the paper's 12-state.

    Args:
        state_vector: the 12-state ``(x, y, z, u, v, w, φ, θ, γ, φ', θ', γ')``.
        coefficients: the aerodynamic coefficients.
        disc: mass properties and size (only ``area`` and ``diameter`` are used).
        environment: air density, wind, and gravity (which enters only the
            nondimensional rates ``sqrt(d/g) ω`` of the options that use them).
        t: time [s], for a time-dependent wind.

    Returns:
        ``(F_B, M_B)``: force and moment components in the non-spinning frame B.
    """
    x, y, z, u, v, w, phi, theta, _, phi_dot, theta_dot, gamma_dot = state_vector
    # Air-relative velocity in B: v − T(φ, θ)ᵀ W.
    W_B = T_NB(phi, theta).T @ environment.wind(jnp.stack([x, y, z]), t)
    v_air = jnp.stack([u, v, w]) - W_B
    omega = jnp.stack([phi_dot * jnp.cos(theta), theta_dot, phi_dot * jnp.sin(theta) + gamma_dot])
    magnus = omega[2] if coefficients.magnus_rate == "omega3" else gamma_dot
    return aero_body(v_air, omega, magnus, coefficients, disc, environment)
