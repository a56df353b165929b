"""The figures of one flight (:func:`plot_states`, :func:`plot_path`,
:func:`plot_flight`) and the style every figure of :mod:`frisbee_jax.plot` shares.

Which trajectories a figure already holds is read back from its own artists
(each trajectory's lines carry a ``gid`` with its run index and label), so no
state is kept outside the figure.
"""

from __future__ import annotations

import math
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np

from .state import IPHI, ITHETA, POSITION, STATE_NAMES, VELOCITY

# Matplotlib is imported by the functions that draw, not with this module.
if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

# ---------------------------------------------------------------------------
# One style for every figure (read-only mappings: constants, not state)

TITLE = MappingProxyType({"loc": "left", "fontsize": "medium"})  # panel titles
LEGEND = MappingProxyType({"fontsize": "small", "loc": "best"})
GRID = MappingProxyType({"alpha": 0.3})
LINESTYLES = ("-", "--", ":", "-.")  # one per trajectory of an overlay
HIGHLIGHT = "C3"  # targets, regions, the best of a sweep
# Marks on paths in fixed colours, so that each mark looks as its legend entry does.
RELEASE = MappingProxyType(
    {"marker": "o", "ms": 7, "mfc": "white", "mec": "k", "mew": 1.3, "ls": "none"}
)
LANDING = MappingProxyType({"marker": "v", "ms": 8, "mfc": "k", "mec": "k", "ls": "none"})
TICK = MappingProxyType({"marker": "o", "ms": 3.5, "mfc": "0.25", "mec": "none", "ls": "none"})
GROUND = MappingProxyType({"color": "0.45", "lw": 1.0})
_TICK_STEPS = (0.05, 0.1, 0.2, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0)  # [s]
MAX_TICKS = 8  # time ticks along a path at most

_STATES_TAG = "frisbee_jax.states."
_PATH_TAG = "frisbee_jax.path."
_RUN_GID = "frisbee_jax.run:"  # + "<index>:<label>" on each trajectory's main lines
_RUNS_LEGEND = "frisbee_jax.runs"
# The column of each state in rows(); 0 is t.
_COLUMN = MappingProxyType({name: 1 + i for i, name in enumerate(STATE_NAMES)})


def new_figure(figsize) -> Figure:
    from matplotlib.figure import Figure

    return Figure(figsize=figsize, layout="constrained")


def panel(fig: Figure, cell, title: str, xlabel: str, ylabel: str, label: str = "") -> Axes:
    """An axes in the common style: title on the left, light grid."""
    ax = fig.add_subplot(cell, label=label)
    ax.set_title(title, **TITLE)
    ax.set(xlabel=xlabel, ylabel=ylabel)
    ax.grid(True, **GRID)
    return ax


def legend(ax: Axes, first=(), last=(), skip=()) -> None:
    """The axes' legend, entries whose label is in ``first`` first and in ``last``
    last, without those in ``skip`` (already explained by a neighbour's legend)."""

    def rank(label: str) -> tuple[int, int]:
        if label in first:
            return (0, first.index(label))
        if label in last:
            return (2, last.index(label))
        return (1, 0)

    pairs = [hl for hl in zip(*ax.get_legend_handles_labels(), strict=True) if hl[1] not in skip]
    if pairs:
        pairs.sort(key=lambda hl: rank(hl[1]))
        ax.legend(*zip(*pairs, strict=True), **LEGEND)
    elif ax.get_legend() is not None:
        ax.get_legend().remove()


def once(ax: Axes, label: str) -> str:
    """``label`` for the first artist of that name in ``ax``; hidden from the legend after."""
    artists = [*ax.get_lines(), *ax.patches, *ax.collections]
    return "_" + label if any(a.get_label() == label for a in artists) else label


