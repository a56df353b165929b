"""Objectives for throw design: differentiable scalars of a flight.

An objective is a small `equinox.Module` whose numeric parameters (a target
point, a radius, weights) are array leaves: :func:`~frisbee_jax.design_throw`
passes them into its compiled step as values, so designing for a new target
does not recompile; only the kind of objective and its options (``direction``,
whether a flight time or a minimum range is given) are part of the structure.
:class:`Objective` is abstract (equinox's abstract/final style): each concrete
objective is final and has

* ``value(trajectory, y0) -> scalar`` in natural units (metres, radians, seconds),
* ``label`` and ``unit``: what the value measures (``"range"``, ``"m"``), for
  summaries and figures (:attr:`Objective.value_label` joins them),
* ``sense``: ``"max"`` or ``"min"``,
* ``loss(trajectory, y0) = −value`` (``max``) or ``value`` (``min``): what the
  optimiser minimises (:meth:`Objective.value_of_loss` turns a loss back into a
  value, e.g. for a design's history of best losses),
* ``report(trajectory, y0) -> dict``: extra, non-differentiable diagnostics.

These descriptive attributes are class variables or properties, not fields, so
they are no part of the pytree that the design step is compiled for.

Objectives combine: ``a + b`` and ``2.0 * a`` give a :class:`Combined` loss
``Σ w_i loss_i``, and :class:`Constraint` adds a quadratic penalty on any outcome
(``OUTCOME_NAMES``).  Formulas (outcomes as in ``outcomes.py``):

* :class:`Range` — maximise ``range``;
* :class:`Target` — minimise ``(x_land − x)² + (y_land − y)²`` [m²], plus
  ``w_t (t_land − T)²`` [s², weighted by ``time_weight`` m²/s²] with a flight time T;
* :class:`Curve` — maximise ``s · heading_change`` with s = +1 (left) or −1
  (right), optionally with the penalty ``w (max(0, R_min − range))²`` for a minimum
  range R_min;
* :class:`Hover` — maximise the smooth time inside the region
  ``{horizontal distance to (x, y) ≤ R, z ≥ z_min}`` before landing:
  ``∫ σ((R − r)/ε_r) σ((z − z_min)/ε_z) dt`` on the output grid (trapezoid rule,
  σ the logistic function, ε_r = 0.05 R and ε_z = 0.05 m by default); its report
  gives the exact time inside (from the grid, with crossings located linearly).

The S-curve (turn one way, then the other) is not offered: on a fixed output grid
the split point of the two turns is a non-differentiable choice, and we found no
formulation that is both smooth and well posed.
"""

import abc
from typing import ClassVar, final

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ._arrays import as_float
from .outcomes import OUTCOME_NAMES, end_outcomes, flight_outcomes
from .state import IX, IY, IZ

__all__ = ["Objective", "Range", "Target", "Curve", "Hover", "Combined", "Constraint"]


def _float(x):
    """An objective parameter as a float array; a clear error for a non-number."""
    try:
        return as_float(x)
    except TypeError:
        raise ValueError(f"objective parameters must be numbers, got {x!r}") from None


def _optional_float(x):
    return None if x is None else _float(x)


def _check_numbers(objective, finite=(), positive=()):
    """Each named parameter that is given (not None) must be finite; those in
    ``positive`` also > 0.  A ValueError names the first bad one."""
    for name in (*finite, *positive):
        x = getattr(objective, name)
        if x is None:
            continue
        value = float(x)
        if not np.isfinite(value):
            raise ValueError(f"{name} must be finite, got {value}")
        if name in positive and not value > 0:
            raise ValueError(f"{name} must be positive, got {value}")


class Objective(eqx.Module):
    """An objective of throw design (abstract): a differentiable scalar of a flight.

    A concrete objective defines :meth:`value` and the class variables (or
    properties) ``label``, ``unit`` and ``sense``.

    Attributes:
        label: what :meth:`value` measures, e.g. ``"range"``.
        unit: its unit, e.g. ``"m"`` (``""`` for none).
        sense: ``"max"`` or ``"min"``.
    """

    label: eqx.AbstractVar[str]
    unit: eqx.AbstractVar[str]
    sense: eqx.AbstractVar[str]

    grid: ClassVar[bool] = True
    """Whether :meth:`value` reads the flight's output grid (``ts``, ``ys``); False
    where it needs only the end of the flight (``t_final``, ``y_final``, as from
    ``simulate(..., dt=None)``), so that a design solves its steps without a grid."""

    @abc.abstractmethod
    def value(self, trajectory, y0):
        """The objective's value for a flight, in natural units (:attr:`unit`)."""

    @property
    def name(self) -> str:
        """The objective's short name, ``"range"`` etc."""
        return type(self).__name__.lower()

    @property
    def value_label(self) -> str:
        """``"range [m]"``: the label with its unit, for an axis or a summary."""
        return f"{self.label} [{self.unit}]" if self.unit else self.label

    def loss(self, trajectory, y0):
        """What the optimiser minimises: ``−value`` for ``"max"``, else ``value``."""
        v = self.value(trajectory, y0)
        return -v if self.sense == "max" else v

    def value_of_loss(self, loss):
        """The value that a loss stands for (the inverse of :meth:`loss`'s sign)."""
        return -loss if self.sense == "max" else loss

    def report(self, trajectory, y0) -> dict:
        """Extra, non-differentiable diagnostics of a flight (none by default)."""
        return {}

    def __add__(self, other):
        return Combined(((1.0, self),)) + other

    def __rmul__(self, weight):
        return Combined(((as_float(weight), self),))


