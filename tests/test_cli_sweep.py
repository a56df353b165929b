"""Tests of ``frisbee sweep``: the CSV layout and order, numbers equal to
``frisbee_jax.sweep`` and ``frisbee_jax.outcomes``, the ``--states`` round trip, the
figures, and one-line errors.

Every sweep here is one compiled batch: 9 throws (3 x 3 grids, 9-point lines,
9-row states files) of the default disc (ultrastar) in still air with the sweep
defaults (tolerances 1e-6, dt 0.02 s) but t_end 1 s, so that some throws land
and some are still in the air.
"""

import csv
import re

import jax.numpy as jnp
import numpy as np
import pytest
from matplotlib.collections import QuadMesh

import frisbee_jax as fj
from frisbee_jax.cli import main
from frisbee_jax.outcomes import OUTCOME_NAMES
from frisbee_jax.plot import plot_sweep
from tests.helpers import PNG_SIGNATURE, THROW_ARG, ULTRASTAR, assert_one_error_line, read_csv

SETTINGS = dict(dt=0.02, t_end=1.0, rtol=1e-6, atol=1e-6, max_steps=10_000)
OUTCOME_COLUMNS = list(OUTCOME_NAMES)  # every outcome, in the library's order
ANGLES, HEIGHTS = np.linspace(-0.3, 0.1, 3), np.linspace(0.5, 1.5, 3)
GRID = ["sweep", "--vary", "launch_angle=-0.3:0.1:3", "--vary", "height=0.5:1.5:3"]
GRID += ["--t-end", "1"]


def read_table(path) -> tuple[list[str], np.ndarray, list[str]]:
    """(header, numeric columns, status column) of a sweep CSV."""
    with open(path, newline="") as f:
        header, *rows = list(csv.reader(f))
    values = np.array([[float(x) for x in row[:-1]] for row in rows])
    return header, values, [row[-1] for row in rows]


def api_sweep(releases):
    return fj.sweep(releases, ULTRASTAR.coefficients, ULTRASTAR.disc, progress=False, **SETTINGS)


def assert_outcomes_equal(values, labels, result):
    outcomes = np.column_stack([getattr(result.outcomes, c) for c in OUTCOME_COLUMNS])
    # Exact: the same compiled batch of the same inputs, and repr round-trips floats.
    np.testing.assert_array_equal(values[:, -len(OUTCOME_COLUMNS) :], outcomes)
    assert labels == result.labels


