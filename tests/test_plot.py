"""Tests of frisbee_jax.plot: panels, plotted data, overlays, atomic saving."""

import os
import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from matplotlib.figure import Figure

import frisbee_jax as fj
from frisbee_jax.plot import plot_flight, plot_path, plot_states, save_figure

# Columns of Trajectory.rows(): 0 is t, then STATE_NAMES.
COL = {name: 1 + i for i, name in enumerate(fj.STATE_NAMES)}
STATE_PANEL_NAMES = (
    ("x", "y", "z"),
    ("u", "v", "w"),
    ("phi", "theta"),
    ("phi_dot", "theta_dot", "gamma_dot"),
)
N_OUT = 31  # same output-grid length for every flight here: one jit compile for the module


@pytest.fixture(scope="module")
def flights():
    """bffl8 (reconstruction) over 0.5 s (in the air) and 1.5 s (lands at about 0.97 s)."""
    flight = fj.paper_flight("bffl8")

    def run(t_end):
        ts = jnp.linspace(0.0, t_end, N_OUT)
        return fj.simulate(flight.state0, flight.reconstructed, t_end=t_end, ts=ts, ground=True)

    air, landed = run(0.5), run(1.5)
    assert air.status_name == "reached_t_end" and not bool(air.landed)
    assert landed.status_name == "landed" and bool(landed.landed)
    return air, landed


def _data_lines(ax):
    """Lines of an axes that carry trajectory data (not the ground line or markers)."""
    return [
        ln
        for ln in ax.get_lines()
        if ln.get_marker() == "None" and not ln.get_label().startswith("ground")
    ]


def test_plot_states_panels_and_data(flights):
    air, _ = flights
    rows = air.rows()
    fig = plot_states(air, title="bffl8")
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 4
    assert fig.get_suptitle() == "bffl8"
    for ax, names, title in zip(fig.axes, STATE_PANEL_NAMES, "abcd", strict=True):
        assert ax.get_title(loc="left").startswith(f"{title})")
        assert ax.get_xlabel() == "t [s]"
        lines = ax.get_lines()
        assert len(lines) == len(names)
        for line, name in zip(lines, names, strict=True):
            np.testing.assert_array_equal(line.get_xdata(), rows[:, 0])
            np.testing.assert_array_equal(line.get_ydata(), rows[:, COL[name]])
            assert line.get_linestyle() == "-"
    assert [ax.get_ylabel() for ax in fig.axes] == ["[m]", "[m/s]", "[rad]", "[rad/s]"]
    legend = [t.get_text() for t in fig.axes[3].get_legend().get_texts()]
    assert legend == ["φ'", "θ'", "γ'"]
    # Eleven of the twelve states: γ is omitted, as in the paper.
    assert sum(len(ax.get_lines()) for ax in fig.axes) == 11
    assert not fig.legends  # one unlabelled trajectory needs no figure legend


def test_plot_states_overlay(flights):
    air, landed = flights
    fig = plot_states(air, label="first")
    assert plot_states(landed, label="second", fig=fig) is fig
    assert len(fig.axes) == 4
    rows = landed.rows()
    for ax, names in zip(fig.axes, STATE_PANEL_NAMES, strict=True):
        lines = ax.get_lines()
        assert len(lines) == 2 * len(names)
        for line, name in zip(lines[len(names) :], names, strict=True):
            assert line.get_linestyle() == "--"
            np.testing.assert_array_equal(line.get_ydata(), rows[:, COL[name]])
        # The panel legend still names each variable once.
        assert len(ax.get_legend().get_texts()) == len(names)
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == ["first", "second"]
    assert [h.get_linestyle() for h in legend.legend_handles] == ["-", "--"]


def test_landed_rows_stop_at_the_ground(flights):
    _, landed = flights
    fig = plot_states(landed)
    t = fig.axes[0].get_lines()[0].get_xdata()
    z = fig.axes[0].get_lines()[2].get_ydata()
    # The grid rows after the landing are inf in the trajectory; none is plotted.
    assert np.isinf(np.asarray(landed.ts)).any()
    assert all(np.isfinite(ln.get_ydata()).all() for ax in fig.axes for ln in ax.get_lines())
    assert t[-1] == float(landed.t_final)
    # The last row is the root-found landing (root_tol 1e-12 s, |z'| ~ 5 m/s).
    assert abs(z[-1]) < 1e-9
    assert np.all(np.diff(t) > 0)


