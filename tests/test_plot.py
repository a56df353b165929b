"""Tests of frisbee_jax.plot: panels, plotted data, units, marks and legends, the
ground line, titles, overlays, the design, fit and sweep figures, atomic saving."""

import math
import os
import subprocess
import sys
import types

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure

import frisbee_jax as fj
from frisbee_jax.aerodynamics import aero_quantities
from frisbee_jax.frames import T_NB
from frisbee_jax.markers import MarkerData
from frisbee_jax.plot import (
    plot_design,
    plot_fit,
    plot_flight,
    plot_path,
    plot_states,
    plot_sweep,
    save_figure,
)

# Columns of Trajectory.rows(): 0 is t, then STATE_NAMES.
COL = {name: 1 + i for i, name in enumerate(fj.state.STATE_NAMES)}
# (title start, y label, quantities) of the six state panels, in order.
STATE_PANELS = (
    ("a) position", "[m]", ("x", "y", "z")),
    ("b) velocity in B, speed", "[m/s]", ("u", "v", "w", "speed")),
    ("c) attitude", "[rad]", ("phi", "theta")),
    ("d) wobble rates", "[rad/s]", ("phi_dot", "theta_dot")),
    ("e) spin rate", "γ' [rad/s]", ("gamma_dot",)),
    ("f) angle of attack", "α [rad]", ("alpha",)),
)
ANGLES = {"phi", "theta", "alpha", "phi_dot", "theta_dot", "gamma_dot"}
N_OUT = 31  # same output-grid length for every flight here: one jit compile for the module
GROUND = "ground (z = 0)"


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


def expected(rows, name, environment=None):
    """The quantity ``name`` per row, computed independently of the plot module."""
    if name == "speed":
        return np.sqrt((rows[:, COL["u"] : COL["w"] + 1] ** 2).sum(axis=1))
    if name == "alpha":
        v = rows[:, COL["u"] : COL["w"] + 1]
        if environment is not None:
            wind = [
                np.asarray(T_NB(r[COL["phi"]], r[COL["theta"]])).T
                @ np.asarray(environment.wind(jnp.asarray(r[1:4]), r[0]))
                for r in rows
            ]
            v = v - np.array(wind)
        return np.asarray(aero_quantities(*v.T).alpha)
    return rows[:, COL[name]]


def data_lines(ax):
    """Lines of an axes that carry trajectory data (not the ground line or marks)."""
    return [
        ln
        for ln in ax.get_lines()
        if ln.get_marker() in ("None", "") and not ln.get_label().lstrip("_").startswith("ground")
    ]


def lines_labelled(ax, label):
    return [ln for ln in ax.get_lines() if ln.get_label().lstrip("_") == label]


def legend_entries(ax):
    legend = ax.get_legend()
    if legend is None:
        return {}
    texts = [t.get_text() for t in legend.get_texts()]
    return dict(zip(texts, legend.legend_handles, strict=True))


# ---------------------------------------------------------------------------
# State histories


def test_plot_states_panels_and_data(flights):
    air, _ = flights
    rows = air.rows()
    fig = plot_states(air, title="bffl8")
    assert isinstance(fig, Figure) and len(fig.axes) == 6
    for ax, (title, ylabel, names) in zip(fig.axes, STATE_PANELS, strict=True):
        assert ax.get_title(loc="left").startswith(title)
        assert (ax.get_xlabel(), ax.get_ylabel()) == ("t [s]", ylabel)
        lines = ax.get_lines()
        assert len(lines) == len(names)
        for line, name in zip(lines, names, strict=True):
            np.testing.assert_array_equal(line.get_xdata(), rows[:, 0])
            np.testing.assert_allclose(line.get_ydata(), expected(rows, name), rtol=1e-12)
            assert line.get_linestyle() == "-"
    # The wobble rates and the spin are on separate axes (γ' is ten times φ', θ').
    wobble, spin = fig.axes[3], fig.axes[4]
    assert [t.get_text() for t in wobble.get_legend().get_texts()] == ["φ'", "θ'"]
    assert len(spin.get_lines()) == 1
    spin_rate = np.abs(spin.get_lines()[0].get_ydata())
    assert spin_rate.min() > max(np.abs(ln.get_ydata()).max() for ln in wobble.get_lines())
    assert "still air" in fig.axes[5].get_title(loc="left")
    assert not fig.legends  # one unlabelled trajectory needs no figure legend


