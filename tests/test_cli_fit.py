"""Tests of ``frisbee synth`` and ``frisbee fit``: a noise-free round trip on a
short paper flight recovers the coefficients, the JSON layout, the figure, and
one-line errors for bad inputs.

Two compiled shapes only: one synthesis (bffl8, 0.5 s at 120 Hz, ground off)
and one fit (that flight, C_lo and C_la free).
"""

import json

import numpy as np
import pytest

import frisbee_jax as fj
import frisbee_jax.cli as cli
from frisbee_jax.cli import fit as fit_command
from frisbee_jax.cli import main
from frisbee_jax.cli import synth as synth_command
from frisbee_jax.discs import coefficients_to_json
from tests.helpers import assert_one_error_line

FREE = ("C_lo", "C_la")
PERTURB = {"C_lo": 1.2, "C_la": 0.85}  # start = truth * factor


def _perturbed_start(truth, factors, path):
    """Writes ``truth`` with some coefficients scaled by ``factors`` as a coefficients
    file at ``path``; returns the path as a string."""
    start = coefficients_to_json(truth)
    for name, factor in factors.items():
        start[name] *= factor
    path.write_text(json.dumps(start))
    return str(path)


@pytest.fixture(scope="module")
def round_trip(tmp_path_factory):
    """synth (noise-free) then fit from perturbed coefficients, once for the module."""
    d = tmp_path_factory.mktemp("fit")
    truth = fj.paper_flight("bffl8").reconstructed
    start = _perturbed_start(truth, PERTURB, d / "start.json")
    paths = {k: d / f"{k}" for k in ("flight.csv", "markers.json", "fit.json", "fit.png")}
    assert synth_command in cli._COMMANDS and fit_command in cli._COMMANDS
    synth_rc = main(
        ["synth", "--markers", "default", "--write-markers", str(paths["markers.json"]),
         "--flight", "bffl8", "--coefficients", "reconstructed", "--duration", "0.5",
         "--noise", "0", "--csv", str(paths["flight.csv"])]
    )  # fmt: skip
    fit_rc = main(
        ["fit", "--markers", str(paths["markers.json"]), str(paths["flight.csv"]),
         "--coefficients", start, "--free", ",".join(FREE),
         "--json", str(paths["fit.json"]), "--plot", str(paths["fit.png"])]
    )  # fmt: skip
    return truth, synth_rc, fit_rc, paths


def test_synth_writes_the_paper_flight(round_trip):
    truth, synth_rc, _, paths = round_trip
    assert synth_rc == 0
    np.testing.assert_array_equal(
        fj.io.read_markers_json(paths["markers.json"]), fj.markers.DEFAULT_MARKERS
    )
    data = fj.io.read_flight_csv(paths["flight.csv"], 3)
    # 0.5 s at 120 Hz: times k/120, k = 0..60, three markers each, ground off.
    assert len(data) == 61 * 3
    np.testing.assert_array_equal(np.unique(data.times), np.arange(61) / 120)
    direct = fj.markers.synthesize(
        fj.paper_flight("bffl8").state0, truth, duration=0.5, noise=0.0, ground=False
    )
    # The CSV's repr() round-trips float64 and the solve is the same: exact.
    np.testing.assert_array_equal(data.xyz, direct.xyz)


def test_fit_recovers_the_coefficients_and_writes_json(round_trip, capsys):
    truth, _, fit_rc, paths = round_trip
    assert fit_rc == 0
    result = json.loads(paths["fit.json"].read_text())
    for key in ("coefficients", "std_errors", "initial_states", "rms_m", "rms_per_flight_m"):
        assert key in result
    assert result["status"] == "successful"
    assert list(result["coefficients"]) == list(FREE) == list(result["std_errors"])
    for name in FREE:
        # Noise-free data made with the fit's own solver settings: the optimum is
        # the truth up to the LM termination (1e-8 relative) and the solver error.
        assert result["coefficients"][name] == pytest.approx(float(getattr(truth, name)), rel=1e-6)
    assert len(result["initial_states"]) == 1
    assert list(result["initial_states"][0]) == list(fj.state.STATE_NAMES)
    y0 = np.asarray(fj.paper_flight("bffl8").state0.to_array())
    got = np.array(list(result["initial_states"][0].values()))
    # The spin angle gamma comes from the markers, so only modulo 2 pi.
    got[8] = y0[8] + np.angle(np.exp(1j * (got[8] - y0[8])))
    # The release state too (angles in rad, rates in rad/s): same argument.
    np.testing.assert_allclose(got, y0, rtol=1e-6, atol=1e-7)
    # Noise-free: the residual is at the solver's error, far below a 1 mm marker noise.
    assert result["rms_m"] < 1e-6 and len(result["rms_per_flight_m"]) == 1
    assert result["rms_per_flight_m"][0] == pytest.approx(result["rms_m"], rel=1e-12)


