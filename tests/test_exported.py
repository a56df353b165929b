"""The store of traced programs (frisbee_jax/_exported.py): a stored solve runs without
being traced again and gives the same trajectory; anything that does not match is a
miss, never a wrong answer."""

import importlib
import itertools
import time

import jax
import numpy as np
import pytest

import frisbee_jax as fj
import frisbee_jax.simulation as simulation
import frisbee_jax.throw as throw_module
from frisbee_jax import _exported
from tests.helpers import THROW, ULTRASTAR, assert_tree_allclose


class Store(dict):
    """An in-memory store that counts its writes of exported programs (``puts``).

    A program is also kept as its executable when this process compiled it (not when
    JAX read it from the suite's persistent cache), so those writes are not counted."""

    puts = 0

    def put(self, key, data):
        self.puts += key.startswith("export-")
        self[key] = data


@pytest.fixture
def store(monkeypatch):
    """A store of exported programs only (the executables have tests of their own)."""
    monkeypatch.setattr(_exported, "_one_device", lambda leaves: False)
    s = Store()
    _exported.use_store(s)
    yield s
    _exported.use_store(None)


@pytest.fixture
def store_x():
    """A store as the command line has it: exported programs and their executables."""
    s = Store()
    _exported.use_store(s)
    yield s
    _exported.use_store(None)


def _executables(store):
    """The keys of the executables in ``store``."""
    return sorted(key for key in store if key.startswith("executable-"))


def _fly(throw=THROW, **overrides):
    return fj.simulate(throw.to_state(), ULTRASTAR.coefficients, ULTRASTAR.disc, **overrides)


def _no_trace(*args, **kwargs):
    raise AssertionError("the solve was traced")


def _kinds(store):
    """The exported programs in ``store`` by name (keys ``export-NAME-DIGEST``)."""
    return sorted(key.split("-")[1] for key in store if key.startswith("export-"))


def test_a_stored_solve_runs_in_a_new_process_without_a_trace(store, monkeypatch):
    first = _fly()
    assert first.status_name == "landed"
    # The release's conversion (Throw.to_state) and the solve.
    assert _kinds(store) == ["solve", "to_state"] and store.puts == 2
    # What a new process sees: nothing loaded yet, the store on disk.
    _exported._loaded.clear()
    monkeypatch.setattr(simulation, "_solve", _no_trace)
    monkeypatch.setattr(throw_module, "_to_state", _no_trace)
    again = _fly()
    assert_tree_allclose(again, first, rtol=0.0, atol=0.0)
    assert store.puts == 2
    monkeypatch.undo()
    _exported.use_store(None)
    assert_tree_allclose(_fly(), first, rtol=1e-12, atol=1e-12)  # the usual path


def test_new_values_reuse_the_program_and_static_settings_get_their_own(store):
    _fly()
    _fly(fj.Throw(speed=12.0, spin=-40.0, height=1.5))  # new values: the same programs
    assert store.puts == 2
    _fly(rtol=1e-6, atol=1e-7)  # new tolerances are values too: the same program
    assert store.puts == 2
    _fly(max_steps=2000)  # a static setting (ACCURATE has 10,000): a program of its own
    assert store.puts == 3 and _kinds(store) == ["solve", "solve", "to_state"]


# The store's own rules, on a program that is cheap to trace (a solve is not needed).
_PAIR = jax.tree.structure((0, 0))


def _double(x, y):
    return 2.0 * x, y + 1


def _call_double(x, static="static", fn=_double):
    y = jax.numpy.asarray(1, "int32")
    return _exported.call("test.double", fn, (jax.numpy.asarray(x), y), static, _PAIR)


def test_new_shapes_and_static_parts_get_programs_of_their_own(store):
    np.testing.assert_array_equal(_call_double(np.arange(3.0))[0], [0.0, 2.0, 4.0])
    _call_double(np.ones(3))  # new values: the same program
    assert store.puts == 1
    _call_double(np.ones(4))  # another shape
    _call_double(np.ones(3, "float32"))  # another dtype
    _call_double(np.ones(3), static="other")  # another static part
    assert store.puts == 4 and len(store) == 4


