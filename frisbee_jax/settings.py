"""How a flight is solved: one :class:`SolveSettings` object, its defaults in one place.

Every entry point that solves flights (``simulate``, ``outcomes``, ``sweep``,
``design_throw``, ``fit``) takes ``settings=`` and reads its solver, tolerances,
grid, end time, step budget, root tolerance and adjoint from it; the command
line takes its defaults from the same numbers (``_defaults.py``, which needs no
JAX).  Three named defaults exist: :data:`ACCURATE` (single flights, gradients and
fits), :data:`THROUGHPUT` (sweeps: Dopri8 at 1e-6, chosen by measurement) and
:data:`DESIGN` (throw design).
"""

import dataclasses
import math
from typing import TYPE_CHECKING, Literal

import equinox as eqx

from . import _defaults

__all__ = ["SolveSettings", "ACCURATE", "THROUGHPUT", "DESIGN", "SOLVERS", "ADJOINTS"]

SOLVERS = ("tsit5", "dopri5", "dopri8")
"""The diffrax Runge–Kutta solvers a flight can be solved with."""

ADJOINTS = ("reverse", "forward")
"""How derivatives are taken through a solve (see :class:`SolveSettings`)."""

# diffrax is imported where a solve is built, not here: a process that runs a solve
# from the store of traced programs (_exported.py) never imports it.
if TYPE_CHECKING:
    import diffrax
    import jax

_SOLVER_CLASSES = {"tsit5": "Tsit5", "dopri5": "Dopri5", "dopri8": "Dopri8"}


class SolveSettings(eqx.Module):
    """Solver settings of a flight: static configuration, hashable, not traced.

    Attributes:
        solver: the diffrax solver, one of :data:`SOLVERS` (adaptive, with an
            embedded error estimate).
        rtol, atol: relative and absolute tolerances of diffrax's PID step-size
            controller [-, state units].
        dt: spacing of the regular output grid of ``simulate`` [s]; ``None`` for
            none (only the final state).
        t_end: latest end time [s]; a throw still in the air then has not landed.
        max_steps: step budget per throw (attempted steps); past it the status is
            ``max_steps_reached``.
        root_tol: tolerance of the Newton root find of the landing time [s];
            ``None``: ``max(1e-12, 100 ε)`` of the state's float type (1e-12 in
            float64, about 1e-5 in float32).
        adjoint: ``"reverse"`` (diffrax's ``RecursiveCheckpointAdjoint``, for
            ``jax.grad``/``jacrev``) or ``"forward"`` (``ForwardMode``, for
            ``jax.jvp``/``jacfwd`` and forward-mode least squares).
    """

    solver: Literal["tsit5", "dopri5", "dopri8"] = eqx.field(
        default=_defaults.ACCURATE["solver"], static=True
    )
    rtol: float = eqx.field(default=_defaults.ACCURATE["rtol"], static=True)
    atol: float = eqx.field(default=_defaults.ACCURATE["atol"], static=True)
    dt: float | None = eqx.field(default=_defaults.ACCURATE["dt"], static=True)
    t_end: float = eqx.field(default=_defaults.ACCURATE["t_end"], static=True)
    max_steps: int = eqx.field(default=_defaults.ACCURATE["max_steps"], static=True)
    root_tol: float | None = eqx.field(default=_defaults.ACCURATE["root_tol"], static=True)
    adjoint: Literal["reverse", "forward"] = eqx.field(
        default=_defaults.ACCURATE["adjoint"], static=True
    )

    def __check_init__(self):
        if self.solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {self.solver!r}")
        if self.adjoint not in ADJOINTS:
            raise ValueError(f"adjoint must be one of {ADJOINTS}, got {self.adjoint!r}")
        for name in ("rtol", "atol", "t_end"):
            value = getattr(self, name)
            if not (_is_number(value) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive finite number, got {value!r}")
        if self.dt is not None and not (
            _is_number(self.dt) and math.isfinite(self.dt) and self.dt > 0
        ):
            raise ValueError(f"dt must be a positive number of seconds or None, got {self.dt!r}")
        if self.root_tol is not None and not (
            _is_number(self.root_tol) and math.isfinite(self.root_tol) and self.root_tol > 0
        ):
            raise ValueError(f"root_tol must be a positive number or None, got {self.root_tol!r}")
        if not (isinstance(self.max_steps, int) and self.max_steps >= 1):
            raise ValueError(f"max_steps must be a positive integer, got {self.max_steps!r}")

    def replace(self, **changes) -> "SolveSettings":
        """A copy with some fields changed (``None`` values in ``changes`` other than
        ``dt`` and ``root_tol`` are ignored, so optional keyword arguments pass through)."""
        fields = {f.name for f in dataclasses.fields(self)}
        unknown = set(changes) - fields
        if unknown:
            raise TypeError(f"unknown solver setting(s): {sorted(unknown)}")
        kept = {k: v for k, v in changes.items() if v is not None or k in ("dt", "root_tol")}
        return dataclasses.replace(self, **kept)

    def solve_key(self) -> "SolveSettings":
        """These settings as a compiled solve depends on them: ``t_end``, ``dt``,
        ``rtol``, ``atol`` and ``root_tol`` reach the solve as values (an end-time
        array, output times, an array of the two tolerances, a root tolerance), so
        here they take their defaults.  Passed to the jitted solves, it lets a new end
        time, output grid or tolerance reuse the compiled program."""
        return dataclasses.replace(
            self,
            t_end=_defaults.ACCURATE["t_end"],
            dt=None,
            rtol=_defaults.ACCURATE["rtol"],
            atol=_defaults.ACCURATE["atol"],
            root_tol=_defaults.ACCURATE["root_tol"],
        )

    def tolerances(self, dtype) -> "jax.Array":
        """``(rtol, atol)`` as an array of ``dtype``: what the jitted solves take as a
        value (:meth:`solve_key`).  Placed without a compiled program."""
        from ._arrays import as_dtype

        return as_dtype([self.rtol, self.atol], dtype)

    def diffrax_solver(self) -> "diffrax.AbstractAdaptiveSolver":
        """The diffrax solver instance."""
        import diffrax

        return getattr(diffrax, _SOLVER_CLASSES[self.solver])()

    def diffrax_adjoint(self) -> "diffrax.AbstractAdjoint":
        """The diffrax adjoint instance."""
        import diffrax

        if self.adjoint == "forward":
            return diffrax.ForwardMode()
        return diffrax.RecursiveCheckpointAdjoint()

    def root_tolerance(self, eps: float) -> float:
        """:attr:`root_tol`, or its default for a float type of machine epsilon ``eps``."""
        return self.root_tol if self.root_tol is not None else max(1e-12, 100 * eps)

    def as_dict(self) -> dict:
        """The settings as a plain dict (for JSON)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


ACCURATE = SolveSettings(**_defaults.ACCURATE)
"""Single flights, gradients and coefficient fits: Tsit5 at rtol = atol = 1e-8."""

THROUGHPUT = SolveSettings(**_defaults.THROUGHPUT)
"""Sweeps: Dopri8 at rtol = atol = 1e-6."""

DESIGN = SolveSettings(**_defaults.DESIGN)
"""Throw design: Tsit5 at rtol = atol = 1e-6, objectives on a 0.05 s grid, 4096 steps at
most, forward-mode derivatives."""
