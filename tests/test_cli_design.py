"""Tests of ``frisbee design``: the JSON result (fixed fields exact, bounds kept,
the outcome reproduced by ``simulate``), the summary and the figure, the argument
errors, and a design in which no start produced a valid flight.

Each distinct objective, free/fixed set or budget is a new compile of a
forward-mode solve (10-30 s here), so the tests share two designs: a
target design (run once, module-scoped) and a hover design.
"""

import contextlib
import inspect
import io
import json
import math
import re

import numpy as np
import pytest

import frisbee_jax as fj
from frisbee_jax.cli import design as cli_design
from frisbee_jax.cli import main
from frisbee_jax.design import RandomSearchBest
from frisbee_jax.outcomes import OUTCOME_NAMES, flight_outcomes
from tests.helpers import PNG_SIGNATURE, ULTRASTAR, assert_one_error_line

TARGET_X, TARGET_Y = 25.0, 3.0
TARGET = [
    "design", "target", "--x", "25", "--y", "3", "--fix", "speed=18", "--fix", "spin=-70",
    "--bounds", "height=0.8:1.6", "--bounds", "roll=-0.5:0.5", "--starts", "2", "--steps", "5",
]  # fmt: skip
FREE = ("launch_angle", "heading", "nose", "roll", "height")  # DESIGN_FIELDS minus the fixed
BOUNDS = {**fj.design.DEFAULT_BOUNDS, "height": (0.8, 1.6), "roll": (-0.5, 0.5)}
JSON_KEYS = {"objective", "value", "throw", "state0", "outcome", "random_search_best",
             "history", "status"}  # fmt: skip
THROW_DEFAULTS = fj.Throw().as_dict()


@pytest.fixture(scope="module")
def target_run(tmp_path_factory):
    out_dir = tmp_path_factory.mktemp("design")
    js, png = out_dir / "target.json", out_dir / "target.png"
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main([*TARGET, "--json", str(js), "--plot", str(png)])
    return code, json.loads(js.read_text()), png, stdout.getvalue(), stderr.getvalue()


@pytest.mark.slow
def test_target_json_keeps_the_fixed_fields_and_the_bounds(target_run):
    code, result, _, _, _ = target_run
    assert code == 0
    assert JSON_KEYS <= set(result)
    assert result["objective"] == "target" and result["status"] == "landed"
    throw = result["throw"]
    assert set(throw) == set(fj.throw.THROW_FIELDS)
    # Fixed fields are exactly the given values; the rest that are not free keep the
    # Throw defaults exactly.
    assert throw["speed"] == 18.0 and throw["spin"] == -70.0
    for name in set(fj.throw.THROW_FIELDS) - set(FREE) - {"speed", "spin"}:
        assert throw[name] == THROW_DEFAULTS[name], name
    # Free fields (and the random search's best) stay inside the bounds: --bounds for
    # height and roll, the defaults for the others.
    rs = result["random_search_best"]
    assert set(rs["throw"]) == set(fj.throw.THROW_FIELDS)  # the whole release, as "throw"
    assert rs["throw"]["speed"] == 18.0 and rs["throw"]["spin"] == -70.0
    for name in FREE:
        lo, hi = BOUNDS[name]
        assert lo <= throw[name] <= hi, name
        assert lo <= rs["throw"][name] <= hi, name
    assert list(result["state0"]) == list(fj.state.STATE_NAMES)
    # The history is the best loss so far: one entry per step, never increasing; the
    # reported value is its last entry (the same flight re-simulated: rounding only).
    history = result["history"]
    assert len(history) == 5 and all(b <= a for a, b in zip(history, history[1:], strict=False))
    assert result["value"] == pytest.approx(history[-1], rel=1e-9)
    assert rs["n"] == 2 * 5 and math.isfinite(rs["value"])
    # The target value is the squared miss of the landing point (same floats: rounding).
    o = result["outcome"]
    miss2 = (o["x_land"] - TARGET_X) ** 2 + (o["y_land"] - TARGET_Y) ** 2
    assert result["value"] == pytest.approx(miss2, rel=1e-12)
    assert o["miss_distance"] == pytest.approx(math.sqrt(miss2), rel=1e-12)


