"""Figures: of a flight, of a throw design, of a coefficient fit and of a sweep.

Every function draws on a :class:`matplotlib.figure.Figure` built with the object
API, so nothing here needs a display or touches pyplot's global state or backend,
and every figure has the same style: panel titles on the left, a light grid, one
colour per variable (state panels) or per trajectory (paths), release and landing
marks drawn as their legend shows them.  A trajectory is **unbatched and
concrete** (index a vmapped batch first); the data drawn are
:meth:`Trajectory.rows`: the output grid up to the end of the flight plus the
exact final (landing) row, so the ``inf`` padding past a landing never reaches a
plot.

* :func:`plot_states` — the state histories in six panels: a) x, y, z; b) u, v,
  w and the speed; c) φ, θ; d) the wobble rates φ', θ'; e) the spin rate γ'
  (apart from the wobble rates, which it would flatten); f) the angle of attack
  α (γ itself grows without bound and is omitted, as in the paper's Figs. 5, 6);
* :func:`plot_path` — top view (x–y, equal aspect) and side view (z against the
  distance along the ground track), with the release, the landing, dots every
  so many seconds and the ground z = 0 when the flight ran with it;
* :func:`plot_flight` — both in one figure (the CLI's ``simulate --plot``);
* :func:`plot_design` — a designed throw: its path with the target or the hover
  region, the convergence against the random search, and its state histories;
* :func:`plot_fit` — measured and predicted marker paths per flight (the paper's
  Fig. 3) and the residuals (Fig. 4);
* :func:`plot_sweep` — an outcome over a sweep's grid (heat map, line or
  histogram);
* :func:`plot_coefficients` — C_L, C_D and C_M of discs against the angle of
  attack (``frisbee discs --plot``);
* :func:`save_figure` — an atomic write to png, pdf or svg; :func:`show` — a
  figure as a PNG in a notebook.

Angles are in radians unless ``degrees=True``.  A new figure's title gives the
release (speed, spin and angles).  Passing the figure of an earlier call as
``fig`` overlays another trajectory on the same panels in the next line style
(solid, dashed, dotted, dash-dot), which is how the paper's printed coefficients
and the reconstruction are compared.

References:
    M. Hubbard and S. A. Hummel, "Simulation of Frisbee Flight", Figs. 3 to 6.
"""

from __future__ import annotations

import os
import secrets
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING

from ._plot_discs import plot_coefficients
from ._plot_flight import plot_flight, plot_path, plot_states
from ._plot_results import plot_design, plot_fit, plot_sweep

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "plot_states",
    "plot_path",
    "plot_flight",
    "plot_design",
    "plot_fit",
    "plot_sweep",
    "plot_coefficients",
    "save_figure",
    "show",
]

_FORMATS = MappingProxyType({".png": "png", ".pdf": "pdf", ".svg": "svg"})


def save_figure(fig: Figure, path: str | os.PathLike) -> Path:
    """Writes a figure to ``path`` atomically, creating parent directories.

    The figure is written to a temporary file in the destination directory and
    moved into place with :func:`os.replace`, so a reader never sees a partial
    file and an existing file is either kept or fully replaced.

    Args:
        fig: the figure.
        path: destination; the suffix (``.png``, ``.pdf`` or ``.svg``) picks the format.

    Returns:
        The destination as a :class:`~pathlib.Path`.

    Raises:
        ValueError: for an unsupported suffix.
    """
    path = Path(path)
    fmt = _FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise ValueError(
            f"cannot tell the figure format from {path.name!r}: use one of " + ", ".join(_FORMATS)
        )
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")
    try:
        # "xb" creates a new file with the usual permissions (umask), unlike mkstemp's 0600.
        with open(tmp, "xb") as fh:
            fig.savefig(fh, format=fmt)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def show(fig: Figure, dpi: float = 80) -> None:
    """Shows a figure in a notebook, as a PNG, whatever matplotlib's backend.

    Args:
        fig: the figure.
        dpi: resolution of the PNG [dots per inch].

    Raises:
        ImportError: outside IPython (there is nowhere to show it; use
            :func:`save_figure`).
    """
    import io

    from IPython.display import Image, display

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    display(Image(buffer.getvalue()))