@pytest.mark.parametrize("which", ["air", "landed"])
def test_plot_path(flights, which):
    traj = dict(zip(["air", "landed"], flights, strict=True))[which]
    rows = traj.rows()
    fig = plot_path(traj, title="path")
    top, side = fig.axes
    assert (top.get_xlabel(), top.get_ylabel()) == ("x [m]", "y [m]")
    assert (side.get_xlabel(), side.get_ylabel()) == ("x [m]", "z [m]")
    assert top.get_aspect() == 1.0
    (ground,) = [ln for ln in side.get_lines() if ln.get_label() == "ground (z = 0)"]
    np.testing.assert_array_equal(ground.get_ydata(), [0.0, 0.0])
    for ax, col in ((top, COL["y"]), (side, COL["z"])):
        (path,) = _data_lines(ax)
        np.testing.assert_array_equal(path.get_xdata(), rows[:, COL["x"]])
        np.testing.assert_array_equal(path.get_ydata(), rows[:, col])
        markers = {
            ln.get_label().lstrip("_"): ln for ln in ax.get_lines() if ln.get_marker() != "None"
        }
        np.testing.assert_array_equal(markers["release"].get_xydata(), [rows[0, [COL["x"], col]]])
        if which == "landed":
            np.testing.assert_array_equal(
                markers["landing"].get_xydata(), [rows[-1, [COL["x"], col]]]
            )
        else:
            assert "landing" not in markers
        legend = [t.get_text() for t in ax.get_legend().get_texts()]
        assert legend[0] == "path" and "release" in legend


def test_plot_path_overlay(flights):
    air, landed = flights
    fig = plot_path(air, label="a")
    plot_path(landed, label="b", fig=fig)
    top, side = fig.axes
    for ax in (top, side):
        first, second = _data_lines(ax)
        assert (first.get_linestyle(), second.get_linestyle()) == ("-", "--")
        assert first.get_color() != second.get_color()
        legend = [t.get_text() for t in ax.get_legend().get_texts()]
        # The landing marker of the second run appears once even though the first did not land.
        assert legend[:2] == ["a", "b"] and legend.count("release") == 1
        assert legend.count("landing") == 1


def test_plot_flight_combines_both_and_accepts_overlays(flights):
    air, landed = flights
    fig = plot_flight(landed, title="flight")
    assert len(fig.axes) == 6
    assert fig.get_suptitle() == "flight"
    n_lines = [len(ax.get_lines()) for ax in fig.axes]
    # 4 state panels (3, 3, 2, 3 lines); top: path, release, landing; side: + ground.
    assert n_lines == [3, 3, 2, 3, 3, 4]
    plot_states(air, label="air", fig=fig)
    plot_path(air, label="air", fig=fig)
    assert [len(ax.get_lines()) for ax in fig.axes] == [6, 6, 4, 6, 5, 6]


def test_foreign_figure_is_refused(flights):
    air, _ = flights
    fig = Figure()
    fig.add_subplot()
    with pytest.raises(ValueError, match="none made by this module"):
        plot_states(air, fig=fig)
    with pytest.raises(ValueError, match="none made by this module"):
        plot_path(air, fig=plot_states(air))
    # An empty figure is drawn on.
    empty = Figure()
    assert plot_path(air, fig=empty) is empty and len(empty.axes) == 2


def test_batched_trajectory_is_refused(flights):
    air, landed = flights
    batch = jax.tree.map(lambda a, b: jnp.stack([a, b]), air, landed)
    for plot in (plot_states, plot_path, plot_flight):
        with pytest.raises(ValueError, match=r"unbatched trajectory \(ts.ndim == 1\).*\(2, 31\)"):
            plot(batch)


def test_save_figure_png_atomic(tmp_path, flights):
    air, _ = flights
    fig = plot_states(air)
    target = tmp_path / "new" / "dir" / "states.png"
    assert save_figure(fig, target) == target
    data = target.read_bytes()
    assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 10_000
    assert os.listdir(target.parent) == ["states.png"]  # no temporary file left
    # Overwriting replaces the file in one step.
    save_figure(plot_path(air), target)
    assert target.read_bytes() != data and os.listdir(target.parent) == ["states.png"]


@pytest.mark.parametrize(("suffix", "magic"), [(".pdf", b"%PDF"), (".svg", b"<?xml")])
def test_save_figure_other_formats(tmp_path, flights, suffix, magic):
    path = save_figure(plot_path(flights[0]), tmp_path / f"path{suffix}")
    assert path.read_bytes().startswith(magic)


def test_save_figure_errors_leave_nothing(tmp_path, flights, monkeypatch):
    fig = plot_path(flights[0])
    with pytest.raises(ValueError, match="cannot tell the figure format"):
        save_figure(fig, tmp_path / "path.jpeg")
    target = tmp_path / "path.png"
    target.write_bytes(b"old")

    def broken(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(fig, "savefig", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        save_figure(fig, target)
    assert os.listdir(tmp_path) == ["path.png"] and target.read_bytes() == b"old"


def test_import_leaves_backend_and_pyplot_alone():
    code = (
        "import sys, matplotlib\n"
        "before = matplotlib.rcParams._get_backend_or_none()\n"
        "import frisbee_jax.plot\n"
        "assert matplotlib.rcParams._get_backend_or_none() == before, before\n"
        "assert 'matplotlib.pyplot' not in sys.modules\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    subprocess.run([sys.executable, "-c", code], check=True, env=env, timeout=120)
