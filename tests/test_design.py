"""Throw design: a known optimum, bounds and fixed fields, failed starts, re-simulation."""

import json
import math

import equinox as eqx
import jax
import numpy as np
import pytest

import frisbee_jax as fj
from frisbee_jax.design import RandomSearchBest
from frisbee_jax.io import json_safe
from frisbee_jax.outcomes import OUTCOME_NAMES, flight_outcomes

G = 9.7935
# Drag-free: the disc is a projectile, so the range-optimal launch angle from a
# height h is atan(v / sqrt(v^2 + 2 g h)) and the best range (v/g) sqrt(v^2 + 2 g h).
SETTINGS = dict(dt=0.05, t_end=2.0, rtol=1e-10, atol=1e-10, starts=4, steps=150, seed=0)
# The accuracy tests stop only once the best stops changing at all, with every start
# kept (a pruned design stops at the first plateau of its 3 last starts: with the
# 10-step patience of before, here 8e-7 m short of the optimum, below the 1e-9 the
# tests ask for).
FULL_BUDGET = dict(tol=0.0, prune_every=None)


def _design(speed, **kw):
    return fj.design_throw(
        fj.Range(), fj.Coefficients.zero(), free=("launch_angle",),
        fixed={"speed": speed, "height": 1.0, "heading": 0.0, "nose": 0.0, "roll": 0.0,
               "spin": -60.0},
        progress=False, **{**SETTINGS, **kw},
    )  # fmt: skip


def _flights(result):
    """The flights a design solved, from its starts' status (no failed start)."""
    steps = {"ok": result.steps}
    return sum(steps.get(s) or int(s.removeprefix("pruned at step ")) for s in result.start_status)


@pytest.mark.slow
def test_finds_the_drag_free_optimum_and_respects_the_setup():
    v, h = 10.0, 1.0
    result = _design(v, **FULL_BUDGET)
    theta_star = math.atan(v / math.sqrt(v**2 + 2 * G * h))
    range_star = v / G * math.sqrt(v**2 + 2 * G * h)
    assert result.status == "landed"
    # The range is flat at the optimum (its error goes as the angle error squared);
    # Adam with the cosine schedule gets within ~1e-7 of it in 150 steps.
    assert result.value == pytest.approx(range_star, rel=1e-6)
    assert result.value <= range_star * (1 + 1e-9)  # cannot beat the analytic optimum
    assert float(result.throw.launch_angle) == pytest.approx(theta_star, abs=3e-3)
    # Fixed fields are exactly the given values; the free one is inside its bounds.
    for name, value in {"speed": 10.0, "height": 1.0, "nose": 0.0, "spin": -60.0}.items():
        assert float(getattr(result.throw, name)) == value
    lo, hi = fj.design.DEFAULT_BOUNDS["launch_angle"]
    assert lo < float(result.throw.launch_angle) < hi
    # Multi-start: the reported optimum is the best start.
    assert result.loss == pytest.approx(min(result.start_losses), rel=1e-12)
    assert result.history[-1] == pytest.approx(result.loss, rel=1e-9)
    # Gradient descent matches or beats a random search of the same budget.
    rs = result.random_search_best
    assert rs.n == _flights(result) and result.loss <= rs.loss + 1e-9
    # The designed throw re-simulated through simulate reproduces the outcome.
    throw = result.throw
    traj = fj.simulate(throw.to_state(), fj.Coefficients.zero(), t_end=2.0, dt=0.05,
                       rtol=1e-10, atol=1e-10)  # fmt: skip
    o = flight_outcomes(traj, throw.to_state())
    for name in OUTCOME_NAMES:
        assert float(getattr(o, name)) == pytest.approx(
            float(getattr(result.outcome, name)), abs=1e-9
        )
    np.testing.assert_allclose(result.state0.to_array(), throw.to_state().to_array(), atol=1e-12)


@pytest.mark.slow
def test_a_failed_start_never_wins():
    # At 15 m/s the unconstrained optimum (0.765 rad) flies 2.21 s, beyond t_end = 2 s:
    # every start climbing towards it stops landing and is frozen.  The reported
    # optimum must be a landed flight: the longest one that lands by t = 2 s,
    # launched at asin(a / v) with a + sqrt(a^2 + 2 g h) = g t_end.
    result = _design(15.0, **FULL_BUDGET)
    assert result.status == "landed"
    assert any(s == "not_landed" for s in result.start_status)
    g_t = G * 2.0
    a = (g_t**2 - 2 * G * 1.0) / (2 * g_t)
    theta_limit = math.asin(a / 15.0)
    assert float(result.throw.launch_angle) <= theta_limit + 1e-9
    assert float(result.outcome.t_land) <= 2.0
    assert np.isfinite(result.value)


