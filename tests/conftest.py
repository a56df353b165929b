"""Test configuration: float64 for the whole suite (physics and gradient checks)."""

import jax

jax.config.update("jax_enable_x64", True)
