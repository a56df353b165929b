"""Tests of ``frisbee simulate``: outputs equal to the public API, the defaults
with and without --flight, discs, throws, wind and air, and one-line errors.

The runs share a handful of static configurations (bffl8 for 1 s without ground;
20 s with ground; one tiny step budget; the ultrastar disc for 20 s with ground,
in still air or constant wind and in a log-profile wind).
"""

import json
import re

import numpy as np
import pytest

import frisbee_jax as fj
from frisbee_jax.cli import main
from frisbee_jax.discs import load_coefficients
from tests.helpers import (
    BFFL8,
    BFFL8_STATE_ARG,
    BFFL8_Y0,
    HEADER,
    PAPER_RECONSTRUCTED,
    THROW,
    THROW_ARG,
    api_landing,
    assert_one_error_line,
    assert_tree_allclose,
    read_csv,
    run_json,
    summary_number,
)


def test_simulate_paper_flight_csv_json_and_summary(tmp_path, capsys):
    csv, js = tmp_path / "out" / "out.csv", tmp_path / "out.json"
    assert main([*PAPER_RECONSTRUCTED, "--csv", str(csv), "--json", str(js)]) == 0
    out, err = capsys.readouterr()
    assert err == ""

    header, rows = read_csv(csv)
    assert header == HEADER
    # Rows at the multiples of dt = 0.01 from 0 to 1.0, computed as k * dt.
    assert rows.shape == (101, 13)
    np.testing.assert_array_equal(rows[:, 0], np.arange(101) * 0.01)
    direct = fj.simulate(BFFL8_Y0, BFFL8.reconstructed, t_end=1.0, ground=False)
    # Exact: the same compiled solve, and the CSV's repr() round-trips float64.
    np.testing.assert_array_equal(rows, direct.rows())

    summary = json.loads(js.read_text())
    assert list(summary) == ["landed", "landing", "final_state", "status"]
    assert summary["landed"] is False and summary["landing"] is None
    assert summary["status"] == "reached_t_end"
    assert list(summary["final_state"]) == list(fj.state.STATE_NAMES)
    np.testing.assert_array_equal(list(summary["final_state"].values()), direct.y_final)

    # The printed summary (4 decimals) shows the section-4 quantities of this run.
    y0, y1 = BFFL8_Y0, np.asarray(direct.y_final)
    assert "reached_t_end" in out and "HYPOTHESIS" in out
    assert summary_number(out, "x travel") == pytest.approx(y1[0] - y0[0], abs=1e-4)
    assert summary_number(out, "drop") == pytest.approx(y0[2] - y1[2], abs=1e-4)
    assert summary_number(out, "final angles") == pytest.approx(y1[6], abs=1e-4)
    assert re.search(r"theta = -0\.2050 rad", out), out
    assert "-37.1 -> -35.46 rad/s" in out
    # ... and they are the paper's: x travel 6.71 m, φ 0.29, θ −0.21 (to the
    # 2 decimals printed in section 4, plus the reconstruction's 0.01 misfit).
    assert y1[0] - y0[0] == pytest.approx(6.71, abs=0.02)
    assert y1[6] == pytest.approx(0.29, abs=0.01) and y1[7] == pytest.approx(-0.21, abs=0.01)


def test_simulate_with_ground_ends_with_the_exact_landing_row(tmp_path, capsys):
    csv, js = tmp_path / "g.csv", tmp_path / "g.json"
    args = ["simulate", "--state", BFFL8_STATE_ARG, "--coefficients", "reconstructed"]
    assert main([*args, "--csv", str(csv), "--json", str(js)]) == 0
    out = capsys.readouterr().out
    assert "landed" in out and "ground on" in out

    _, rows = read_csv(csv)
    summary = json.loads(js.read_text())
    assert summary["landed"] is True and summary["status"] == "landed"
    landing = summary["landing"]
    # Without --flight: ground on, up to 20 s; this throw lands after ~0.97 s.
    assert 0.9 < landing["t"] < 1.1
    # The last row is the landing, exactly as in the JSON (repr round trip).
    assert rows[-1, :3].tolist() == [landing["t"], landing["x"], landing["y"]]
    assert rows[-1, 1:].tolist() == list(summary["final_state"].values())
    # Newton root find to 1e-12 s at |z'| ~ 3 m/s: z(landing) is zero to ~1e-11 m.
    assert abs(rows[-1, 3]) < 1e-9
    n = rows.shape[0] - 1
    np.testing.assert_array_equal(rows[:-1, 0], np.arange(n) * 0.01)
    assert rows[-2, 0] < landing["t"] < rows[-2, 0] + 0.01
    direct = fj.simulate(BFFL8_Y0, BFFL8.reconstructed, t_end=20.0, ground=True)
    np.testing.assert_array_equal(rows, direct.rows())


