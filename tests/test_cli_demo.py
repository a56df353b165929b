"""Tests of ``frisbee demo``: its designed maximal-range throw, its files and table,
and that it samples bffl8 as ``frisbee simulate`` does.  One run of the demo (with
the design: about two minutes here) serves every check."""

import json
import os
import re

import pytest

import frisbee_jax as fj
from frisbee_jax.cli import main
from tests.helpers import PAPER_RECONSTRUCTED, PNG_SIGNATURE, read_csv


@pytest.mark.slow
def test_demo_designs_a_throw_and_writes_plots_csvs_and_table(tmp_path, capsys):
    out_dir = tmp_path / "demo"
    assert main(["demo", "--out", str(out_dir)]) == 0
    captured = capsys.readouterr()
    out = captured.out
    names = {f"{f}_{w}.csv" for f in fj.presets.FLIGHTS for w in fj.presets.COEFFICIENT_SETS}
    names |= {f"{f}_{kind}.png" for f in fj.presets.FLIGHTS for kind in ("states", "path")}
    names |= {"design_range.json", "design_range.png"}
    assert set(os.listdir(out_dir)) == names | {"summary.txt"}

    # The designed throw: fixed fields exact, a landed flight, reported in the summary
    # (printed with %.6g) next to the random search of the same budget.
    design = json.loads((out_dir / "design_range.json").read_text())
    assert design["objective"] == "range" and design["status"] == "landed"
    throw = design["throw"]
    assert (throw["speed"], throw["spin"], throw["heading"]) == (20.0, -80.0, 0.0)
    assert design["value"] == pytest.approx(design["outcome"]["range"], rel=1e-12)
    rs = design["random_search_best"]
    # As many random throws as the descent solved flights: 4 starts for 10 steps, then
    # 3 (the default pruning, D21), to the end of the 40.
    assert design["start_status"].count("pruned at step 10") == 1
    assert rs["n"] == 4 * 10 + 3 * (len(design["history"]) - 10) == 130
    row = re.search(r"^range\s+(\S+) m \(gradient descent: 4 starts", out, re.M)
    assert row and float(row[1]) == pytest.approx(design["value"], rel=1e-5)
    row = re.search(rf"^random\s+(\S+) m \(best of {rs['n']} random throws", out, re.M)
    assert row and float(row[1]) == pytest.approx(rs["value"], rel=1e-5)
    # The headline: gradient descent beats the random search of the same budget
    # (seed 0: 32.25 m vs 29.04 m, a margin far beyond rounding differences).
    assert design["value"] > rs["value"] + 1.0
    assert "gradient descent is better" in out
    # No progress: stderr is not a terminal here.
    assert "1/40" not in captured.err and "1/40" not in out
    for name in names:
        if name.endswith(".png"):
            assert (out_dir / name).read_bytes()[:8] == PNG_SIGNATURE
    # bffl8 is sampled every 10 ms as `simulate` does; fssh3 (0.5 s) every 5 ms.
    assert main([*PAPER_RECONSTRUCTED, "--csv", str(tmp_path / "s.csv")]) == 0
    demo_csv = (out_dir / "bffl8_reconstructed.csv").read_bytes()
    assert demo_csv == (tmp_path / "s.csv").read_bytes()
    _, fssh3 = read_csv(out_dir / "fssh3_table1.csv")
    assert fssh3.shape == (101, 13) and fssh3[-1, 0] == 0.5

    # The table shows each run's x travel and drop; the reconstruction is within
    # 0.05 m of the paper's bffl8 numbers (6.71 m, 0.84 m), Table 1 far from them.
    row = re.search(r"^bffl8\s+reconstructed\*\s+reached_t_end\s+(\S+)\s+(\S+)", out, re.M)
    assert row and abs(float(row[1]) - 6.71) < 0.05 and abs(float(row[2]) - 0.84) < 0.05
    row = re.search(r"^bffl8\s+table1\s+reached_t_end\s+(\S+)", out, re.M)
    assert row and float(row[1]) < 3.0
    assert "paper (sec. 4)" in out and "HYPOTHESIS" in out
    assert (out_dir / "summary.txt").read_text() in out