def set_title(fig: Figure, title: str | None, release: str | None, overlay: bool = False):
    """The figure title: ``title`` over the description of the release.

    On an ``overlay`` (another trajectory drawn on the figure), None keeps the
    title there, and the release line stays only while every release is the same.
    """
    import textwrap

    if overlay:
        old = fig.get_suptitle()
        head, sep, old_release = old.partition("release: ")
        title = " ".join(head.split()) if title is None else title
        same = sep and " ".join((sep + old_release).split()) == release
        release = release if same else None
    # About ten characters of the title's font per inch of figure.
    width = max(40, int(10.5 * fig.get_figwidth()))
    lines = [textwrap.fill(title, width)] if title else []
    if release:
        # Broken between the quantities, never inside "name value unit".
        rows = [""]
        for part in release.split(", "):
            if rows[-1] and len(rows[-1]) + len(part) + 2 > width:
                rows.append("")
            rows[-1] += (", " if rows[-1] else "") + part
        lines.append(",\n".join(rows))
    if lines or overlay:
        fig.suptitle("\n".join(lines))


# ---------------------------------------------------------------------------
# Units


def angle_unit(degrees: bool) -> tuple[float, str]:
    """The factor from radians and the unit of the angles drawn."""
    return (180.0 / math.pi, "deg") if degrees else (1.0, "rad")


def scaled(unit: str, degrees: bool) -> tuple[float, str]:
    """``(factor, unit)`` of a quantity in ``unit`` drawn with or without degrees."""
    if degrees and unit in ("rad", "rad/s"):
        return 180.0 / math.pi, unit.replace("rad", "deg")
    return 1.0, unit


def pretty_unit(unit: str) -> str:
    return unit.replace("^2", "²")


def release_text(throw, degrees: bool = False) -> str:
    """``"release: speed 14 m/s, spin -60 rad/s, launch angle 0.1 rad, ..."``."""
    a, unit = angle_unit(degrees)
    d = {k: float(v) for k, v in throw.as_dict().items()}

    def num(x: float) -> str:
        # No exponents; round-off of the conversion from the state (1e-15) is 0.
        x = 0.0 if abs(x) < 1e-9 else x
        return f"{x:.0f}" if abs(x) >= 1000 else f"{x:.3g}"

    parts = [
        f"speed {num(d['speed'])} m/s",
        f"spin {num(a * d['spin'])} {unit}/s",
        f"launch angle {num(a * d['launch_angle'])} {unit}",
        f"nose {num(a * d['nose'])} {unit}",
        f"roll {num(a * d['roll'])} {unit}",
        f"heading {num(a * d['heading'])} {unit}",
        f"height {num(d['height'])} m",
    ]
    wobble = [f"{s} {num(a * d[k])} {unit}/s" for k, s in (("phi_dot", "φ'"), ("theta_dot", "θ'"))]
    if d["phi_dot"] or d["theta_dot"]:
        parts += wobble
    return "release: " + ", ".join(parts)


def _release_of(rows: np.ndarray, degrees: bool) -> str:
    from .state import State
    from .throw import Throw

    return release_text(Throw.from_state(State.from_array(rows[0, 1:])), degrees)


# ---------------------------------------------------------------------------
# Rows and the quantities drawn


def rows_of(trajectory) -> np.ndarray:
    """The rows ``(t, *state)`` of one unbatched trajectory."""
    ts = getattr(trajectory, "ts", None)
    if ts is None or not callable(getattr(trajectory, "rows", None)):
        raise TypeError(f"expected a Trajectory, got {type(trajectory).__name__}")
    if np.ndim(ts) != 1:
        raise ValueError(
            "plotting needs one unbatched trajectory (ts.ndim == 1), got ts with shape "
            f"{np.shape(ts)}; index the batch first, e.g. jax.tree.map(lambda a: a[i], batch)"
        )
    rows = trajectory.rows()
    if rows.shape[0] == 0:
        raise ValueError("the trajectory has no output rows to plot (simulated with dt=None?)")
    return rows


def _air_velocity(rows: np.ndarray, environment) -> np.ndarray:
    """(u, v, w) relative to the air, in B, per row [m/s]."""
    velocity = rows[:, 1:][:, VELOCITY]  # rows: t, then the state
    if environment is None:
        return velocity
    import jax
    import jax.numpy as jnp

    from .frames import T_NB

    def wind_in_B(row):
        t, y = row[0], row[1:]
        return T_NB(y[IPHI], y[ITHETA]).T @ environment.wind(y[POSITION], t)

    return velocity - np.asarray(jax.vmap(wind_in_B)(jnp.asarray(rows)))