def test_fit_plot_is_a_png(round_trip):
    png = round_trip[3]["fit.png"].read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000


def test_bad_flight_csv_is_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,marker,x,y\n0,0,1,2\n")
    assert main(["fit", "--markers", "default", str(bad)]) == 2
    assert_one_error_line(capsys.readouterr().err, "missing column(s) z")


def test_missing_markers_file_is_one_line(tmp_path, capsys):
    rc = main(["synth", "--markers", str(tmp_path / "none.json"), "--csv", str(tmp_path / "f.csv")])
    assert rc == 2
    assert_one_error_line(capsys.readouterr().err, "none.json")
    assert not (tmp_path / "f.csv").exists()


def test_bad_free_name_is_one_line(tmp_path, capsys):
    assert main(["fit", "--markers", "default", "x.csv", "--free", "C_lo,C_xx"]) == 2
    assert_one_error_line(capsys.readouterr().err, "'C_xx'")


def test_write_markers_only(tmp_path, capsys):
    path = tmp_path / "m.json"
    assert main(["synth", "--markers", "default", "--write-markers", str(path)]) == 0
    np.testing.assert_array_equal(fj.io.read_markers_json(path), fj.markers.default_markers())


ULTRASTAR_THROWS = (
    "speed=14,launch_angle=0.1,nose=0.05,roll=-0.1,spin=-60,height=1.0",
    "speed=10,launch_angle=0.2,nose=0.25,roll=0.2,spin=-30,height=1.2",
    "speed=18,launch_angle=0.05,nose=0.0,roll=-0.3,spin=-90,height=1.0",
)
ULTRASTAR_PERTURB = {"C_lo": 1.2, "C_la": 0.85, "C_M0": 0.8}  # C_M0: the general model's term


@pytest.mark.slow
def test_synth_then_fit_round_trips_on_three_ultrastar_flights(tmp_path, capsys):
    # Three 0.5 s flights of the default disc's coefficients with different releases,
    # written by 'frisbee synth' and fitted together by 'frisbee fit' from a perturbed
    # start.  Both go through coefficients files, which fly the Table 2 disc (a file
    # cannot carry the preset's own disc, the thesis'), so that synth and fit fly
    # the same disc.
    truth = fj.disc_preset("ultrastar").coefficients
    start = _perturbed_start(truth, ULTRASTAR_PERTURB, tmp_path / "start.json")
    truth_file = _perturbed_start(truth, {}, tmp_path / "truth.json")
    csvs = []
    for k, throw in enumerate(ULTRASTAR_THROWS):
        csvs.append(str(tmp_path / f"flight{k}.csv"))
        rc = main(["synth", "--markers", "default", "--disc", truth_file, "--throw", throw,
                   "--duration", "0.5", "--noise", "0", "--csv", csvs[-1]])  # fmt: skip
        assert rc == 0
    out = tmp_path / "fit.json"
    rc = main(["fit", "--markers", "default", *csvs, "--disc", start,
               "--free", ",".join(ULTRASTAR_PERTURB), "--json", str(out)])  # fmt: skip
    assert rc == 0, capsys.readouterr().err
    result = json.loads(out.read_text())
    assert result["status"] == "successful"
    for name in ULTRASTAR_PERTURB:
        assert result["coefficients"][name] == pytest.approx(float(getattr(truth, name)), rel=1e-6)
    assert len(result["initial_states"]) == 3 and len(result["rms_per_flight_m"]) == 3
    for state, throw in zip(result["initial_states"], ULTRASTAR_THROWS, strict=True):
        fields = {k: float(v) for k, v in (kv.split("=") for kv in throw.split(","))}
        y0 = np.asarray(fj.Throw(**fields).to_state().to_array())
        got = np.array(list(state.values()))
        got[8] = y0[8] + np.angle(np.exp(1j * (got[8] - y0[8])))  # gamma modulo 2 pi
        np.testing.assert_allclose(got, y0, rtol=1e-6, atol=1e-7)
    assert result["rms_m"] < 1e-6