def test_grid_csv_order_values_summary_and_heat_map(tmp_path, capsys):
    out_csv, plot = tmp_path / "out" / "grid.csv", tmp_path / "grid.png"
    args = [*GRID, "--fixed", "speed=13", "--fixed", "spin=-50,nose=0.04"]
    assert main([*args, "--csv", str(out_csv), "--plot", str(plot)]) == 0
    out, err = capsys.readouterr()
    header, values, labels = read_table(out_csv)
    assert header == ["launch_angle", "height", "speed", "spin", "nose", *OUTCOME_COLUMNS, "status"]
    # C order of the varied fields in the order given: launch_angle varies slowest.
    angles, heights = np.repeat(ANGLES, 3), np.tile(HEIGHTS, 3)
    np.testing.assert_array_equal(values[:, 0], angles)
    np.testing.assert_array_equal(values[:, 1], heights)
    np.testing.assert_array_equal(values[:, 2:5], np.tile([13.0, -50.0, 0.04], (9, 1)))

    fixed = dict(speed=13.0, spin=-50.0, nose=0.04)
    throws = fj.Throw(launch_angle=jnp.asarray(angles), height=jnp.asarray(heights), **fixed)
    result = api_sweep(throws)
    assert_outcomes_equal(values, labels, result)
    # Within 1 s the low, downward throws land and the others are still in the air.
    assert {"landed", "not_landed"} == set(labels)
    t_land = values[:, 5]
    landed = np.array([lab == "landed" for lab in labels])
    assert np.all(t_land[landed] < 1.0)
    # A throw that did not land has no outcomes: NaN in every column, never 0.0.
    assert np.all(np.isnan(values[~landed, 5:]))
    # A throw never peaks below its release height.
    max_height = values[:, 5 + OUTCOME_COLUMNS.index("max_height")]
    assert np.all(max_height[landed] >= heights[landed])
    for i in (0, 8):  # a landed and a not-landed row against one throw alone
        throw = fj.Throw(launch_angle=angles[i], height=heights[i], **fixed)
        single = fj.outcomes(throw, ULTRASTAR.coefficients, ULTRASTAR.disc,
                             settings=result.settings)  # fmt: skip
        assert single.status_label == labels[i]
        if labels[i] != "landed":
            continue
        for j, name in enumerate(OUTCOME_COLUMNS):
            # The engine takes the steps of the single solve: equal to round-off.
            expected = float(getattr(single, name))
            assert values[i, 5 + j] == pytest.approx(expected, rel=1e-9, abs=1e-9)

    landed = labels.count("landed")
    assert f"status       {landed} landed, {9 - landed} not_landed, 0 failed" in out
    best = int(np.argmax(np.where(result.landed, result.outcomes.range, -np.inf)))
    assert re.search(
        rf"^best range   {result.outcomes.range[best]:.6g} m at row {best + 1}: "
        rf"launch_angle {angles[best]:.6g}, height {heights[best]:.6g}$",
        out,
        re.M,
    ), out
    assert "9/9" not in err  # no progress bar: stderr is not a terminal here
    assert plot.read_bytes()[:8] == PNG_SIGNATURE

    # The heat map: launch_angle on x, height on y, the cells that did not land masked.
    columns = {"launch_angle": angles, "height": heights}
    varied = {"launch_angle": ANGLES, "height": HEIGHTS}
    fig = plot_sweep(result, "range", columns, varied, title="grid")
    (mesh,) = [c for c in fig.axes[0].collections if isinstance(c, QuadMesh)]
    shown = mesh.get_array().reshape(3, 3)  # rows: heights; columns: angles
    np.testing.assert_array_equal(shown.mask, ~result.landed.reshape(3, 3).T)
    ranges = result.outcomes.range.reshape(3, 3).T
    np.testing.assert_array_equal(shown.compressed(), ranges[~shown.mask])


def test_one_varied_field_gives_a_line_plot(tmp_path, capsys):
    out_csv, plot = tmp_path / "line.csv", tmp_path / "line.png"
    args = ["sweep", "--vary", "launch_angle=-0.3:0.1:9", "--t-end", "1", "--of", "flight_time"]
    assert main([*args, "--csv", str(out_csv), "--plot", str(plot)]) == 0
    out = capsys.readouterr().out
    header, values, labels = read_table(out_csv)
    assert header == ["launch_angle", *OUTCOME_COLUMNS, "status"]
    np.testing.assert_array_equal(values[:, 0], np.linspace(-0.3, 0.1, 9))
    result = api_sweep(fj.Throw(launch_angle=jnp.asarray(values[:, 0])))
    assert_outcomes_equal(values, labels, result)
    assert "best t_land" in out and plot.read_bytes()[:8] == PNG_SIGNATURE

    axis = {"launch_angle": values[:, 0]}
    fig = plot_sweep(result, "t_land", axis, axis, title="line")
    line = fig.axes[0].lines[0]
    expected = np.where(result.landed, result.outcomes.t_land, np.nan)
    np.testing.assert_array_equal(line.get_ydata(), expected)


