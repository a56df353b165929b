"""Frames and rotations of the 1-2-3 Euler set.

Frames (see ``design/equations.md``):

* N — inertial, x and y horizontal, z up.
* A — N rotated by φ about n1.
* B — A rotated by θ about a2; the non-spinning frame in which the state's
  velocities are expressed.
* C — B rotated by γ about b3; body-fixed.
* D — B rotated by β about b3, with d1 along the projection of the velocity
  on the disc plane; the aerodynamic frame.

``R_x``, ``R_y``, ``R_z`` are active rotation matrices: ``R_x(φ) @ v_A`` gives
the N components of a vector with A components ``v_A``.
"""

import jax.numpy as jnp
from jaxtyping import Array, Float

__all__ = ["R_x", "R_y", "R_z", "T_NB", "R_NC"]


def R_x(a: Float[Array, ""]) -> Float[Array, "3 3"]:
    """Active rotation by ``a`` [rad] about the first axis."""
    c, s = jnp.cos(a), jnp.sin(a)
    o, z = jnp.ones_like(a), jnp.zeros_like(a)
    return jnp.array([[o, z, z], [z, c, -s], [z, s, c]])


def R_y(a: Float[Array, ""]) -> Float[Array, "3 3"]:
    """Active rotation by ``a`` [rad] about the second axis."""
    c, s = jnp.cos(a), jnp.sin(a)
    o, z = jnp.ones_like(a), jnp.zeros_like(a)
    return jnp.array([[c, z, s], [z, o, z], [-s, z, c]])


def R_z(a: Float[Array, ""]) -> Float[Array, "3 3"]:
    """Active rotation by ``a`` [rad] about the third axis."""
    c, s = jnp.cos(a), jnp.sin(a)
    o, z = jnp.ones_like(a), jnp.zeros_like(a)
    return jnp.array([[c, -s, z], [s, c, z], [z, z, o]])


def T_NB(phi: Float[Array, ""], theta: Float[Array, ""]) -> Float[Array, "3 3"]:
    """The paper's Eq. 1: maps B components to N components, ``R_x(φ) R_y(θ)``."""
    return R_x(phi) @ R_y(theta)


def R_NC(
    phi: Float[Array, ""], theta: Float[Array, ""], gamma: Float[Array, ""]
) -> Float[Array, "3 3"]:
    """Attitude of the body frame C: maps C components to N components."""
    return R_x(phi) @ R_y(theta) @ R_z(gamma)