def test_flight_defaults_and_coefficient_files(tmp_path, capsys):
    def run(*args):
        path = tmp_path / f"run{len(list(tmp_path.iterdir()))}.csv"
        assert main(["simulate", *args, "--csv", str(path)]) == 0
        return path.read_bytes()

    preset = run("--flight", "bffl8", "--coefficients", "reconstructed")
    # Neither --flight nor --state: the same as --flight bffl8.
    assert run("--coefficients", "reconstructed") == preset

    c = BFFL8.reconstructed
    values = {name: float(getattr(c, name)) for name in fj.aerodynamics.COEFFICIENT_NAMES}
    file = tmp_path / "coefficients.json"
    file.write_text(json.dumps({**values, "spin_scale": "sqrt(d/g)"}))
    assert_tree_allclose(load_coefficients(file), c, rtol=0, atol=0)
    assert run("--flight", "bffl8", "--coefficients", str(file)) == preset

    # Without "spin_scale" the file means σ = 1: Table 1's bffl8 row is then table1.
    t1 = BFFL8.table1
    file.write_text(
        json.dumps({n: float(getattr(t1, n)) for n in fj.aerodynamics.COEFFICIENT_NAMES})
    )
    table1 = run("--coefficients", str(file))
    assert table1 == run("--coefficients", "table1")
    assert table1 != preset
    capsys.readouterr()


_GOOD = {n: 0.1 for n in fj.aerodynamics.COEFFICIENT_NAMES}


@pytest.mark.parametrize(
    "content, fragment",
    [
        (json.dumps({k: v for k, v in _GOOD.items() if k != "C_Nr"}), "lacks the key(s) C_Nr"),
        (json.dumps({**_GOOD, "C_xx": 1.0}), "unknown key(s) 'C_xx'"),
        (json.dumps({**_GOOD, "C_lo": "0.1"}), 'C_lo must be a finite number, got "0.1"'),
        (json.dumps({**_GOOD, "C_la": True}), "C_la must be a finite number, got true"),
        (json.dumps({**_GOOD, "C_do": None}), "C_do must be a finite number, got null"),
        (json.dumps({**_GOOD, "C_lo": float("nan")}), "C_lo must be a finite number, got NaN"),
        (json.dumps({**_GOOD, "spin_scale": "sqrt"}), "spin_scale must be one of"),
        (json.dumps([1, 2]), "must hold a JSON object, got list"),
        ('{"C_lo": 0.1,', "is not valid JSON"),
        (None, "cannot read coefficients file"),
    ],
)
def test_bad_coefficient_files(tmp_path, capsys, content, fragment):
    file = tmp_path / "c.json"
    if content is not None:
        file.write_text(content)
    csv = tmp_path / "never.csv"
    assert main(["simulate", "--coefficients", str(file), "--csv", str(csv)]) == 2
    out, err = capsys.readouterr()
    assert_one_error_line(err, fragment)
    assert out == "" and not csv.exists()


STATE_11 = ",".join(["0.1"] * 11)
STATE_NAN = BFFL8_STATE_ARG.replace("4.4,", "nan,")
STATE_UNDERGROUND = BFFL8_STATE_ARG.replace("0.81,", "-0.01,")


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["--state", STATE_11], "expected 12 comma-separated numbers"),
        (["--state", STATE_NAN], "gamma: 'nan' is not a finite number"),
        (["--state", STATE_UNDERGROUND], "initial z = -0.01 m is at or below the ground"),
        (["--state", "1,2,x,4,5,6,7,8,9,10,11,12"], "z: 'x' is not a number"),
        (["--flight", "frisbee9"], "argument --flight: invalid choice: 'frisbee9'"),
        (["--coefficients", "tabel1"], "'tabel1' is neither table1 nor reconstructed"),
        (["--dt", "-0.01"], "argument --dt: must be positive, got '-0.01'"),
        (["--t-end", "0"], "argument --t-end: must be positive"),
        (["--rtol", "nan"], "argument --rtol: 'nan' is not a finite number"),
        (["--atol", "-1e-8"], "argument --atol: must be positive"),
        (["--max-steps", "0"], "argument --max-steps: must be positive"),
        (["--dt", "1e-9"], "output rows"),
        (["--plot", "flight.gif"], "cannot tell the figure format"),
        (["--ground", "--no-ground"], "not allowed with argument"),
        (["--bogus"], "unrecognized arguments: --bogus"),
    ],
)
def test_bad_arguments_give_one_line_and_exit_2(tmp_path, capsys, args, fragment):
    csv = tmp_path / "never.csv"
    assert main(["simulate", *args, "--csv", str(csv)]) == 2
    out, err = capsys.readouterr()
    assert_one_error_line(err, fragment)
    assert out == "" and not csv.exists()


