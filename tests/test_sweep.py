"""Sweeps (the batched engine): equal to single solves, per-throw status, lane refill,
sharding, no recompilation."""

import importlib
import json
import os
import subprocess
import sys
import textwrap

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import frisbee_jax as fj
from frisbee_jax.io import json_safe
from frisbee_jax.outcomes import OUTCOME_NAMES

# The module, not the function of the same name that the package exports.
sweep_mod = importlib.import_module("frisbee_jax.sweep")
ULTRASTAR = fj.disc_preset("ultrastar")
# Tsit5, the design's solver: the sweeps' default, Dopri8, is held equal to single solves
# in tests/test_cli_sweep.py.
SETTINGS = dict(solver="tsit5", dt=0.05, t_end=3.0, rtol=1e-6, atol=1e-6, max_steps=800)


def _throws(n, seed=0):
    rng = np.random.default_rng(seed)
    f = {name: np.zeros(n) for name in fj.throw.THROW_FIELDS}
    f["speed"] = rng.uniform(10, 16, n)
    f["launch_angle"] = rng.uniform(0.0, 0.2, n)
    f["nose"] = rng.uniform(0.0, 0.1, n)
    f["spin"] = rng.uniform(-80, -50, n)
    f["height"] = rng.uniform(0.8, 1.5, n)
    return f


def _batch(fields):
    return fj.Throw(**{k: jnp.asarray(v) for k, v in fields.items()})


def test_sweep_equals_single_solves_and_marks_each_status(capsys):
    f = _throws(7)
    f["height"][2] = 300.0  # still in the air at t_end: not_landed
    f["spin"][4] = -3000.0  # a very fast spin: its nutation needs > 800 steps
    f["speed"][5] = np.nan  # invalid input
    calls, chunks = [], []
    result = fj.sweep(_batch(f), ULTRASTAR.coefficients, chunk_size=4, on_chunk=chunks.append,
                      progress=lambda *a: calls.append(a), **SETTINGS)  # fmt: skip
    labels = result.labels
    assert labels[2] == "not_landed"
    assert labels[4] == "max_steps_reached"
    assert labels[5] == "invalid_input" and int(result.n_steps[5]) == 0  # never flown
    assert [labels[i] for i in (0, 1, 3, 6)] == ["landed"] * 4
    assert list(result.landed) == [lab == "landed" for lab in labels]
    assert result.n_chunks == 2 and result.chunk_size == 4 and len(result) == 7
    for i in (0, 1, 3, 6):
        throw = fj.Throw(**{k: float(v[i]) for k, v in f.items()})
        single = fj.outcomes(throw, ULTRASTAR.coefficients, settings=result.settings)
        assert int(result.n_steps[i]) > 0
        for name in OUTCOME_NAMES:
            # The engine takes the same steps as diffeqsolve and accumulates the same
            # apex and turn; only the landing's Newton iteration differs (to 1e-12 s).
            expected = float(getattr(single, name))
            assert getattr(result.outcomes, name)[i] == pytest.approx(expected, rel=1e-9, abs=1e-9)
    # A throw that did not land has no outcomes: NaN, never a plausible number.
    for i in (2, 4, 5):
        assert all(np.isnan(getattr(result.outcomes, name)[i]) for name in OUTCOME_NAMES), i
    # The progress callable gets the throws done after each chunk; nothing is printed.
    assert calls == [(4, 7), (7, 7)]
    assert capsys.readouterr().err == ""
    # The last chunk holds 3 throws and a padding slot, which is never flown: every
    # step the chunk's lanes took was one of its throws'.
    assert [len(c.n_steps) for c in chunks] == [4, 3]
    for c in chunks:
        assert c.padded_steps == int(np.sum(c.n_steps)) <= c.lane_steps


