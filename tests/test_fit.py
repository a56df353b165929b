"""Coefficient identification from marker tracks: exact recovery from noise-free
data, honest standard errors with noise, and the gain from fitting many flights.

Every fit here has one flight of 61 samples (bffl8's first 0.5 s at 120 Hz) or
three such flights, so the suite compiles the solve twice (the single-flight fits
share one progress callable, which is part of the compiled solve).
"""

import dataclasses
import json
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import frisbee_jax as fj
from frisbee_jax.fit import _covariance, fit
from frisbee_jax.markers import DEFAULT_MARKERS, MarkerData, estimate_initial_state, synthesize

DURATION = 0.5  # as in test_markers.py: the synthesis compiles once
FREE = ("C_lo", "C_la", "C_do", "C_da", "C_Ma")
SIGMA = 0.001
TRUTH = fj.paper_flight("bffl8").reconstructed


def _perturbed(c, factors):
    return eqx.tree_at(
        lambda k: tuple(getattr(k, n) for n in FREE),
        c,
        tuple(jnp.asarray(float(getattr(c, n)) * f) for n, f in zip(FREE, factors, strict=True)),
    )


# A start 5–15 % off in every free coefficient (the noise-free RMS at the start is ~1 cm).
START = _perturbed(TRUTH, (1.10, 0.90, 1.15, 0.95, 1.10))


def _releases():
    a = np.array(fj.paper_flight("bffl8").state0.to_array())
    b = a.copy()
    b[[3, 5, 7, 9, 11]] = (7.0, -0.6, -0.15, -3.0, -30.0)  # slower, flatter, less spin
    c = a.copy()
    c[[3, 4, 6, 7, 10, 11]] = (9.5, 0.5, 0.1, -0.3, 1.0, -45.0)  # faster, banked, more spin
    return a, b, c


def _synth(y0, noise, seed):
    return synthesize(y0, TRUTH, markers=DEFAULT_MARKERS, duration=DURATION, noise=noise, seed=seed)


CALLS = []


def _record(*report):
    """The progress callable of the single-flight fits: one function, so that they
    share their compiled solve (the callable is part of it)."""
    CALLS.append(report)


@pytest.fixture(scope="module")
def single():
    """The noisy single-flight fit (release a), with its progress reports."""
    CALLS.clear()
    data = _synth(_releases()[0], SIGMA, seed=11)
    res = fit(data, DEFAULT_MARKERS, START, free=FREE, progress=_record)
    return res, list(CALLS)


# Slow: one fit's program, 10.6 s of a run from an empty cache (2026-12-18); -m "not
# slow" still fits a flight end to end (tests/test_cli_fit.py).
@pytest.mark.slow
def test_noise_free_recovery():
    a = _releases()[0]
    res = fit(_synth(a, 0.0, seed=0), DEFAULT_MARKERS, START, free=FREE, progress=_record)
    assert res.status == "successful"
    assert res.rms_start_m > 1e-3  # the start is really off
    # The data come from the same solver at the same tolerances, so the optimum is
    # the truth up to round-off: observed RMS 1e-14 m, relative errors ~1e-12.  The
    # bounds leave 3 orders of magnitude and are far below the noisy errors (1e-2).
    assert res.rms_m < 1e-9
    for name in FREE:
        truth = float(getattr(TRUTH, name))
        assert abs(res.values_dict()[name] / truth - 1) < 1e-8, name
    y = np.array(res.initial_state(0).to_array())
    y[8] = (y[8] - a[8] + math.pi) % (2 * math.pi) + a[8] - math.pi  # γ modulo 2π
    np.testing.assert_allclose(y, a, rtol=0, atol=1e-8)
    # Fixed coefficients stay exactly as given.
    for name in fj.aerodynamics.ALL_COEFFICIENT_NAMES:
        if name not in FREE:
            assert float(getattr(res.coefficients, name)) == float(getattr(START, name))
    assert res.simulation_ok.tolist() == [True] and res.non_identifiable == []