def test_plot_states_degrees(flights):
    air, _ = flights
    rows = air.rows()
    fig = plot_states(air, degrees=True)
    units = ["[m]", "[m/s]", "[deg]", "[deg/s]", "γ' [deg/s]", "α [deg]"]
    assert [ax.get_ylabel() for ax in fig.axes] == units
    for ax, (_, _, names) in zip(fig.axes, STATE_PANELS, strict=True):
        for line, name in zip(ax.get_lines(), names, strict=True):
            factor = 180.0 / math.pi if name in ANGLES else 1.0
            np.testing.assert_allclose(line.get_ydata(), factor * expected(rows, name), rtol=1e-12)
    assert "deg" in fig.get_suptitle() and "rad" not in fig.get_suptitle()
    # An overlay in the other unit is refused rather than drawn on the wrong scale.
    with pytest.raises(ValueError, match="fig shows angles in degrees; pass degrees=True"):
        plot_states(air, fig=fig)


def test_angle_of_attack_relative_to_the_wind(flights):
    air, _ = flights
    rows = air.rows()
    env = fj.Environment(wind=fj.ConstantWind(4.0, 0.5))
    fig = plot_states(air, environment=env)
    alpha = fig.axes[5]
    assert "relative to the air" in alpha.get_title(loc="left")
    drawn = alpha.get_lines()[0].get_ydata()
    np.testing.assert_allclose(drawn, expected(rows, "alpha", env), rtol=1e-10, atol=1e-12)
    # A 4 m/s wind at ~8 m/s changes α by a lot; still air would be a different curve.
    assert np.abs(drawn - expected(rows, "alpha")).max() > 0.05


def test_angles_are_drawn_unwrapped():
    # The solve reports φ in (-π, π]: a roll through π is drawn as one continuous curve.
    t = np.linspace(0.0, 1.0, 21)
    ys = np.zeros((t.size, 12))
    ys[:, 0], ys[:, 2], ys[:, 3] = 5.0 * t, 1.0, 5.0
    phi = 2.5 + 1.5 * t  # from 2.5 to 4 rad
    ys[:, 6] = np.angle(np.exp(1j * phi))  # wrapped into (-π, π]
    trajectory = fj.Trajectory(
        ts=jnp.asarray(t), ys=jnp.asarray(ys), t_final=jnp.asarray(1.0),
        y_final=jnp.asarray(ys[-1]), landed=jnp.asarray(False), status=jnp.asarray(0),
        n_steps=jnp.asarray(1),
    )  # fmt: skip
    assert np.abs(np.diff(ys[:, 6])).max() > 6.0  # the wrapped data jump by 2π
    attitude = plot_states(trajectory).axes[2]
    np.testing.assert_allclose(attitude.get_lines()[0].get_ydata(), phi, rtol=1e-12)


def test_plot_states_overlay(flights):
    air, landed = flights
    fig = plot_states(air, label="first")
    assert plot_states(landed, label="second", fig=fig) is fig
    assert len(fig.axes) == 6
    rows = landed.rows()
    for ax, (_, _, names) in zip(fig.axes, STATE_PANELS, strict=True):
        lines = ax.get_lines()
        assert len(lines) == 2 * len(names)
        for line, name in zip(lines[len(names) :], names, strict=True):
            assert line.get_linestyle() == "--"
            np.testing.assert_allclose(line.get_ydata(), expected(rows, name), rtol=1e-12)
        if len(names) > 1:  # the panel legend still names each variable once
            assert len(ax.get_legend().get_texts()) == len(names)
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == ["first", "second"]
    assert [h.get_linestyle() for h in legend.legend_handles] == ["-", "--"]