@pytest.mark.slow
def test_target_throw_resimulated_reproduces_the_outcome(target_run):
    _, result, _, _, _ = target_run
    throw = fj.Throw(**result["throw"])
    y0 = throw.to_state().to_array()
    for name, value in zip(fj.state.STATE_NAMES, y0, strict=True):
        assert result["state0"][name] == pytest.approx(float(value), abs=1e-12)
    # The CLI's defaults: the ultrastar disc, still air, dt 0.05 s, t_end 20 s,
    # rtol = atol = 1e-6 and design_throw's max_steps.  The JSON holds the floats in
    # full (repr) precision, so the same solve gives the outcome to rounding.
    traj = fj.simulate(
        y0, ULTRASTAR.coefficients, ULTRASTAR.disc, t_end=20.0, dt=0.05, rtol=1e-6,
        atol=1e-6, max_steps=4096,
    )  # fmt: skip
    assert traj.status_name == "landed"
    outcomes = flight_outcomes(traj, y0)
    for name in OUTCOME_NAMES:
        assert float(getattr(outcomes, name)) == pytest.approx(result["outcome"][name], abs=1e-9)


@pytest.mark.slow
def test_target_summary_and_plot(target_run):
    _, result, png, out, err = target_run
    assert png.read_bytes()[:8] == PNG_SIGNATURE
    value = re.search(r"^squared miss ([\d.e+-]+) m\^2 \(gradient descent", out, re.M)
    assert value and float(value[1]) == pytest.approx(result["value"], rel=1e-5)  # %.6g
    rs = re.search(r"^random\s+([\d.e+-]+) m\^2 \(best of 10 random throws", out, re.M)
    assert rs and float(rs[1]) == pytest.approx(result["random_search_best"]["value"], rel=1e-5)
    assert re.search(r"^release\s+speed 18 m/s, .*spin -70 rad/s", out, re.M | re.S)
    assert re.search(r"^landing\s+t = \d", out, re.M)
    assert re.search(r"^status\s+landed; starts: 2 ok", out, re.M)
    assert re.search(r"^time\s+\d", out, re.M)
    # No progress: stderr is not a terminal here (tests/test_cli_design.py checks the bar).
    assert "5/5" not in err and "5/5" not in out