def test_noisy_fit_is_consistent_with_its_errors(single):
    res, _ = single
    assert res.status == "successful"
    # σ = 1 mm per coordinate: the RMS is σ sqrt(1 − m/n) = 0.98 σ in expectation and
    # its sampling spread is ~3 % (n = 549): 20 % is a loose bound.
    assert abs(res.rms_m / SIGMA - 1) < 0.2
    assert abs(res.sigma_m / SIGMA - 1) < 0.2
    assert abs(res.rms_per_flight_m[0] - res.rms_m) < 1e-15
    values, errors = res.values_dict(), res.std_errors_dict()
    for name in FREE:
        err = values[name] - float(getattr(TRUTH, name))
        # Within 3 standard errors (the seed is fixed; observed at most 1.7).
        assert abs(err) < 3 * errors[name], (name, err, errors[name])
        assert 0 < errors[name] < 0.2 * abs(float(getattr(TRUTH, name)))
    corr = np.array([[res.correlation_dict()[a][b] for b in FREE] for a in FREE])
    np.testing.assert_allclose(corr, corr.T, atol=1e-12)
    np.testing.assert_allclose(np.diag(corr), 1.0, atol=1e-12)
    assert np.all(np.abs(corr) <= 1 + 1e-12)
    # C_lo and C_lα both act through lift, α changes little over 0.5 s: strongly
    # anti-correlated (observed −0.96).
    assert res.correlation_dict()["C_lo"]["C_la"] < -0.8


def test_progress_and_json(single):
    res, calls = single
    # One report per LM step; the first is the RMS at the start.
    assert len(calls) == res.lm_steps
    assert [c[0] for c in calls] == list(range(res.lm_steps))
    assert calls[0][2] == pytest.approx(res.rms_start_m, rel=1e-12)
    assert res.rms_start_m > 3 * res.rms_m
    out = json.loads(json.dumps(res.as_json(), allow_nan=False))
    for key in ("coefficients", "std_errors", "initial_states", "rms_m", "rms_per_flight_m"):
        assert key in out
    assert set(out["coefficients"]) == set(FREE) == set(out["std_errors"])
    assert set(out["initial_states"][0]) == set(fj.state.STATE_NAMES)
    assert out["status"] == "successful"
    assert set(out["correlation"]) == set(FREE)


def test_the_result_is_a_module_of_arrays(single):
    """A FitResult is an equinox Module: the fitted coefficients, arrays of the
    estimates, errors and correlations (free names static), batched States of the
    initial states; it passes through jax.tree.map and as_json() keeps its layout."""
    res, _ = single
    assert isinstance(res, eqx.Module) and isinstance(res.coefficients, fj.Coefficients)
    assert isinstance(res.initial_states, fj.State) and res.free == FREE
    leaves = jax.tree.leaves(res)
    assert all(isinstance(x, np.ndarray | jax.Array) for x in leaves)
    assert res.values.shape == res.std_errors.shape == (len(FREE),)
    assert res.correlation.shape == (len(FREE), len(FREE))
    assert res.initial_states.x.shape == res.t0.shape == res.rms_per_flight_m.shape == (1,)
    assert res.null_directions.shape == (0, res.n_parameters) and res.non_identifiable == []
    assert res.unknowns[: len(FREE)] == FREE and res.unknowns[-1] == "flight0.gamma_dot"
    assert jax.tree.map(lambda x: x, res).as_json() == res.as_json()
    out = res.as_json()
    assert list(out) == [
        "coefficients", "std_errors", "all_coefficients", "initial_states",
        "initial_state_std_errors", "t0", "rms_m", "rms_per_flight_m", "rms_start_m", "sigma_m",
        "n_residuals", "n_parameters", "status", "lm_steps", "simulation_ok", "correlation",
        "non_identifiable", "seconds",
    ]  # fmt: skip
    assert out["coefficients"] == res.values_dict() and list(out["coefficients"]) == list(FREE)
    assert out["std_errors"]["C_lo"] == float(res.std_errors[0])
    assert out["correlation"] == res.correlation_dict()
    assert out["initial_states"] == [res.initial_state(0).as_dict()]
    assert out["rms_m"] == float(res.rms_m) and out["simulation_ok"] == [True]
    # A non-identifiable direction, from the arrays: its components above 0.01 by name.
    v = np.zeros(res.n_parameters)
    v[[0, 1, 7]] = (0.8, -0.6, 0.005)
    weak = dataclasses.replace(res, null_singular_values=np.array([1e-12]),
                               null_directions=v[None])  # fmt: skip
    assert weak.non_identifiable == [
        {"relative_singular_value": 1e-12, "direction": {"C_lo": 0.8, "C_la": -0.6}}
    ]


