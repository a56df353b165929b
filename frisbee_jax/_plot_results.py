"""The figures of results: a throw design (:func:`plot_design`), a coefficient fit
(:func:`plot_fit`) and a sweep (:func:`plot_sweep`), in the style of the flight
figures (``_plot_flight.py``)."""

from __future__ import annotations

import math
from types import MappingProxyType

import numpy as np

from ._plot_flight import (
    GRID,
    HIGHLIGHT,
    LEGEND,
    PATH_LEGEND_LAST,
    STATE_PANELS,
    TITLE,
    draw_path,
    draw_states,
    new_figure,
    panel,
    path_axes,
    path_legends,
    pretty_unit,
    release_text,
    rows_of,
    scaled,
    set_title,
    state_axes,
    track_distance,
)

# The units of the names on the axes of the result figures: Throw fields and outcomes.
UNITS = MappingProxyType({
    "speed": "m/s", "launch_angle": "rad", "heading": "rad", "nose": "rad", "roll": "rad",
    "spin": "rad/s", "height": "m", "x": "m", "y": "m", "phi_dot": "rad/s",
    "theta_dot": "rad/s", "spin_angle": "rad", "t_land": "s", "x_land": "m", "y_land": "m",
    "range": "m", "max_height": "m", "lateral": "m", "heading_change": "rad", "time_aloft": "s",
})  # fmt: skip


def _axis(name: str, degrees: bool) -> tuple[float, str]:
    """``(factor, axis label)`` of a Throw field or an outcome."""
    factor, unit = scaled(UNITS.get(name, ""), degrees)
    return factor, (f"{name} [{unit}]" if unit else name)


# ---------------------------------------------------------------------------
# Design