def test_a_partial_chunk_is_spread_over_the_devices():
    # 5 throws in a chunk of 8 slots on 2 devices: 3 on the first device's 4 slots,
    # 2 on the second's, each slice's live slots first; every throw exactly once.
    rows, alive, slots = sweep_mod._chunk_layout(5, 8, 2)
    assert alive.tolist() == [True, True, True, False, True, True, False, False]
    assert slots.tolist() == [0, 1, 2, 4, 5] and rows[slots].tolist() == [0, 1, 2, 3, 4]
    rows, alive, slots = sweep_mod._chunk_layout(1, 4, 2)  # a device with nothing to fly
    assert alive.tolist() == [True, False, False, False] and rows[slots].tolist() == [0]


def test_chunks_as_they_finish_and_a_start_offset():
    """``on_chunk`` gets each finished chunk in order, and a sweep from a chunk
    boundary (a resumed sweep) gives the same numbers as the whole sweep: the same
    compiled blocks of the same throws."""
    f = _throws(10, seed=3)
    f["speed"][6] = np.nan  # invalid_input: NaN outcomes in its chunk too
    batch = _batch(f)
    chunks = []
    whole = fj.sweep(batch, ULTRASTAR.coefficients, chunk_size=4, on_chunk=chunks.append,
                     **SETTINGS)  # fmt: skip
    assert [(c.start, c.stop) for c in chunks] == [(0, 4), (4, 8), (8, 10)]
    for c in chunks:
        np.testing.assert_array_equal(c.status, whole.status[c.start : c.stop])
        for name in OUTCOME_NAMES:
            np.testing.assert_array_equal(
                getattr(c.outcomes, name), getattr(whole.outcomes, name)[c.start : c.stop]
            )
    assert chunks[1].labels[2] == "invalid_input"
    assert all(np.isnan(getattr(chunks[1].outcomes, name)[2]) for name in OUTCOME_NAMES)
    rest = []
    tail = fj.sweep(batch, ULTRASTAR.coefficients, chunk_size=4, start=4, on_chunk=rest.append,
                    progress=lambda *a: rest.append(a), **SETTINGS)  # fmt: skip
    assert tail.start == 4 and len(tail) == 6 and tail.n_chunks == 2
    assert [getattr(c, "start", c) for c in rest] == [4, (8, 10), 8, (10, 10)]
    for name in OUTCOME_NAMES:
        # Exact: the blocks are those of the whole sweep.
        np.testing.assert_array_equal(
            getattr(tail.outcomes, name), getattr(whole.outcomes, name)[4:]
        )
    np.testing.assert_array_equal(tail.status, whole.status[4:])
    done = fj.sweep(batch, ULTRASTAR.coefficients, chunk_size=4, start=10, **SETTINGS)
    assert len(done) == 0 and done.n_chunks == 0
    assert done.outcomes.range.shape == done.status.shape == done.n_steps.shape == (0,)
    with pytest.raises(ValueError, match="start must be an integer from 0 to 10"):
        fj.sweep(batch, ULTRASTAR.coefficients, start=11, **SETTINGS)


def test_results_are_modules_of_arrays():
    """SweepResult and SweepChunk are equinox Modules: their leaves are the arrays
    (the Outcomes of every throw, the step counts), the metadata static, so they pass
    through jax.tree.map; as_json() gives every outcome, the labels and the metadata."""
    chunks = []
    f = _throws(5, seed=3)
    f["speed"][1] = np.nan
    result = fj.sweep(_batch(f), ULTRASTAR.coefficients, chunk_size=4, on_chunk=chunks.append,
                      **SETTINGS)  # fmt: skip
    for r in (result, *chunks):
        assert isinstance(r, eqx.Module) and isinstance(r.outcomes, fj.Outcomes)
        leaves = jax.tree.leaves(r)
        assert len(leaves) == len(OUTCOME_NAMES) + 2  # the outcomes, status, n_steps
        assert all(isinstance(x, np.ndarray) and x.shape == (len(r.status),) for x in leaves)
        np.testing.assert_array_equal(r.status, r.outcomes.status)
    doubled = jax.tree.map(lambda x: 2 * x, result)
    np.testing.assert_array_equal(doubled.outcomes.range, 2 * result.outcomes.range)
    assert (doubled.settings, doubled.n_chunks, doubled.start) == (result.settings, 2, 0)
    out = json.loads(json.dumps(json_safe(result.as_json()), allow_nan=False))
    keys = ["outcomes", "status", "n_steps", "start", "settings", "lane_efficiency",
            "n_devices", "chunk_size", "n_chunks", "seconds"]  # fmt: skip
    assert list(out) == keys
    assert list(out["outcomes"]) == list(OUTCOME_NAMES)
    assert out["status"] == result.labels and out["status"][1] == "invalid_input"
    assert out["outcomes"]["range"][1] is None  # NaN: the throw did not land
    assert out["outcomes"]["range"][0] == float(result.outcomes.range[0])
    assert out["n_steps"] == result.n_steps.tolist() and out["chunk_size"] == 4