def test_runs_are_read_from_each_figure(flights):
    # No state outside the figures: overlays on one figure do not shift another's styles.
    air, landed = flights
    first = plot_path(air)
    plot_path(landed, fig=first)
    second = plot_path(landed)
    (line,) = data_lines(second.axes[0])
    assert line.get_linestyle() == "-" and line.get_color() == "C0"
    plot_path(air, fig=first)
    assert [ln.get_linestyle() for ln in data_lines(first.axes[0])] == ["-", "--", ":"]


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


# ---------------------------------------------------------------------------
# Path


@pytest.mark.parametrize("which", ["air", "landed"])
def test_plot_path(flights, which):
    traj = dict(zip(["air", "landed"], flights, strict=True))[which]
    rows = traj.rows()
    fig = plot_path(traj, title="path")
    top, side = fig.axes
    assert (top.get_xlabel(), top.get_ylabel()) == ("x [m]", "y [m]")
    assert (side.get_xlabel(), side.get_ylabel()) == (
        "distance along the ground track [m]",
        "z [m]",
    )
    assert top.get_aspect() == 1.0
    # The side view is against the distance along the ground track.
    track = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(rows[:, 1:3], axis=0).T))])
    for ax, (h, v) in ((top, (rows[:, 1], rows[:, 2])), (side, (track, rows[:, 3]))):
        (path,) = data_lines(ax)
        np.testing.assert_allclose(path.get_xdata(), h, rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(path.get_ydata(), v)
        (release,) = lines_labelled(ax, "release")
        np.testing.assert_allclose(release.get_xydata(), [[h[0], v[0]]], atol=1e-12)
        landing = lines_labelled(ax, "landing")
        if which == "landed":
            np.testing.assert_allclose(landing[0].get_xydata(), [[h[-1], v[-1]]], atol=1e-12)
        else:
            assert not landing
    legend = list(legend_entries(top))
    assert legend[0] == "path" and "release" in legend
    # The ground line: by default when the flight landed (the ground was on).
    assert bool(lines_labelled(side, GROUND)) == (which == "landed")


def test_ground_line_only_with_the_ground(flights):
    air, landed = flights
    for traj, ground, drawn in ((air, True, True), (landed, False, False), (air, None, False)):
        side = plot_path(traj, ground=ground).axes[1]
        grounds = lines_labelled(side, GROUND)
        assert bool(grounds) == drawn
        if drawn:
            np.testing.assert_array_equal(grounds[0].get_ydata(), [0.0, 0.0])
            assert GROUND in legend_entries(side)
    # plot_flight passes it on.
    fig = plot_flight(landed, ground=False)
    assert not any(lines_labelled(ax, GROUND) for ax in fig.axes)


def test_time_ticks_along_the_path(flights):
    _, landed = flights
    rows = landed.rows()
    top = plot_path(landed).axes[0]
    (ticks,) = [ln for ln in top.get_lines() if ln.get_label().startswith("every ")]
    step = float(ticks.get_label().split()[1])
    times = np.arange(1, 10) * step
    times = times[times < rows[-1, 0] - 0.25 * step]
    assert 3 <= len(times) <= 8
    np.testing.assert_allclose(ticks.get_xdata(), np.interp(times, rows[:, 0], rows[:, 1]))
    np.testing.assert_allclose(ticks.get_ydata(), np.interp(times, rows[:, 0], rows[:, 2]))
    assert [t.get_text() for t in top.texts] == [f"{t:g} s" for t in times]


def test_marks_look_like_their_legend_entries(flights):
    # Two trajectories: every release, landing and time mark, of either, is drawn as
    # the one legend entry of its kind shows it.
    air, landed = flights
    fig = plot_path(landed, label="a")
    plot_path(air, label="b", fig=fig)
    for ax in fig.axes[:1]:
        entries = legend_entries(ax)
        kinds = ["release", "landing", next(k for k in entries if k.startswith("every "))]
        for kind in kinds:
            handle = entries[kind]
            marks = lines_labelled(ax, kind)
            assert len(marks) == (1 if kind == "landing" else 2)
            for mark in marks:
                assert mark.get_marker() == handle.get_marker()
                assert to_rgba(mark.get_markerfacecolor()) == to_rgba(handle.get_markerfacecolor())
                assert to_rgba(mark.get_markeredgecolor()) == to_rgba(handle.get_markeredgecolor())
        # The paths themselves: one colour each, as in the legend.
        for name, line in zip(["a", "b"], data_lines(ax), strict=True):
            assert to_rgba(entries[name].get_color()) == to_rgba(line.get_color())


def test_plot_path_overlay(flights):
    air, landed = flights
    fig = plot_path(air, label="a")
    plot_path(landed, label="b", fig=fig)
    top, side = fig.axes
    for ax in (top, side):
        first, second = data_lines(ax)
        assert (first.get_linestyle(), second.get_linestyle()) == ("-", "--")
        assert first.get_color() != second.get_color()
    legend = list(legend_entries(top))
    # The landing mark of the second run appears once even though the first did not land.
    assert legend[:2] == ["a", "b"] and legend.count("release") == 1
    assert legend.count("landing") == 1
    # The side view's legend names only what the top view's does not: the ground.
    assert list(legend_entries(side)) == [GROUND]


def test_title_gives_the_release(flights):
    air, landed = flights
    throw = fj.Throw.from_state(fj.State.from_array(air.rows()[0, 1:]))
    title = plot_path(air, title="bffl8").get_suptitle()
    head, release = title.split("\n", 1)
    release = " ".join(release.split())
    assert head == "bffl8" and release.startswith("release: ")
    for text in (f"speed {float(throw.speed):.3g} m/s", f"spin {float(throw.spin):.3g} rad/s",
                 f"launch angle {float(throw.launch_angle):.3g} rad",
                 f"height {float(throw.height):.3g} m"):  # fmt: skip
        assert text in release
    # An overlay of the same release keeps it; of another release, drops it.
    fig = plot_states(air, title="bffl8")
    plot_states(landed, fig=fig)
    assert fig.get_suptitle() == plot_states(air, title="bffl8").get_suptitle()
    flight = fj.paper_flight("bffl8")
    other = fj.simulate(fj.Throw(speed=10.0).to_state(), flight.reconstructed, t_end=0.5,
                        ts=jnp.linspace(0.0, 0.5, N_OUT), ground=True)  # fmt: skip
    plot_states(other, fig=fig, title="two releases")
    assert fig.get_suptitle() == "two releases"


def test_plot_flight_combines_both_and_accepts_overlays(flights):
    air, landed = flights
    fig = plot_flight(landed, title="flight")
    assert len(fig.axes) == 8
    assert fig.get_suptitle().startswith("flight\nrelease: ")
    n_lines = [len(ax.get_lines()) for ax in fig.axes]
    # top: path, ticks, release, landing; side: + ground; the six state panels.
    assert n_lines == [4, 5, 3, 4, 2, 2, 1, 1]
    plot_states(air, label="air", fig=fig)
    plot_path(air, label="air", fig=fig)
    assert [len(ax.get_lines()) for ax in fig.axes] == [7, 8, 6, 8, 4, 4, 2, 2]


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


# ---------------------------------------------------------------------------
# Design, fit and sweep figures


def design_result(objective, history, throw=None, rs_loss=None):
    """What plot_design reads of a DesignResult."""
    rs = types.SimpleNamespace(loss=math.nan if rs_loss is None else rs_loss, n=12)
    return types.SimpleNamespace(
        objective=objective.name, history=np.asarray(history), throw=throw,
        status="landed" if throw is not None else "no start produced a valid flight",
        random_search_best=rs,
    )  # fmt: skip


def axes_titled(fig, title):
    (ax,) = [ax for ax in fig.axes if ax.get_title(loc="left").startswith(title)]
    return ax


def test_plot_design_target(flights):
    _, landed = flights
    rows = landed.rows()
    throw = fj.Throw.from_state(fj.State.from_array(rows[0, 1:]))
    target = fj.Target(x=1.0, y=-0.5)
    fig = plot_design(design_result(target, [4.0, 1.0, 0.25], throw, 2.0), target, landed,
                      title="design")  # fmt: skip
    conv = axes_titled(fig, "convergence")
    assert conv.get_ylabel() == "squared miss [m²]" and conv.get_yscale() == "log"
    np.testing.assert_array_equal(conv.get_lines()[0].get_ydata(), [4.0, 1.0, 0.25])
    (rs,) = [ln for ln in conv.get_lines() if ln.get_label().startswith("random search")]
    assert rs.get_ydata()[0] == 2.0
    # The designed flight's state histories are there, and its release in the title.
    for title, _, _ in STATE_PANELS:
        axes_titled(fig, title)
    assert "release: speed" in fig.get_suptitle()
    top = axes_titled(fig, "top view")
    (mark,) = lines_labelled(top, "target")
    np.testing.assert_array_equal(mark.get_xydata(), [[1.0, -0.5]])
    assert bool(lines_labelled(axes_titled(fig, "side view"), GROUND))


def test_plot_design_maximised_objective_and_hover_region(flights):
    _, landed = flights
    rows = landed.rows()
    hover = fj.Hover(x=float(rows[-1, 1]), y=float(rows[-1, 2]), radius=1.0, z_min=0.2)
    fig = plot_design(design_result(hover, [-0.1, -0.3]), hover, landed)
    conv = axes_titled(fig, "convergence")
    # The history holds losses; a maximised objective's value is −loss.
    assert conv.get_ylabel() == "time inside [s]" and conv.get_yscale() == "linear"
    np.testing.assert_array_equal(conv.get_lines()[0].get_ydata(), [0.1, 0.3])
    # The region is shaded on the side view where the ground track is within R.
    side = axes_titled(fig, "side view")
    (span,) = side.patches
    track = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(rows[:, 1:3], axis=0).T))])
    inside = np.hypot(rows[:, 1] - hover.x, rows[:, 2] - hover.y) <= 1.0
    x0, x1 = span.get_x(), span.get_x() + span.get_width()
    np.testing.assert_allclose([x0, x1], [track[inside][0], track[inside][-1]])