@pytest.mark.slow
def test_hover_with_explicit_free_fields(tmp_path, capsys):
    js, png = tmp_path / "hover.json", tmp_path / "hover.png"
    args = ["design", "hover", "--x", "15", "--y", "0", "--radius", "3", "--z-min", "0.5",
            "--free", "speed,launch_angle", "--starts", "2", "--steps", "5",
            "--json", str(js), "--plot", str(png)]  # fmt: skip
    assert main(args) == 0
    out = capsys.readouterr().out
    result = json.loads(js.read_text())
    throw = result["throw"]
    for name in set(fj.throw.THROW_FIELDS) - {"speed", "launch_angle"}:
        assert throw[name] == THROW_DEFAULTS[name], name
    for name in ("speed", "launch_angle"):
        lo, hi = fj.design.DEFAULT_BOUNDS[name]
        assert lo <= throw[name] <= hi
    # The smooth time inside integrates weights in [0, 1] over the flight, so it lies
    # in [0, t_land]; the exact time inside too.
    o = result["outcome"]
    assert 0.0 <= result["value"] <= o["t_land"]
    assert 0.0 <= o["time_inside_exact"] <= o["t_land"]
    assert re.search(r"^time inside\s+\d", out, re.M)
    assert png.read_bytes()[:8] == PNG_SIGNATURE


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["target", "--y", "3"], "the target objective requires --x"),
        (["hover", "--x", "1", "--y", "2"], "the hover objective requires --radius"),
        (["curve"], "the curve objective requires --direction"),
        (["range", "--radius", "2"], "argument --radius: not used by the range objective"),
        (["range", "--free", "speed,wobble"], "argument --free: unknown field 'wobble'"),
        (["range", "--fix", "wobble=1"], "argument --fix: unknown key 'wobble'"),
        (["range", "--bounds", "wobble=0:1"], "argument --bounds: unknown field 'wobble'"),
        (["range", "--free", "speed,nose", "--fix", "speed=20"],
         "speed cannot be both free (--free) and fixed"),
        (["range", "--bounds", "speed=5:5"], "argument --bounds: speed: LO must be below HI"),
        (["range", "--bounds", "speed=5"], "is not NAME=LO:HI"),
        (["range", "--fix", "speed=20", "--bounds", "speed=5:25"], "speed is not free"),
        (["range", "--free", "x"], "x has no default bounds; give --bounds x=LO:HI"),
        (["range", "--fix", "height=0"], "at or below the ground"),
        (["range", "--disc", "frisbee9000"], "unknown disc 'frisbee9000'"),
        (["range", "--starts", "0"], "argument --starts: must be positive"),
    ],
)  # fmt: skip
def test_bad_arguments_are_one_line_exit_2(args, fragment, tmp_path, capsys):
    js = tmp_path / "d.json"
    assert main(["design", *args, "--json", str(js)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert_one_error_line(captured.err, fragment)
    assert not js.exists()


def test_no_valid_start_writes_the_json_and_exits_1(tmp_path, capsys, monkeypatch):
    # A stand-in for design_throw with the result it gives when every start failed:
    # the CLI's handling of it, without a compile.
    calls = []

    def failed(objective, coefficients, disc, environment, **kw):
        calls.append((objective, kw))
        return fj.DesignResult(
            value=np.asarray(math.nan), loss=np.asarray(math.nan), throw=None, state0=None,
            outcome=None, report={}, history=np.full(3, math.inf),
            start_losses=np.full(2, math.inf),
            random_search_best=RandomSearchBest(value=np.asarray(math.nan),
                                                loss=np.asarray(math.nan), throw=None, n=6),
            objective=objective.name, status="no start produced a valid flight",
            start_status=("not_landed",) * 2, steps=3, stopped="every start failed (step 3)",
            seconds=0.1,
        )  # fmt: skip

    monkeypatch.setattr(cli_design, "design_throw", failed)
    js, png = tmp_path / "d.json", tmp_path / "d.png"
    args = ["design", "curve", "--direction", "right", "--min-range", "20", "--fix",
            "speed=20,spin=-80", "--starts", "2", "--steps", "3", "--seed", "7",
            "--json", str(js), "--plot", str(png)]  # fmt: skip
    assert main(args) == 1
    ((objective, kw),) = calls
    assert objective == fj.Curve(direction="right", min_range=20.0)
    assert kw["free"] == ("launch_angle", "heading", "nose", "roll", "height")
    assert kw["fixed"] == {"speed": 20.0, "spin": -80.0} and kw["bounds"] == {}
    assert (kw["starts"], kw["steps"], kw["seed"], kw["prune_every"]) == (2, 3, 7, 10)
    assert (kw["dt"], kw["t_end"], kw["rtol"], kw["atol"]) == (0.05, 20.0, 1e-6, 1e-6)
    captured = capsys.readouterr()
    failure = "frisbee: design failed: no start produced a valid flight"
    assert captured.err.splitlines()[-1] == failure
    result = json.loads(js.read_text())
    # Non-finite numbers are null in the (strict) JSON.
    assert result["value"] is None and result["history"] == [None] * 3
    assert result["status"] == "no start produced a valid flight" and result["throw"] == {}
    assert png.read_bytes()[:8] == PNG_SIGNATURE
    assert re.search(r"^status\s+no start produced a valid flight; starts: 0 ok, 2 not_landed",
                     captured.out, re.M)  # fmt: skip


def test_prune_every_zero_keeps_every_start(tmp_path, monkeypatch):
    seen = []

    def stop(objective, coefficients, disc, environment, **kw):
        seen.append(kw["prune_every"])
        raise ValueError("stand-in: stop here")

    monkeypatch.setattr(cli_design, "design_throw", stop)
    js = tmp_path / "d.json"
    assert main(["design", "range", "--prune-every", "0", "--json", str(js)]) == 2
    assert seen == [None] and not js.exists()
    assert main(["design", "range", "--prune-every", "-1", "--json", str(js)]) == 2
    assert seen == [None]
    # The help states the library's pruning defaults (it cannot import them with JAX).
    defaults = inspect.signature(fj.design_throw).parameters
    assert cli_design.DEFAULT_PRUNE_EVERY == defaults["prune_every"].default == 10
    assert f"down to {defaults['prune_to'].default} " in " ".join(cli_design._BUDGET_TEXT.split())