def quantities(rows: np.ndarray, environment=None) -> dict[str, np.ndarray]:
    """Every state by name, plus ``speed`` |v| [m/s] and ``alpha`` α [rad], the angle
    of attack (relative to the air of ``environment``; still air without one)."""
    q = {name: rows[:, col] for name, col in _COLUMN.items()}
    for name in ("phi", "theta"):
        # The solve reports the angles in (-π, π]; a continuous curve reads better.
        q[name] = np.unwrap(q[name])
    q["speed"] = np.linalg.norm(rows[:, 1:][:, VELOCITY], axis=1)
    u, v, w = _air_velocity(rows, environment).T
    q["alpha"] = np.arctan2(-w, np.hypot(u, v))  # as aerodynamics.aero_quantities
    return q


def track_distance(rows: np.ndarray) -> np.ndarray:
    """Distance along the ground track (x, y) from the release, per row [m]."""
    steps = np.hypot(np.diff(rows[:, _COLUMN["x"]]), np.diff(rows[:, _COLUMN["y"]]))
    return np.concatenate([[0.0], np.cumsum(steps)])


def tick_step(duration: float) -> float:
    """The spacing [s] of the time ticks along a path of ``duration``."""
    for step in _TICK_STEPS:
        if duration / step <= MAX_TICKS:
            return step
    return _TICK_STEPS[-1]


# ---------------------------------------------------------------------------
# Runs (trajectories) already drawn on a figure, read back from the artists


def _run_gid(k: int, label: str | None) -> str:
    return f"{_RUN_GID}{k}:{label or ''}"


def runs(ax: Axes) -> list[str | None]:
    """The labels of the trajectories drawn on ``ax``, in order (None: unlabelled)."""
    found: dict[int, str | None] = {}
    for line in ax.get_lines():
        gid = line.get_gid() or ""
        if gid.startswith(_RUN_GID):
            k, _, label = gid[len(_RUN_GID) :].partition(":")
            found.setdefault(int(k), label or None)
    return [found[k] for k in sorted(found)]


def _run_names(labels: list[str | None]) -> list[str]:
    return [f"trajectory {k + 1}" if lab is None else lab for k, lab in enumerate(labels)]


def _tagged_axes(fig: Figure, tag: str, names) -> dict[str, Axes] | None:
    """The axes of ``fig`` labelled ``tag + name`` for each name, or None if there are none."""
    found = {ax.get_label()[len(tag) :]: ax for ax in fig.axes if ax.get_label().startswith(tag)}
    if not found:
        return None
    if set(found) != set(names):
        raise ValueError(f"fig has an incomplete set of {tag.rstrip('.')} panels: {sorted(found)}")
    return found


def figure_for(fig, tag: str, names, figsize) -> tuple[Figure, dict | None]:
    from matplotlib.figure import Figure

    if fig is None:
        return new_figure(figsize), None
    if not isinstance(fig, Figure):
        raise TypeError(f"fig must be a matplotlib.figure.Figure, got {type(fig).__name__}")
    axes = _tagged_axes(fig, tag, names)
    if axes is None and fig.axes:
        raise ValueError(
            f"fig has axes but none made by this module for this plot ({tag.rstrip('.')}); "
            "pass a figure returned by it, an empty figure, or None"
        )
    return fig, axes


def _outside(fig: Figure, loc: str) -> str:
    # "outside" legend placement needs the constrained layout engine.
    from matplotlib.layout_engine import ConstrainedLayoutEngine

    constrained = isinstance(fig.get_layout_engine(), ConstrainedLayoutEngine)
    return f"outside {loc}" if constrained else loc


# ---------------------------------------------------------------------------
# State histories

