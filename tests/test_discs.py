"""Disc presets, the coefficients file format, and the ultrastar physical checks."""

import json

import numpy as np
import pytest

import frisbee_jax as fj
from frisbee_jax.frames import T_NB

PAPER8 = {"C_lo": 0.28, "C_la": 1.17, "C_do": 0.077, "C_da": 5.07, "C_Ma": 0.22,
          "C_Ma_dot": 0.025, "C_Rg": -0.003, "C_Nr": -2.5e-7}  # fmt: skip


def test_registry():
    assert set(fj.discs.DISC_PRESETS) == {
        "ultrastar", "ultrastar-f2302", "potts-crowther", "paper-fssh3", "paper-bffl8",
        "paper-fssh3-reconstructed", "paper-bffl8-reconstructed",
    }  # fmt: skip
    for name in fj.discs.DISC_PRESETS:
        p = fj.disc_preset(name)
        assert p.name == name and p.source
    assert "HYPOTHESIS" in fj.disc_preset("paper-bffl8-reconstructed").notes
    assert fj.disc_preset("paper-bffl8").coefficients.as_dict() == (
        fj.paper_flight("bffl8").table1.as_dict()
    )
    assert fj.discs.DEFAULT_DISC == "ultrastar"
    with pytest.raises(ValueError, match="unknown disc 'frisbee'; expected one of ultrastar"):
        fj.disc_preset("frisbee")


def test_ultrastar_mapping():
    # design/aerodynamics.md §4.3: thesis (z down, nose-up positive) -> ours (z up, M2
    # nose-down); the thesis' short-flight CNr = +0.0000071 spins up, hence C_Nr < 0.
    c = fj.disc_preset("ultrastar").coefficients
    seven = {"C_lo": 0.3331, "C_la": 1.9124, "C_do": 0.1769, "C_da": 0.685, "C_Ma": -0.4338,
             "C_Ma_dot": 0.0, "C_Rg": -0.00171, "C_M0": 0.0821}  # fmt: skip
    assert c.as_dict() == {**seven, "C_Nr": -7.1e-6, "C_Rp": 0.0055, "C_Mq": 0.005}
    options = {"spin_scale": "sqrt(d/g)", "spin_down": "paper", "drag_min": "zero_lift",
               "magnus_rate": "omega3", "damping_scale": "none"}  # fmt: skip
    assert c.options() == options
    assert not c.is_paper_model
    long = fj.disc_preset("ultrastar-f2302").coefficients
    assert long.as_dict() == {**seven, "C_Nr": 3.41e-5, "C_Rp": 0.0125, "C_Mq": 0.0144}
    assert long.options() == options
    for name in ("ultrastar", "ultrastar-f2302"):
        disc = fj.disc_preset(name).disc  # the thesis code's disc, not Table 2
        assert (float(disc.mass), float(disc.I_axial), float(disc.I_diametral)) == (
            0.175, 0.002352, 0.001219,
        )  # fmt: skip
        assert (float(disc.area), float(disc.diameter)) == (0.057, 2 * np.sqrt(0.057 / np.pi))


def test_paper_file_has_zero_extra_terms(tmp_path):
    path = tmp_path / "c.json"
    path.write_text(json.dumps({**PAPER8, "spin_scale": "sqrt(d/g)"}))
    c = fj.discs.load_coefficients(path)
    assert c.is_paper_model and c.spin_scale == "sqrt(d/g)"
    assert c.as_dict() == {**PAPER8, "C_M0": 0.0, "C_Rp": 0.0, "C_Mq": 0.0}


def test_general_file_round_trip(tmp_path):
    c = fj.disc_preset("ultrastar").coefficients
    path = tmp_path / "u.json"
    path.write_text(json.dumps(fj.discs.coefficients_to_json(c)))
    back = fj.discs.load_coefficients(path)
    assert back.as_dict() == c.as_dict() and back.options() == c.options()


@pytest.mark.parametrize(
    "data, message",
    [
        ({k: v for k, v in PAPER8.items() if k != "C_Rg"}, "lacks the key\\(s\\) C_Rg"),
        ({**PAPER8, "C_M0": 0.1}, "lacks the key\\(s\\) C_Rp, C_Mq \\(for the general set\\)"),
        ({**PAPER8, "spin_down": "paper"}, "lacks the key\\(s\\) C_M0, C_Rp, C_Mq"),
        ({**PAPER8, "CL0": 0.1}, "unknown key\\(s\\) 'CL0'"),
        ({**PAPER8, "drag_min": "somewhere", "C_M0": 0, "C_Rp": 0, "C_Mq": 0},
         "drag_min must be one of 'zero_alpha', 'zero_lift'"),
        ({**PAPER8, "C_Nr": "small"}, 'C_Nr must be a finite number, got "small"'),
        ([1, 2], "must hold a JSON object, got list"),
    ],
)  # fmt: skip
def test_bad_files(tmp_path, data, message):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match=message):
        fj.discs.load_coefficients(path)