def test_failed_solve_writes_files_then_exits_1(tmp_path, capsys):
    csv, js = tmp_path / "f.csv", tmp_path / "f.json"
    args = [*PAPER_RECONSTRUCTED, "--max-steps", "3", "--csv", str(csv), "--json", str(js)]
    assert main(args) == 1
    out, err = capsys.readouterr()
    assert_one_error_line(err, "max_steps_reached: the solver used its whole step budget",
                          prefix="frisbee: solve failed: ")  # fmt: skip
    assert "max_steps_reached" in out
    summary = json.loads(js.read_text())
    assert summary["status"] == "max_steps_reached" and summary["landed"] is False
    header, rows = read_csv(csv)
    assert header == HEADER
    # Three steps do not reach t = 1 s: the CSV ends at the time where the solve stopped.
    assert 0 < rows[-1, 0] < 1.0 and rows[0, 0] == 0.0


def test_plot_is_written(tmp_path, capsys):
    plot = tmp_path / "figs" / "flight.png"
    assert main([*PAPER_RECONSTRUCTED, "--plot", str(plot)]) == 0
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert str(plot) in capsys.readouterr().out


# ---------------------------------------------------------------------------
# Discs, throws, wind and air.  Every run below without --flight shares one static
# configuration per wind type (20 s, dt 0.01, ground on, the ultrastar options):
# two compiles, ConstantWind and LogWind.


def test_throw_with_disc_preset_equals_the_api_and_is_the_default(tmp_path, capsys):
    summary, out = run_json(tmp_path, capsys, "--disc", "ultrastar", "--throw", THROW_ARG)
    assert summary["status"] == "landed" and summary["landed"] is True
    # Exact: the same compiled solve of the same state (Throw.to_state) and disc.
    assert summary["landing"] == api_landing()
    assert out.startswith("throw from --throw; disc ultrastar; ground on; t_end 20 s")
    assert "release      speed 14 m/s, launch_angle 0.1 rad" in out
    assert re.search(r"^disc\s+ultrastar: Hummel \(2003\)", out, re.M), out
    # omega3 = phi' sin(theta) + gamma' starts at the throw's spin and follows
    # I_a omega3' = -C_Nr omega3: the thesis' short-flight CNr (our C_Nr = -7.1e-6 < 0)
    # spins it up by 0.3 % per second, to -60.41 rad/s over this 2.2 s flight
    # (design/aerodynamics.md §4.4).
    spin = re.search(r"spin rate omega3 -60 -> (-\d+\.\d+) rad/s", out)
    assert spin and -60.5 < float(spin[1]) < -60.3, out
    # Still air and Table 2 air: no wind, air or gravity lines.
    assert not re.search(r"^(wind|air|gravity) ", out, re.M), out

    # Without --flight the default disc is ultrastar, for --throw and for --state
    # (previously the state got the bffl8 Table 1 row).
    default, _ = run_json(tmp_path, capsys, "--throw", THROW_ARG)
    assert default == summary
    state = ",".join(repr(float(v)) for v in THROW.to_state().to_array())
    from_state, out = run_json(tmp_path, capsys, "--state", state)
    assert from_state == summary and "disc ultrastar" in out
    # A paper row lands elsewhere, so the default really changed ("reconstructed"
    # shares its compile with the ground test above; table1 would need another).
    paper, _ = run_json(tmp_path, capsys, "--state", state, "--coefficients", "reconstructed")
    # The thesis' ultrastar lands 0.35 m short of this row in x (and 2.2 m further
    # right); both landings are exact to ~1e-8 m, so 0.1 m is far above any noise.
    a, b = paper["landing"], summary["landing"]
    assert abs(a["x"] - b["x"]) > 0.1 and abs(a["y"] - b["y"]) > 0.1


def test_disc_file_equals_coefficients_file(tmp_path, capsys):
    # The 8-key form; --flight bffl8 (1 s, no ground) reuses the paper tests' compile.
    t1 = BFFL8.table1
    file = tmp_path / "bffl8.json"
    file.write_text(
        json.dumps({n: float(getattr(t1, n)) for n in fj.aerodynamics.COEFFICIENT_NAMES})
    )
    by_disc, out = run_json(tmp_path, capsys, "--flight", "bffl8", "--disc", str(file))
    assert f"disc from {file}" in out
    by_coefficients, _ = run_json(
        tmp_path, capsys, "--flight", "bffl8", "--coefficients", str(file)
    )
    assert by_disc == by_coefficients
    table1, _ = run_json(tmp_path, capsys, "--flight", "bffl8", "--disc", "paper-bffl8")
    assert by_disc == table1


