"""A human-friendly release, :class:`Throw`, and its exact conversion to the 12-state.

Angles (see the figure in ``design/throw.md``):

* ``launch_angle`` — elevation of the release velocity above the horizontal [rad];
* ``heading`` — azimuth of the release velocity, from +x towards +y (to the
  thrower's left), counter-clockwise seen from above [rad];
* ``nose`` — the angle of attack at release [rad]: the disc plane is pitched
  nose-up by ``nose`` relative to the velocity, so α(0) = ``nose`` exactly in
  still air (in wind, α is that of the air-relative velocity);
* ``roll`` — bank of the disc about the velocity direction [rad]; **positive rolls
  the right edge down** (seen by the thrower).  For a right-hand backhand (RHBH)
  throw, roll < 0 is *hyzer* (left/outside edge down) and roll > 0 is *anhyzer*;
  for a right-hand forehand it is the other way round;
* ``spin`` — spin rate ω3 about the disc axis b3 (up) [rad/s].  **Negative is
  clockwise seen from above**, the spin of a RHBH (or left-hand forehand) throw;
  positive is a RHFH (or left-hand backhand) throw;
* ``phi_dot``, ``theta_dot`` — wobble: the Euler rates φ', θ' at release [rad/s];
  they are rates of the 1-2-3 angles, which are tied to the x and y axes, so the same
  values at another ``heading`` are a different physical wobble: changing ``heading``
  rotates the whole flight about the vertical only when both are zero;
* ``spin_angle`` — γ at release [rad] (where the markers are; no effect on flight).

Construction, with e_v the velocity direction, e_r = (sin H, −cos H, 0) the
horizontal right and e_u = e_r × e_v: the disc axis is
``b3 = −sin(nose) e_v + cos(nose) (cos(roll) e_u + sin(roll) e_r)``; then
θ = asin(b3·n1), φ = atan2(−b3·n2, b3·n3) (since b3 = T e3), (u, v, w) = Tᵀ v_N and
γ' = spin − φ' sin θ.  :meth:`Throw.from_state` inverts it exactly.
"""

import dataclasses
import functools
import math
import warnings

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from . import _exported
from ._arrays import as_float
from ._text import SUMMARY_WIDTH, UNITS, fill
from .frames import T_NB
from .state import STATE_NAMES, State

__all__ = ["Throw", "THROW_FIELDS"]

THROW_FIELDS: tuple[str, ...] = (
    "speed", "launch_angle", "heading", "nose", "roll", "spin", "height",
    "x", "y", "phi_dot", "theta_dot", "spin_angle",
)  # fmt: skip
"""Names of the :class:`Throw` fields."""


def _f(default):
    return eqx.field(default=default, converter=as_float)


PLAUSIBLE_SPEED = 60.0
"""[m/s]: a release faster than this gets a warning (a plausibility bound, not physics:
the model itself has no speed limit)."""


def _concrete(x):
    """``x`` as a NumPy value, or None when it is traced."""
    return None if isinstance(x, jax.core.Tracer) else np.asarray(x)