def test_plot_design_without_a_flight():
    fig = plot_design(design_result(fj.Range(), [math.inf, math.inf]), fj.Range(), None)
    assert len(fig.axes) == 2
    assert "no designed flight" in fig.axes[0].texts[0].get_text()
    assert fig.axes[1].get_ylabel() == "range [m]"


def fit_inputs(status):
    t = np.repeat(np.arange(5) * 0.1, 2)
    marker = np.tile([0, 1], 5)
    xyz = np.column_stack([t * 10, marker * 0.1, np.ones_like(t)])
    data = MarkerData(t, marker, xyz)
    residual = np.full((10, 3), 1e-3)
    result = types.SimpleNamespace(
        residuals=[residual, residual], rms_m=1e-3, rms_per_flight_m=[1e-3, 1e-3],
        simulation_ok=[True, False], status=status,
    )  # fmt: skip
    return [data, data], result


@pytest.mark.parametrize("status", ["successful", "nonlinear_max_steps_reached"])
def test_plot_fit(status):
    flights, result = fit_inputs(status)
    fig = plot_fit(flights, result, ["a.csv", "b.csv"], title="fit")
    first, second, residuals = fig.axes
    assert first.get_title(loc="left") == "flight 0: a.csv, RMS 1 mm"
    assert second.get_title(loc="left").endswith("(simulation failed)")
    measured, predicted = first.get_lines()[:2]
    np.testing.assert_array_equal(measured.get_xydata(), flights[0].xyz[::2, :2])
    np.testing.assert_allclose(predicted.get_xydata(), flights[0].xyz[::2, :2] + 1e-3)
    assert residuals.get_ylabel() == "predicted − measured [mm]"
    title = fig._suptitle
    if status == "successful":
        assert title.get_text() == "fit"
    else:  # a failed fit says so, in the highlight colour
        assert (
            title.get_text() == f"fit\nfit failed: {status} (the fitted values are not a solution)"
        )
        assert to_rgba(title.get_color()) == to_rgba("C3")