# Slow: the one fit of three flights, a program of its own (10-12 s of a run from an
# empty cache, the longest test of -m "not slow" before it was marked).
@pytest.mark.slow
def test_many_flights_share_coefficients_and_shrink_errors(single):
    one, _ = single
    a, b, c = _releases()
    flights = [_synth(a, SIGMA, seed=11), _synth(b, SIGMA, seed=12), _synth(c, SIGMA, seed=13)]
    # Exercise the padding: flight b misses every 7th row, flight c its last 6 samples.
    fb = flights[1]
    keep = np.arange(len(fb)) % 7 != 3
    flights[1] = MarkerData(fb.times[keep], fb.marker[keep], fb.xyz[keep])
    fc = flights[2]
    keep = fc.times <= fc.times.max() - 5.5 / 120
    flights[2] = MarkerData(fc.times[keep], fc.marker[keep], fc.xyz[keep])
    res = fit(flights, DEFAULT_MARKERS, START, free=FREE, progress=False)
    assert res.status == "successful"
    assert res.n_parameters == len(FREE) + 36
    assert res.n_residuals == 3 * sum(len(f) for f in flights)
    for k, f in enumerate(flights):
        assert res.residuals[k].shape == (len(f), 3)
        assert abs(res.rms_per_flight_m[k] / SIGMA - 1) < 0.2  # as in the single fit
    for name in FREE:
        truth = float(getattr(TRUTH, name))
        assert abs(res.values_dict()[name] - truth) < 3 * res.std_errors_dict()[name], name
        # Three flights carry about three times the information: the errors shrink
        # (observed factors 0.49–0.65; 1/√3 = 0.58 for equal flights).
        assert res.std_errors_dict()[name] < 0.85 * one.std_errors_dict()[name], name
    # Flight a's initial state is fitted as well from one flight as from three.
    for s in ("x", "u", "theta", "gamma_dot"):
        sd = float(getattr(one.initial_state_std_errors, s)[0])
        fitted = float(getattr(res.initial_states, s)[0])
        assert abs(fitted - float(getattr(one.initial_states, s)[0])) < 3 * sd, s


def test_initial_state_estimate():
    a = _releases()[0]
    y, t0 = estimate_initial_state(_synth(a, 0.0, seed=0), DEFAULT_MARKERS)
    assert t0 == 0.0
    dy = y - a
    dy[8] = (dy[8] + math.pi) % (2 * math.pi) - math.pi
    # A quadratic over the first 5 samples (33 ms): the position is exact to its
    # curvature, velocities and angles close; the wobble rates φ', θ' oscillate at
    # ~50 rad/s (nutation), so a 33 ms slope misses them by ~1 rad/s.
    np.testing.assert_allclose(dy[:3], 0, atol=1e-4)
    np.testing.assert_allclose(dy[3:6], 0, atol=0.02)
    np.testing.assert_allclose(dy[6:9], 0, atol=0.005)
    np.testing.assert_allclose(dy[9:], 0, atol=2.0)


def test_covariance_reports_unidentifiable_directions():
    rng = np.random.default_rng(0)
    J = rng.standard_normal((50, 3))
    r_ss = 2.5
    cov, s2, null = _covariance(J, r_ss, 1e-10)
    assert s2 == pytest.approx(r_ss / 47)
    np.testing.assert_allclose(cov, s2 * np.linalg.inv(J.T @ J), rtol=1e-10)
    assert null == []
    # Two columns that only act through their sum: one null direction, (1, −1)/√2.
    J2 = np.column_stack([J, J[:, 2]])
    cov2, _, null2 = _covariance(J2, r_ss, 1e-10)
    assert len(null2) == 1
    rel, v = null2[0]
    assert rel < 1e-10
    np.testing.assert_allclose(np.abs(v), [0, 0, 2**-0.5, 2**-0.5], atol=1e-10)
    assert np.all(np.isfinite(cov2))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"free": ("C_lo", "C_xx")}, r"unknown coefficient\(s\) C_xx"),
        ({"free": ("C_lo", "C_lo")}, "must not repeat"),
        ({"initial_states": []}, "initial_states has 0 entries for 1 flights"),
    ],
)
def test_bad_arguments(kwargs, message):
    data = MarkerData([0.0, 0.1], [0, 0], [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0]])
    with pytest.raises(ValueError, match=message):
        fit(data, DEFAULT_MARKERS, TRUTH, progress=False, **kwargs)