def test_progress_bar_on_request(capsys):
    """progress=True draws a tqdm bar on stderr with the count of throws."""
    fj.sweep(_batch(_throws(6, seed=4)), ULTRASTAR.coefficients, chunk_size=4, progress=True,
             **SETTINGS)  # fmt: skip
    err = capsys.readouterr().err
    assert "sweep" in err and "6/6" in err


def test_no_recompilation_across_chunks_and_calls(monkeypatch):
    traces = []
    original = sweep_mod.fly_block

    def counting(*args):
        traces.append(1)  # runs once per trace, i.e. per compilation
        return original(*args)

    monkeypatch.setattr(sweep_mod, "fly_block", counting)
    sweep_mod._block_function.cache_clear()
    fj.sweep(_batch(_throws(10, seed=3)), ULTRASTAR.coefficients, chunk_size=4, progress=False,
             **SETTINGS)  # fmt: skip
    assert len(traces) == 1  # 3 chunks (the last padded), one compilation
    fj.sweep(_batch(_throws(6, seed=4)), ULTRASTAR.coefficients, chunk_size=4, progress=False,
             **SETTINGS)  # fmt: skip
    assert len(traces) == 1  # another batch with the same chunk shape


def test_lanes_are_refilled():
    """With 4 lanes for 40 throws of very different lengths (heights 0.3–1.2 m), a
    lane whose throw lands takes the next one, so few lane-steps idle."""
    f = _throws(40, seed=5)
    f["height"] = np.linspace(0.3, 1.2, 40)[np.random.default_rng(5).permutation(40)]
    result = fj.sweep(_batch(f), ULTRASTAR.coefficients, lanes=4, progress=False, **SETTINGS)
    assert set(result.labels) == {"landed"}
    # Vmapping chunks of 4 would run each to its slowest: efficiency measured 0.69.
    assert result.lane_efficiency > 0.9
    single = fj.outcomes(fj.Throw(**{k: float(v[17]) for k, v in f.items()}),
                         ULTRASTAR.coefficients, settings=result.settings)  # fmt: skip
    assert result.outcomes.range[17] == pytest.approx(float(single.range), rel=1e-9)


def test_the_fastest_spin_flies_first():
    """Lanes take a block's throws fastest spin first (its steps grow with the spin):
    with 2 lanes for two slow spins and a fast one, the fast throw flies on one lane
    while the two slow ones follow each other on the other, so the block takes
    max(s_fast, s_slow1 + s_slow2) iterations, not s_slow1 + s_fast in the given order."""
    f = _throws(3, seed=6)
    f["spin"] = np.array([-20.0, -20.0, -150.0])
    f["height"] = np.array([1.0, 1.2, 1.0])
    chunks = []
    result = fj.sweep(_batch(f), ULTRASTAR.coefficients, lanes=2, chunk_size=3,
                      devices=jax.devices()[:1], on_chunk=chunks.append, **SETTINGS)  # fmt: skip
    assert set(result.labels) == {"landed"}
    s = [int(n) for n in result.n_steps]
    assert s[2] > s[1]  # the fast spin takes more steps: the given order would cost more
    (chunk,) = chunks
    assert chunk.lane_steps == 2 * max(s[2], s[0] + s[1]) < 2 * (s[0] + s[2])