def sweep_result(landed, values):
    outcomes = types.SimpleNamespace(range=values, heading_change=values / 100)
    return types.SimpleNamespace(landed=np.asarray(landed), outcomes=outcomes)


@pytest.mark.parametrize("degrees", [False, True])
def test_plot_sweep_line_and_degrees(degrees):
    angles = np.linspace(-0.2, 0.4, 4)
    result = sweep_result([True, True, True, False], np.array([10.0, 30.0, 20.0, np.nan]))
    fig = plot_sweep(result, "heading_change", {"launch_angle": angles},
                     {"launch_angle": angles}, title="line", degrees=degrees)  # fmt: skip
    (ax,) = fig.axes
    factor, unit = (180 / math.pi, "deg") if degrees else (1.0, "rad")
    assert (ax.get_xlabel(), ax.get_ylabel()) == (
        f"launch_angle [{unit}]",
        f"heading_change [{unit}]",
    )
    line, missed, best = ax.get_lines()
    np.testing.assert_allclose(line.get_xdata(), factor * angles)
    np.testing.assert_allclose(line.get_ydata(), factor * np.array([0.1, 0.3, 0.2, np.nan]))
    np.testing.assert_allclose(best.get_xydata(), [[factor * angles[1], factor * 0.3]])
    assert missed.get_label() == "not landed or failed"
    assert fig.get_suptitle() == "line: heading_change, 3 of 4 landed"