def test_stops_once_no_start_improves():
    # The default rule: no start lowered its best loss by more than 1e-5 relative over
    # the last 20 steps (design/decisions.md D27).
    v, h = 10.0, 1.0
    range_star = v / G * math.sqrt(v**2 + 2 * G * h)
    result = _design(v)
    assert result.stopped.startswith("converged") and result.steps < 150, result.stopped
    gained = result.history[-21] - result.history[-1]
    assert 0 <= gained <= 1e-5 * abs(result.history[-1])
    assert result.value == pytest.approx(range_star, rel=1e-4)
    assert _design(v, steps=5).stopped == "step budget: 5 steps"


def test_pruning_drops_the_worse_half_and_keeps_the_survivor_exact():
    # 4 starts, a round every 3 steps down to 1: 2 dropped at step 3, 1 at step 6.
    pruned = _design(10.0, steps=8, prune_every=3, prune_to=1, tol=0.0)
    full = _design(10.0, steps=8, prune_every=None, tol=0.0)
    status = pruned.start_status
    assert sorted(status) == ["ok", "pruned at step 3", "pruned at step 3", "pruned at step 6"]
    # A dropped start keeps its best of the step it was dropped at, which is worse than
    # the best of every start kept then (a best loss never rises).
    losses = pruned.start_losses
    at3 = [k for k, s in enumerate(status) if s == "pruned at step 3"]
    later = [k for k, s in enumerate(status) if s != "pruned at step 3"]
    assert min(losses[at3]) >= max(losses[later])
    # Without pruning the dropped starts go on descending; the kept one runs exactly
    # as it does without pruning.
    k = status.index("ok")
    assert np.all(full.start_losses <= losses)
    assert losses[k] == full.start_losses[k] and losses[k] == min(losses)
    # The result's loss is the evaluation program's flight of the same throw: equal to
    # round-off (XLA may contract the arithmetic of two programs differently).
    assert float(pruned.loss) == pytest.approx(losses[k], rel=1e-13)
    # The random search has as many flights as the descent solved: 4*3 + 2*3 + 1*2.
    assert pruned.random_search_best.n == _flights(pruned) == 20
    assert full.random_search_best.n == 4 * 8 and full.start_status == ("ok",) * 4
    # The default keeps 3 of 4 at the first round (ceil(4 / 2) = 2 < 3), then all 3.
    kept = _design(10.0, steps=8, prune_every=3, tol=0.0)
    assert sorted(kept.start_status) == ["ok", "ok", "ok", "pruned at step 3"]
    assert kept.random_search_best.n == 4 * 3 + 3 * 5
    with pytest.raises(ValueError, match="prune_every must be a positive integer or None"):
        _design(10.0, steps=2, prune_every=0)
    with pytest.raises(ValueError, match="prune_to must be a positive integer"):
        _design(10.0, steps=2, prune_to=0)


def test_bad_design_setups():
    c = fj.Coefficients.zero()
    with pytest.raises(ValueError, match="unknown Throw field\\(s\\) wobble"):
        fj.design_throw(fj.Range(), c, free=("wobble",))
    with pytest.raises(ValueError, match="cannot be both free and fixed"):
        fj.design_throw(fj.Range(), c, free=("speed",), fixed={"speed": 3.0}, bounds={})
    with pytest.raises(ValueError, match="bounds of speed must be finite with lo < hi"):
        fj.design_throw(fj.Range(), c, free=("speed",), bounds={"speed": (5.0, 5.0)})
    with pytest.raises(ValueError, match="free field x needs bounds"):
        fj.design_throw(fj.Range(), c, free=("x",))
    with pytest.raises(ValueError, match="steps must be a positive integer, got 0"):
        fj.design_throw(fj.Range(), c, free=("speed",), steps=0)
    with pytest.raises(ValueError, match="starts must be a positive integer, got 2.5"):
        fj.design_throw(fj.Range(), c, free=("speed",), starts=2.5)
    with pytest.raises(ValueError, match="workers must be a positive integer or None, got 0"):
        fj.design_throw(fj.Range(), c, free=("speed",), workers=0)
    with pytest.raises(ValueError, match="direction must be 'left' or 'right'"):
        fj.Curve("up")
    with pytest.raises(ValueError, match="radius must be positive"):
        fj.Hover(1.0, 2.0, 0.0)
    with pytest.raises(ValueError, match="unknown outcome 'distance'"):
        fj.Constraint("distance", upper=3.0)


