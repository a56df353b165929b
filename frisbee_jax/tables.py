"""Tabulated aerodynamics: C_L(α), C_D(α) and C_M(α) from tables, with the rate
terms of Hummel's 2003 thesis.

The derivation and the sign mapping are in ``design/aerodynamics.md`` §5.  The
tables follow the wind-tunnel literature (Potts & Crowther 2002, as tabulated in
Hummel's thesis):

* α is the angle between the air-relative velocity and the disc plane, positive
  when the air meets the underside; it is ``atan2(−w, s)`` here, so it always lies
  in [−90°, 90°] (s ≥ 0).  An upside-down disc needs no rule of its own: its α is
  still measured from its own plane towards its own underside, and its lift still
  points towards its own top.
* C_L is perpendicular to the air-relative velocity, in the plane of that velocity
  and the disc axis, positive towards the disc's top; C_D is along the velocity;
  C_M is the pitching moment about the centre, **positive nose-up**; forces on
  ``q A``, the moment on ``q A d`` (q = ρV²/2).

The rate terms are the thesis's (``discfltEOM.m``), in the thesis's own convention
(z down, so the spin ``r = −ω3`` is positive for a right-hand backhand; roll
positive right side down; pitch positive nose-up):

* roll:  ``q A d (C_R_scale C_R(α, J) + C_Rr sqrt(d/g) r + C_Rp p)``
  about the in-plane velocity direction d1, with ``p = ω·d1`` and the advance
  ratio ``J = d r / (2V)``; ``C_R`` is an optional :class:`RollTable`;
* pitch: ``q A d (C_M_scale C_M(α) + C_Mq q)`` nose-up, with the nose-up pitch rate
  ``q = −ω·d2``;
* spin:  ``C_Nr r`` [N m] about the thesis's downward axis.

C_Rp, C_Mq and C_Nr damp when negative (the thesis's sign).  Interpolation is
interpax's ``"cubic2"``: a C² cubic spline with not-a-knot ends, the spline of the
thesis's MATLAB ``interp1(..., 'spline')``.  The tables are static (hashable
tuples): a new table compiles anew, and the differentiable parameters are the
scales and the rate coefficients (:data:`TABLE_PARAMETER_NAMES`).
"""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ._arrays import as_float
from .aerodynamics import aero_quantities
from .parameters import Disc, Environment

__all__ = [
    "TableCoefficients",
    "RollTable",
    "TABLE_PARAMETER_NAMES",
    "RATE_NAMES",
    "INTERPOLATION",
]

INTERPOLATION = "cubic2"
"""The interpax method of every table: C² cubic spline, not-a-knot ends."""

RATE_NAMES: tuple[str, ...] = ("C_Rr", "C_Rp", "C_Mq", "C_Nr")
"""The thesis's rate coefficients (the ``rates`` of a disc file)."""

TABLE_PARAMETER_NAMES: tuple[str, ...] = (
    "C_L_scale", "C_D_scale", "C_M_scale", "C_R_scale", *RATE_NAMES,
)  # fmt: skip
"""The differentiable (fittable) parameters of :class:`TableCoefficients`."""

# Below this squared speed [m²/s²] the advance ratio is taken as zero.
_TINY_SPEED2 = 1e-20
# The tables must reach ±90° to this tolerance [rad] (a file's degrees, converted).
_RANGE_TOL = 1e-9


def _floats(x) -> tuple[float, ...]:
    return tuple(float(v) for v in np.asarray(x, dtype=float).ravel())


def _rows(x) -> tuple[tuple[float, ...], ...]:
    a = np.asarray(x, dtype=float)
    return tuple(tuple(float(v) for v in row) for row in np.atleast_2d(a))


def _check_nodes(nodes: tuple[float, ...], what: str) -> None:
    if len(nodes) < 4:
        raise ValueError(f"{what} needs at least 4 nodes, got {len(nodes)}")
    if not all(math.isfinite(v) for v in nodes):
        raise ValueError(f"{what} has a non-finite value")
    bad = next((i for i in range(1, len(nodes)) if not nodes[i] > nodes[i - 1]), None)
    if bad is not None:
        raise ValueError(
            f"{what} must be strictly increasing, but node {bad} ({nodes[bad]:g}) does not "
            f"exceed node {bad - 1} ({nodes[bad - 1]:g})"
        )