@final
class Range(Objective):
    """Maximise the horizontal distance from release to landing [m]."""

    label: ClassVar[str] = "range"
    unit: ClassVar[str] = "m"
    sense: ClassVar[str] = "max"
    grid: ClassVar[bool] = False

    def value(self, trajectory, y0):
        return end_outcomes(trajectory, y0).range


@final
class Target(Objective):
    """Land at (x, y) [m], optionally after ``flight_time`` [s].

    Attributes:
        x, y: target landing point [m].
        flight_time: target time aloft [s], or None.
        time_weight: weight of the time error [m²/s²].
    """

    x: float = eqx.field(converter=_float)
    y: float = eqx.field(converter=_float)
    flight_time: float | None = eqx.field(default=None, converter=_optional_float)
    time_weight: float = eqx.field(default=10.0, converter=_float)

    label: ClassVar[str] = "squared miss"
    unit: ClassVar[str] = "m^2"
    sense: ClassVar[str] = "min"
    grid: ClassVar[bool] = False

    def __check_init__(self):
        _check_numbers(self, finite=("x", "y", "time_weight"), positive=("flight_time",))

    def value(self, trajectory, y0):
        o = end_outcomes(trajectory, y0)
        miss = (o.x_land - self.x) ** 2 + (o.y_land - self.y) ** 2
        if self.flight_time is not None:
            miss = miss + self.time_weight * (o.t_land - self.flight_time) ** 2
        return miss

    def report(self, trajectory, y0):
        # The landing point is the final state's (x, y) (flight_outcomes' x_land,
        # y_land), read concretely: no solve-sized program just for a diagnostic.
        final = np.asarray(trajectory.y_final)
        miss = np.hypot(final[IX] - float(self.x), final[IY] - float(self.y))
        return {"miss_distance": float(miss)}


@final
class Curve(Objective):
    """Maximise the heading change to the left or right [rad].

    Attributes:
        direction: ``"left"`` (counter-clockwise from above) or ``"right"``.
        min_range: minimum range [m], enforced by a quadratic penalty, or None.
        range_weight: penalty weight [rad/m²].
    """

    direction: str = eqx.field(default="left", static=True)
    min_range: float | None = eqx.field(default=None, converter=_optional_float)
    range_weight: float = eqx.field(default=1.0, converter=_float)

    label: ClassVar[str] = "heading change"
    unit: ClassVar[str] = "rad"
    sense: ClassVar[str] = "max"

    def __check_init__(self):
        if self.direction not in ("left", "right"):
            raise ValueError(f"direction must be 'left' or 'right', got {self.direction!r}")
        _check_numbers(self, finite=("min_range", "range_weight"))

    def value(self, trajectory, y0):
        o = flight_outcomes(trajectory, y0)
        s = 1.0 if self.direction == "left" else -1.0
        v = s * o.heading_change
        if self.min_range is not None:
            v = v - self.range_weight * jnp.maximum(0.0, self.min_range - o.range) ** 2
        return v


def _region_weights(trajectory, x, y, radius, z_min, eps_r, eps_z):
    valid = jnp.isfinite(trajectory.ts) & (trajectory.ts <= trajectory.t_final)
    ys = jnp.where(valid[:, None], trajectory.ys, trajectory.y_final)
    r = jnp.hypot(ys[:, IX] - x, ys[:, IY] - y)
    # Rows past the end hold the final (landing) state at t_final, so the interval from
    # the last grid time to the landing is counted with the landing's weight, and the
    # value is continuous as the landing time crosses a grid time.
    inside = jax.nn.sigmoid((radius - r) / eps_r) * jax.nn.sigmoid((ys[:, IZ] - z_min) / eps_z)
    return inside, valid


