"""The paper's section 4, with the printed Table 1 and with the reconstruction."""

import functools

import numpy as np
import pytest

import frisbee_jax as fj


@functools.cache
def _flight(name, which):
    flight = fj.paper_flight(name)
    traj = fj.simulate(
        flight.state0, flight.coefficients(which), t_end=flight.duration, dt=0.01, ground=False
    )
    assert traj.status_name == "reached_t_end"
    return np.asarray(traj.ys), np.asarray(traj.ts)


def test_tables_as_printed():
    f = fj.paper_flight("bffl8")
    assert f.table1.as_dict() == {
        "C_lo": 1.17, "C_la": 0.28, "C_do": 5.07, "C_da": 0.077,
        "C_Ma": 0.22, "C_Ma_dot": 0.025, "C_Rg": -0.0030, "C_Nr": -0.00000025,
        "C_M0": 0.0, "C_Rp": 0.0, "C_Mq": 0.0,
    }  # fmt: skip
    assert f.table1.is_paper_model and f.reconstructed.is_paper_model
    assert f.table1.spin_scale == "none" and f.reconstructed.spin_scale == "sqrt(d/g)"
    r = f.reconstructed.as_dict()
    assert (r["C_lo"], r["C_la"], r["C_do"], r["C_da"]) == (0.28, 1.17, 0.077, 5.07)
    assert fj.paper_flight("fssh3").reconstructed.as_dict()["C_lo"] == 0.40
    assert fj.paper_flight("fssh3").state0.as_dict()["gamma_dot"] == -8.91
    assert fj.paper_flight("bffl8").duration == 1.0


def test_bffl8_reconstructed_reproduces_section_4():
    ys, ts = _flight("bffl8", "reconstructed")
    y0, y1 = ys[0], ys[-1]
    # Tolerances: the paper prints 2-3 significant digits read off a simulation of
    # a hypothetical reading of its tables; the bands are a few units in the last
    # printed digit (the 6.71 ± 0.15 m, -35.4 ± 0.3 rad/s, 0.29 ± 0.05 rad).
    assert y1[0] - y0[0] == pytest.approx(6.71, abs=0.15)  # x travel [m]
    assert y0[2] - y1[2] == pytest.approx(0.84, abs=0.08)  # net drop [m]
    assert y1[11] == pytest.approx(-35.4, abs=0.3)  # final spin rate [rad/s]
    assert y1[6] == pytest.approx(0.29, abs=0.05)  # final phi [rad]
    assert y1[7] == pytest.approx(-0.21, abs=0.03)  # final theta [rad]
    assert ts[np.argmax(ys[:, 2])] == pytest.approx(0.2, abs=0.08)  # rises ~0.2 s
    assert np.ptp(ys[:, 1]) < 0.15  # y "relatively constant" [m]
    # Damped phi', theta' oscillations within ~0.3 s: late swings are a fraction
    # of the early ones.
    early, late = ts <= 0.3, ts >= 0.5
    for k in (9, 10):
        assert np.ptp(ys[late, k]) < 0.3 * np.ptp(ys[early, k])


def test_fssh3_reconstructed_reproduces_section_4():
    ys, ts = _flight("fssh3", "reconstructed")
    y0, y1 = ys[0], ys[-1]
    assert y0[2] - y1[2] == pytest.approx(1.04, abs=0.05)  # fall in 0.5 s [m]
    assert y1[0] - y0[0] == pytest.approx(1.62, abs=0.08)  # x travel [m]
    assert 1 - y1[11] / y0[11] == pytest.approx(0.10, abs=0.03)  # spin loss
    # Curves right (-y, with z up and x forward) then back to the left.
    i_min = np.argmin(ys[:, 1])
    assert ys[i_min, 1] < y0[1] - 0.03 and 0 < i_min < len(ts) - 1
    assert y1[1] > ys[i_min, 1] + 0.03


def test_table1_has_the_known_shortfall():
    # Table 1 as printed cannot reproduce section 4 (design/conventions.md): bffl8's
    # C_do = 5.07 gives ~73 m/s² of initial drag deceleration, so the disc covers
    # only ~2.2 m instead of 6.71 m; fssh3 falls ~1.26 m instead of 1.04 m.
    ys, _ = _flight("bffl8", "table1")
    assert ys[-1, 0] - ys[0, 0] < 3.0
    ys, _ = _flight("fssh3", "table1")
    assert ys[0, 2] - ys[-1, 2] > 1.15


def test_unknown_presets_are_errors():
    with pytest.raises(ValueError, match="unknown flight 'bffl9'"):
        fj.paper_flight("bffl9")
    with pytest.raises(ValueError, match="unknown coefficient preset 'table2'"):
        fj.paper_flight("fssh3").coefficients("table2")
    with pytest.raises(ValueError, match="spin_scale must be one of"):
        fj.Coefficients(*([0.0] * 8), spin_scale="d/g")


def test_section4_lines_of_the_demo():
    """The demo's table (section4_lines): the paper's row and one row per coefficient
    set of each flight, the legend and the note; built from (y0, trajectory) pairs."""
    import types

    from frisbee_jax.presets import COEFFICIENT_SETS, FLIGHTS, SECTION4, section4_lines

    y0 = np.zeros(12)
    y0[2], y0[11] = 1.0, -40.0
    y1 = y0.copy()
    y1[0], y1[2], y1[11] = 5.0, 0.25, -36.0
    trajectory = types.SimpleNamespace(y_final=y1, status_name="reached_t_end")
    results = {(f, w): (y0, trajectory) for f in FLIGHTS for w in COEFFICIENT_SETS}
    lines = section4_lines(results, "a NOTE")
    assert lines[0].split() == ["flight", "coefficients", "status", "x", "travel", "drop",
                                "spin", "gamma_dot", "change", "phi", "theta"]  # fmt: skip
    assert len(lines) == 2 + len(FLIGHTS) * (1 + len(COEFFICIENT_SETS)) + 2
    assert lines[2].split() == ["fssh3", "paper", "(sec.", "4)", "1.62", "1.04", "-", "~-10.0%",
                                "-", "-"]  # fmt: skip
    assert "-37.10 -> -35.40" in lines[5] and SECTION4["bffl8"]["phi"] == 0.29
    assert lines[4].split() == ["fssh3", "reconstructed*", "reached_t_end", "5.00", "0.75",
                                "-40.00", "->", "-36.00", "-10.0%", "0.00", "0.00"]  # fmt: skip
    assert lines[-1] == "* a NOTE" and lines[-2].startswith("x travel = x(end) - x(0)")


def test_section4_flights():
    """section4_flights: every flight with every set, on 101 output times over the
    section-4 duration with the ground off (the final state that of a plain solve)."""
    from frisbee_jax.presets import COEFFICIENT_SETS, FLIGHTS, section4_flights

    results = section4_flights()
    assert list(results) == [(f, w) for w in COEFFICIENT_SETS for f in FLIGHTS]
    for (name, which), (y0, trajectory) in results.items():
        flight = fj.paper_flight(name)
        np.testing.assert_array_equal(y0, flight.state0.to_array())
        assert trajectory.ts.shape == (101,) and float(trajectory.t_final) == flight.duration
        assert trajectory.status_name == "reached_t_end"
        ys, ts = _flight(name, which)  # the same flight on another grid
        assert ts[-1] == flight.duration
        np.testing.assert_allclose(trajectory.y_final, ys[-1], rtol=1e-6, atol=1e-6)