def _interpax():
    """interpax, imported where a table is evaluated (traced): a command that runs
    stored programs (``_exported.py``) or flies a disc without tables does not pay
    for its import (about 70 ms)."""
    import interpax

    return interpax


def _interp(xq, nodes, values):
    """The cubic2 spline through ``(nodes, values)`` at the scalar ``xq`` (values may
    carry trailing axes), extrapolated by its end polynomials."""
    x = jnp.asarray(nodes, dtype=xq.dtype)
    f = jnp.asarray(values, dtype=xq.dtype)
    # interpax mixes its integer interval index with floats (in its derivative rules
    # too), which a caller's strict dtype promotion would refuse.
    with jax.numpy_dtype_promotion("standard"):
        return _interpax().interp1d(xq[None], x, f, method=INTERPOLATION, extrap=True)[0]


class RollTable(eqx.Module):
    """A tabulated spin roll-moment coefficient C_R(α, J) (the thesis's
    ``CRr_data`` of Potts & Crowther, ``interp2(..., 'spline')``).

    The roll moment is ``q A d C_R(α, J)`` about d1, positive right side down, with
    the advance ratio ``J = d r / (2V)`` and the thesis's spin ``r = −ω3`` (positive
    for a right-hand backhand).  The table is given for ``J ≥ 0`` and its first
    advance ratio must be 0.  For ``J < 0`` (the other spin sense) the spin-driven
    part changes sign: ``C_R(α, J) = 2 C_R(α, 0) − C_R(α, −J)``, which mirror symmetry
    requires of ``C_R − C_R(α, 0)`` and which is C¹ across J = 0 (``design/
    aerodynamics.md`` §5).  Beyond its nodes it is held at the nearest edge, in α
    and in |J|: C⁰ there (the slope drops to zero), C² inside.

    Attributes:
        alpha: angle-of-attack nodes [rad], strictly increasing.
        advance_ratio: advance-ratio nodes [-], strictly increasing from 0.
        C_R: values [-], ``C_R[i][j]`` at ``alpha[i]``, ``advance_ratio[j]``.
    """

    alpha: tuple[float, ...] = eqx.field(static=True, converter=_floats)
    advance_ratio: tuple[float, ...] = eqx.field(static=True, converter=_floats)
    C_R: tuple[tuple[float, ...], ...] = eqx.field(static=True, converter=_rows)

    def __check_init__(self):
        _check_nodes(self.alpha, "the roll table's alpha")
        _check_nodes(self.advance_ratio, "the roll table's advance_ratio")
        if self.advance_ratio[0] != 0.0:
            raise ValueError(
                f"the roll table's advance_ratio must start at 0, got {self.advance_ratio[0]:g}"
            )
        shape = (len(self.alpha), len(self.advance_ratio))
        if len(self.C_R) != shape[0] or any(len(r) != shape[1] for r in self.C_R):
            raise ValueError(
                f"the roll table's C_R must have {shape[0]} rows of {shape[1]} values "
                "(alpha by advance_ratio)"
            )
        if not all(math.isfinite(v) for r in self.C_R for v in r):
            raise ValueError("the roll table's C_R has a non-finite value")

    def __call__(self, alpha: Float[Array, ""], J: Float[Array, ""]) -> Float[Array, ""]:
        """C_R(α, J) [-] (α [rad], J [-])."""
        x = jnp.asarray(self.alpha, dtype=alpha.dtype)
        y = jnp.asarray(self.advance_ratio, dtype=alpha.dtype)
        f = jnp.asarray(self.C_R, dtype=alpha.dtype)
        # Held at the nearest edge beyond the nodes (a polynomial continuation of a
        # measured table grows without bound: see design/aerodynamics.md §5.4).
        a = jnp.clip(alpha, self.alpha[0], self.alpha[-1])
        j = jnp.clip(jnp.abs(J), 0.0, self.advance_ratio[-1])
        with jax.numpy_dtype_promotion("standard"):  # interpax's index arithmetic
            values = _interpax().interp2d(
                jnp.stack([a, a]), jnp.stack([jnp.zeros_like(j), j]), x, y, f,
                method=INTERPOLATION, extrap=True,
            )  # fmt: skip
        at_zero, at_abs = values[0], values[1]
        return jnp.where(J >= 0, at_abs, 2.0 * at_zero - at_abs)

    def as_json(self) -> dict:
        """The disc-file form: ``{"alpha_deg", "advance_ratio", "C_R"}``."""
        return {
            "alpha_deg": [math.degrees(a) for a in self.alpha],
            "advance_ratio": list(self.advance_ratio),
            "C_R": [list(r) for r in self.C_R],
        }


