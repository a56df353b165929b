"""Input validation: one table of rules, checked on concrete values and on traced ones.

Each :class:`Rule` of :data:`RULES` is a condition an input of a flight must meet,
written once: a name, a predicate ``broken(xp, **values)`` built from operators and
``xp`` functions (``xp`` is NumPy for concrete values, ``jax.numpy`` for traced ones),
the values of the inputs it reads (``items``), and a message template.  From the table:

* :func:`check_inputs` raises a ``ValueError`` with the message of the first broken
  rule, for whatever is concrete among the inputs (the Python boundary, before any
  work starts);
* :func:`invalid_input_mask` is every rule as one traced boolean, which ``simulate``
  turns into the status ``invalid_input`` (never a NaN);
* :func:`rule_error` evaluates one rule on given values, for the CLI's checks of an
  option that becomes such a value later (``design --fix height``).

Rules that only concern Python structure (an option's allowed values, a table's
nodes) stay in the constructors of their classes; they have no traced form.
"""

import dataclasses
from collections.abc import Callable, Iterable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .state import IZ, STATE_NAMES
from .tables import TableCoefficients

__all__ = ["Inputs", "Rule", "RULES", "check_inputs", "invalid_input_mask", "rule_error"]

_DISC_FIELDS = ("mass", "I_axial", "I_diametral", "diameter", "area")
_ARRAY_INPUTS = ("y0", "coefficients", "disc", "environment", "t_end", "ts")


class Inputs(NamedTuple):
    """What the rules read: a flight's inputs (each optional: the rules of a missing
    one do not apply) and whether it stops at the ground."""

    y0: Any = None
    coefficients: Any = None
    disc: Any = None
    environment: Any = None
    t_end: Any = None
    ts: Any = None
    ground: bool = False


Item = tuple[dict[str, str], dict[str, Any]]
"""One case of a rule: the labels of its message and the values its predicate reads."""


@dataclasses.dataclass(frozen=True)
class Rule:
    """A condition on the inputs.

    Attributes:
        name: identifies the rule (tests, :func:`rule_error`).
        message: a ``str.format`` template over an item's labels and values.
        broken: ``broken(xp, **values)``: true where the rule is broken.
        items: the cases it applies to, ``(labels, values)``, for some inputs.
    """

    name: str
    message: str
    broken: Callable[..., Any]
    items: Callable[[Inputs], Iterable[Item]]


def _one(**values) -> tuple[Item, ...]:
    return (({}, values),)


def _fields(obj, names) -> list[Item]:
    """One item per named attribute of ``obj`` (none when ``obj`` is None)."""
    return [] if obj is None else [({"name": n}, {"value": getattr(obj, n)}) for n in names]


def _table(i: Inputs) -> bool:
    return isinstance(i.coefficients, TableCoefficients)


def _option(i: Inputs, name: str) -> str | None:
    """An option of linear coefficients (None for none or a table disc's)."""
    return None if i.coefficients is None or _table(i) else getattr(i.coefficients, name)


def _gravity(i: Inputs):
    return None if i.environment is None else i.environment.gravity


def _needs_gravity(condition: Callable[[Inputs], bool]):
    """The items of a rule on g alone that applies where ``condition`` holds."""
    return lambda i: _one(g=_gravity(i)) if _gravity(i) is not None and condition(i) else ()


def _rate_terms(i: Inputs) -> Iterable[Item]:
    if _gravity(i) is None or _option(i, "damping_scale") != "sqrt(d/g)":
        return ()
    g = _gravity(i)
    return [({"name": n}, {"g": g, "value": getattr(i.coefficients, n)}) for n in ("C_Rp", "C_Mq")]


def _positive(xp, value):
    return ~xp.isfinite(value) | (value <= 0)


def _not_finite(xp, value):
    return ~xp.isfinite(value)