def test_the_starts_on_threads_give_the_same_design():
    # Each start's steps are calls of the same one-start program, whichever thread
    # makes them: one thread or three give the same design, bit for bit, pruning and
    # the random search (run on the same threads) included.
    one = _design(10.0, steps=7, prune_every=3, prune_to=1, tol=0.0, workers=1)
    three = _design(10.0, steps=7, prune_every=3, prune_to=1, tol=0.0, workers=3)
    np.testing.assert_array_equal(one.history, three.history)
    np.testing.assert_array_equal(one.start_losses, three.start_losses)
    assert one.throw == three.throw and one.start_status == three.start_status
    rs1, rs3 = one.random_search_best, three.random_search_best
    assert (rs1.n, float(rs1.loss), rs1.throw) == (rs3.n, float(rs3.loss), rs3.throw)


def test_the_pool_runs_in_order_and_each_program_alone_first():
    import threading

    from frisbee_jax.design import _worker_count, _Workers

    main = threading.get_ident()
    calls = []

    def record(x):
        calls.append((x, threading.get_ident() == main))
        return 10 * x

    pool = _Workers(3)
    try:
        assert pool.map("a", record, range(6)) == [0, 10, 20, 30, 40, 50]
        # The first call of program "a" ran alone, on the calling thread; the rest on
        # the pool's threads, and so do the calls of a program already called.
        assert calls[0] == (0, True) and all(not on_main for _, on_main in calls[1:])
        calls.clear()
        assert pool.map("a", record, [7, 8]) == [70, 80] and not any(m for _, m in calls)
        assert pool.map("b", record, []) == []
    finally:
        pool.close()
    assert _worker_count(None, 1) == 1 and _worker_count(8, 3) == 3 and _worker_count(2, 8) == 2


def test_new_values_reuse_the_compiled_step(caplog):
    # The structure of _design (objective kind, free and fixed names, solver settings)
    # with new values: fixed speed and spin, bounds, learning rate, step budget.  It
    # must neither build nor compile its step or evaluation again.  (That an
    # objective's numbers, e.g. a new target point, are values and not structure is
    # checked in test_objectives.py.)
    from frisbee_jax.design import _builders

    first = _design(10.0, steps=2)
    misses = _builders.cache_info().misses
    with caplog.at_level("WARNING"), jax.log_compiles():
        second = fj.design_throw(
            fj.Range(), fj.Coefficients.zero(), free=("launch_angle",),
            fixed={"speed": 9.0, "height": 1.5, "heading": 0.0, "nose": 0.1, "roll": 0.0,
                   "spin": -40.0},
            bounds={"launch_angle": (0.1, 0.5)}, learning_rate=0.05, progress=False,
            **{**SETTINGS, "steps": 3},
        )  # fmt: skip
    assert _builders.cache_info().misses == misses
    compiled = [r.getMessage() for r in caplog.records if "Compiling" in r.getMessage()]
    assert not [m for m in compiled if "step" in m or "evaluate" in m], compiled
    # And the new values were used.
    assert first.steps == 2 and second.steps == 3
    assert float(second.throw.speed) == 9.0 and float(second.throw.height) == 1.5
    assert 0.1 < float(second.throw.launch_angle) < 0.5
    assert second.random_search_best.n == 4 * 3
    # The random search reports a whole release, fixed fields included.
    assert float(second.random_search_best.throw.spin) == -40.0
    assert set(second.random_search_best.as_json()["throw"]) == set(fj.throw.THROW_FIELDS)


