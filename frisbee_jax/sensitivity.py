"""Sensitivity of a flight outcome to the release and to every coefficient.

The paper remarks that flights "are very sensitive to the aerodynamic
coefficients"; :func:`sensitivity` makes that quantitative with one forward-mode
Jacobian through the solve (including the moving landing time; ``adjoint="reverse"``
takes one reverse-mode gradient instead): the derivative
of an outcome f with respect to each initial-state component and each
coefficient, and optionally the elasticities ``∂ log f / ∂ log p = (p / f) ∂f/∂p``
(the relative change of f per relative change of p; undefined where p = 0 or
f = 0: NaN in the result, ``None`` in its dict views and its JSON).
"""

import dataclasses
import math

import equinox as eqx
import jax
import numpy as np
from jaxtyping import Array, Float

from . import _exported
from ._arrays import as_dtype, as_float
from ._text import UNITS
from .aerodynamics import Coefficients
from .outcomes import OUTCOME_NAMES, outcome_inputs, outcome_status_label, outcomes
from .simulation import LANDED
from .state import STATE_NAMES, State
from .tables import TableCoefficients

__all__ = ["sensitivity", "Sensitivity", "OUTCOME_ALIASES", "resolve_outcome"]

OUTCOME_ALIASES: dict[str, str] = {
    "landing_x": "x_land",
    "landing_y": "y_land",
    "flight_time": "t_land",
}
"""Command-line names of outcomes and the :data:`OUTCOME_NAMES` they stand for."""


def resolve_outcome(name: str) -> str:
    """The outcome field for ``name`` (an alias or an outcome name).

    Raises:
        ValueError: for an unknown name.
    """
    name = OUTCOME_ALIASES.get(name, name)
    if name not in OUTCOME_NAMES:
        known = ", ".join([*OUTCOME_ALIASES, *OUTCOME_NAMES])
        raise ValueError(f"unknown outcome {name!r}; expected one of {known}")
    return name


class Sensitivity(eqx.Module):
    """An outcome f and its derivatives with respect to the release and the
    coefficients: a pytree of arrays in the package's own Modules, the names and the
    status as static fields.

    Attributes:
        value: the outcome's value, a 0-d array (SI units, see ``outcomes.py``); NaN
            when the throw did not land (or the solve failed), as are then all the
            derivatives.
        state: a :class:`~frisbee_jax.State` of ∂f/∂(initial state component) [unit of
            f per unit of the component: per m, m/s, rad, rad/s]; ``state.z`` is ∂f/∂z.
        coefficients: ∂f/∂(coefficient) [unit of f per unit of the coefficient], in the
            type of the model's coefficients (:class:`~frisbee_jax.Coefficients` or
            :class:`~frisbee_jax.TableCoefficients`, with its static options or
            tables); ``coefficients.C_lo`` is ∂f/∂C_lo.  Its parameters are
            ``coefficients.parameter_names``.
        outcome: the outcome's name (static).
        status: ``"landed"``, ``"not_landed"`` or the solver's failure reason (static).
        relative: whether ``state`` and ``coefficients`` hold the elasticities
            (p / f) ∂f/∂p [-] instead of derivatives (static).
        undefined: the names (state or coefficient) whose elasticity is undefined,
            where p = 0 or f = 0: NaN in ``state`` or ``coefficients``, ``None`` in the
            dict views and the JSON (static; empty for derivatives).
    """

    value: Float[Array, ""]
    state: State
    coefficients: Coefficients | TableCoefficients
    outcome: str = eqx.field(static=True)
    status: str = eqx.field(static=True)
    relative: bool = eqx.field(default=False, static=True)
    undefined: tuple[str, ...] = eqx.field(default=(), static=True)

    def state_dict(self) -> dict[str, float | None]:
        """``{state name: ∂f/∂component}`` (or the elasticity; ``None`` where undefined)."""
        return {n: self._entry(self.state, n) for n in STATE_NAMES}

    def coefficients_dict(self) -> dict[str, float | None]:
        """``{coefficient name: ∂f/∂coefficient}`` (or the elasticity; ``None`` where
        undefined), in the order of ``coefficients.parameter_names``."""
        return {n: self._entry(self.coefficients, n) for n in self.coefficients.parameter_names}

    def _entry(self, tree, name: str) -> float | None:
        return None if name in self.undefined else float(getattr(tree, name))

    def as_json(self) -> dict:
        """``{"outcome", "value", "gradient": {"state", "coefficients"}}`` (plus status)."""
        return {
            "outcome": self.outcome,
            "value": float(self.value),
            "gradient": {"state": self.state_dict(), "coefficients": self.coefficients_dict()},
            "status": self.status,
            "relative": self.relative,
        }

    def summary_lines(self, state0, coefficients, elasticities=None, largest: int = 6):
        """The result as ``frisbee sensitivity`` prints it: the status, the value, and a
        table of the derivatives by release-state component (at ``state0``, (12,)) and
        by coefficient (of ``coefficients``, the model's), with ``elasticities`` (the
        :class:`Sensitivity` of ``relative=True``) beside them and the ``largest`` of
        those by size; ``undefined`` where an elasticity is."""
        unit, rel = UNITS.get(self.outcome, ""), elasticities
        lines = [
            f"status       {self.status}",
            f"{self.outcome:<12} {float(self.value):.6g} {unit}",
            "",
            f"derivatives df/dp of f = {self.outcome} [{unit} per unit of p]"
            + ("" if rel is None else "; elasticities (p/f) df/dp [-]"),
        ]
        names = coefficients.parameter_names
        tables = (
            ("state", dict(zip(STATE_NAMES, map(float, state0), strict=True)), UNITS,
             self.state_dict(), rel and rel.state_dict()),
            ("coefficient", {n: float(getattr(coefficients, n)) for n in names}, {},
             self.coefficients_dict(), rel and rel.coefficients_dict()),
        )  # fmt: skip

        def number(x: float | None) -> str:
            return "undefined" if x is None else f"{x:.6g}"

        for title, values, units, gradient, elasticity in tables:
            head = f"  {title:<12}{'p':>14} {'':<6}{'df/dp':>14}"
            lines.append(head + ("" if rel is None else f"{'elasticity':>14}"))
            for name, p in values.items():
                line = f"  {name:<12}{p:>14.6g} {units.get(name, ''):<6}"
                line += f"{number(gradient[name]):>14}"
                lines.append(line + ("" if rel is None else f"{number(elasticity[name]):>14}"))
        if rel is not None:
            every = {**rel.state_dict(), **rel.coefficients_dict()}
            ranked = sorted(((n, e) for n, e in every.items() if e is not None),
                            key=lambda ne: -abs(ne[1]))[:largest]  # fmt: skip
            lines.append("largest      " + ", ".join(f"{n} {e:+.3g}" for n, e in ranked))
        return lines