def test_unreadable_and_malformed(tmp_path):
    with pytest.raises(ValueError, match="cannot read coefficients file"):
        fj.discs.load_coefficients(tmp_path / "missing.json")
    (tmp_path / "m.json").write_text('{"C_lo": ')
    with pytest.raises(ValueError, match="is not valid JSON"):
        fj.discs.load_coefficients(tmp_path / "m.json")


def _ultrastar_flight(throw):
    p = fj.disc_preset("ultrastar")
    traj = fj.simulate(throw.to_state(), p.coefficients, p.disc, dt=0.01)
    rows = traj.rows()
    v_N = np.array([np.asarray(T_NB(r[7], r[8])) @ r[4:7] for r in rows])
    heading = np.unwrap(np.arctan2(v_N[:, 1], v_N[:, 0]))
    return traj, rows, heading


def test_ultrastar_flat_backhand_is_physical():
    """design/aerodynamics.md, "Physical check": a flat right-hand backhand at 14 m/s."""
    throw = fj.Throw(speed=14.0, launch_angle=0.1, nose=0.05, roll=0.0, spin=-60.0, height=1.0,
                     phi_dot=2.0, theta_dot=2.0)  # fmt: skip
    traj, rows, heading = _ultrastar_flight(throw)
    t, phi, theta = rows[:, 0], rows[:, 7], rows[:, 8]
    assert traj.status_name == "landed"
    assert float(traj.t_final) > 1.5  # flies well over a second
    assert np.max(np.abs(phi)) < 0.8 and np.max(np.abs(theta)) < 0.8  # never turns over
    # The spin follows I_a omega3' = -C_Nr omega3 exactly (no dynamic pressure), and
    # the thesis' short-flight CNr = +7.1e-6 (our C_Nr < 0) spins the disc UP, by
    # 0.3 % per second (design/aerodynamics.md §4.4): 60 -> 60.41 rad/s here.
    p = fj.disc_preset("ultrastar")
    omega3 = rows[:, 10] * np.sin(theta) + rows[:, 12]
    rate = -float(p.coefficients.C_Nr) / float(p.disc.I_axial)
    np.testing.assert_allclose(omega3, omega3[0] * np.exp(rate * t), rtol=1e-7)
    assert rate > 0 and np.all(np.diff(np.abs(omega3)) > 0)
    # The release wobble (|omega_inplane| = 2.8 rad/s) damps, within a few tenths of a
    # second (the thesis' C_Rp, C_Mq act on the rates in rad/s), to the slow
    # precession (about 0.8 rad/s at release, 0.1 rad/s late in the flight).
    w_inplane = np.hypot(rows[:, 10] * np.cos(theta), rows[:, 11])
    assert np.max(w_inplane[t >= 0.3]) < 0.35 * w_inplane[0]
    assert np.max(w_inplane[t > 1.5]) < 0.05 * w_inplane[0]
    # At low angle of attack the thesis' pitching moment is nose-down (C_M0 > -C_Ma
    # alpha), which with clockwise spin banks the disc right, and it turns right all
    # the way; as alpha grows past alpha_trim = 0.19 rad late in the flight the moment
    # turns nose-up and the bank comes back to the left: the start of the fade.
    assert np.all(np.diff(heading) < 0) and rows[-1, 2] < -5.0
    i_max = int(np.argmax(phi))
    assert t[i_max] < t[-1] - 0.3 and phi[-1] < phi[i_max] - 0.03


def test_ultrastar_fades_left_at_the_end_of_a_nose_up_release():
    # A floaty flat backhand, released nose-up (launch 0.2 rad, nose 0.2 rad): the
    # angle of attack passes alpha_trim = 0.19 rad early, and the fade is clear.
    throw = fj.Throw(speed=14.0, launch_angle=0.2, nose=0.2, roll=0.0, spin=-60.0, height=1.0)
    traj, rows, heading = _ultrastar_flight(throw)
    t = rows[:, 0]
    rate = np.gradient(heading, t)
    assert traj.status_name == "landed" and float(traj.t_final) > 2.0
    assert np.min(rate[t < 1.0]) < -0.2  # an early drift right (rad/s) ...
    # ... whose turn rate shrinks steadily and reverses to the left before landing.
    i_rev = int(np.argmax(rate > 0))
    assert rate[-1] > 0.5 and np.all(rate[i_rev:] > 0) and t[i_rev] < t[-1] - 0.5