def test_many_lanes_landing_at_once():
    """Landings are refined and lanes refilled on a gathered few lanes (8) at a time,
    on all lanes when more land in one iteration: 10 copies of one throw land
    together, then 10 copies of another, beside throws that land alone."""
    f = _throws(24, seed=6)
    for name in f:
        f[name][1:10], f[name][13:22] = f[name][0], f[name][12]
    result = fj.sweep(_batch(f), ULTRASTAR.coefficients, lanes=12, progress=False, **SETTINGS)
    assert set(result.labels) == {"landed"}
    for copies in (range(10), range(12, 22)):
        for name in OUTCOME_NAMES:
            values = getattr(result.outcomes, name)[list(copies)]
            assert np.all(values == values[0]), name
    for i in (0, 10, 11, 12, 22, 23):
        throw = fj.Throw(**{k: float(v[i]) for k, v in f.items()})
        single = fj.outcomes(throw, ULTRASTAR.coefficients, settings=result.settings)
        for name in OUTCOME_NAMES:
            expected = float(getattr(single, name))
            assert getattr(result.outcomes, name)[i] == pytest.approx(expected, rel=1e-9, abs=1e-9)


def test_batched_coefficients():
    # Sweep a coefficient instead of the release: shared throw, batched C_M0.
    c = ULTRASTAR.coefficients
    values = jnp.array([0.0, 0.04, 0.0821])
    fields = {n: jnp.full(3, getattr(c, n)) for n in fj.aerodynamics.ALL_COEFFICIENT_NAMES}
    batched = fj.Coefficients(**{**fields, "C_M0": values}, **c.options())
    throw = fj.Throw()
    settings = {**SETTINGS, "t_end": 6.0}  # all three land (the middle one after 3 s)
    result = fj.sweep(throw, batched, progress=False, **settings)
    assert set(result.labels) == {"landed"}
    single = fj.outcomes(throw, c, settings=result.settings)
    assert result.outcomes.y_land[2] == pytest.approx(float(single.y_land), rel=1e-9)
    # A stronger nose-down moment banks this right-hand backhand further right.
    assert np.all(np.diff(result.outcomes.y_land) < 0)


def test_errors():
    with pytest.raises(ValueError, match="nothing to sweep"):
        fj.sweep(fj.Throw(), ULTRASTAR.coefficients)
    f = _throws(3)
    bad = fj.Throw(**{k: jnp.asarray(v if k != "speed" else v[:2]) for k, v in f.items()})
    with pytest.raises(ValueError, match="disagree in length: \\[2, 3\\]"):
        fj.sweep(bad, ULTRASTAR.coefficients)


DISTRIBUTED_SCRIPT = textwrap.dedent(
    """
    import json, sys
    import jax
    process_id, n_processes, port = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
    jax.config.update("jax_enable_x64", True)
    if n_processes > 1:
        jax.config.update("jax_cpu_collectives_implementation", "gloo")
        jax.distributed.initialize(coordinator_address=f"localhost:{{port}}",
                                   num_processes=n_processes, process_id=process_id)
    import frisbee_jax as fj
    sys.path.insert(0, {root!r})
    from tests.test_sweep import SETTINGS, _batch, _throws
    c = fj.disc_preset("ultrastar").coefficients
    batch = _batch(_throws(9, seed=7))
    out = {{"devices": len(jax.devices())}}
    for name, devices in (("all", jax.devices()), ("first", jax.devices()[:1])):
        if name == "first" and n_processes > 1:
            break  # a one-device sweep of another process's device cannot run here
        r = fj.sweep(batch, c, chunk_size=4, lanes=2, progress=False, devices=devices,
                     **SETTINGS)
        out[name] = {{"range": r.outcomes.range.tolist(), "status": r.status.tolist(),
                     "n_devices": r.n_devices}}
    print(json.dumps(out))
    """
)