def test_the_result_is_a_module_of_arrays():
    """A DesignResult is an equinox Module: the designed Throw, its State and its
    Outcomes, the losses as arrays, the names and counts static; it passes through
    jax.tree.map, and as_json() is the JSON of frisbee design."""
    result = _design(10.0, steps=3)
    assert isinstance(result, eqx.Module) and isinstance(result.throw, fj.Throw)
    assert isinstance(result.state0, fj.State) and isinstance(result.outcome, fj.Outcomes)
    assert isinstance(result.random_search_best, RandomSearchBest) and result.report == {}
    leaves = jax.tree.leaves(result)
    assert all(isinstance(x, np.ndarray | jax.Array) for x in leaves)
    assert result.history.shape == (3,) and result.start_losses.shape == (4,)
    np.testing.assert_array_equal(result.state0.to_array(), result.throw.to_state().to_array())
    doubled = jax.tree.map(lambda x: 2 * x, result)
    assert float(doubled.throw.speed) == 20.0 and float(doubled.loss) == 2 * float(result.loss)
    assert (doubled.steps, doubled.stopped, doubled.status) == (3, result.stopped, "landed")
    out = result.as_json()
    assert list(out) == [
        "objective", "value", "loss", "throw", "state0", "outcome", "random_search_best",
        "history", "status", "start_losses", "start_status", "steps", "stopped", "seconds",
    ]  # fmt: skip
    assert out["throw"] == result.throw.as_dict() and out["state0"] == result.state0.as_dict()
    assert out["outcome"] == result.outcome.as_dict() == result.outcome_dict()
    assert out["history"] == result.history.tolist() and out["start_status"] == ["ok"] * 4
    assert out["random_search_best"] == {
        "value": float(result.random_search_best.value),
        "loss": float(result.random_search_best.loss),
        "throw": result.random_search_best.throw.as_dict(),
        "n": 12,
    }
    json.dumps(json_safe(out), allow_nan=False)


def _result(throw=True, **kw):
    outcome = fj.Outcomes(t_land=np.asarray(2.5), x_land=np.asarray(40.0),
                          y_land=np.asarray(-3.0), range=np.asarray(40.1),
                          max_height=np.asarray(4.0), lateral=np.asarray(-3.0),
                          heading_change=np.asarray(-0.1), time_aloft=np.asarray(2.5),
                          status=np.asarray(1))  # fmt: skip
    rs = RandomSearchBest(value=np.asarray(38.0), loss=np.asarray(-38.0),
                          throw=fj.Throw(speed=15.0), n=24)  # fmt: skip
    fields = dict(
        value=np.asarray(40.1), loss=np.asarray(-40.1), throw=fj.Throw(speed=20.0),
        state0=fj.Throw(speed=20.0).to_state(), outcome=outcome,
        report={"miss_distance": np.asarray(0.25)}, history=np.full(3, -40.1),
        start_losses=np.full(2, -40.1), random_search_best=rs, objective="range",
        status="landed", start_status=("ok", "not_landed"), steps=3, stopped="step budget",
        seconds=0.1,
    )  # fmt: skip
    if not throw:
        fields |= dict(throw=None, state0=None, outcome=None, report={},
                       value=np.asarray(math.nan), loss=np.asarray(math.nan))  # fmt: skip
    return fj.DesignResult(**(fields | kw))


def test_summary_lines_compare_with_the_random_search_and_count_the_starts():
    # The lines of 'frisbee design' and 'frisbee demo': the value of the gradient
    # descent against the random search, the release, the landing, the objective's
    # report and the starts by status.
    lines = _result().summary_lines(fj.Range(), 5)
    assert lines[0] == "range        40.1 m (gradient descent: 2 starts, 3 steps of at most 5)"
    assert lines[1] == ("random       38 m (best of 24 random throws in the same bounds); "
                        "gradient descent is better")  # fmt: skip
    assert lines[2] == "stopped      step budget"
    assert lines[3] == fj.Throw(speed=20.0).summary_line()
    assert lines[4].startswith("landing      t = 2.5000 s, x = 40.0000 m, y = -3.0000 m;")
    assert lines[-2] == "miss         0.2500 m from the target"
    assert lines[-1] == "status       landed; starts: 1 ok, 1 not_landed"
    failed = _result(throw=False, random_search_best=None, status="no start produced a flight")
    assert failed.summary_lines(fj.Range(), 3) == [
        "range        - m (gradient descent: 2 starts, 3 steps of at most 3)",
        "random       - (no random search)",
        "stopped      step budget",
        "status       no start produced a flight; starts: 1 ok, 1 not_landed",
    ]
    assert failed.flight(fj.disc_preset("ultrastar").coefficients) is None