def test_ultrastar_flight_is_invariant_under_a_rotation_about_the_vertical():
    # With magnus_rate="omega3" the model has no preferred horizontal direction: the
    # same throw along another heading gives the same range and curvature.  (With
    # the paper's gamma_dot, a frame-dependent Euler rate, it would not: 18.1907 m
    # vs 18.1937 m for headings 0 and 1 rad.)
    p = fj.disc_preset("ultrastar")
    c = p.coefficients
    assert c.magnus_rate == "omega3"
    runs = [
        fj.outcomes(
            fj.Throw(speed=14.0, launch_angle=0.1, nose=0.05, spin=-60.0, heading=h),
            c,
            p.disc,
            rtol=1e-10,
            atol=1e-10,
        )  # fmt: skip
        for h in (0.0, 1.0)
    ]
    for name in ("range", "lateral", "heading_change", "t_land", "max_height"):
        assert float(getattr(runs[1], name)) == pytest.approx(float(getattr(runs[0], name)),
                                                              abs=1e-9)  # fmt: skip


def test_summary_lines_of_a_linear_and_a_table_disc():
    # What 'frisbee discs' lists for a preset: its coefficients and options, or its
    # tables and rate terms, then its mass properties; the source and notes filled to
    # the width asked.
    lines = fj.disc_preset("paper-bffl8").summary_lines(width=60)
    assert lines[0] == "paper-bffl8" and lines[1].startswith("  source        ")
    assert "  coefficients  C_lo 1.17  C_la 0.28  C_do 5.07  C_da 0.077" in lines
    assert any(ln.startswith("  options       spin_scale none") for ln in lines)
    assert lines[-1].startswith("  disc          m 0.175 kg") and lines[-1].endswith("m^2")
    head = lines[: lines.index("  coefficients  C_lo 1.17  C_la 0.28  C_do 5.07  C_da 0.077")]
    filled = "\n".join(head).splitlines()
    assert len(filled) > 3 and all(len(ln) <= 60 for ln in filled)
    table = fj.disc_preset("potts-crowther").summary_lines()
    assert any(ln.startswith("  tables        C_L C_D C_M at 26 angles, -90...90 deg")
               for ln in table)  # fmt: skip
    assert any(ln.startswith("  rates         C_Rr ") for ln in table)


def test_choose_model_of_a_disc_or_coefficients_spec(tmp_path):
    """choose_model: a preset, a paper set (the row of the flight), a file, and the
    defaults (Table 1 for a paper flight, else the default disc); a spec that names
    nothing is an UnknownModel naming the option."""
    from frisbee_jax.discs import UnknownModel, choose_model, disc_to_json

    default = choose_model()
    assert default.label == "disc ultrastar" and default.lines[0].startswith("disc         ")
    assert default.coefficients.as_dict() == fj.disc_preset("ultrastar").coefficients.as_dict()
    paper = choose_model(flight="fssh3", flight_mode=True)
    assert paper.label == "coefficients table1 (fssh3 row)" and paper.lines == ()
    assert paper.coefficients.as_dict() == fj.paper_flight("fssh3").table1.as_dict()
    rec = choose_model(coefficients="reconstructed")
    assert rec.label == "coefficients reconstructed (bffl8 row)"
    path = tmp_path / "c.json"
    path.write_text(json.dumps(PAPER8))
    assert choose_model(coefficients=str(path)).label == f"coefficients from {path}"
    assert choose_model(disc=str(path)).label == f"disc from {path}"
    both = tmp_path / "all.json"
    both.write_text(json.dumps({"u": disc_to_json(fj.disc_preset("ultrastar"))}))
    assert choose_model(disc=f"{both}:u").lines[0].startswith("disc         ultrastar: ")
    with pytest.raises(UnknownModel, match="'frisbee' is neither table1 nor reconstructed") as e:
        choose_model(coefficients="frisbee")
    assert e.value.option == "coefficients"
    with pytest.raises(UnknownModel, match="unknown disc 'frisbee'; expected one of") as e:
        choose_model(disc="frisbee")
    assert e.value.option == "disc"
    with pytest.raises(ValueError, match="has no disc 'v'"):
        choose_model(disc=f"{both}:v")