def test_states_round_trip_from_a_simulate_csv(tmp_path, capsys):
    # A trajectory of the default disc (ultrastar, ground on, dt 0.01 s).
    trajectory = tmp_path / "trajectory.csv"
    assert main(["simulate", "--throw", THROW_ARG, "--csv", str(trajectory)]) == 0
    _, rows = read_csv(trajectory)
    t_landing, x_landing, y_landing = rows[-1, :3]
    # Releases: states along the last 0.8 s of the flight; each lands within 1 s.
    picks = np.flatnonzero((rows[:-1, 0] > t_landing - 0.8) & (rows[:-1, 0] < t_landing - 0.1))
    picks = picks[:: max(1, len(picks) // 7)][:7]
    assert len(picks) == 7
    lines = trajectory.read_text().splitlines()
    # The simulate CSV without t, its columns reversed (any order is accepted).
    cells = [line.split(",")[1:][::-1] for line in lines]
    body = [cells[1 + i] for i in picks]
    nan_row = list(body[0])
    nan_row[cells[0].index("u")] = "nan"
    high_row = list(body[0])
    high_row[cells[0].index("z")] = "100.0"  # 100 m up: still falling after 1 s
    body[2:2] = [nan_row]
    body[5:5] = [high_row]
    states_csv = tmp_path / "states.csv"
    states_csv.write_text("\n".join(",".join(r) for r in [cells[0], *body]) + "\n")

    out_csv, plot = tmp_path / "states_out.csv", tmp_path / "hist.png"
    args = ["sweep", "--states", str(states_csv), "--t-end", "1", "--csv", str(out_csv)]
    assert main([*args, "--plot", str(plot)]) == 0
    out, err = capsys.readouterr()
    header, values, labels = read_table(out_csv)
    assert header == [*fj.state.STATE_NAMES, *OUTCOME_COLUMNS, "status"]
    # The input states, in the canonical column order, exactly (NaN included).
    order = [cells[0].index(n) for n in fj.state.STATE_NAMES]
    states = np.array([[float(r[j]) for j in order] for r in body])
    np.testing.assert_array_equal(values[:, :12], states)
    expected = ["landed"] * 7
    expected[2:2], expected[5:5] = ["invalid_input"], ["not_landed"]
    assert labels == expected
    assert_outcomes_equal(values, labels, api_sweep(states))

    # Each landed release continues the original flight, so it lands where and when
    # that one did.  The two solves differ only by their error control (rtol 1e-8
    # over the whole flight, 1e-6 from the release on, over < 0.8 s): observed
    # ~3e-10 s and ~3e-9 m; the bounds leave a factor of 300 for other platforms.
    landed = np.array([lab == "landed" for lab in labels])
    t0 = rows[picks, 0]
    np.testing.assert_allclose(t0 + values[landed, 12], t_landing, rtol=0, atol=1e-7)
    np.testing.assert_allclose(values[landed, 13], x_landing, rtol=0, atol=1e-6)
    np.testing.assert_allclose(values[landed, 14], y_landing, rtol=0, atol=1e-6)
    # The invalid and the not-landed rows: NaN in every outcome column, never 0.0.
    assert np.all(np.isnan(values[~landed, 12:]))

    assert "status       7 landed, 1 not_landed, 1 failed (invalid_input 1)" in out
    assert "frisbee: 1 of 9 throws failed (invalid_input 1)" in err
    assert plot.read_bytes()[:8] == PNG_SIGNATURE


GOOD_HEADER = ",".join(fj.state.STATE_NAMES)
GOOD_ROW = ",".join(["1.0"] * 12)


@pytest.mark.parametrize(
    "args, fragment",
    [
        ([], "one of the arguments --vary --states is required"),
        (["--vary", "speed=10:16"], "argument --vary: 'speed=10:16' is not NAME=START:STOP:N"),
        (["--vary", "speed10:16:3"], "argument --vary: 'speed10:16:3' is not NAME=START:STOP:N"),
        (["--vary", "speed=10:16:0"], "argument --vary: speed: N must be at least 1, got 0"),
        (["--vary", "speed=10:16:x"], "argument --vary: speed: N 'x' is not an integer"),
        (["--vary", "speed=a:16:3"], "argument --vary: speed: 'a' is not a number"),
        (["--vary", "speed=10:inf:3"], "argument --vary: speed: 'inf' is not a finite number"),
        (["--vary", "sped=10:16:3"], "argument --vary: unknown field 'sped'; expected one of"),
        (["--vary", "speed=1:2:2", "--vary", "speed=3:4:2"], "--vary: speed is given twice"),
        (["--vary", "speed=1:2:2", "--fixed", "speed=12"], "--fixed: speed is also varied"),
        (["--vary", "speed=1:2:2", "--fixed", "spin=1", "--fixed", "spin=2"], "spin is given tw"),
        (["--vary", "speed=1:2:2", "--fixed", "spinn=1"], "--fixed: unknown key 'spinn'"),
        (["--vary", "speed=1:2:2", "--fixed", "spin"], "--fixed: 'spin' is not KEY=VALUE"),
        (["--vary", "speed=1:2:2", "--fixed", "spin=x"], "--fixed: spin: 'x' is not a number"),
        (["--vary", "speed=1:2:2", "--states", "s.csv"], "--states: not allowed with argument"),
        (["--vary", "speed=1:2:9999", "--vary", "spin=1:2:9999"], "at most 10000000 allowed"),
        (["--vary", "speed=1:2:2", "--plot", "x.gif"], "cannot tell the figure format"),
        (["--vary", "speed=1:2:2", "--of", "distance"], "argument --of: unknown outcome"),
        (["--vary", "speed=1:2:2", "--chunk-size", "0"], "--chunk-size: must be positive"),
        (["--states", "missing.csv"], "cannot read states file 'missing.csv': No such file"),
        (["--states", "{f}", "--fixed", "spin=1"], "--fixed: not allowed with argument --states"),
    ],
)
def test_bad_arguments_give_one_line_and_exit_2(tmp_path, capsys, args, fragment):
    states = tmp_path / "ok.csv"
    states.write_text(f"{GOOD_HEADER}\n{GOOD_ROW}\n")
    out_csv = tmp_path / "never.csv"
    args = [a.replace("{f}", str(states)) for a in args]
    assert main(["sweep", *args, "--csv", str(out_csv)]) == 2
    out, err = capsys.readouterr()
    assert_one_error_line(err, fragment)
    assert out == "" and not out_csv.exists()


@pytest.mark.parametrize(
    "content, fragment",
    [
        ("", "is empty; it needs a header naming the columns x,y,z"),
        (f"{GOOD_HEADER}\n", "has a header but no rows"),
        (f"t,{GOOD_HEADER}\n0,{GOOD_ROW}\n", "unknown column(s) 't'; the header must name"),
        (GOOD_HEADER.replace(",gamma_dot", "") + "\n1\n", "missing column(s) gamma_dot"),
        (f"{GOOD_HEADER},x\n{GOOD_ROW},1\n", "repeated column(s) x"),
        (f"{GOOD_HEADER}\n{GOOD_ROW}\n1,2\n", "line 3: 2 values, expected 12"),
        (f"{GOOD_HEADER}\nabc{GOOD_ROW[3:]}\n", "line 2, column x: 'abc' is not a number"),
        (None, "cannot read states file"),  # a directory
    ],
)
def test_malformed_states_files_give_one_line_and_exit_2(tmp_path, capsys, content, fragment):
    states = tmp_path / "states.csv"
    if content is None:
        states.mkdir()
    else:
        states.write_text(content)
    out_csv = tmp_path / "never.csv"
    assert main(["sweep", "--states", str(states), "--csv", str(out_csv)]) == 2
    out, err = capsys.readouterr()
    assert_one_error_line(err, fragment)
    assert out == "" and not out_csv.exists()


@pytest.mark.parametrize("quiet", [False, True])
def test_progress_on_a_terminal_unless_quiet(tmp_path, capsys, monkeypatch, quiet):
    """On a terminal the sweep draws a progress bar (count and time left) on stderr,
    never on stdout; --quiet turns it off."""
    monkeypatch.setattr("sys.stderr.isatty", lambda: True)
    args = [*GRID, "--csv", str(tmp_path / "p.csv"), *(["--quiet"] if quiet else [])]
    assert main(args) == 0
    out, err = capsys.readouterr()
    assert ("9/9" in err) != quiet and "9/9" not in out


def test_resume_with_nothing_to_resume_is_a_plain_sweep(tmp_path, capsys):
    plain, resumed = tmp_path / "plain.csv", tmp_path / "resumed.csv"
    assert main([*GRID, "--csv", str(plain)]) == 0
    capsys.readouterr()
    assert main([*GRID, "--csv", str(resumed), "--resume"]) == 0
    out, err = capsys.readouterr()
    assert f"nothing to resume for {resumed}: starting at the first throw" in err
    assert "resumed " not in out
    assert resumed.read_bytes() == plain.read_bytes()
    # No leftovers: the table and its journal are gone once the file is complete.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plain.csv", "resumed.csv"]