def test_synth_then_fit_round_trips_on_fssh3(tmp_path, capsys):
    # The paper's other flight, 0.5 s as for bffl8: the same problem shape, so the
    # fit reuses the compiled solver of the module fixture.
    truth = fj.paper_flight("fssh3").reconstructed
    start = _perturbed_start(truth, PERTURB, tmp_path / "start.json")
    csv, out = tmp_path / "fssh3.csv", tmp_path / "fit.json"
    synth = ["synth", "--markers", "default", "--flight", "fssh3", "--coefficients",
             "reconstructed", "--duration", "0.5", "--noise", "0", "--csv", str(csv)]  # fmt: skip
    assert main(synth) == 0
    rc = main(["fit", "--markers", "default", str(csv), "--coefficients", start,
               "--free", ",".join(FREE), "--json", str(out)])  # fmt: skip
    assert rc == 0, capsys.readouterr().err
    result = json.loads(out.read_text())
    assert result["status"] == "successful" and result["rms_m"] < 1e-6
    for name in FREE:
        assert result["coefficients"][name] == pytest.approx(float(getattr(truth, name)), rel=1e-6)


def _synth_recorded(tmp_path, *extra):
    """A noise-free 0.5 s bffl8 flight with the reconstructed row (the module's compiled
    shape), and its synth record beside it."""
    csv = tmp_path / "s.csv"
    args = ["synth", "--markers", "default", "--coefficients", "reconstructed",
            "--duration", "0.5", "--noise", "0", "--csv", str(csv), *extra]  # fmt: skip
    assert main(args) == 0
    return csv


def test_fit_starts_from_the_model_that_synth_recorded(round_trip, tmp_path, capsys):
    """Without --disc/--coefficients, fit takes the model and environment from the
    record that synth wrote beside the data, starts 20 % off it, and recovers it."""
    csv = _synth_recorded(tmp_path)
    record = json.loads((tmp_path / "s.csv.json").read_text())
    assert record["format"] == "frisbee synth record" and record["data"] == "s.csv"
    assert record["model"]["coefficients"] == "reconstructed"
    assert record["model"]["flight"] == "bffl8" and record["model"]["flight_mode"]
    truth = fj.paper_flight("bffl8").reconstructed
    assert record["model"]["values"]["C_lo"] == float(truth.C_lo)
    assert record["release"]["state0"]["u"] == float(fj.paper_flight("bffl8").state0.u)
    assert "wrote        " in capsys.readouterr().out

    out = tmp_path / "fit.json"
    rc = main(["fit", "--markers", "default", str(csv), "--free", ",".join(FREE),
               "--json", str(out)])  # fmt: skip
    stdout = capsys.readouterr().out
    assert rc == 0, stdout
    assert "(recorded by synth), perturbed by 0.2" in stdout
    assert "environment  as recorded by synth" in stdout
    # The start: C_lo x 1.2, C_la x 0.8; the table shows the recorded values beside.
    line = next(ln for ln in stdout.splitlines() if ln.startswith("C_lo "))
    assert f"{1.2 * float(truth.C_lo):.6g}" in line and line.rstrip().endswith("σ")
    result = json.loads(out.read_text())
    assert result["status"] == "successful" and result["rms_m"] < 1e-6
    for name in FREE:
        # Noise-free data of the same solver: the truth to round-off.
        assert result["coefficients"][name] == pytest.approx(float(getattr(truth, name)), rel=1e-6)