RULES: tuple[Rule, ...] = (
    Rule(
        "state_finite",
        "initial state {name} = {value} is not finite",
        _not_finite,
        lambda i: (
            ()
            if i.y0 is None
            else [({"name": n}, {"value": i.y0[k]}) for k, n in enumerate(STATE_NAMES)]
        ),
    ),
    Rule(
        "release_above_ground",
        "initial z = {z:.6g} m is at or below the ground; release above z = 0",
        lambda xp, z: z <= 0,
        lambda i: _one(z=i.y0[IZ]) if i.y0 is not None and i.ground else (),
    ),
    Rule(
        "coefficient_finite",
        "coefficient {name} = {value} is not finite",
        _not_finite,
        lambda i: _fields(i.coefficients, getattr(i.coefficients, "parameter_names", ())),
    ),
    Rule(
        "zero_lift_needs_lift_slope",
        "drag_min 'zero_lift' needs C_la != 0 (alpha0 = -C_lo/C_la)",
        lambda xp, C_la: C_la == 0,
        lambda i: _one(C_la=i.coefficients.C_la) if _option(i, "drag_min") == "zero_lift" else (),
    ),
    Rule(
        "disc_positive",
        "disc {name} = {value} must be positive and finite",
        _positive,
        lambda i: _fields(i.disc, _DISC_FIELDS),
    ),
    Rule(
        "disc_inertia",
        "disc I_axial = {I_a} exceeds 2 * I_diametral = 2 * {I_d}: "
        "no rigid body has such inertia (I_a <= 2 I_d)",
        lambda xp, I_a, I_d: I_a > 2 * I_d,
        lambda i: () if i.disc is None else _one(I_a=i.disc.I_axial, I_d=i.disc.I_diametral),
    ),
    Rule(
        "air_density_positive",
        "air_density = {value} kg/m^3 must be positive and finite",
        _positive,
        lambda i: () if i.environment is None else _one(value=i.environment.air_density),
    ),
    Rule(
        "gravity_non_negative",
        "gravity = {g} m/s^2 must be non-negative and finite",
        lambda xp, g: ~xp.isfinite(g) | (g < 0),
        _needs_gravity(lambda i: True),
    ),
    Rule(
        "table_roll_needs_gravity",
        "C_Rr (on the spin scaled by sqrt(d/g)) needs gravity > 0",
        lambda xp, g, C_Rr: (g == 0) & (C_Rr != 0),
        lambda i: (
            _one(g=_gravity(i), C_Rr=i.coefficients.C_Rr)
            if _gravity(i) is not None and _table(i)
            else ()
        ),
    ),
    Rule(
        "spin_scale_needs_gravity",
        "spin_scale 'sqrt(d/g)' needs gravity > 0, got gravity = 0",
        lambda xp, g: g == 0,
        _needs_gravity(lambda i: _option(i, "spin_scale") == "sqrt(d/g)"),
    ),
    Rule(
        "spin_down_needs_gravity",
        "spin_down 'dynamic_pressure' needs gravity > 0, got gravity = 0",
        lambda xp, g: g == 0,
        _needs_gravity(lambda i: _option(i, "spin_down") == "dynamic_pressure"),
    ),
    Rule(
        "damping_needs_gravity",
        "{name} (on the rate scaled by sqrt(d/g), damping_scale 'sqrt(d/g)') needs gravity > 0",
        lambda xp, g, value: (g == 0) & (value != 0),
        _rate_terms,
    ),
    Rule(
        "wind_finite",
        "wind{path} = {value} is not finite",
        _not_finite,
        lambda i: (
            ()
            if i.environment is None
            else [
                ({"path": jax.tree_util.keystr(path)}, {"value": leaf})
                for path, leaf in jax.tree_util.tree_leaves_with_path(i.environment.wind)
            ]
        ),
    ),
    Rule(
        "t_end_positive",
        "t_end = {value} s must be positive and finite",
        _positive,
        lambda i: () if i.t_end is None else _one(value=i.t_end),
    ),
    Rule(
        "output_times_finite",
        "output times ts must be finite",
        _not_finite,
        lambda i: () if i.ts is None else _one(value=i.ts),
    ),
)
"""Every rule, in the order they are checked (the first broken one is reported)."""