def test_too_little_data():
    data = MarkerData([0.0, 0.1], [0, 0], [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0]])
    with pytest.raises(ValueError, match="at least two times at which every marker"):
        fit(data, DEFAULT_MARKERS, TRUTH, progress=False)
    state = np.zeros(12)
    with pytest.raises(ValueError, match="6 residuals cannot determine 20 unknowns"):
        fit(data, DEFAULT_MARKERS, TRUTH, initial_states=[state], progress=False)
    with pytest.raises(ValueError, match="at least one flight"):
        fit([], DEFAULT_MARKERS, TRUTH)


def test_summary_lines_tabulate_the_estimates_the_residuals_and_the_status():
    # The table of 'frisbee fit': start, estimate, standard error and relative error
    # of each free coefficient (with the recorded truth of synthetic data: its value
    # and the distance in standard errors), the RMS per flight and overall, the
    # status and the non-identifiable directions.
    start = fj.paper_flight("bffl8").coefficients("table1")
    states = fj.State.from_array(np.zeros((2, 12)))
    result = fj.FitResult(
        coefficients=start, values=np.array([1.2, 0.0]), std_errors=np.array([0.012, 0.1]),
        correlation=np.eye(2), initial_states=states, initial_state_std_errors=states,
        t0=np.zeros(2), rms_m=np.asarray(0.001), rms_per_flight_m=np.array([0.001, 0.002]),
        rms_start_m=np.asarray(0.5), sigma_m=np.asarray(0.001),
        simulation_ok=np.array([True, False]), null_singular_values=np.array([1e-9]),
        null_directions=np.array([[0.0, 1.0]]), residuals=[], free=("C_lo", "C_la"),
        unknowns=("C_lo", "C_la"), n_residuals=600, n_parameters=26, status="successful",
        lm_steps=7, seconds=1.25,
    )  # fmt: skip
    lines = result.summary_lines(start, ["a.csv", "long/b.csv"], truth={"C_lo": 1.17, "C_la": 0})
    assert lines[0].split() == ["coefficient", "start", "fitted", "std", "error", "rel.",
                                "error", "recorded", "fit", "error"]  # fmt: skip
    assert lines[1].split() == ["C_lo", "1.17", "1.2", "±", "0.012", "1.00%", "1.17", "+2.50σ"]
    assert lines[2].split() == ["C_la", "0.28", "0", "±", "0.1", "-", "0", "+0.00σ"]
    assert lines[3] == ""
    assert lines[4] == "flight 0   a.csv       RMS 0.001 m"
    assert lines[5] == "flight 1   long/b.csv  RMS 0.002 m  (simulation failed)"
    assert lines[6].startswith("overall      RMS 0.001 m (start 0.5 m; noise estimate 0.001 m)")
    assert lines[7] == "status       successful after 7 LM steps (1.2 s)"
    assert lines[8].startswith("warning      non-identifiable direction (relative singular")
    assert lines[8].endswith("C_la +1.00")
    assert result.summary_lines(start, ["a", "b"])[0].split()[-1] == "error"  # no truth


def test_perturbed_start():
    """fit.perturbed: the free coefficients times 1 + f, 1 - f, ... in turn; f = 0 is
    the coefficients themselves."""
    from frisbee_jax.fit import perturbed

    start = perturbed(TRUTH, ("C_lo", "C_do", "C_Ma"), 0.2)
    for name, factor in (("C_lo", 1.2), ("C_do", 0.8), ("C_Ma", 1.2)):
        assert float(getattr(start, name)) == pytest.approx(float(getattr(TRUTH, name)) * factor)
    assert float(start.C_la) == float(TRUTH.C_la) and start.spin_scale == TRUTH.spin_scale
    assert perturbed(TRUTH, ("C_lo",), 0.0) is TRUTH