@final
class Hover(Objective):
    """Maximise the time spent within ``radius`` of (x, y) at z ≥ ``z_min`` [s].

    Attributes:
        x, y: centre of the region [m].
        radius: horizontal radius R [m].
        z_min: lowest height counted [m].
        eps_r: smoothing width of the radial edge [m] (default 0.05 R).
        eps_z: smoothing width of the floor [m].
    """

    x: float = eqx.field(converter=_float)
    y: float = eqx.field(converter=_float)
    radius: float = eqx.field(converter=_float)
    z_min: float = eqx.field(default=0.5, converter=_float)
    eps_r: float | None = eqx.field(default=None, converter=_optional_float)
    eps_z: float = eqx.field(default=0.05, converter=_float)

    label: ClassVar[str] = "time inside"
    unit: ClassVar[str] = "s"
    sense: ClassVar[str] = "max"

    def __check_init__(self):
        _check_numbers(self, finite=("x", "y", "z_min"), positive=("radius", "eps_r", "eps_z"))

    def _weights(self, trajectory):
        eps_r = self.eps_r if self.eps_r is not None else 0.05 * self.radius
        return _region_weights(
            trajectory, self.x, self.y, self.radius, self.z_min, eps_r, self.eps_z
        )

    def value(self, trajectory, y0):
        w, valid = self._weights(trajectory)
        ts = jnp.where(valid, trajectory.ts, trajectory.t_final)
        return jnp.sum(0.5 * (w[1:] + w[:-1]) * (ts[1:] - ts[:-1]))

    def report(self, trajectory, y0):
        rows = trajectory.rows()
        t, pos = rows[:, 0], rows[:, 1:4]
        x, y, radius, z_min = (float(v) for v in (self.x, self.y, self.radius, self.z_min))
        g = np.minimum(radius - np.hypot(pos[:, 0] - x, pos[:, 1] - y), pos[:, 2] - z_min)
        inside = 0.0
        for k in range(len(t) - 1):
            a, b = g[k], g[k + 1]
            if a >= 0 and b >= 0:
                inside += t[k + 1] - t[k]
            elif a >= 0 or b >= 0:  # one crossing, located linearly
                frac = a / (a - b) if a >= 0 else b / (b - a)
                inside += frac * (t[k + 1] - t[k])
        return {"time_inside_exact": float(inside)}


@final
class Constraint(Objective):
    """A quadratic penalty ``weight · max(0, violation)²`` on an outcome.

    Attributes:
        outcome: one of ``OUTCOME_NAMES``.
        lower, upper: bounds on the outcome (either may be None).
        weight: penalty weight.
    """

    outcome: str = eqx.field(static=True)
    lower: float | None = eqx.field(default=None, converter=_optional_float)
    upper: float | None = eqx.field(default=None, converter=_optional_float)
    weight: float = eqx.field(default=10.0, converter=_float)

    unit: ClassVar[str] = ""  # weight x the outcome's unit squared
    sense: ClassVar[str] = "min"

    @property
    def label(self) -> str:
        return f"{self.outcome} penalty"

    @property
    def grid(self) -> bool:
        return self.outcome in ("max_height", "heading_change")

    def __check_init__(self):
        if self.outcome not in OUTCOME_NAMES:
            raise ValueError(f"unknown outcome {self.outcome!r}; expected one of {OUTCOME_NAMES}")
        if self.lower is None and self.upper is None:
            raise ValueError(f"constraint on {self.outcome} needs a lower or an upper bound")
        if self.lower is not None and self.upper is not None and self.lower > self.upper:
            raise ValueError(
                f"constraint on {self.outcome}: lower {float(self.lower)} exceeds upper "
                f"{float(self.upper)}"
            )
        _check_numbers(self, finite=("lower", "upper", "weight"))

    def value(self, trajectory, y0):
        outcomes = flight_outcomes if self.grid else end_outcomes
        v = getattr(outcomes(trajectory, y0), self.outcome)
        p = 0.0
        if self.lower is not None:
            p = p + jnp.maximum(0.0, self.lower - v) ** 2
        if self.upper is not None:
            p = p + jnp.maximum(0.0, v - self.upper) ** 2
        return self.weight * p


@final
class Combined(Objective):
    """A weighted sum of losses, ``Σ w_i loss_i`` (minimised).

    Attributes:
        terms: ``((weight, objective), ...)``; the weights are array leaves.
    """

    terms: tuple = eqx.field(converter=lambda terms: tuple((as_float(w), o) for w, o in terms))

    label: ClassVar[str] = "loss"
    unit: ClassVar[str] = ""
    sense: ClassVar[str] = "min"

    @property
    def name(self):
        return " + ".join(f"{float(w):g}*{o.name}" for w, o in self.terms)

    @property
    def grid(self) -> bool:
        return any(o.grid for _, o in self.terms)

    def value(self, trajectory, y0):
        return sum(w * o.loss(trajectory, y0) for w, o in self.terms)

    def report(self, trajectory, y0):
        out = {}
        for _, o in self.terms:
            out.update(o.report(trajectory, y0))
        return out

    def __add__(self, other):
        terms = other.terms if isinstance(other, Combined) else ((1.0, other),)
        return Combined(self.terms + tuple(terms))

    def __rmul__(self, weight):
        return Combined(tuple((as_float(weight) * w, o) for w, o in self.terms))