# (tag, title, unit kind, ((quantity, symbol), ...)); units: "m", "m/s", "angle", "rate".
STATE_PANELS: tuple[tuple[str, str, str, tuple[tuple[str, str], ...]], ...] = (
    ("position", "a) position", "m", (("x", "x"), ("y", "y"), ("z", "z"))),
    ("velocity", "b) velocity in B, speed", "m/s",
     (("u", "u"), ("v", "v"), ("w", "w"), ("speed", "speed |v|"))),
    ("attitude", "c) attitude", "angle", (("phi", "φ"), ("theta", "θ"))),
    ("wobble", "d) wobble rates", "rate", (("phi_dot", "φ'"), ("theta_dot", "θ'"))),
    ("spin", "e) spin rate", "rate", (("gamma_dot", "γ'"),)),
    ("alpha", "f) angle of attack", "angle", (("alpha", "α"),)),
)  # fmt: skip
STATE_TAGS = tuple(tag for tag, *_ in STATE_PANELS)


def _state_unit(kind: str, degrees: bool) -> tuple[float, str]:
    a, unit = angle_unit(degrees)
    return {"angle": (a, unit), "rate": (a, f"{unit}/s")}.get(kind, (1.0, kind))


def state_axes(fig: Figure, cells, degrees: bool, environment) -> dict[str, Axes]:
    axes = {}
    for (tag, title, kind, names), cell in zip(STATE_PANELS, cells, strict=True):
        if tag == "alpha":
            title += " (relative to the air)" if environment is not None else " (still air)"
        unit = f"[{_state_unit(kind, degrees)[1]}]"
        ylabel = f"{names[0][1]} {unit}" if len(names) == 1 else unit  # one: named on the axis
        axes[tag] = panel(fig, cell, title, "t [s]", ylabel, _STATES_TAG + tag)
    return axes


def _check_units(axes: dict[str, Axes], degrees: bool) -> None:
    unit = f"[{angle_unit(degrees)[1]}]"
    if axes["attitude"].get_ylabel() != unit:  # the attitude panel names no variable
        drawn = "degrees" if "deg" in axes["attitude"].get_ylabel() else "radians"
        raise ValueError(f"fig shows angles in {drawn}; pass degrees={drawn == 'degrees'}")


def draw_states(fig: Figure, axes, rows, label, degrees: bool, environment) -> None:
    from matplotlib.lines import Line2D

    _check_units(axes, degrees)
    k = len(runs(axes["position"]))
    style = LINESTYLES[k % len(LINESTYLES)]
    q = quantities(rows, environment)
    t = rows[:, 0]
    for tag, _, kind, names in STATE_PANELS:
        ax, factor = axes[tag], _state_unit(kind, degrees)[0]
        for j, (name, symbol) in enumerate(names):
            (line,) = ax.plot(t, factor * q[name], ls=style, color=f"C{j}", label=symbol)
            line.set_gid(_run_gid(k, label))
            if k:
                line.set_label("_" + symbol)  # the panel legend names each variable once
        if len(names) > 1:
            legend(ax)
    labels = runs(axes["position"])
    for old in [lg for lg in fig.legends if lg.get_label() == _RUNS_LEGEND]:
        old.remove()
    if len(labels) > 1 or label is not None:
        # Which trajectory is which (by line style), for the whole figure.
        handles = [
            Line2D([], [], color="0.25", ls=LINESTYLES[i % len(LINESTYLES)], label=name)
            for i, name in enumerate(_run_names(labels))
        ]
        runs_legend = fig.legend(
            handles=handles, loc=_outside(fig, "lower center"), ncols=len(handles)
        )
        runs_legend.set_label(_RUNS_LEGEND)


# ---------------------------------------------------------------------------
# Path


def path_axes(fig: Figure, top_cell, side_cell) -> dict[str, Axes]:
    top = panel(fig, top_cell, "top view", "x [m]", "y [m]", _PATH_TAG + "top")
    top.set_aspect("equal", adjustable="datalim")
    side = panel(
        fig, side_cell, "side view along the ground track",
        "distance along the ground track [m]", "z [m]", _PATH_TAG + "side",
    )  # fmt: skip
    return {"top": top, "side": side}


PATH_LEGEND_LAST = ("release", "landing", "ground (z = 0)")