def test_wind_and_air_options_equal_the_api(tmp_path, capsys):
    still, _ = run_json(tmp_path, capsys, "--throw", THROW_ARG)

    headwind, out = run_json(tmp_path, capsys, "--throw", THROW_ARG, "--wind", "3,180")
    assert headwind["landing"] == api_landing(fj.Environment(wind=fj.ConstantWind(3.0, np.pi)))
    assert "wind         constant 3 m/s towards 180 deg from +x; headwind 3.00 m/s" in out
    # A 3 m/s headwind over a ~2 s flight moves the landing by far more than the
    # solver tolerance (1e-8); a physical change, not round-off.
    assert abs(headwind["landing"]["x"] - still["landing"]["x"]) > 0.1

    log, out = run_json(tmp_path, capsys, "--throw", THROW_ARG, "--wind", "5,90,log:10,0.03")
    wind = fj.LogWind(ref_speed=5.0, ref_height=10.0, roughness=0.03, direction=np.pi / 2)
    assert log["status"] == "landed"
    assert log["landing"] == api_landing(fj.Environment(wind=wind))
    assert "log profile 5 m/s at 10 m (roughness 0.03 m) towards 90 deg" in out
    # Air blowing towards +y (the thrower's left) carries the disc towards +y.
    assert log["landing"]["y"] > still["landing"]["y"] + 0.1

    args = ["--throw", THROW_ARG, "--altitude", "1600", "--temperature", "25"]
    thin, out = run_json(tmp_path, capsys, *args)
    rho = fj.air_density(1600, 25)
    assert 0.9 < rho < 1.0  # ~0.976 kg/m³ at 1600 m and 25 °C
    assert thin["landing"] == api_landing(fj.Environment(air_density=rho))
    assert f"rho = {rho:.4f} kg/m^3 (altitude 1600 m, 25 deg C" in out
    assert thin["landing"] != still["landing"]

    # The defaults are the paper's Table 2: giving them explicitly changes nothing.
    explicit, out = run_json(
        tmp_path, capsys, "--throw", THROW_ARG, "--air-density", "1.23", "--gravity", "9.7935"
    )
    assert explicit == still and "rho = 1.23 kg/m^3" in out


@pytest.mark.parametrize(
    "args, fragment",
    [
        (
            ["--disc", "frisbee9"],
            "argument --disc: unknown disc 'frisbee9'; expected one of "
            + ", ".join(fj.discs.DISC_PRESETS),
        ),
        (["--disc", "missing.json"], "cannot read disc file 'missing.json'"),
        (
            ["--disc", "ultrastar", "--coefficients", "table1"],
            "argument --coefficients: not allowed with argument --disc",
        ),
        (["--throw", THROW_ARG, "--state", BFFL8_STATE_ARG], "not allowed with argument --throw"),
        (["--throw", "spin=abc"], "argument --throw: spin: 'abc' is not a number"),
        (["--throw", "spin=inf"], "argument --throw: spin: 'inf' is not a finite number"),
        (["--throw", "foo=1"], "argument --throw: unknown key 'foo'; expected some of speed,"),
        (["--throw", "speed14"], "argument --throw: 'speed14' is not KEY=VALUE"),
        (["--throw", "spin=-60,spin=-50"], "argument --throw: spin is given twice"),
        (["--wind", "3"], "argument --wind: expected SPEED,DIRECTION_DEG or"),
        (["--wind", "nan,0"], "argument --wind: speed: 'nan' is not a finite number"),
        (["--wind", "-3,0"], "argument --wind: speed must be >= 0, got '-3'"),
        (["--wind", "3,0,log:10"], "argument --wind: expected SPEED,DIRECTION_DEG or"),
        (
            ["--wind", "3,0,log:0.01,0.03"],
            "argument --wind: reference height 0.01 m must exceed the roughness 0.03 m",
        ),
        (["--wind", "3,0,log:10,0"], "argument --wind: roughness must be positive"),
        (["--air-density", "-1"], "argument --air-density: must be positive, got '-1'"),
        (
            ["--air-density", "1.2", "--altitude", "100"],
            "argument --altitude: not allowed with argument --air-density",
        ),
        (["--altitude", "20000"], "argument --altitude: altitude = 20000.0 m is outside"),
        (["--temperature", "-300"], "argument --temperature: temperature = -300.0"),
        (["--gravity", "0"], "argument --gravity: must be positive, got '0'"),
    ],
)
def test_bad_disc_throw_wind_and_air_give_one_line_and_exit_2(tmp_path, capsys, args, fragment):
    csv = tmp_path / "never.csv"
    assert main(["simulate", *args, "--csv", str(csv)]) == 2
    out, err = capsys.readouterr()
    assert_one_error_line(err, fragment)
    assert out == "" and not csv.exists()
