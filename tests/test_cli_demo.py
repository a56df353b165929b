"""Tests of ``frisbee demo``: its files and table, and that it samples bffl8 as
``frisbee simulate`` does."""

import os
import re

import frisbee_jax as fj
from frisbee_jax.cli import main
from tests.test_cli import PAPER_RECONSTRUCTED, read_csv


def test_demo_writes_plots_csvs_and_table(tmp_path, capsys):
    out_dir = tmp_path / "demo"
    assert main(["demo", "--out", str(out_dir)]) == 0
    out = capsys.readouterr().out
    names = {f"{f}_{w}.csv" for f in fj.FLIGHTS for w in fj.COEFFICIENT_SETS}
    names |= {f"{f}_{kind}.png" for f in fj.FLIGHTS for kind in ("states", "path")}
    assert set(os.listdir(out_dir)) == names | {"summary.txt"}
    for name in names:
        if name.endswith(".png"):
            assert (out_dir / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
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