def test_progress_bar_shows_the_best_value_of_the_objective(capsys):
    # design_throw(progress=True): the steps of the budget and the objective's best
    # value so far in its own unit (the loss of Range is the negative range).
    from frisbee_jax.design import _Progress

    show = _Progress(True, 5, fj.Range())
    show(1, -41.5)
    show(2, -42.25)
    show.close()
    text = capsys.readouterr().err
    assert "design" in text and "2/5" in text and "best range [m] 42.25" in text
    quiet = _Progress(False, 5, fj.Range())
    quiet(1, -1.0)
    quiet.close()
    # The disabled bar shows nothing.  (Read apart from the bar above, whose rate,
    # e.g. "11.0step/s", may hold any digits.)
    assert capsys.readouterr() == ("", "")


def test_the_numpy_throw_of_a_point_equals_the_traced_one_everywhere():
    # The optimum's Throw is made in NumPy (design._make_throw(xp=np)) from the point the
    # steps made in JAX: the same values, out to where the sigmoid saturates, and no
    # overflow warning there (np.exp(800) is inf: the field sits on its lower bound).
    import warnings

    from frisbee_jax.design import _make_throw

    free, lo, hi = ("speed", "spin"), np.array([5.0, -150.0]), np.array([30.0, 150.0])
    for z in ([0.3, -2.0], [40.0, -40.0], [800.0, -800.0]):
        z = np.array(z)
        traced = _make_throw(jax.numpy.asarray(z), free, {"height": 1.5}, lo, hi)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            concrete = _make_throw(z, free, {"height": 1.5}, lo, hi, xp=np)
        for name in ("speed", "spin", "height"):
            assert float(getattr(concrete, name)) == pytest.approx(
                float(getattr(traced, name)), rel=1e-15, abs=1e-13
            ), (name, z)
    assert (float(concrete.speed), float(concrete.spin)) == (30.0, -150.0)


def test_the_random_search_in_chunks_is_one_draw_of_all_its_releases():
    # The first chunk flies beside the first step and the rest once the budget is known:
    # the releases and the best of them are those of one draw of all n (here 19 = two
    # chunks of 8 and a padded one of 3), on any number of threads.
    from frisbee_jax.design import _Model, _RandomSearch, _Workers

    free, bounds = ("speed", "spin"), {"speed": (5.0, 30.0), "spin": (-150.0, 150.0)}
    model = _Model(None, None, None, np.zeros(0), np.array([5.0, -150.0]),
                   np.array([30.0, 150.0]), None)  # fmt: skip
    flown = []

    def evaluate(z, model):  # loss: distance of the release from (20 m/s, 0 rad/s)
        z = np.asarray(z)
        assert z.shape == (8, 2)
        flown.append(z)
        u = 1 / (1 + np.exp(-z))
        loss = np.hypot(5.0 + 25.0 * u[:, 0] - 20.0, -150.0 + 300.0 * u[:, 1])
        return loss, -loss, None

    u = np.random.default_rng(3 + 1).uniform(1e-6, 1 - 1e-6, size=(19, 2))
    k = int(np.argmin(np.hypot(5.0 + 25.0 * u[:, 0] - 20.0, -150.0 + 300.0 * u[:, 1])))
    for workers in (1, 2):
        flown.clear()
        pool = _Workers(workers)
        try:
            best = _RandomSearch(evaluate, model, free, {"height": 1.5}, bounds, 3, 8, pool)
            best = best.finish(19)
        finally:
            pool.close()
        assert len(flown) == 3 and best["n"] == 19
        z = np.log(u / (1 - u))
        # The chunks in the order they were flown (threads finish in any order); the
        # padding (copies of a chunk's first row) dropped.
        rows = np.unique(np.concatenate(flown), axis=0)
        np.testing.assert_allclose(rows, np.unique(z, axis=0), rtol=1e-15)
        assert best["throw"]["speed"] == pytest.approx(5.0 + 25.0 * u[k, 0], rel=1e-15)
        assert best["throw"]["spin"] == pytest.approx(-150.0 + 300.0 * u[k, 1], rel=1e-15)
        assert best["throw"]["height"] == 1.5