@pytest.mark.slow
def test_sharded_and_distributed_equal_one_device():
    """One process with 2 host devices shards each block over both and equals the
    same sweep on one device; 2 localhost processes under jax.distributed (one CPU
    device each, gloo collectives) each get that same result."""
    import socket

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    with socket.socket() as s:
        s.bind(("localhost", 0))
        port = str(s.getsockname()[1])
    script = DISTRIBUTED_SCRIPT.format(root=root)
    env = {**os.environ, "JAX_PLATFORMS": "cpu"}
    flags = [f for f in env.get("XLA_FLAGS", "").split() if "device_count" not in f]
    env["XLA_FLAGS"] = " ".join(flags)  # one device per process (the suite's flags stay)
    run = [sys.executable, "-c", script]
    procs = [
        subprocess.Popen(
            [*run, str(i), "2", port],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
            cwd=root,
        )  # fmt: skip
        for i in range(2)
    ]
    two_devices = {
        **env,
        "XLA_FLAGS": f"{env['XLA_FLAGS']} --xla_force_host_platform_device_count=2",
    }
    single = subprocess.run([*run, "0", "1", port], capture_output=True, text=True,
                            env=two_devices, cwd=root, timeout=600)  # fmt: skip
    assert single.returncode == 0, single.stderr[-3000:]
    local = json.loads(single.stdout.strip().splitlines()[-1])
    assert local["devices"] == 2
    assert local["all"]["n_devices"] == 2 and local["first"]["n_devices"] == 1
    expected = local["first"]
    # Each lane's arithmetic does not depend on how the batch is laid out.
    assert local["all"]["status"] == expected["status"]
    np.testing.assert_allclose(local["all"]["range"], expected["range"], rtol=1e-12, atol=1e-12)
    for proc in procs:
        out, err = proc.communicate(timeout=600)
        assert proc.returncode == 0, err[-3000:]
        got = json.loads(out.strip().splitlines()[-1])
        assert got["devices"] == 2 and got["all"]["n_devices"] == 2
        assert got["all"]["status"] == expected["status"]
        np.testing.assert_allclose(got["all"]["range"], expected["range"], rtol=1e-12, atol=1e-12)


def test_summary_lines_count_the_statuses_and_name_the_best_throw():
    # The lines of 'frisbee sweep': the throws by status (the failures by reason) and
    # the landed throw with the largest outcome, with its inputs.
    nan = np.nan
    outcomes = {name: np.array([1.0, 3.0, nan, 2.0, nan]) for name in sweep_mod.OUTCOME_NAMES}
    labels = ("landed", "landed", "not_landed", "landed", "max_steps_reached")
    status = np.array([fj.Status.from_label(s) for s in labels])
    result = fj.SweepResult(outcomes=fj.Outcomes(**outcomes, status=status),
                            n_steps=np.zeros(5, int), settings=fj.SolveSettings(),
                            lane_efficiency=1.0, n_devices=1, chunk_size=5, n_chunks=1,
                            seconds=0.0)  # fmt: skip
    assert result.failures() == {"max_steps_reached": 1} and result.best("range") == 1
    lines = result.summary_lines("range", {"speed": np.arange(10.0, 15.0)})
    assert lines == [
        "status       3 landed, 1 not_landed, 1 failed (max_steps_reached 1)",
        "best range   3 m at row 2: speed 11",
    ]
    none = eqx.tree_at(lambda r: r.outcomes.status, result, np.full(5, status[2]))
    assert none.best("range") is None and none.failures() == {}
    assert none.summary_lines("range", {}) == [
        "status       0 landed, 5 not_landed, 0 failed",
        "best range   - (no throw landed)",
    ]