def test_plot_sweep_histogram():
    result = sweep_result([True] * 20 + [False], np.append(np.arange(20.0), np.nan))
    (ax,) = plot_sweep(result, "range", {}, None).axes
    assert ax.get_xlabel() == "range [m]" and ax.get_ylabel() == "throws"
    assert sum(p.get_height() for p in ax.patches) == 20  # the 20 that landed
    (best,) = ax.get_lines()
    assert best.get_xdata()[0] == 19.0


# ---------------------------------------------------------------------------
# Saving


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


def test_no_module_level_mutable_state():
    # What a figure holds is read back from the figure; the modules keep only constants.
    import weakref

    from frisbee_jax import _plot_flight, _plot_results, plot

    mutable = (dict, list, set, bytearray, weakref.WeakKeyDictionary, weakref.WeakValueDictionary)
    for module in (plot, _plot_flight, _plot_results):
        found = [
            name
            for name, value in vars(module).items()
            if not name.startswith("__") and isinstance(value, mutable)
        ]
        assert not found, (module.__name__, found)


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


def test_show_displays_a_png(flights, monkeypatch):
    # The notebooks' helper: the figure as a PNG, through IPython's display.
    import IPython.display

    from frisbee_jax.plot import show

    shown = []
    monkeypatch.setattr(IPython.display, "display", shown.append)
    show(plot_path(flights[0]), dpi=50)
    (image,) = shown
    assert isinstance(image, IPython.display.Image)
    assert image.data.startswith(b"\x89PNG\r\n\x1a\n")
    # The IHDR chunk's size: the path figure (7.5 x 8 in) at 50 dots per inch.
    width, height = (int.from_bytes(image.data[k : k + 4], "big") for k in (16, 20))
    assert (width, height) == (375, 400)