def test_damaged_or_foreign_entries_are_misses(store):
    first = _call_double(np.arange(3.0))
    (key,) = store
    good = store[key]
    _call_double(np.arange(4.0))
    other = next(v for k, v in store.items() if k != key)
    for damaged in (good[: len(good) // 2], b"\0" * 64, other):
        store[key] = damaged
        _exported._loaded.clear()
        puts = store.puts
        assert_tree_allclose(_call_double(np.arange(3.0)), first, rtol=0.0, atol=0.0)
        assert store.puts == puts + 1 and store[key] != damaged  # exported again, put back
    _exported._loaded.clear()
    again = _call_double(np.arange(3.0), fn=_no_trace)  # and it loads
    assert_tree_allclose(again, first, rtol=0.0, atol=0.0)


def _qr_apply(a, c):
    # Applies the reflectors of a QR factorisation, as lineax's QR solve does in
    # `frisbee fit`: a LAPACK kernel (ormqr) that jax.export refuses by default.
    h, taus = jax.numpy.linalg.qr(a, mode="raw")
    return (jax.lax.linalg.ormqr(h.mT, taus, c, transpose=True),)


def test_a_program_with_linear_algebra_is_stored_and_loaded(store):
    a = np.arange(12.0).reshape(4, 3) + np.eye(4, 3)
    c = np.arange(8.0).reshape(4, 2)

    def run(fn=_qr_apply):
        args = (jax.numpy.asarray(a), jax.numpy.asarray(c))
        return _exported.call("test.qr_apply", fn, args, "static", jax.tree.structure((0,)))

    first = run()
    assert _kinds(store) == ["qr_apply"] and b"custom_call" in next(iter(store.values()))
    _exported._loaded.clear()
    assert_tree_allclose(run(_no_trace), first, rtol=0.0, atol=0.0)  # loaded, not traced
    assert_tree_allclose(first, _qr_apply(a, c), rtol=1e-12, atol=1e-12)


def test_traced_inputs_and_a_failing_store_fall_back_to_the_solve(store, monkeypatch):
    y0s = jax.numpy.stack([THROW.to_state().to_array()] * 2)
    batch = jax.vmap(lambda y0: fj.simulate(y0, ULTRASTAR.coefficients, ULTRASTAR.disc, dt=None))(
        y0s
    )
    assert list(np.asarray(batch.status)) == [fj.Status.LANDED] * 2
    assert _kinds(store) == ["to_state"]  # the concrete conversion above; no solve

    def broken(key, data):
        raise OSError("disk full")

    monkeypatch.setattr(store, "put", broken)
    np.testing.assert_array_equal(_call_double(np.arange(3.0))[0], [0.0, 2.0, 4.0])
    assert _kinds(store) == ["to_state"]


@pytest.mark.slow  # two design compilations (about 30 s each)
def test_a_stored_design_step_gives_the_same_design_without_a_trace(store, monkeypatch):
    import frisbee_jax.design as design

    def run():
        return fj.design_throw(
            fj.Range(), fj.Coefficients.zero(), free=("launch_angle",),
            fixed={"speed": 10.0, "height": 1.0, "spin": -60.0}, dt=0.05, t_end=2.0,
            starts=2, steps=3, seed=0, progress=False,
        )  # fmt: skip

    first = run()
    # The step and the evaluation, and the optimiser's initial state and learning rates.
    assert _kinds(store) == ["evaluate", "init", "rates", "step"]
    _exported._loaded.clear()
    design._builders.cache_clear()  # a new process: nothing traced yet
    monkeypatch.setattr(design, "simulate", _no_trace)  # called only while tracing
    again = run()
    assert (again.value, again.steps, again.stopped) == (first.value, first.steps, first.stopped)
    np.testing.assert_array_equal(again.history, first.history)
    assert again.throw == first.throw and store.puts == 4


# Slow: a sensitivity (reverse-mode) traced and stored, 10.8 s of a run from an empty
# cache (2026-12-18), the third longest test of -m "not slow" before it was marked.
@pytest.mark.slow
def test_a_stored_sensitivity_equals_the_traced_one(store, monkeypatch):
    # The module (``import frisbee_jax.sensitivity as m`` gives the public function).
    sensitivity = importlib.import_module("frisbee_jax.sensitivity")
    flight = fj.paper_flight("bffl8")

    def run():
        return fj.sensitivity("range", flight.state0, flight.table1)

    first = run()
    assert [k.rsplit("-", 1)[0] for k in store] == ["export-jacobian"]
    _exported._loaded.clear()
    monkeypatch.setattr(sensitivity, "outcomes", _no_trace)  # called only while tracing
    assert_tree_allclose(run(), first, rtol=0.0, atol=0.0)
    monkeypatch.undo()
    _exported.use_store(None)
    assert_tree_allclose(run(), first, rtol=1e-12, atol=1e-12)  # the usual path


def test_a_stored_sweep_flies_its_chunks_without_a_trace(store, monkeypatch):
    sweep = importlib.import_module("frisbee_jax.sweep")
    throws = fj.Throw(speed=np.linspace(10.0, 15.0, 6), spin=-60.0, height=1.0)

    def run():
        return fj.sweep(throws, ULTRASTAR.coefficients, ULTRASTAR.disc, t_end=3.0, lanes=2,
                        chunk_size=4, progress=False)  # fmt: skip

    first = run()
    assert first.n_chunks == 2 and set(first.labels) == {"landed"}
    assert [k.rsplit("-", 1)[0] for k in store] == ["export-block"] and store.puts == 1
    _exported._loaded.clear()
    sweep._block_function.cache_clear()  # a new process: nothing traced yet
    monkeypatch.setattr(sweep, "fly_block", _no_trace)  # called only while tracing
    again = run()
    assert_tree_allclose(again.outcomes, first.outcomes, rtol=0.0, atol=0.0)
    np.testing.assert_array_equal(again.n_steps, first.n_steps)
    assert again.lane_efficiency == first.lane_efficiency and store.puts == 1


_SERIAL = itertools.count()


def _unique_double():
    """A program that no earlier run compiled (its constant is new in every run), so
    that this process compiles it and keeps its executable: the suite's persistent
    compilation cache cannot hold it."""
    c = float(time.time_ns() % 1_000_003) + next(_SERIAL) / 1024 + 0.5  # distinct here too

    def fn(x, y):
        return c * x, y + 1

    return fn, ("unique", c)


def test_a_compiled_program_is_kept_as_its_executable_and_runs_from_it(store_x, monkeypatch):
    fn, static = _unique_double()
    first = _call_double(np.arange(3.0), static, fn)
    assert _kinds(store_x) == ["double"] and len(_executables(store_x)) == 1
    _exported._loaded.clear()  # a new process
    monkeypatch.setattr(_exported, "_load", _no_trace)  # the export is not even read
    again = _call_double(np.arange(3.0), static, _no_trace)
    assert_tree_allclose(again, first, rtol=0.0, atol=0.0)
    np.testing.assert_array_equal(first[0], static[1] * np.arange(3.0))


def _with_a_wrong_executable(store):
    """A program stored with another program's executable (one that takes 4 numbers, so
    it loads and fails to run): ``(static, first result, its key, the other's key)``."""
    fn, static = _unique_double()
    first = _call_double(np.arange(3.0), static, fn)
    (mine,) = _executables(store)
    fn4, static4 = _unique_double()
    _call_double(np.arange(4.0), static4, fn4)
    (other,) = [k for k in _executables(store) if k != mine]
    store[mine] = store[other]
    _exported._loaded.clear()  # a new process
    return static, first, mine, other


def test_an_executable_that_does_not_load_or_run_gives_way_to_the_export(store_x):
    # The wrong executable loads, fails to run, and is marked; the export runs instead,
    # and later processes skip the executable.
    static, first, mine, other = _with_a_wrong_executable(store_x)
    assert_tree_allclose(_call_double(np.arange(3.0), static, _no_trace), first, rtol=0, atol=0)
    assert store_x[mine] == _exported._UNLOADABLE_ENTRY
    # A damaged one does not load: the export runs.
    store_x[mine] = store_x[other][:100]
    _exported._loaded.clear()
    assert_tree_allclose(_call_double(np.arange(3.0), static, _no_trace), first, rtol=0, atol=0)


def test_an_executable_that_fails_to_run_is_left_even_if_the_mark_cannot_be_written(
    store_x, monkeypatch
):
    static, first, mine, other = _with_a_wrong_executable(store_x)

    def broken(key, data):
        raise OSError("read-only cache")

    monkeypatch.setattr(store_x, "put", broken)
    assert_tree_allclose(_call_double(np.arange(3.0), static, _no_trace), first, rtol=0, atol=0)
    assert store_x[mine] == store_x[other]  # not marked, and not tried again


def test_no_executable_is_kept_from_a_compile_jax_read_from_its_cache(store_x):
    # JAX's persistent cache (the suite's, which keeps every program) holds the
    # program once this process compiled it; the same program exported again in a
    # new store is then compiled from that cache, and an executable read from JAX's
    # cache serialises without its code: none is kept.
    fn, static = _unique_double()
    first = _call_double(np.arange(3.0), static, fn)
    assert len(_executables(store_x)) == 1
    store_x.clear()
    _exported._loaded.clear()
    jax.clear_caches()  # a new process, with JAX's persistent cache
    assert_tree_allclose(_call_double(np.arange(3.0), static, fn), first, rtol=0, atol=0)
    assert _kinds(store_x) == ["double"] and _executables(store_x) == []


def test_a_program_that_cannot_be_exported_is_traced_once_a_process(store, monkeypatch):
    first = _call_double(np.arange(3.0))
    store.clear()
    _exported._loaded.clear()

    def refuse(*args, **kwargs):
        raise ValueError("a host callback")  # what jax.export says of equinox's checks

    monkeypatch.setattr(jax.export, "export", refuse)
    assert_tree_allclose(_call_double(np.arange(3.0)), first, rtol=0.0, atol=0.0)
    ((key, entry),) = store.items()
    assert entry == _exported._UNEXPORTABLE_ENTRY
    _exported._loaded.clear()  # a new process: the entry says not to try
    monkeypatch.setattr(_exported, "_export", _no_trace)
    assert_tree_allclose(_call_double(np.arange(3.0)), first, rtol=0.0, atol=0.0)


def test_fresh_arrays_and_a_programs_results_run_one_compiled_program(store):
    # A design's first step gets fresh arrays and its later steps the previous step's
    # results, which jit keeps committed to their device: both run one program.
    x, y = jax.numpy.arange(3.0), jax.numpy.asarray(1, "int32")
    assert not x.committed
    for _ in range(3):
        x, y = _exported.call("test.double", _double, (x, y), "static", _PAIR)
        assert x.committed
    np.testing.assert_array_equal(x, [0.0, 8.0, 16.0])
    assert int(y) == 4
    (run,) = _exported._loaded.values()
    assert run.jitted._cache_size() == 1


def test_only_a_program_that_calls_lapack_sets_it_up(store, monkeypatch):
    # JAX sets up LAPACK's handlers (importing SciPy's LAPACK, 0.1 s) before it lowers
    # the call of any deserialised CPU program; the flight programs make no custom
    # call and skip it, a program that solves a linear system does not.
    from jax._src.lax import linalg

    calls, setup = [], linalg.initialize_lapack
    monkeypatch.setattr(linalg, "initialize_lapack", lambda: (calls.append(1), setup()))
    for _ in range(2):  # exported, then loaded as in a new process
        _exported._loaded.clear()
        np.testing.assert_array_equal(_call_double(np.arange(3.0))[0], [0.0, 2.0, 4.0])
    assert calls == []

    def solve(a, b):
        return jax.numpy.linalg.solve(a, b), b

    args = (2.0 * jax.numpy.eye(3), jax.numpy.ones(3))
    for n in (1, 2):
        _exported._loaded.clear()
        x, _ = _exported.call("test.solve", solve, args, "static", _PAIR)
        np.testing.assert_allclose(x, [0.5, 0.5, 0.5], rtol=1e-15)
        assert len(calls) == n
