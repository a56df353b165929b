"""The 12-component state of a disc in flight.

The state vector ``y`` is ordered as the paper's Table 3::

    y = (x, y, z, u, v, w, φ, θ, γ, φ', θ', γ')

* x, y, z — centre of mass in the inertial frame N (z up) [m];
* u, v, w — centre-of-mass velocity, components in the non-spinning frame B [m/s];
* φ, θ, γ — the 1-2-3 Euler angles [rad];
* φ', θ', γ' — their time derivatives [rad/s].
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from ._arrays import as_float

__all__ = ["State", "STATE_NAMES"]

STATE_NAMES: tuple[str, ...] = (
    "x", "y", "z", "u", "v", "w", "phi", "theta", "gamma", "phi_dot", "theta_dot", "gamma_dot",
)  # fmt: skip
"""Names of the 12 state components, in the order of the state vector."""

# Named positions in a state vector (``y[..., IZ]``, ``y[..., VELOCITY]``) for code that
# works on raw arrays instead of a State (traced solves: plain static indices, free).
IX, IY, IZ, IU, IV, IW, IPHI, ITHETA, IGAMMA, IPHI_DOT, ITHETA_DOT, IGAMMA_DOT = range(12)
POSITION = slice(IX, IZ + 1)  # x, y, z in N
VELOCITY = slice(IU, IW + 1)  # u, v, w in B
ANGLES = slice(IPHI, IGAMMA + 1)  # φ, θ, γ
RATES = slice(IPHI_DOT, IGAMMA_DOT + 1)  # φ', θ', γ'


class State(eqx.Module):
    """A named 12-state: see the module docstring for frames and units.

    Attributes:
        x, y, z: position of the centre of mass in N [m].
        u, v, w: velocity of the centre of mass in B [m/s].
        phi, theta, gamma: 1-2-3 Euler angles [rad].
        phi_dot, theta_dot, gamma_dot: Euler angle rates [rad/s].
    """

    x: Float[Array, ""] = eqx.field(converter=as_float)
    y: Float[Array, ""] = eqx.field(converter=as_float)
    z: Float[Array, ""] = eqx.field(converter=as_float)
    u: Float[Array, ""] = eqx.field(converter=as_float)
    v: Float[Array, ""] = eqx.field(converter=as_float)
    w: Float[Array, ""] = eqx.field(converter=as_float)
    phi: Float[Array, ""] = eqx.field(converter=as_float)
    theta: Float[Array, ""] = eqx.field(converter=as_float)
    gamma: Float[Array, ""] = eqx.field(converter=as_float)
    phi_dot: Float[Array, ""] = eqx.field(converter=as_float)
    theta_dot: Float[Array, ""] = eqx.field(converter=as_float)
    gamma_dot: Float[Array, ""] = eqx.field(converter=as_float)

    @classmethod
    def from_array(cls, y: Float[ArrayLike, "12"]) -> "State":
        """Builds a State from a state vector ordered as :data:`STATE_NAMES`."""
        # Concrete values are split in NumPy (each field placed without a program, D34);
        # eager indexing of a JAX array compiled a slice and a reshape.
        y = jnp.asarray(y) if isinstance(y, jax.core.Tracer) else np.asarray(y)
        if y.shape[-1:] != (12,):
            raise ValueError(f"a state vector has 12 components, got shape {y.shape}")
        return cls(*(y[..., i] for i in range(12)))

    def to_array(self) -> Float[Array, "12"]:
        """The state vector, ordered as :data:`STATE_NAMES`."""
        return _to_array(self)

    def as_dict(self) -> dict[str, float]:
        """The state as ``{name: float}`` (unbatched, concrete values only)."""
        return {n: float(getattr(self, n)) for n in STATE_NAMES}


# One small compiled program on concrete values instead of eager operations (each a
# program of its own); inlined under a trace.
_to_array = jax.jit(lambda state: jnp.stack([getattr(state, n) for n in STATE_NAMES], axis=-1))