class TableCoefficients(eqx.Module):
    """Tabulated aerodynamics and the thesis's rate terms (module docstring).

    Attributes:
        alpha: angle-of-attack nodes [rad], strictly increasing, covering at least
            [−π/2, π/2] (static).
        C_L: lift coefficient at the nodes [-], towards the disc's top (static).
        C_D: drag coefficient at the nodes [-] (static).
        C_M: pitching-moment coefficient at the nodes [-], **positive nose-up**,
            on ``q A d`` (static).
        C_L_scale, C_D_scale, C_M_scale: factors on the three tables [-] (default
            1; fittable).
        C_R_scale: factor on the roll table [-] (default 1).
        C_Rr: spin roll moment on the nondimensional spin ``sqrt(d/g) r`` [-]
            (thesis convention: positive rolls the right side down for r > 0).
        C_Rp: roll damping on the roll rate p [rad/s] about d1, [s]; negative damps.
        C_Mq: pitch damping on the nose-up pitch rate q [rad/s], [s]; negative damps.
        C_Nr: spin moment ``C_Nr r`` [N m s] about the thesis's downward axis;
            negative slows the spin.
        roll_table: an optional :class:`RollTable` C_R(α, J), or ``None``.
    """

    alpha: tuple[float, ...] = eqx.field(static=True, converter=_floats)
    C_L: tuple[float, ...] = eqx.field(static=True, converter=_floats)
    C_D: tuple[float, ...] = eqx.field(static=True, converter=_floats)
    C_M: tuple[float, ...] = eqx.field(static=True, converter=_floats)
    C_L_scale: Float[Array, ""] = eqx.field(default=1.0, converter=as_float)
    C_D_scale: Float[Array, ""] = eqx.field(default=1.0, converter=as_float)
    C_M_scale: Float[Array, ""] = eqx.field(default=1.0, converter=as_float)
    C_R_scale: Float[Array, ""] = eqx.field(default=1.0, converter=as_float)
    C_Rr: Float[Array, ""] = eqx.field(default=0.0, converter=as_float)
    C_Rp: Float[Array, ""] = eqx.field(default=0.0, converter=as_float)
    C_Mq: Float[Array, ""] = eqx.field(default=0.0, converter=as_float)
    C_Nr: Float[Array, ""] = eqx.field(default=0.0, converter=as_float)
    roll_table: RollTable | None = None

    def __check_init__(self):
        _check_nodes(self.alpha, "alpha")
        n = len(self.alpha)
        for name in ("C_L", "C_D", "C_M"):
            values = getattr(self, name)
            if len(values) != n:
                raise ValueError(f"{name} has {len(values)} values for {n} alpha nodes")
            if not all(math.isfinite(v) for v in values):
                raise ValueError(f"{name} has a non-finite value")
        lo, hi = self.alpha[0], self.alpha[-1]
        if lo > -math.pi / 2 + _RANGE_TOL or hi < math.pi / 2 - _RANGE_TOL:
            raise ValueError(
                f"alpha must cover -90...90 deg, got "
                f"{math.degrees(lo):g}...{math.degrees(hi):g} deg"
            )

    # The dynamics evaluate the spin term with the physical spin, never γ'.
    magnus_rate = "omega3"

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """The differentiable parameters, in field order."""
        return TABLE_PARAMETER_NAMES

    def as_dict(self) -> dict[str, float]:
        """The parameters as ``{name: float}`` (concrete values only)."""
        return {n: float(getattr(self, n)) for n in TABLE_PARAMETER_NAMES}

    def options(self) -> dict[str, str]:
        """No static options (for symmetry with :class:`Coefficients`)."""
        return {}

    def rates(self) -> dict:
        """The disc-file ``rates`` object: the four rate coefficients, and the roll
        table under ``"C_R_table"`` if there is one."""
        out = {n: float(getattr(self, n)) for n in RATE_NAMES}
        if self.roll_table is not None:
            out["C_R_table"] = self.roll_table.as_json()
        return out

    def coefficients_at(self, alpha) -> dict[str, Float[Array, "..."]]:
        """``{"C_L", "C_D", "C_M"}`` at the angles ``alpha`` [rad] (any shape),
        scales applied (for plots and tests)."""
        a = jnp.asarray(alpha, dtype=jnp.result_type(float))
        flat = a.reshape(-1)
        x = jnp.asarray(self.alpha, dtype=a.dtype)
        f = jnp.asarray(np.stack([self.C_L, self.C_D, self.C_M], axis=1), dtype=a.dtype)
        with jax.numpy_dtype_promotion("standard"):  # interpax's index arithmetic
            v = _interpax().interp1d(flat, x, f, method=INTERPOLATION, extrap=True)
        scale = jnp.stack([self.C_L_scale, self.C_D_scale, self.C_M_scale]).astype(a.dtype)
        v = v * scale
        return {n: v[:, i].reshape(a.shape) for i, n in enumerate(("C_L", "C_D", "C_M"))}

    def forces_moments(
        self,
        v_air: Float[Array, "3"],
        omega: Float[Array, "3"],
        disc: Disc,
        environment: Environment,
    ) -> tuple[Float[Array, "3"], Float[Array, "3"]]:
        """Aerodynamic force [N] and moment [N m] in any frame whose third axis is
        the disc axis (as :func:`~frisbee_jax.aerodynamics.aero_body`).

        Args:
            v_air: air-relative velocity of the centre of mass [m/s].
            omega: the disc's angular velocity [rad/s] (third component ω3).
            disc: size (``area``, ``diameter``).
            environment: air density and gravity (for sqrt(d/g) of C_Rr).
        """
        u, v, w = v_air[0], v_air[1], v_air[2]
        aq = aero_quantities(u, v, w)
        cb, sb, alpha, V, s = aq.cos_beta, aq.sin_beta, aq.alpha, aq.speed, aq.in_plane_speed
        rho, A, d = environment.air_density, disc.area, disc.diameter

        tables = jnp.asarray(np.stack([self.C_L, self.C_D, self.C_M], axis=1), dtype=alpha.dtype)
        C = _interp(alpha, self.alpha, tables)
        C_L, C_D, C_M = C[0] * self.C_L_scale, C[1] * self.C_D_scale, C[2] * self.C_M_scale
        k = 0.5 * rho * A * V
        F_d1 = k * (-C_L * w - C_D * s)
        F_d3 = k * (C_L * s - C_D * w)

        qAd = 0.5 * rho * V**2 * A * d
        r = -omega[2]  # the thesis's spin, about its downward axis
        g = environment.gravity
        tau = jnp.sqrt(d / jnp.where(g > 0, g, 1.0))  # g > 0 is checked where C_Rr != 0
        roll = self.C_Rr * tau * r
        if self.roll_table is not None:
            V_ok = V * V > _TINY_SPEED2
            J = jnp.where(V_ok, d * r / (2.0 * jnp.where(V_ok, V, 1.0)), 0.0)
            roll = roll + self.C_R_scale * self.roll_table(alpha, J)
        M1 = qAd * roll  # about d1, right side down
        M2 = -qAd * C_M  # about d2 (left): positive is nose-down, C_M is nose-up

        # Damping (design/aerodynamics.md §5): thesis roll C_Rp p with p = p_d, pitch
        # C_Mq q (nose-up) with q = −q_d, so M1 += qAd C_Rp p_d and M2 += qAd C_Mq q_d.
        # Written, as in aero_body, as an isotropic part (defined at s = 0) plus an
        # anisotropic part along (p_d d1 − q_d d2), which needs d1.
        k_roll, k_pitch = -self.C_Rp, -self.C_Mq
        k_iso = 0.5 * (k_roll + k_pitch)
        k_aniso = 0.5 * (k_roll - k_pitch)
        o1, o2 = omega[0], omega[1]
        p_d = o1 * cb + o2 * sb
        q_d = -o1 * sb + o2 * cb
        damp1 = -qAd * (k_iso * o1 + k_aniso * (p_d * cb + q_d * sb))
        damp2 = -qAd * (k_iso * o2 + k_aniso * (p_d * sb - q_d * cb))

        M3 = self.C_Nr * omega[2]  # C_Nr r about −b3 = C_Nr ω3 about b3

        F = jnp.stack([F_d1 * cb, F_d1 * sb, F_d3])
        M = jnp.stack([M1 * cb - M2 * sb + damp1, M1 * sb + M2 * cb + damp2, M3])
        return F, M