def _intervals(inside: np.ndarray, s: np.ndarray) -> list[tuple[float, float]]:
    """The ranges of ``s`` over which the boolean ``inside`` holds (row resolution)."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], inside.astype(int), [0]])))
    return [(float(s[a]), float(s[b - 1])) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def _mark_objective(axes: dict, objective, rows: np.ndarray) -> None:
    """The target point or the hover region on the two views of the designed flight."""
    from matplotlib.patches import Circle

    from .objectives import Hover, Target

    top, side = axes["top"], axes["side"]
    if not isinstance(objective, (Target, Hover)):
        return
    x, y = float(objective.x), float(objective.y)
    s = track_distance(rows)
    r_to = np.hypot(rows[:, 1] - x, rows[:, 2] - y)
    if isinstance(objective, Target):
        top.plot([x], [y], "X", color=HIGHLIGHT, ms=11, mec="w", label="target", zorder=3.5)
        # On the side view: at the ground, where the track passes nearest to the target.
        nearest = int(np.argmin(r_to))
        side.plot([s[nearest]], [0.0], "X", color=HIGHLIGHT, ms=11, mec="w",
                  label="target (nearest point of the track)", zorder=3.5)  # fmt: skip
        marks = ("target", "target (nearest point of the track)")
    else:
        radius, z_min = float(objective.radius), float(objective.z_min)
        region = f"region: within {radius:g} m of ({x:g}, {y:g}), z ≥ {z_min:g} m"
        top.add_patch(Circle((x, y), radius, color=HIGHLIGHT, alpha=0.15, label=region))
        top.plot([x], [y], "+", color=HIGHLIGHT, ms=10)
        for a, b in _intervals(r_to <= radius, s):
            side.axvspan(a, b, ymin=0.0, ymax=1.0, color=HIGHLIGHT, alpha=0.12,
                         label=region if not side.patches else "_region")  # fmt: skip
        side.axhline(z_min, color=HIGHLIGHT, ls="--", lw=1.0, label=f"z_min = {z_min:g} m")
        marks = (region, f"z_min = {z_min:g} m")
    names = [lab for lab in top.get_legend_handles_labels()[1] if lab not in marks]
    paths = tuple(n for n in names if n not in PATH_LEGEND_LAST and not n.startswith("every"))
    path_legends(axes, first=paths, last=marks)


def _convergence(ax, result, objective) -> None:
    from matplotlib.ticker import MaxNLocator

    history = objective.value_of_loss(np.asarray(result.history, dtype=float))
    steps = np.arange(1, len(history) + 1)
    ok = np.isfinite(history)
    if ok.any():
        ax.plot(steps[ok], history[ok], "o-", color="C0", ms=3,
                label="gradient descent (best of all starts)")  # fmt: skip
    else:
        ax.text(0.5, 0.5, "no step gave a finite value", ha="center", va="center",
                color=HIGHLIGHT, transform=ax.transAxes)  # fmt: skip
    if len(history):
        ax.set_xlim(0.5, len(history) + 0.5)
    rs = result.random_search_best
    if rs is not None and math.isfinite(rs.loss):
        ax.axhline(objective.value_of_loss(float(rs.loss)), color="C1", ls="--",
                   label=f"random search, best of {rs.n} throws")  # fmt: skip
    ax.set_title("convergence", **TITLE)
    ax.set(xlabel="optimiser step", ylabel=pretty_unit(objective.value_label))
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    if objective.sense == "min" and ok.any() and np.all(history[ok] > 0):
        ax.set_yscale("log")
    ax.grid(True, **GRID)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**LEGEND)


def plot_design(result, objective, trajectory=None, *, title=None, degrees=False,
                environment=None):  # fmt: skip
    """A designed throw: its path (top and side views, with the target point or the
    hover region), the convergence (the best value over all starts after each step
    against the random search's best) and the state histories of the designed flight.

    Args:
        result: a :class:`~frisbee_jax.DesignResult`.
        objective: its objective.
        trajectory: the designed release re-simulated with the ground on (on a fine
            output grid), or None when no start produced a valid flight: then only
            the convergence is drawn.
        title: figure title, over a line describing the designed release.
        degrees: angles in degrees in the state panels and the release.
        environment: the environment of the design, for the angle of attack
            relative to its wind (None: still air).

    Returns:
        The :class:`matplotlib.figure.Figure`.
    """
    if trajectory is None:
        fig = new_figure((12.0, 4.5))
        grid = fig.add_gridspec(1, 2)
        ax = fig.add_subplot(grid[0, 0])
        ax.text(0.5, 0.5, f"no designed flight:\n{result.status}", ha="center", va="center",
                color=HIGHLIGHT, fontsize="large", transform=ax.transAxes)  # fmt: skip
        ax.set_axis_off()
        _convergence(fig.add_subplot(grid[0, 1]), result, objective)
        set_title(fig, title, None)
        return fig
    rows = rows_of(trajectory)
    fig = new_figure((16.0, 12.0))
    grid = fig.add_gridspec(3, 3, height_ratios=(1.3, 1.0, 1.0))
    axes = path_axes(fig, grid[0, 0], grid[0, 1])
    draw_path(fig, axes, rows, landed=bool(trajectory.landed), ground=True,
              label="designed throw")  # fmt: skip
    _mark_objective(axes, objective, rows)
    _convergence(fig.add_subplot(grid[0, 2]), result, objective)
    cells = [grid[1 + i // 3, i % 3] for i in range(len(STATE_PANELS))]
    states = state_axes(fig, cells, degrees, environment)
    draw_states(fig, states, rows, None, degrees, environment)
    release = release_text(result.throw, degrees) if result.throw is not None else None
    set_title(fig, title, release)
    return fig


# ---------------------------------------------------------------------------
# Fit


def plot_fit(flights, result, names=None, *, title=None):
    """Measured (symbols) and predicted (lines) marker paths seen from above, per
    flight, as the paper's Fig. 3, and the residuals of all flights end to end
    (Fig. 4).  A fit that did not succeed says so in red in the title.

    Args:
        flights: the :class:`~frisbee_jax.markers.MarkerData` of each flight.
        result: the :class:`~frisbee_jax.FitResult` of fitting them.
        names: a name per flight for the panel titles (e.g. its file), or None.
        title: figure title.

    Returns:
        The :class:`matplotlib.figure.Figure`.
    """
    n = len(flights)
    names = [f"{k}" for k in range(n)] if names is None else [str(m) for m in names]
    cols = min(n, 3)
    n_rows = math.ceil(n / cols)
    fig = new_figure((max(4.5 * cols + 1.0, 9.0), 3.8 * n_rows + 3.2))
    grid = fig.add_gridspec(n_rows + 1, cols, height_ratios=[1.0] * n_rows + [0.8])
    for k, (data, r) in enumerate(zip(flights, result.residuals, strict=True)):
        ok = "" if result.simulation_ok[k] else " (simulation failed)"
        rms = result.rms_per_flight_m[k] * 1e3
        ax = panel(fig, grid[k // cols, k % cols], f"flight {k}: {names[k]}, RMS {rms:.3g} mm{ok}",
                   "x [m]", "y [m]")  # fmt: skip
        predicted = data.xyz + np.asarray(r)
        for i in np.unique(data.marker):
            rows_i = np.flatnonzero(data.marker == i)
            rows_i = rows_i[np.argsort(data.times[rows_i], kind="stable")]
            color = f"C{int(i) % 10}"
            ax.plot(*data.xyz[rows_i, :2].T, "o", ms=3, mfc="none", color=color,
                    label=f"marker {i}, measured")  # fmt: skip
            ax.plot(*predicted[rows_i, :2].T, "-", lw=1.2, color=color,
                    label=f"marker {i}, predicted")  # fmt: skip
        ax.set_aspect("equal", adjustable="datalim")
        if k == 0:
            ax.legend(fontsize="x-small", ncols=2)
    ax = panel(fig, grid[n_rows, :], f"residuals, RMS {result.rms_m * 1e3:.3g} mm",
               "row (flights end to end, in file order)",
               "predicted − measured [mm]")  # fmt: skip
    offset = 0
    for k, r in enumerate(result.residuals):
        r = np.asarray(r) * 1e3
        index = offset + np.arange(r.shape[0])
        for j, axis in enumerate("xyz"):
            ax.plot(index, r[:, j], ".", ms=2, color=f"C{j}", label=axis if k == 0 else None)
        offset += r.shape[0]
        if k < n - 1:
            ax.axvline(offset - 0.5, color="0.6", lw=0.8)
    ax.axhline(0.0, color="k", lw=0.6)
    ax.legend(fontsize="small", markerscale=4, loc="upper right")
    if result.status != "successful":
        failed = f"fit failed: {result.status} (the fitted values are not a solution)"
        fig.suptitle("\n".join(t for t in (title, failed) if t), color=HIGHLIGHT)
    else:
        set_title(fig, title, None)
    return fig


# ---------------------------------------------------------------------------
# Sweep


def plot_sweep(result, field, columns, varied=None, *, title=None, degrees=False):
    """An outcome ``field`` of a sweep over the throws that landed.

    Two varied fields with more than one value: a heat map with the other cells
    masked (grey) and the best landed cell marked; one: a line; otherwise (or
    for releases that are not a grid) a histogram.

    Args:
        result: a :class:`~frisbee_jax.SweepResult`.
        field: the outcome to show (one of ``OUTCOME_NAMES``).
        columns: ``{name: values}``, one value per throw, of the varied fields.
        varied: ``{name: axis values}`` of a grid in C order (the first name varies
            slowest), or None when the releases are not a grid.
        title: figure title (the outcome and the number landed are appended).
        degrees: angles (fields and outcomes in rad or rad/s) in degrees.

    Returns:
        The :class:`matplotlib.figure.Figure`.
    """
    from matplotlib import colormaps
    from matplotlib.ticker import MaxNLocator

    landed = np.asarray(result.landed)
    f_scale, label = _axis(field, degrees)
    values = f_scale * np.asarray(getattr(result.outcomes, field), dtype=float)
    unit = label[len(field) + 2 : -1] if label != field else ""
    axes = {k: a for k, a in (varied or {}).items() if len(a) > 1}
    best = int(np.argmax(np.where(landed, values, -np.inf))) if landed.any() else None
    best_label = None if best is None else f"best: {values[best]:.4g} {unit}".rstrip()
    n_bad = int((~landed).sum())
    fig = new_figure((7.5, 5.5))
    head = f"{field}, {int(landed.sum())} of {len(landed)} landed"
    set_title(fig, head if title is None else f"{title}: {head}", None)
    if len(axes) == 2:
        (xn, xa), (yn, ya) = axes.items()
        (xs, xlabel), (ys, ylabel) = _axis(xn, degrees), _axis(yn, degrees)
        ax = panel(fig, 111, f"{field} over the grid", xlabel, ylabel)
        ax.grid(False)
        shape = tuple(len(a) for a in varied.values())
        keep = tuple(slice(None) if len(a) > 1 else 0 for a in varied.values())
        grid = np.ma.masked_array(values.reshape(shape)[keep], ~landed.reshape(shape)[keep])
        cmap = colormaps["viridis"].with_extremes(bad="0.85")
        # The first field on x: rows of the C-ordered grid are x, so transpose.
        mesh = ax.pcolormesh(xs * np.asarray(xa), ys * np.asarray(ya), grid.T,
                             shading="nearest", cmap=cmap)  # fmt: skip
        fig.colorbar(mesh, ax=ax, label=label)
        if n_bad:
            ax.plot([], [], "s", color="0.85", label=f"not landed or failed ({n_bad})")
        if best is not None:
            ax.plot(xs * columns[xn][best], ys * columns[yn][best], "*", ms=16,
                    color=HIGHLIGHT, mec="w", label=best_label)  # fmt: skip
    elif len(axes) == 1:
        ((xn, _),) = axes.items()
        xs, xlabel = _axis(xn, degrees)
        ax = panel(fig, 111, f"{field} against {xn}", xlabel, label)
        x = xs * np.asarray(columns[xn])
        ax.plot(x, np.where(landed, values, np.nan), "o-", ms=4, color="C0", label="landed")
        if n_bad:
            ax.plot(x[~landed], np.full(n_bad, 0.02), "x", color="0.4",
                    transform=ax.get_xaxis_transform(), label="not landed or failed")  # fmt: skip
        if best is not None:
            ax.plot(x[best], values[best], "*", ms=16, color=HIGHLIGHT, mec="w", label=best_label)
    else:
        ax = panel(fig, 111, f"distribution of {field}", label, "throws")
        ax.hist(
            values[landed], bins=min(50, max(5, int(np.sqrt(landed.sum())))), color="C0", ec="white"
        )
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        if best is not None:
            ax.axvline(values[best], color=HIGHLIGHT, ls="--", label=best_label)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**LEGEND)
    return fig