def test_chunk_rows_result_after_kept_rows_and_fingerprint():
    """The pieces of a resumable sweep table: a chunk's rows (inputs, outcomes,
    status), a result with an interrupted run's rows before it, and the fingerprint
    that a resumed run must match (one entry per thing that may differ)."""
    from frisbee_jax.outcomes import OUTCOME_NAMES, Outcomes
    from frisbee_jax.simulation import Status
    from frisbee_jax.sweep import TABLE_OUTPUTS, SweepChunk, SweepResult, fingerprint

    assert TABLE_OUTPUTS == (*OUTCOME_NAMES, "status")
    values = {n: np.array([1.0, np.nan]) + i for i, n in enumerate(OUTCOME_NAMES)}
    status = np.array([Status.LANDED, Status.REACHED_T_END], np.int32)
    outcomes = Outcomes(**values, status=status)
    chunk = SweepChunk(outcomes, np.array([5, 6]), start=1, lane_steps=0, padded_steps=0)
    inputs = np.array([[10.0], [11.0], [12.0]])
    rows = chunk.rows(inputs)
    assert rows[0] == (11.0, *[1.0 + i for i in range(len(OUTCOME_NAMES))], "landed")
    assert rows[1][0] == 12.0 and rows[1][-1] == "not_landed" and np.isnan(rows[1][1])
    result = SweepResult(outcomes, np.array([5, 6]), fj.SolveSettings(), 1.0, 1, 2, 1, 0.1)
    kept = [[repr(v) for v in row[:-1]] + [row[-1]] for row in rows[:1]]
    both = result.after_rows(kept)
    assert len(both) == 3 and both.labels == ["landed", "landed", "not_landed"]
    assert both.n_steps.tolist() == [0, 5, 6] and both.status.dtype == np.int32
    assert both.outcomes.range.tolist()[:2] == [1.0 + OUTCOME_NAMES.index("range")] * 2
    c, disc, env = fj.disc_preset("ultrastar").coefficients, fj.Disc(), fj.Environment()
    args = (("a",), inputs, c, disc, env, (20.0, 1e-6, 1e-6, 100), 64, 1, 8)
    prints = fingerprint(*args)
    assert list(prints) == ["inputs (throws)", "model (disc, coefficients, environment)",
                            "solver settings", "chunk size or device count", "version"]  # fmt: skip
    assert fingerprint(*args) == prints
    other = fingerprint(*args[:4], fj.Environment(gravity=9.81), *args[5:])
    assert [k for k in prints if prints[k] != other[k]] == [
        "model (disc, coefficients, environment)"
    ]


def test_a_float32_sweep_agrees_with_float64():
    """float32 inputs fly the engine in float32 (its fast mode, benchmarks/README.md):
    the same statuses, float32 outcomes, and landings within a few millimetres of the
    float64 sweep at the same tolerances."""
    f = _throws(6, seed=3)
    f["height"][1] = 300.0  # still in the air at t_end
    cast = lambda tree, dtype: jax.tree.map(lambda x: jnp.asarray(x, dtype), tree)  # noqa: E731
    run = lambda dtype: fj.sweep(  # noqa: E731
        cast(_batch(f), dtype), cast(ULTRASTAR.coefficients, dtype),
        cast(ULTRASTAR.disc, dtype), chunk_size=4, progress=False, **SETTINGS,
    )  # fmt: skip
    r32, r64 = run(jnp.float32), run(jnp.float64)
    assert r32.outcomes.range.dtype == np.float32
    assert list(r32.labels) == list(r64.labels) == ["landed", "not_landed"] + ["landed"] * 4
    landed = np.asarray(r64.landed)
    for name in ("range", "lateral", "x_land", "y_land", "max_height"):
        got, want = np.asarray(getattr(r32.outcomes, name)), np.asarray(getattr(r64.outcomes, name))
        np.testing.assert_allclose(got[landed], want[landed], rtol=0, atol=5e-3, err_msg=name)
        assert np.all(np.isnan(got[~landed])), name
