"""Long sweeps lose nothing: the chunked output table (``_resumable``) and
``frisbee sweep --resume`` after a real sweep is killed (SIGKILL) or interrupted
(SIGINT) midway, against an uninterrupted run."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from frisbee_jax._resumable import ChunkedTable, part_paths

HEADER = ["a", "b", "status"]
FINGERPRINT = {"inputs": "1", "settings": "2"}


def _table(path, resume=False, fingerprint=FINGERPRINT, n_rows=5):
    return ChunkedTable(path, HEADER, n_rows, fingerprint, resume=resume)


def test_table_appears_only_complete(tmp_path):
    path = tmp_path / "sub" / "t.csv"
    part, journal = part_paths(path)
    t = _table(path)
    t.append([(1.0, float("nan"), "landed"), (2.5, 0.1, "not_landed")])
    assert not path.exists() and part.exists()
    assert json.loads(journal.read_text())["rows"] == 2
    t.append([(3.0, 1 / 3, "x"), (4.0, 0.0, "y"), (5.0, -1e300, "z")])
    t.finish()
    assert not part.exists() and not journal.exists()
    assert path.read_text().splitlines() == [
        "a,b,status", "1.0,nan,landed", "2.5,0.1,not_landed", "3.0,0.3333333333333333,x",
        "4.0,0.0,y", "5.0,-1e+300,z",
    ]  # fmt: skip


def test_resume_keeps_whole_chunks_and_drops_a_cut_one(tmp_path):
    path = tmp_path / "t.csv"
    part, _ = part_paths(path)
    t = _table(path)
    t.append([(1.0, 2.0, "landed"), (3.0, 4.0, "landed")])
    with open(part, "a") as f:  # a kill in the middle of the next chunk's rows
        f.write("5.0,6.0,lan")
    r = _table(path, resume=True)
    assert r.rows_done == r.resumed == 2
    assert r.kept_rows() == [["1.0", "2.0", "landed"], ["3.0", "4.0", "landed"]]
    r.append([(5.0, 6.0, "landed"), (7.0, 8.0, "landed"), (9.0, 0.0, "landed")])
    r.finish()
    assert path.read_text().count("\n") == 6 and "lan\n" not in path.read_text()


def test_interrupted_table_is_never_overwritten_nor_resumed_from_other_inputs(tmp_path):
    path = tmp_path / "t.csv"
    part, journal = part_paths(path)
    _table(path).append([(1.0, 2.0, "landed")])
    with pytest.raises(ValueError, match=r"interrupted run of 1 of 5 rows .* add --resume"):
        _table(path)
    other = {**FINGERPRINT, "settings": "3"}
    with pytest.raises(ValueError, match="it holds a run with other settings"):
        _table(path, resume=True, fingerprint=other)
    with pytest.raises(ValueError, match="another number of rows"):
        _table(path, resume=True, n_rows=6)
    assert _table(path, resume=True).rows_done == 1  # still there, untouched
    journal.write_text("{not json")
    with pytest.raises(ValueError, match="not a journal of this program"):
        _table(path, resume=True)
    # A table whose run had no finished chunk holds nothing to lose: start again.
    part.unlink()
    journal.unlink()
    _table(path)
    assert _table(path).rows_done == 0
    # A stale journal (the run ended between the rename and the removal) is dropped.
    part.unlink()
    assert journal.exists()
    t = _table(path, resume=True)
    assert t.rows_done == 0
    # A run that stops before its first chunk leaves nothing behind.
    t.discard_if_empty()
    assert not part.exists() and not journal.exists()


# --------------------------------------------------------------------- real sweeps

N_THROWS = 240
SWEEP = [
    "sweep", "--vary", "speed=10:16:24", "--vary", "launch_angle=0.0:0.2:10",
    "--chunk-size", "8",
]  # fmt: skip
T_END = ["--t-end", "3"]
CACHE = [""]  # the command line's cache directory of the running test


def _frisbee(*args):
    """``frisbee ARGS`` in a new process, with the command line's own cache in
    ``CACHE`` (the suite's JAX cache dropped): the runs after the first load the
    traced engine from it (``_exported.py``) instead of tracing it again."""
    env = {k: v for k, v in os.environ.items() if k != "JAX_COMPILATION_CACHE_DIR"}
    env |= {"MPLBACKEND": "Agg", "FRISBEE_CACHE_DIR": CACHE[0]}
    return subprocess.Popen(
        [sys.executable, "-m", "frisbee_jax.cli", *args],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
    )  # fmt: skip


def _run(*args) -> tuple[int, str, str]:
    proc = _frisbee(*args)
    out, err = proc.communicate(timeout=600)
    return proc.returncode, out, err


def _journal(journal) -> dict:
    try:
        return json.loads(journal.read_text())
    except (OSError, ValueError):
        return {"rows": 0}


def _interrupt_midway(csv, sig) -> tuple[int, str, str]:
    """Runs the sweep and sends ``sig`` once some chunks, not all, are done."""
    _, journal = part_paths(csv)
    proc = _frisbee(*SWEEP, *T_END, "--csv", str(csv))
    deadline = time.monotonic() + 600
    while _journal(journal)["rows"] < 16:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.002)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=600)
    return proc.returncode, out, err


@pytest.mark.slow
def test_killed_or_interrupted_sweep_resumes_to_the_uninterrupted_file(tmp_path):
    """A sweep of 240 throws in chunks of 8, killed (SIGKILL) or interrupted (SIGINT,
    as Ctrl-C) midway, keeps every finished chunk; --resume flies the rest, and the
    file equals the uninterrupted run's byte for byte.  The runs after the first
    fly from the stored engine, the first traced it: the same bytes either way."""
    CACHE[0] = str(tmp_path / "cache")
    whole = tmp_path / "whole.csv"
    code, _, err = _run(*SWEEP, *T_END, "--csv", str(whole))
    assert code == 0, err
    expected = whole.read_bytes()
    lines = expected.splitlines(keepends=True)
    assert len(lines) == N_THROWS + 1

    for sig in (signal.SIGKILL, signal.SIGINT):
        csv = tmp_path / f"{sig.name}.csv"
        part, journal = part_paths(csv)
        code, _, err = _interrupt_midway(csv, sig)
        # Nothing looks finished, and every finished chunk is kept, whole.
        assert not csv.exists() and part.exists()
        kept = _journal(journal)["rows"]
        assert 16 <= kept < N_THROWS and kept % 8 == 0, kept
        assert part.read_bytes()[: _journal(journal)["bytes"]] == b"".join(lines[: kept + 1])
        if sig == signal.SIGINT:
            assert code == 130
            assert err.splitlines()[-1].startswith("frisbee: interrupted: ")
            assert "--resume" in err
        else:
            assert code == -signal.SIGKILL

        if sig == signal.SIGKILL:
            # Without --resume nothing kept is overwritten; other settings are refused.
            for args, fragment in (
                ([*T_END], "add --resume"),
                (["--resume", "--t-end", "2.5"], "other solver settings"),
            ):
                code, _, err = _run(*SWEEP, *args, "--csv", str(csv))
                assert code == 2 and fragment in err and len(err.splitlines()) == 1, err
            assert _journal(journal)["rows"] == kept

        code, out, err = _run(*SWEEP, *T_END, "--csv", str(csv), "--resume")
        assert code == 0, err
        assert f"resumed      at row {kept + 1}: {kept} throws kept" in out
        assert csv.read_bytes() == expected
        assert not part.exists() and not journal.exists()