def draw_path(fig: Figure, axes, rows, *, landed: bool, ground: bool, label) -> None:
    top, side = axes["top"], axes["side"]
    k = len(runs(top))
    style, color = LINESTYLES[k % len(LINESTYLES)], f"C{k}"
    t, x, y, z = rows[:, 0], rows[:, _COLUMN["x"]], rows[:, _COLUMN["y"]], rows[:, _COLUMN["z"]]
    s = track_distance(rows)
    step = _tick_label_step(top, t[-1] - t[0])
    ticks = np.arange(step, t[-1] - 0.25 * step, step) if t[-1] > t[0] else np.array([])
    tick_label = f"every {step:g} s"
    for ax, (h, v) in ((top, (x, y)), (side, (s, z))):
        (line,) = ax.plot(h, v, ls=style, color=color, lw=1.6)
        line.set_gid(_run_gid(k, label))
        if ticks.size:
            th, tv = np.interp(ticks, t, h), np.interp(ticks, t, v)
            ax.plot(th, tv, **TICK, label=once(ax, tick_label), zorder=3)
            if k == 0:  # the first trajectory's ticks are labelled with their time
                for tk, a, b in zip(ticks, th, tv, strict=True):
                    ax.annotate(f"{tk:g} s", (a, b), xytext=(4, 4), textcoords="offset points",
                                fontsize="x-small", color="0.25")  # fmt: skip
        ax.plot(h[:1], v[:1], **RELEASE, label=once(ax, "release"), zorder=4)
        if landed:
            ax.plot(h[-1:], v[-1:], **LANDING, label=once(ax, "landing"), zorder=4)
    if ground and once(side, "ground (z = 0)") == "ground (z = 0)":
        side.axhline(0.0, **GROUND, label="ground (z = 0)", zorder=1)
    labels = runs(top)
    names = ["path"] if labels == [None] else _run_names(labels)
    for ax in (top, side):
        for line in ax.get_lines():
            gid = line.get_gid() or ""
            if gid.startswith(_RUN_GID):
                line.set_label(names[int(gid[len(_RUN_GID) :].partition(":")[0])])
    path_legends(axes, first=tuple(names), last=(tick_label, *PATH_LEGEND_LAST))


def path_legends(axes, first=(), last=()) -> None:
    """The legends of the two views: the side view's names only what the top
    view's does not (the ground, for one)."""
    legend(axes["top"], first=first, last=last)
    shown = axes["top"].get_legend_handles_labels()[1]
    legend(axes["side"], first=first, last=last, skip=shown)


def _tick_label_step(top: Axes, duration: float) -> float:
    """The tick spacing of the figure: the first trajectory's (read from its legend
    label), or one for ``duration`` if this is the first."""
    for line in top.get_lines():
        label = line.get_label().lstrip("_")
        if label.startswith("every ") and label.endswith(" s"):
            return float(label[len("every ") : -len(" s")])
    return tick_step(duration)


# ---------------------------------------------------------------------------
# The public functions


