"""The coefficient curves of discs (``frisbee discs --plot``).

Kept beside ``plot.py``: a figure of the aerodynamic model, not of a flight.
"""

from __future__ import annotations

import numpy as np

__all__ = ["plot_coefficients"]

_NAMES = (
    ("C_L", "lift C_L [-]"),
    ("C_D", "drag C_D [-]"),
    ("C_M", "pitching moment C_M [-] (nose-up > 0)"),
)


def plot_coefficients(presets, *, title: str | None = None, n: int = 721):
    """C_L(α), C_D(α) and C_M(α) of each disc over −90…90°, one line per disc.

    The convention is that of the wind-tunnel tables (``design/aerodynamics.md``
    §5): C_M positive nose-up, forces on ``q A``, the moment on ``q A d``.  A table
    disc's nodes are marked.

    Args:
        presets: :class:`~frisbee_jax.discs.DiscPreset` objects (or ``(label,
            coefficients)`` pairs).
        title: the figure title.
        n: points per curve.

    Returns:
        A matplotlib ``Figure`` with three panels.
    """
    from matplotlib.figure import Figure

    alpha_deg = np.linspace(-90.0, 90.0, n)
    fig = Figure(figsize=(12.0, 3.8), layout="constrained")
    axes = fig.subplots(1, 3, sharex=True)
    for preset in presets:
        label, c = (preset.name, preset.coefficients) if hasattr(preset, "name") else preset
        curves = c.coefficients_at(np.radians(alpha_deg))
        for ax, (key, _) in zip(axes, _NAMES, strict=True):
            (line,) = ax.plot(alpha_deg, np.asarray(curves[key]), label=label, lw=1.4)
            nodes = getattr(c, "alpha", None)
            if nodes is not None and not np.isscalar(nodes):
                scale = float(getattr(c, f"{key}_scale"))
                ax.plot(np.degrees(nodes), scale * np.asarray(getattr(c, key)), ".",
                        color=line.get_color(), ms=4)  # fmt: skip
    for ax, (_, ylabel) in zip(axes, _NAMES, strict=True):
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.set(xlabel="angle of attack α [deg]", ylabel=ylabel, xlim=(-90, 90))
        ax.set_xticks(np.arange(-90, 91, 30))
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize="small")
    if title:
        fig.suptitle(title)
    return fig