class Throw(eqx.Module):
    """A release described as a person would: speed, angles, spin, height.

    Attributes (angles are documented in the module docstring):
        speed: release speed |v| [m/s].
        launch_angle: elevation of the velocity [rad].
        heading: azimuth of the velocity, from +x towards +y [rad].
        nose: angle of attack at release [rad].
        roll: bank about the velocity, positive right edge down [rad].
        spin: spin rate ω3 [rad/s]; negative = clockwise from above (RHBH).
        height: release height z [m].
        x, y: release position [m].
        phi_dot, theta_dot: wobble, the Euler rates φ', θ' [rad/s].
        spin_angle: γ at release [rad].

    Example (float64 on): the 12-state of a release, and back::

        >>> import frisbee_jax as fj
        >>> throw = fj.Throw(speed=14.0, launch_angle=0.1, nose=0.05, spin=-60.0, height=1.0)
        >>> state = throw.to_state()
        >>> round(float(state.u), 4), round(float(state.w), 4), round(float(state.theta), 4)
        (13.9825, -0.6997, -0.15)
        >>> back = fj.Throw.from_state(state)
        >>> round(float(back.speed), 10), round(float(back.nose), 10)
        (14.0, 0.05)
    """

    speed: Float[Array, ""] = _f(14.0)
    launch_angle: Float[Array, ""] = _f(0.1)
    heading: Float[Array, ""] = _f(0.0)
    nose: Float[Array, ""] = _f(0.05)
    roll: Float[Array, ""] = _f(0.0)
    spin: Float[Array, ""] = _f(-60.0)
    height: Float[Array, ""] = _f(1.0)
    x: Float[Array, ""] = _f(0.0)
    y: Float[Array, ""] = _f(0.0)
    phi_dot: Float[Array, ""] = _f(0.0)
    theta_dot: Float[Array, ""] = _f(0.0)
    spin_angle: Float[Array, ""] = _f(0.0)

    def _velocity_frame(self):
        cL, sL = jnp.cos(self.launch_angle), jnp.sin(self.launch_angle)
        cH, sH = jnp.cos(self.heading), jnp.sin(self.heading)
        zero = jnp.zeros_like(cH)
        e_v = jnp.stack([cL * cH, cL * sH, sL])
        e_r = jnp.stack([sH, -cH, zero])
        e_u = jnp.cross(e_r, e_v)
        return e_v, e_r, e_u

    def __check_init__(self):
        # Concrete values only (a traced Throw is checked by the solve's status).
        speed = _concrete(self.speed)
        if speed is not None:
            # A negative speed is never a throw.  A non-finite one is an error for one
            # throw; in a batch it is reported per throw (the status invalid_input).
            if np.any(speed < 0) or (speed.ndim == 0 and not np.isfinite(speed)):
                raise ValueError(f"speed = {speed} m/s must be a finite number >= 0")
            if np.any(speed > PLAUSIBLE_SPEED):
                warnings.warn(
                    f"speed = {np.max(speed):g} m/s is above {PLAUSIBLE_SPEED:g} m/s, more "
                    "than a thrown disc plausibly flies: check the units (m/s)",
                    UserWarning,
                    stacklevel=3,
                )

    def to_state(self) -> State:
        """The exact 12-state of this release."""
        # Through the store of traced programs when the command line set one up
        # (_exported.py): a later process loads the conversion instead of tracing it.
        return _exported.call("throw.to_state", _to_state, (self,), (), _state_tree())

    def _to_state(self) -> State:
        e_v, e_r, e_u = self._velocity_frame()
        cn, sn = jnp.cos(self.nose), jnp.sin(self.nose)
        b3 = -sn * e_v + cn * (jnp.cos(self.roll) * e_u + jnp.sin(self.roll) * e_r)
        theta = jnp.arcsin(jnp.clip(b3[0], -1.0, 1.0))
        phi = jnp.arctan2(-b3[1], b3[2])
        u, v, w = T_NB(phi, theta).T @ (self.speed * e_v)
        gamma_dot = self.spin - self.phi_dot * jnp.sin(theta)
        return State(
            self.x, self.y, self.height, u, v, w, phi, theta, self.spin_angle,
            self.phi_dot, self.theta_dot, gamma_dot,
        )  # fmt: skip

    @classmethod
    def from_state(cls, state: State) -> "Throw":
        """The release that :meth:`to_state` maps to ``state`` (its inverse).

        The velocity must not be vertical (the heading and roll are then undefined).
        """
        return _from_state(cls, state)

    @classmethod
    def _from_state(cls, state: State) -> "Throw":
        T = T_NB(state.phi, state.theta)
        v_N = T @ jnp.stack([state.u, state.v, state.w])
        b3 = T[:, 2]
        speed = jnp.linalg.norm(v_N)
        launch = jnp.arcsin(jnp.clip(v_N[2] / speed, -1.0, 1.0))
        heading = jnp.arctan2(v_N[1], v_N[0])
        probe = cls(speed=speed, launch_angle=launch, heading=heading)
        e_v, e_r, e_u = probe._velocity_frame()
        nose = jnp.arcsin(jnp.clip(-jnp.dot(b3, e_v), -1.0, 1.0))
        roll = jnp.arctan2(jnp.dot(b3, e_r), jnp.dot(b3, e_u))
        spin = state.phi_dot * jnp.sin(state.theta) + state.gamma_dot
        return cls(
            speed=speed, launch_angle=launch, heading=heading, nose=nose, roll=roll,
            spin=spin, height=state.z, x=state.x, y=state.y, phi_dot=state.phi_dot,
            theta_dot=state.theta_dot, spin_angle=state.gamma,
        )  # fmt: skip

    @classmethod
    def grid(cls, varied: dict, fixed: dict | None = None) -> tuple["Throw", dict]:
        """Every combination of the values of the ``varied`` fields (``{field: 1-D
        values}``) in C order (the first field varies slowest), with the ``fixed``
        fields (``{field: value}``) the same in every throw and the other fields at
        their defaults: a batched Throw, and its columns ``{field: NumPy array of one
        value per throw}``, the varied fields then the fixed ones.

        Raises:
            ValueError: a value that the Throw rejects.
        """
        fixed = dict(fixed or {})
        n = math.prod(len(values) for values in varied.values())
        mesh = np.meshgrid(*varied.values(), indexing="ij")
        columns = {name: m.ravel() for name, m in zip(varied, mesh, strict=True)}
        throws = cls(**{k: jnp.asarray(v) for k, v in columns.items()}, **fixed)
        return throws, columns | {name: np.full(n, value) for name, value in fixed.items()}

    def as_dict(self) -> dict[str, float]:
        """The fields as ``{name: float}`` (concrete values only)."""
        return {n: float(getattr(self, n)) for n in THROW_FIELDS}

    def summary_line(self, width: int = SUMMARY_WIDTH) -> str:
        """The release as the summaries of ``frisbee`` show it (``release      speed
        14 m/s, ...``): speed to height, then the other fields not at their defaults,
        filled to ``width``.  Concrete values only."""
        values = self.as_dict()
        defaults = {f.name: f.default for f in dataclasses.fields(Throw)}
        shown = [*THROW_FIELDS[:7], *(k for k in THROW_FIELDS[7:] if values[k] != defaults[k])]
        text = ", ".join(f"{k} {values[k]:g} {UNITS[k]}" for k in shown)
        return fill("release      ", text, width=width)


# The conversions as compiled programs: called on concrete values (the command line,
# a user's script) each is one small compilation, not one per primitive (eager JAX
# compiles every operation of a new shape on its own: some thirty programs here);
# under a trace they are inlined as nested calls.
_to_state = jax.jit(Throw._to_state)


@functools.cache
def _state_tree():
    """The tree structure of a :class:`State` (every field an array)."""
    return jax.tree.structure(State(*([np.zeros(())] * len(STATE_NAMES))))


_from_state = jax.jit(lambda cls, state: cls._from_state(state), static_argnums=0)