def test_a_failed_fit_says_so(round_trip, tmp_path, capsys, monkeypatch):
    """A fit that does not succeed: exit 1, its status in the table and the JSON, and
    "fit failed" in the figure's title."""
    import dataclasses

    csv = _synth_recorded(tmp_path)
    # The command imports the library when it runs: patch the names it imports.
    real_fit, titles = fj.fit, []

    def failing_fit(*args, **kwargs):
        return dataclasses.replace(real_fit(*args, **kwargs), status="nonlinear_max_steps_reached")

    def plot_fit(*args, **kwargs):
        fig = real_plot(*args, **kwargs)
        titles.append(fig._suptitle.get_text())
        return fig

    real_plot = fj.plot.plot_fit
    monkeypatch.setattr(fj, "fit", failing_fit)
    monkeypatch.setattr(fj.plot, "plot_fit", plot_fit)
    out, png = tmp_path / "fit.json", tmp_path / "fit.png"
    rc = main(["fit", "--markers", "default", str(csv), "--free", ",".join(FREE),
               "--json", str(out), "--plot", str(png)])  # fmt: skip
    captured = capsys.readouterr()
    assert rc == 1
    assert "status       nonlinear_max_steps_reached" in captured.out
    assert captured.err.splitlines()[-1] == "frisbee: fit failed: nonlinear_max_steps_reached"
    assert json.loads(out.read_text())["status"] == "nonlinear_max_steps_reached"
    assert "fit failed: nonlinear_max_steps_reached" in titles[0]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_flights_of_different_records_need_a_model(tmp_path, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir(), b.mkdir()
    csv_a = _synth_recorded(a)
    csv_b = _synth_recorded(b, "--gravity", "9.81")
    capsys.readouterr()
    assert main(["fit", "--markers", "default", str(csv_a), str(csv_b)]) == 2
    assert_one_error_line(capsys.readouterr().err, "different models or environments")
    (b / "s.csv.json").unlink()
    assert main(["fit", "--markers", "default", str(csv_a), str(csv_b)]) == 2
    assert_one_error_line(capsys.readouterr().err, "has no synth record")


@pytest.mark.slow
def test_the_default_synth_then_fit_identifies_the_truth(tmp_path, capsys):
    """The README's identification: 'frisbee synth --markers default --csv s.csv' then
    'frisbee fit --markers default s.csv' (bffl8 table1, 1 s, 1 mm noise, the five
    default free coefficients from 20 % off) succeeds and lands near the truth."""
    csv, out = tmp_path / "s.csv", tmp_path / "fit.json"
    assert main(["synth", "--markers", "default", "--csv", str(csv)]) == 0
    rc = main(["fit", "--markers", "default", str(csv), "--json", str(out)])
    assert rc == 0, capsys.readouterr()
    result = json.loads(out.read_text())
    assert result["status"] == "successful"
    truth = fj.paper_flight("bffl8").coefficients("table1")
    for name, value in result["coefficients"].items():
        # 1 mm noise: within 4 standard errors of the truth (observed at most 1.4).
        err = result["std_errors"][name]
        assert abs(value - float(getattr(truth, name))) < 4 * err, name
    assert result["rms_m"] == pytest.approx(1e-3, rel=0.1)  # the noise level


def test_free_names_resolve_against_the_disc():
    from frisbee_jax.cli import fit as cli_fit
    from frisbee_jax.cli._common import CLIError

    linear = fj.disc_preset("ultrastar").coefficients
    table = fj.disc_preset("potts-crowther").coefficients
    assert cli_fit._resolve_free("all", linear) == fj.aerodynamics.ALL_COEFFICIENT_NAMES
    assert cli_fit._resolve_free("paper", linear) == fj.aerodynamics.COEFFICIENT_NAMES
    assert cli_fit._resolve_free("all", table) == fj.tables.TABLE_PARAMETER_NAMES
    assert cli_fit._resolve_free(("C_L_scale", "C_Mq"), table) == ("C_L_scale", "C_Mq")
    assert cli_fit.free_names("C_L_scale,C_Mq") == ("C_L_scale", "C_Mq")
    with pytest.raises(CLIError, match="a table disc needs --free"):
        cli_fit._resolve_free(cli_fit.DEFAULT_FREE, table)
    with pytest.raises(CLIError, match="--free paper: a table disc has no paper coefficients"):
        cli_fit._resolve_free("paper", table)
    with pytest.raises(CLIError, match="--free C_lo: not a parameter of this table disc"):
        cli_fit._resolve_free(("C_lo",), table)
    with pytest.raises(CLIError, match="--free C_L_scale: not a parameter of this linear disc"):
        cli_fit._resolve_free(("C_L_scale",), linear)