def sensitivity(
    outcome: str,
    state0,
    coefficients: Coefficients,
    disc=None,
    environment=None,
    *,
    relative: bool = False,
    **settings,
) -> Sensitivity:
    """The value of ``outcome`` and its gradient w.r.t. the release and the coefficients.

    Args:
        outcome: an outcome name (``OUTCOME_NAMES``) or alias (``OUTCOME_ALIASES``).
        state0: release (:class:`State`, :class:`~frisbee_jax.Throw` or 12-vector).
        coefficients, disc, environment: the model, as for ``simulate``.
        relative: return elasticities instead of derivatives.
        **settings: passed to :func:`~frisbee_jax.outcomes` (``t_end``, ``rtol``,
            ``atol``, ``max_steps``, ``adjoint``: ``"forward"`` by default).

    Raises:
        ValueError: for an unknown outcome.
    """
    field = resolve_outcome(outcome)
    if hasattr(state0, "to_state"):
        state0 = state0.to_state()
    y0 = state0.to_array() if isinstance(state0, State) else as_float(state0)
    # The gradient traces its inputs, so validate the concrete values here first.
    outcome_inputs(y0, coefficients, disc, environment, **settings)
    # The inputs and derivatives are handled on the host, in NumPy: eager jnp on them
    # compiled a small program per operation, a tenth of a warm `frisbee sensitivity`.
    dtype = y0.dtype
    y0 = np.asarray(y0)
    names = coefficients.parameter_names  # ALL_COEFFICIENT_NAMES, or a table disc's
    c0 = np.array([np.asarray(getattr(coefficients, n)) for n in names], dtype)

    def f(y, c, coefficients, disc, environment):
        model = dataclasses.replace(coefficients, **dict(zip(names, c, strict=True)))
        o = outcomes(y, model, disc, environment, **settings)
        return getattr(o, field), o.status

    model = (coefficients, disc, environment)
    if settings.setdefault("adjoint", "forward") == "forward":
        # Forward mode, one tangent per input: measured to compile in about 60 % of
        # the time of the reverse pass through the saved steps (benchmarks/README.md).
        n = y0.shape[0]

        def jacobian(x, *model):
            def with_value(x):
                value, status = f(x[:n], x[n:], *model)
                return value, (value, status)

            return jax.jacfwd(with_value, has_aux=True)(x)

        # Through the store of traced programs when the command line set one up
        # (_exported.py): a later `frisbee sensitivity` does not trace it again.
        key = (field, names, tuple(sorted(settings.items())))
        jac, (value, status) = _exported.call(
            "sensitivity.jacobian", jacobian, (as_dtype(np.concatenate([y0, c0]), dtype), *model),
            key, jax.tree.structure((0, (0, 0))),
        )  # fmt: skip
        jac = np.asarray(jac)
        g_state, g_coef = jac[:n], jac[n:]
    else:
        (value, status), (g_state, g_coef) = jax.value_and_grad(f, argnums=(0, 1), has_aux=True)(
            as_dtype(y0, dtype), as_dtype(c0, dtype), *model
        )
        g_state, g_coef = np.asarray(g_state), np.asarray(g_coef)
    value = float(value)
    if int(status) != LANDED:
        # A throw that did not land has no outcome, so no derivative of one: NaN (JSON
        # null), never the finite value at t_end or a zero gradient.
        value, g_state, g_coef = (
            math.nan,
            np.full_like(g_state, np.nan),
            np.full_like(g_coef, np.nan),
        )

    def undefined(p) -> bool:
        return relative and (float(p) == 0 or value == 0)

    def scale(g, p):
        g, p = float(g), float(p)
        if not relative:
            return g
        return math.nan if undefined(p) else g * p / value

    return Sensitivity(
        value=as_float(value),
        state=State(*(scale(g, p) for g, p in zip(g_state, y0, strict=True))),
        coefficients=dataclasses.replace(
            coefficients, **{n: scale(g, p) for n, g, p in zip(names, g_coef, c0, strict=True)}
        ),
        outcome=field,
        status=outcome_status_label(status),
        relative=relative,
        undefined=tuple(
            n
            for n, p in [*zip(STATE_NAMES, y0, strict=True), *zip(names, c0, strict=True)]
            if undefined(p)
        ),
    )