def plot_states(trajectory, *, title=None, label=None, fig=None, degrees=False, environment=None):
    """Plots the state histories and the speed and angle of attack in six panels.

    Panels: a) x, y, z [m]; b) u, v, w (velocity components in the non-spinning
    frame B, not the derivatives of x, y, z) and the speed |v| [m/s]; c) φ, θ;
    d) the wobble rates φ', θ'; e) the spin rate γ' (on its own axes: it is ten
    times the wobble rates); f) the angle of attack α.  γ itself grows without
    bound and is omitted, as in the paper's Figs. 5 and 6.

    Args:
        trajectory: one unbatched :class:`~frisbee_jax.Trajectory`.
        title: figure title; a new figure also gets a line describing the release.
        label: name of this trajectory in the figure legend (e.g. the coefficient
            preset).
        fig: ``None`` for a new figure; a figure returned by :func:`plot_states`
            or :func:`plot_flight` to overlay this trajectory in the next line
            style (dashed for the second); or an empty figure to draw on.
        degrees: angles in degrees and rates in deg/s (default radians).
        environment: the :class:`~frisbee_jax.Environment` flown in, for the angle
            of attack relative to its wind; None: still air.

    Returns:
        The :class:`matplotlib.figure.Figure`.

    Raises:
        ValueError: for a batched trajectory (``ts.ndim != 1``), one without
            output rows, a ``fig`` that holds other axes, or one drawn in the
            other angle unit.
    """
    rows = rows_of(trajectory)
    fig, axes = figure_for(fig, _STATES_TAG, STATE_TAGS, (11.0, 9.5))
    new = axes is None
    if new:
        grid = fig.add_gridspec(3, 2)
        axes = state_axes(fig, [grid[i // 2, i % 2] for i in range(6)], degrees, environment)
    draw_states(fig, axes, rows, label, degrees, environment)
    set_title(fig, title, _release_of(rows, degrees), overlay=not new)
    return fig


def plot_path(trajectory, *, title=None, label=None, fig=None, ground=None):
    """Plots the path of the centre of mass: a top view (x–y) and a side view (z
    against the distance along the ground track, so that a curved or angled flight
    shows its true length).

    The top view has equal aspect (the true shape of the curve seen from above:
    x forward, y to the left).  The release is a white circle, the landing (when
    the trajectory landed) a black triangle, and small dots mark the time along
    the path (labelled on the first trajectory).

    Args:
        trajectory: one unbatched :class:`~frisbee_jax.Trajectory`.
        title: figure title; a new figure also gets a line describing the release.
        label: name of this trajectory in the legends.
        fig: ``None`` for a new figure; a figure returned by :func:`plot_path` or
            :func:`plot_flight` to overlay this trajectory (next colour and line
            style); or an empty figure to draw on.
        ground: whether the flight was simulated with the ground (draws the line
            z = 0); None: when the trajectory landed.

    Returns:
        The :class:`matplotlib.figure.Figure`.

    Raises:
        ValueError: for a batched trajectory (``ts.ndim != 1``), one without
            output rows, or a ``fig`` that holds other axes.
    """
    rows = rows_of(trajectory)
    landed = bool(trajectory.landed)
    fig, axes = figure_for(fig, _PATH_TAG, ("top", "side"), (7.5, 8.0))
    new = axes is None
    if new:
        grid = fig.add_gridspec(2, 1, height_ratios=(1.3, 1.0))
        axes = path_axes(fig, grid[0, 0], grid[1, 0])
    ground = landed if ground is None else bool(ground)
    draw_path(fig, axes, rows, landed=landed, ground=ground, label=label)
    set_title(fig, title, _release_of(rows, False), overlay=not new)
    return fig


def plot_flight(trajectory, *, title=None, label=None, ground=None, degrees=False,
                environment=None):  # fmt: skip
    """Plots one flight: the two views of :func:`plot_path` and the six state panels
    of :func:`plot_states`, in one figure (the CLI's ``--plot``).

    The result can be passed as ``fig`` to :func:`plot_states` and
    :func:`plot_path` to overlay another trajectory.

    Args:
        trajectory: one unbatched :class:`~frisbee_jax.Trajectory`.
        title: figure title, over a line describing the release.
        label: name of this trajectory in the legends.
        ground: whether the ground was on (see :func:`plot_path`).
        degrees: angles in degrees (see :func:`plot_states`).
        environment: the environment flown in (see :func:`plot_states`).

    Returns:
        The :class:`matplotlib.figure.Figure`.

    Raises:
        ValueError: for a batched trajectory (``ts.ndim != 1``) or one without
            output rows.
    """
    rows = rows_of(trajectory)
    landed = bool(trajectory.landed)
    fig = new_figure((17.0, 10.0))
    grid = fig.add_gridspec(3, 3, width_ratios=(1.25, 1.0, 1.0))
    path = path_axes(fig, grid[0:2, 0], grid[2, 0])
    states = state_axes(fig, [grid[i // 2, 1 + i % 2] for i in range(6)], degrees, environment)
    draw_path(fig, path, rows, landed=landed, ground=landed if ground is None else ground,
              label=label)  # fmt: skip
    draw_states(fig, states, rows, label, degrees, environment)
    set_title(fig, title, _release_of(rows, degrees))
    return fig