_BY_NAME = {rule.name: rule for rule in RULES}


def _numpy(x):
    """``x`` as a NumPy value, or itself when it is traced."""
    return x if isinstance(x, jax.core.Tracer) else np.asarray(x)


def _error(rule: Rule, labels: dict, values: dict) -> str | None:
    """The message of ``rule`` if its concrete (NumPy) ``values`` break it; None when
    they keep it or one of them is traced."""
    if any(isinstance(v, jax.core.Tracer) for v in values.values()):
        return None
    if not np.any(rule.broken(np, **values)):
        return None
    return rule.message.format(**labels, **values)


def check_inputs(inputs: Inputs) -> None:
    """Raises ``ValueError`` with the message of the first rule that the concrete
    values among ``inputs`` break (traced ones are left to :func:`invalid_input_mask`)."""
    inputs = inputs._replace(**{f: jax.tree.map(_numpy, getattr(inputs, f)) for f in _ARRAY_INPUTS})
    for rule in RULES:
        for labels, values in rule.items(inputs):
            message = _error(rule, labels, values)
            if message is not None:
                raise ValueError(message)


def invalid_input_mask(inputs: Inputs):
    """Whether ``inputs`` break any rule, as one traced boolean.

    Each rule's predicate is evaluated once, on the values of all its items side by
    side (one vector per argument, the items' values broadcast together and
    flattened), and the count of broken cases is one ``dot`` of the joined results
    with ones.  Written item by item with ``|``, or reduced rule by rule (XLA splits
    the reduction of a concatenation into one per piece, joined with ``or``), the
    mask was a chain of scalar operations, and XLA's fusion copied it into every
    consumer: a solve's program recomputed the whole mask in each of the 30-odd
    fusions that select its placeholders for an invalid throw, a third of the
    program of ``simulate``'s solve (design/decisions.md D37).
    """
    broken = []
    for rule in RULES:
        columns: dict[str, list] = {}
        for _, values in rule.items(inputs):
            arrays = jnp.broadcast_arrays(*(jnp.asarray(v) for v in values.values()))
            for name, array in zip(values, arrays, strict=True):
                columns.setdefault(name, []).append(jnp.ravel(array))
        if columns:
            stacked = {name: jnp.concatenate(parts) for name, parts in columns.items()}
            broken.append(jnp.ravel(rule.broken(jnp, **stacked)))
    if not broken:
        return jnp.asarray(False)
    cases = jnp.concatenate(broken).astype(jnp.float32)
    return jnp.dot(cases, jnp.ones_like(cases)) > 0


def rule_error(name: str, **values) -> str | None:
    """The message of the rule ``name`` if the concrete ``values`` break it, else None."""
    return _error(_BY_NAME[name], {}, {k: np.asarray(v) for k, v in values.items()})


def check_output_times(ts, t_end) -> None:
    """Raises ``ValueError`` unless concrete output times are 1-D, finite,
    non-decreasing and within ``[0, t_end]``."""
    if ts.ndim != 1:
        raise ValueError(f"output times ts must be 1-D, got shape {ts.shape}")
    t, t1 = (None if isinstance(x, jax.core.Tracer) else np.asarray(x) for x in (ts, t_end))
    if t is None or t.size == 0:
        return
    check_inputs(Inputs(ts=t))
    if np.any(np.diff(t) < 0):
        raise ValueError("output times ts must be non-decreasing")
    if t[0] < 0 or (t1 is not None and t[-1] > t1):
        raise ValueError(f"output times ts must lie in [0, t_end = {t1}], got [{t[0]}, {t[-1]}]")
