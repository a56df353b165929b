"""The file formats of ``frisbee_jax.io``: atomic writes, tables, JSON, the states
CSV, the flight CSV and the marker JSON (round trips, and the messages of bad files)."""

import json
import os

import numpy as np
import pytest

import frisbee_jax as fj
from frisbee_jax.io import (
    CSV_HEADER,
    FLIGHT_COLUMNS,
    atomic_open,
    json_safe,
    read_flight_csv,
    read_markers_json,
    read_numeric_csv,
    read_states_csv,
    table_line,
    write_csv,
    write_flight_csv,
    write_markers_json,
    write_table,
)
from frisbee_jax.markers import DEFAULT_MARKERS, MarkerData


def _write(tmp_path, text, name="f.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_the_csv_header_is_t_and_the_states():
    assert CSV_HEADER == ("t", *fj.state.STATE_NAMES)


# ------------------------------------------------------------------ atomic writes


def test_atomic_open_keeps_the_old_file_on_error(tmp_path):
    target = tmp_path / "data.csv"
    target.write_text("old\n")
    with pytest.raises(RuntimeError), atomic_open(target) as f:
        f.write("partial")
        raise RuntimeError("midway")
    assert target.read_text() == "old\n"
    assert os.listdir(tmp_path) == ["data.csv"]  # no temporary file left behind
    with atomic_open(tmp_path / "new" / "dir" / "x.txt") as f:
        f.write("new\n")
    assert (tmp_path / "new" / "dir" / "x.txt").read_text() == "new\n"
    with pytest.raises(ValueError, match="mode must be 'w' or 'wb'"), atomic_open(target, "a"):
        pass


def test_write_table_and_json_safe(tmp_path):
    path = tmp_path / "t.csv"
    third = 1 / 3
    write_table(path, ["a", "b", "status"], [(third, float("nan"), "landed"), (1e-300, 2, "x")])
    # repr round-trips every float64; NaN is written as such, labels as they are.
    assert path.read_text() == f"a,b,status\n{third!r},nan,landed\n1e-300,2.0,x\n"
    assert table_line((third, float("inf"), "landed")) == f"{third!r},inf,landed"
    with pytest.raises(ValueError, match="may not contain a comma"):
        write_table(path, ["status"], [("a,b",)])
    with pytest.raises(ValueError, match="a row has 1 values, the header 2"):
        write_table(path, ["a", "b"], [(1.0,)])
    assert path.read_text().startswith("a,b,status")  # the failed writes left it alone
    nested = {"a": [1.0, float("inf")], "b": {"c": float("nan"), "d": "x", "e": None}}
    assert json_safe(nested) == {"a": [1.0, None], "b": {"c": None, "d": "x", "e": None}}


# --------------------------------------------------------------------- states CSV


def test_trajectory_csv_is_a_states_csv_without_t(tmp_path):
    rng = np.random.default_rng(0)
    rows = np.column_stack([np.arange(4) / 3, rng.standard_normal((4, 12))])
    rows[2, 5] = np.nan  # a failed row is read back as such, not dropped
    path = tmp_path / "traj.csv"
    write_csv(path, rows)
    assert path.read_text().splitlines()[0] == ",".join(CSV_HEADER)
    # Without its t column, in reversed column order: the same states, exactly.
    cells = [line.split(",")[1:][::-1] for line in path.read_text().splitlines()]
    states = _write(tmp_path, "\n".join(",".join(c) for c in cells) + "\n\n")
    np.testing.assert_array_equal(read_states_csv(states), rows[:, 1:])
    with pytest.raises(ValueError, match=r"rows must have shape \(n, 13\)"):
        write_csv(path, rows[:, 1:])


HEADER = ",".join(fj.state.STATE_NAMES)
ROW = ",".join(["1"] * 12)


@pytest.mark.parametrize(
    "text, message",
    [
        ("", "is empty; it needs a header naming the columns x,y,z,"),
        (f"{HEADER}\n", "has a header but no rows"),
        (f"t,{HEADER}\n0,{ROW}\n", r"unknown column\(s\) 't'; the header must name exactly"),
        (HEADER.replace(",gamma_dot", "") + "\n1\n", r"missing column\(s\) gamma_dot"),
        (f"{HEADER},x\n{ROW},1\n", r"repeated column\(s\) x;"),
        (f"{HEADER}\n{ROW}\n1,2\n", "line 3: 2 values, expected 12"),
        (f"{HEADER}\n{ROW.replace('1', 'a', 1)}\n", r"line 2, column x: 'a' is not a number"),
    ],
)
def test_bad_states_files(tmp_path, text, message):
    with pytest.raises(ValueError, match=r"^states file '.*f\.csv'") as info:
        read_states_csv(_write(tmp_path, text))
    assert info.match(message)


def test_the_header_check_is_one_for_every_csv(tmp_path):
    # The flight and states readers give the same message for the same fault.
    path = _write(tmp_path, "a,a,b\n1,2,3\n")
    with pytest.raises(ValueError) as info:
        read_numeric_csv(path, ("a", "c"), "table")
    assert str(info.value) == (
        "table: missing column(s) c; unknown column(s) 'b'; repeated column(s) a; "
        "the header must name exactly a,c (any order)"
    )
    values, lines = read_numeric_csv(_write(tmp_path, "c,a\n\n2,1\n4,3\n"), ("a", "c"), "t")
    np.testing.assert_array_equal(values, [[1, 2], [3, 4]])
    np.testing.assert_array_equal(lines, [3, 4])  # line numbers count the blank line


# --------------------------------------------------------------------- flight CSV

GOOD = "t,marker,x,y,z\n0.0,0,1,2,3\n0.0,1,1,2,3\n0.1,0,1,2,3\n0.1,1,1,2,3\n"


def test_flight_csv_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    data = MarkerData(np.repeat(np.arange(5) / 120, 3), np.tile([0, 1, 2], 5),
                      rng.standard_normal((15, 3)))  # fmt: skip
    path = tmp_path / "sub" / "flight.csv"
    write_flight_csv(path, data)
    lines = path.read_text().splitlines()
    assert lines[0] == ",".join(FLIGHT_COLUMNS)
    t, k, *xyz = lines[4].split(",")  # the 4th sample: marker 0 at t = 1/120, full precision
    assert (t, k, xyz) == (repr(1 / 120), "0", [repr(float(v)) for v in data.xyz[3]])
    back = read_flight_csv(path, 3)
    # repr() of a float round-trips exactly.
    np.testing.assert_array_equal(back.times, data.times)
    np.testing.assert_array_equal(back.marker, data.marker)
    np.testing.assert_array_equal(back.xyz, data.xyz)
    assert not list(tmp_path.glob("sub/.*.tmp"))  # the temporary file is gone


def test_flight_columns_any_order(tmp_path):
    data = read_flight_csv(_write(tmp_path, "z,y,x,marker,t\n3,2,1,0,0.5\n6,5,4,1,0.5\n"), 2)
    np.testing.assert_array_equal(data.xyz, [[1, 2, 3], [4, 5, 6]])
    np.testing.assert_array_equal(data.times, [0.5, 0.5])


@pytest.mark.parametrize(
    "text, n_markers, message",
    [
        ("t,marker,x,y\n0,0,1,2\n", 3, r"missing column\(s\) z"),
        ("t,x,y,z\n0,1,2,3\n", 3, r"missing column\(s\) marker"),
        ("t,marker,x,y,z,w\n0,0,1,2,3,4\n", 3, r"unknown column\(s\) 'w'"),
        (
            GOOD.replace("0.1,1,", "0.1,3,"),
            3,
            r"unknown marker index\(es\) 3; expected integers 0 to 2",
        ),
        (GOOD.replace("0.1,1,", "0.1,-1,"), 2, r"unknown marker index\(es\) -1"),
        (GOOD.replace("0.1,1,", "0.1,0.5,"), 2, r"unknown marker index\(es\) 0.5"),
        (GOOD.replace("0.1,0,", "0.0,0,"), 2, r"line 4: time of marker 0 does not increase"),
        (GOOD + "0.05,1,1,2,3\n", 2, r"line 6: time of marker 1 does not increase"),
        (GOOD + "0.2,1,1,inf,3\n", 2, r"line 6: values must be finite"),
        ("t,marker,x,y,z\n", 2, "has a header but no rows"),
        ("", 2, "is empty"),
        ("t,marker,x,y,z\n0,0,1,2,abc\n", 2, r"line 2, column z: 'abc' is not a number"),
        ("t,marker,x,y,z\n0,0,1,2\n", 2, r"line 2: 4 values, expected 5"),
    ],
)
def test_bad_flight_files(tmp_path, text, n_markers, message):
    with pytest.raises(ValueError, match=r"^flight file '.*f\.csv'") as info:
        read_flight_csv(_write(tmp_path, text), n_markers)
    assert info.match(message)


def test_nan_rows_are_dropped_with_a_warning(tmp_path):
    text = GOOD.replace("0.1,0,1,2,3", "0.1,0,nan,2,3").replace("0.0,1,1,2,3", "0.0,1,1,2,NaN")
    with pytest.warns(UserWarning, match=r"dropped 2 row\(s\) with NaN"):
        data = read_flight_csv(_write(tmp_path, text), 2)
    assert len(data) == 2
    np.testing.assert_array_equal(data.marker, [0, 1])
    with pytest.warns(UserWarning), pytest.raises(ValueError, match="no rows left"):
        read_flight_csv(_write(tmp_path, "t,marker,x,y,z\nnan,0,1,2,3\n"), 2)


# -------------------------------------------------------------------- marker JSON


def test_markers_json_round_trip(tmp_path):
    path = tmp_path / "markers.json"
    write_markers_json(path, DEFAULT_MARKERS)
    assert json.loads(path.read_text()) == {"markers": DEFAULT_MARKERS.tolist()}
    assert path.read_text() == json.dumps({"markers": DEFAULT_MARKERS.tolist()}, indent=2) + "\n"
    np.testing.assert_array_equal(read_markers_json(path), DEFAULT_MARKERS)
    with pytest.raises(ValueError, match="markers must have shape"):
        write_markers_json(tmp_path / "bad.json", [1.0, 2.0, 3.0])
    assert not (tmp_path / "bad.json").exists()


@pytest.mark.parametrize(
    "text, message",
    [
        ('{"markers": [[0.1, 0, 0.01]', "is not valid JSON"),
        ("[[0.1, 0, 0.01]]", 'an object with the key "markers"'),
        ('{"marker": [[0.1, 0, 0.01]]}', 'an object with the key "markers"'),
        ('{"markers": [[0.1, 0, 0.01]], "units": "m"}', r"unknown key\(s\) 'units'"),
        ('{"markers": [[0.1, 0]]}', r"\[x, y, z\] triples"),
        ('{"markers": []}', r"\[x, y, z\] triples"),
        ('{"markers": [[0.1, 0, "a"]]}', r"\[x, y, z\] triples"),
        ('{"markers": [[0.1, 0, true]]}', r"\[x, y, z\] triples"),
    ],
)
def test_bad_marker_files(tmp_path, text, message):
    with pytest.raises(ValueError, match=message):
        read_markers_json(_write(tmp_path, text, "m.json"))
    with pytest.raises(ValueError, match="cannot read marker file"):
        read_markers_json(tmp_path / "missing.json")


def test_synth_record_beside_a_flight_csv(tmp_path):
    # The record 'frisbee synth' writes beside PATH (PATH.json) and 'frisbee fit'
    # reads: None without one; a one-line ValueError naming it when it is unreadable,
    # of another program or version, or lacks what a fit needs.
    import re

    from frisbee_jax.io import read_synth_record, same_synth_setup, synth_record_path

    csv = tmp_path / "s.csv"
    path = synth_record_path(csv)
    assert path == tmp_path / "s.csv.json" and read_synth_record(csv) is None
    record = {
        "format": "frisbee synth record", "version": 1, "data": "s.csv",
        "model": {"disc": None, "coefficients": "table1", "flight": "bffl8",
                  "flight_mode": True, "values": {"C_lo": 1.17}},
        "environment": {"air_density": 1.23, "gravity": 9.7935,
                        "wind": {"speed": 2.0, "direction_deg": 90.0}},
    }  # fmt: skip
    path.write_text(json.dumps(record))
    assert read_synth_record(csv) == record and same_synth_setup(record, record)
    other = {**record, "environment": {**record["environment"], "gravity": 9.81}}
    assert not same_synth_setup(record, other)
    bad = {
        "{": "cannot read synth record",
        json.dumps({"format": "x"}): "is not a record of 'frisbee synth'; move it away",
        json.dumps({**record, "version": 2}): "has version 2; expected 1",
        json.dumps({**record, "model": {}}): "is malformed ('disc'); move it away to fit",
        json.dumps({**record, "environment": {**other["environment"], "gravity": "inf"}}):
            "is malformed (environment gravity is not finite)",
        json.dumps({**record, "environment": {**other["environment"], "wind": {"speed": 1}}}):
            "is malformed (wind needs speed, direction_deg",
    }  # fmt: skip
    for text, message in bad.items():
        path.write_text(text)
        with pytest.raises(ValueError, match=re.escape(message)) as e:
            read_synth_record(csv)
        assert "\n" not in str(e.value) and str(path) in str(e.value)


def test_synth_record_is_built_and_read_back(tmp_path):
    """synth_record (what 'frisbee synth' writes) and the model specs and environment
    that 'frisbee fit' rebuilds from it; a recorded file is found where it was."""
    from frisbee_jax._wind_spec import WindSpec
    from frisbee_jax.discs import choose_model
    from frisbee_jax.io import (
        read_synth_record,
        synth_record,
        synth_record_environment,
        synth_record_model,
        synth_record_path,
    )

    path = tmp_path / "c.json"
    path.write_text(json.dumps(fj.discs.coefficients_to_json(fj.paper_flight("bffl8").table1)))
    model = choose_model(coefficients=str(path))
    env = fj.Environment(air_density=1.1, wind=WindSpec(2.0, 90.0).wind())
    record = synth_record(
        tmp_path / "s.csv", disc=None, coefficients=str(path), flight="bffl8", flight_mode=False,
        model=model, environment=env, wind=WindSpec(2.0, 90.0), release_label="flight bffl8",
        state0=np.arange(12.0), markers=np.eye(3), sampling={"rate": 120.0}, solver={"rtol": 1e-8},
    )  # fmt: skip
    assert record["data"] == "s.csv" and record["model"]["files"] == {"coefficients": str(path)}
    assert record["model"]["label"] == f"coefficients from {path}"
    assert record["model"]["values"] == model.coefficients.as_dict()
    assert record["environment"]["wind"] == {"speed": 2.0, "direction_deg": 90.0,
                                             "ref_height": None, "roughness": None}  # fmt: skip
    assert record["release"]["state0"]["gamma_dot"] == 11.0
    assert record["markers"] == [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    synth_record_path(tmp_path / "s.csv").write_text(json.dumps(record))
    assert read_synth_record(tmp_path / "s.csv") == record
    assert synth_record_model(record) == (None, str(path), "bffl8", False)
    moved = {**record, "model": {**record["model"], "coefficients": "gone.json"}}
    assert synth_record_model(moved)[1] == str(path)  # the file where it was
    rebuilt = synth_record_environment(record)
    assert float(rebuilt.air_density) == 1.1 and isinstance(rebuilt.wind, fj.ConstantWind)
    assert float(rebuilt.wind.speed) == 2.0
