"""Tabulated aerodynamics (``tables.py``), the disc file format and the
``potts-crowther`` preset.

* The table model against Hummel's thesis model (``discfltEOM.m``, ``CoefUsed = 2``)
  written independently in its own z-down frame (``thesis_field`` of
  ``test_thesis_model.py`` with spline tables in place of the linear ones).
* Interpolation: C¹ across nodes, finite-difference gradients at and between nodes.
* Gradients of a flight w.r.t. the table scales and rate terms.
* The file format: every error is one line naming the problem; round trips.
"""

import dataclasses
import json
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

import frisbee_jax as fj
from frisbee_jax import discs as discs_module
from tests.test_thesis_model import (
    AREA,
    DIAMETER,
    GRAVITY,
    I_AXIAL,
    I_DIAMETRAL,
    MASS,
    RHO,
    _cross,
    _release_thesis_common,
    package_from_thesis,
    thesis_from_package,
)

PC = fj.disc_preset("potts-crowther")


# ------------------------------------------------------------------ the reference


class ThesisTables:
    """The thesis's CoefUsed = 2 coefficient functions: not-a-knot cubic splines
    (MATLAB interp1/interp2 'spline') through given nodes, in radians."""

    def __init__(self, alpha, CL, CD, CM, roll_alpha, roll_J, roll_CR):
        self.L, self.D, self.M = (CubicSpline(alpha, v) for v in (CL, CD, CM))
        self.roll_J, self.roll_alpha = np.asarray(roll_J), np.asarray(roll_alpha)
        # interp2 'spline' is the tensor-product spline: along alpha, then along J.
        self.roll_columns = [CubicSpline(roll_alpha, np.asarray(roll_CR)[:, j]) for j in
                             range(len(roll_J))]  # fmt: skip

    clamp = False  # the package's rule: held at the nearest edge (tables.RollTable)

    def roll(self, alpha, J):
        if self.clamp:
            alpha = min(max(alpha, self.roll_alpha[0]), self.roll_alpha[-1])
            J = min(J, self.roll_J[-1])  # J > 0 in every flight here
        at = np.array([c(alpha) for c in self.roll_columns])
        return float(CubicSpline(self.roll_J, at)(J))


def thesis_table_field(t, s, k, tab):
    """discfltEOM.m with CoefUsed = 2 (module docstring of test_thesis_model.py for
    the frame): C_L, C_D, C_M and CRr(alpha, AdvR) from the tables ``tab``."""
    vel = s[3:6]
    phi, theta, phi_d, theta_d, gamma_d = s[6], s[7], s[8], s[9], s[10]
    st, ct, sf, cf = math.sin(theta), math.cos(theta), math.sin(phi), math.cos(phi)
    T_c_N = np.array([[ct, st * sf, -st * cf], [0.0, cf, sf], [st, -ct * sf, ct * cf]])
    c3 = T_c_N[2]
    speed = math.sqrt(vel @ vel)
    v_c3 = vel @ c3
    v_p = vel - v_c3 * c3
    alpha = math.atan(v_c3 / math.sqrt(v_p @ v_p))
    qA = AREA * RHO * speed * speed / 2.0
    u_vel, u_p = vel / speed, v_p / math.sqrt(v_p @ v_p)
    u_lat = _cross(c3, u_p)
    omega_N = T_c_N.T @ np.array([phi_d * ct, theta_d, phi_d * st + gamma_d])
    p, q, r = omega_N @ u_p, omega_N @ u_lat, omega_N @ c3
    adv = DIAMETER * r / 2.0 / speed
    C_L, C_D, C_M = float(tab.L(alpha)), float(tab.D(alpha)), float(tab.M(alpha))
    C_R = tab.roll(alpha, adv) + k["CRr"] * math.sqrt(DIAMETER / GRAVITY) * r
    F = C_L * qA * (-_cross(u_vel, u_lat)) - C_D * qA * u_vel + np.array([0.0, 0.0, MASS * GRAVITY])
    M_roll = qA * DIAMETER * (C_R + k["CRp"] * p) * u_p
    M_pitch = qA * DIAMETER * (C_M + k["CMq"] * q) * u_lat
    M = T_c_N @ (M_roll + M_pitch) + np.array([0.0, 0.0, k["CNr"] * r])
    spin = phi_d * st + gamma_d
    phi_dd = (M[0] + 2.0 * I_DIAMETRAL * theta_d * phi_d * st - I_AXIAL * theta_d * spin) / (
        I_DIAMETRAL * ct
    )
    theta_dd = (M[1] + I_AXIAL * phi_d * ct * spin - I_DIAMETRAL * phi_d**2 * ct * st) / I_DIAMETRAL
    gamma_dd = (M[2] - I_AXIAL * (phi_dd * st + theta_d * phi_d * ct)) / I_AXIAL
    return np.array([*vel, *(F / MASS), phi_d, theta_d, phi_dd, theta_dd, gamma_dd, gamma_d])


def _ground(t, s, k, tab):
    return s[2]


_ground.terminal, _ground.direction = True, 1.0


def solve_reference(s0, k, tab, tol=1e-10):
    sol = solve_ivp(thesis_table_field, (0.0, 6.0), s0, method="DOP853", args=(k, tab),
                    events=_ground, rtol=tol, atol=tol, dense_output=True)  # fmt: skip
    assert sol.status == 1, sol.message
    return sol


THESIS_RATES = {"CRr": 0.0, "CRp": -1.25e-2, "CMq": -1.44e-2, "CNr": -3.41e-5}  # f2302


def _preset_tables(c):
    roll = c.roll_table
    tab = ThesisTables(np.array(c.alpha), c.C_L, c.C_D, c.C_M, np.array(roll.alpha),
                        roll.advance_ratio, np.array(roll.C_R))  # fmt: skip
    tab.clamp = True
    return tab


class ThesisTablesSplit(ThesisTables):
    """As ThesisTables, but C_L, C_D and C_M each on its own measured grid."""

    def __init__(self, d, roll):
        def spline(table):
            return CubicSpline(np.radians([a for a, _ in table]), [v for _, v in table])

        self.L, self.D, self.M = spline(d._PC_CL), spline(d._PC_CD), spline(d._PC_CM)
        self.roll_J, self.roll_alpha = np.asarray(roll.advance_ratio), np.asarray(roll.alpha)
        self.roll_columns = [CubicSpline(roll.alpha, np.asarray(roll.C_R)[:, j])
                             for j in range(len(roll.advance_ratio))]  # fmt: skip


def _package_flight(s0, coefficients, disc, **kw):
    y0 = package_from_thesis(s0)
    return fj.simulate(jnp.asarray(y0), coefficients, disc, rtol=1e-10, atol=1e-10, **kw)


# ------------------------------------------------------------------ the preset


def test_sampled_nodes_are_the_thesis_spline():
    # A coefficient at a node where it was not measured is the thesis's interp1
    # 'spline' of its data there, rounded to 1e-6.
    d = discs_module
    for name, table in (("C_L", d._PC_CL), ("C_D", d._PC_CD), ("C_M", d._PC_CM)):
        spline = CubicSpline(np.radians([a for a, _ in table]), [v for _, v in table])
        for a, value in d._PC_SAMPLED[name].items():
            assert abs(float(spline(math.radians(a))) - value) <= 5e-7, (name, a)
        assert set(d._PC_SAMPLED[name]) | {a for a, _ in table} == set(d._PC_UNION_DEG)


def test_preset_tables_cover_the_range_and_follow_the_data():
    c = PC.coefficients
    assert math.isclose(c.alpha[0], -math.pi / 2) and math.isclose(c.alpha[-1], math.pi / 2)
    # Every measured value is a node value, exactly.
    deg = [round(math.degrees(a), 9) for a in c.alpha]
    for name, table in (("C_L", discs_module._PC_CL), ("C_M", discs_module._PC_CM)):
        for a, v in table:
            assert getattr(c, name)[deg.index(a)] == v
    # Flat plate at +-90 deg: no lift, no moment, C_D = 1.17.
    for i in (0, -1):
        assert abs(c.C_L[i]) < 1e-15 and c.C_M[i] == 0 and math.isclose(c.C_D[i], 1.17)


@pytest.mark.slow  # a reference solve or a fresh compile: about 30 s idle
def test_table_model_is_the_thesis_model_on_the_same_tables():
    # The preset's own tables flown by the independent thesis-frame reference: the
    # same splines, so any difference is the frame mapping or the equations.
    # Measured on the common throw: landing times 1.2e-11 s, positions 1.1e-10 m apart.
    c = PC.coefficients
    tab = _preset_tables(c)
    for s0 in (_release_thesis_common(), thesis_from_package(
        fj.Throw(speed=12.0, launch_angle=0.15, nose=0.1, roll=0.3, spin=-45.0, height=1.5,
                 phi_dot=1.0, theta_dot=-2.0).to_state().to_array())):  # fmt: skip
        ref = solve_reference(s0, THESIS_RATES, tab)
        t_land = float(ref.t_events[0][0])
        pkg = _package_flight(s0, c, PC.disc, dt=None)
        y = thesis_from_package(np.asarray(pkg.y_final))
        assert abs(float(pkg.t_final) - t_land) < 1e-8
        assert np.max(np.abs(y[:3] - ref.y_events[0][0][:3])) < 1e-7


@pytest.mark.slow  # a reference solve or a fresh compile: about 30 s idle
def test_common_throw_reproduces_the_thesis():
    # The thesis's "common throw" (simulate_flight_hummel.m: 14 m/s, flight-path
    # angle 0.105 rad, pitch 0.192 rad, so alpha 5 deg, 50 rad/s RHBH, 1 m up),
    # with Potts & Crowther's tables.  The thesis reports about 3.5 s aloft, about
    # 25 m, an apex of about 2.55 m, curving right first and back left after ~3 s.
    pkg = _package_flight(_release_thesis_common(), PC.coefficients, PC.disc, dt=0.01)
    rows = pkg.rows()
    t, x, y, z = rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3]
    assert 3.3 < float(pkg.t_final) < 3.7
    assert 24.0 < math.hypot(x[-1], y[-1]) < 28.0
    assert 2.35 < z.max() < 2.75
    k = int(np.argmin(y))  # right is -y: the right-most point, then back left
    assert y[k] < -0.5 and 2.8 < t[k] < float(pkg.t_final) - 0.1 and y[-1] > y[k] + 0.01
    # Against the thesis's tables on their own grids (its exact interpolant within
    # -10...30 deg, its cubic continuation beyond): measured 0.03 m and 0.006 s apart.
    ref = solve_reference(_release_thesis_common(), THESIS_RATES, ThesisTablesSplit(
        discs_module, PC.coefficients.roll_table))  # fmt: skip
    land = ref.y_events[0][0]
    assert abs(float(ref.t_events[0][0]) - float(pkg.t_final)) < 0.02
    assert math.hypot(land[0] - x[-1], -land[1] - y[-1]) < 0.1


# ------------------------------------------------------------- interpolation


def _curve(c, name):
    return lambda a: c.coefficients_at(a)[name]


@pytest.mark.parametrize("name", ["C_L", "C_D", "C_M"])
def test_tables_are_c1_across_nodes(name):
    # Value and slope from the left and from the right of every interior node agree
    # (C1; cubic2 is C2): one-sided slopes by jax.grad at node -+ 1e-9 rad differ by
    # the curvature times 2e-9 only.
    c = PC.coefficients
    f = _curve(c, name)
    df = jax.grad(lambda a: f(a))
    for a in c.alpha[1:-1]:
        left, right = a - 1e-9, a + 1e-9
        assert abs(float(f(left)) - float(f(right))) < 1e-7
        assert abs(float(df(left)) - float(df(right))) < 1e-5 * max(1.0, abs(float(df(a))))


@pytest.mark.parametrize("where", ["at", "between"])
def test_table_gradients_match_central_differences(where):
    c = PC.coefficients
    nodes = np.array(c.alpha)
    points = nodes[1:-1] if where == "at" else 0.5 * (nodes[1:] + nodes[:-1])
    h = 1e-6
    for name in ("C_L", "C_D", "C_M"):
        f = _curve(c, name)
        grad = jax.vmap(jax.grad(f))(jnp.asarray(points))
        fd = (f(jnp.asarray(points + h)) - f(jnp.asarray(points - h))) / (2 * h)
        # central differences err by f''' h^2 / 6 (< 1e-8 here) plus round-off 1e-10
        np.testing.assert_allclose(grad, fd, rtol=1e-6, atol=1e-7)


def test_roll_table_is_c1_across_zero_spin():
    roll = PC.coefficients.roll_table
    for a in (0.0, 0.1, 0.3):
        a = jnp.asarray(a)
        f = lambda J, a=a: roll(a, J)  # noqa: E731
        assert abs(float(f(jnp.asarray(-1e-9))) - float(f(jnp.asarray(1e-9)))) < 1e-9
        assert (
            abs(float(jax.grad(f)(jnp.asarray(-1e-7))) - float(jax.grad(f)(jnp.asarray(1e-7))))
            < 1e-5
        )
    # The mirror rule: the spin-driven part changes sign with the spin.
    a, J = jnp.asarray(0.1), jnp.asarray(0.7)
    assert abs(float(roll(a, -J) - roll(a, 0.0 * J)) + float(roll(a, J) - roll(a, 0.0 * J))) < 1e-15


@pytest.mark.slow  # a reference solve or a fresh compile: about 30 s idle
def test_flight_gradients_wrt_scales_and_rates():
    # d range / d parameter through the solve, against central differences.
    throw = fj.Throw(speed=14.0, launch_angle=0.105, nose=0.087, spin=-50.0, height=1.0)
    c0 = PC.coefficients
    names = ("C_L_scale", "C_D_scale", "C_M_scale", "C_R_scale", "C_Mq", "C_Nr")
    # Forward mode (the design and sensitivity default), and one compiled program for
    # the twelve finite-difference solves.
    kw = dict(rtol=1e-10, atol=1e-10, dt=None, adjoint="forward")

    @jax.jit
    def rng(values):
        c = dataclasses.replace(c0, **dict(zip(names, values, strict=True)))
        return fj.outcomes(throw, c, PC.disc, **kw).range

    p0 = jnp.array([float(getattr(c0, n)) for n in names])
    g = jax.jacfwd(rng)(p0)
    for i in range(len(names)):
        # A 1 % step keeps the solver's noise (~1e-9 m at tolerance 1e-10) and the
        # truncation error below 1e-3 of the derivative (observed up to 1.1e-4).
        h = 1e-2 * abs(float(p0[i]))  # every parameter here is nonzero
        e = jnp.zeros_like(p0).at[i].set(h)
        fd = (rng(p0 + e) - rng(p0 - e)) / (2 * h)
        assert abs(float(g[i]) - float(fd)) <= 1e-3 * abs(float(fd)), names[i]


@pytest.mark.slow  # a reference solve or a fresh compile: about 30 s idle
def test_sweep_and_sensitivity_fly_table_discs():
    throws = fj.Throw(speed=jnp.array([12.0, 14.0]), launch_angle=0.105, nose=0.087,
                      spin=-50.0, height=1.0)  # fmt: skip
    result = fj.sweep(throws, PC.coefficients, PC.disc, rtol=1e-10, atol=1e-10)
    for k, speed in enumerate((12.0, 14.0)):
        one = fj.outcomes(dataclasses.replace(throws, speed=speed), PC.coefficients, PC.disc,
                          rtol=1e-10, atol=1e-10, dt=None)  # fmt: skip
        assert abs(float(result.outcomes.range[k]) - float(one.range)) < 1e-6
    s = fj.sensitivity("range", dataclasses.replace(throws, speed=14.0), PC.coefficients,
                       PC.disc, dt=None)  # fmt: skip
    assert isinstance(s.coefficients, fj.TableCoefficients)
    assert list(s.coefficients_dict()) == list(fj.tables.TABLE_PARAMETER_NAMES)
    assert s.coefficients.C_L_scale > 0  # more lift, further


# --------------------------------------------------------------- file format


def _table_file(**over):
    alpha = [-90, -45, 0, 45, 90]
    data = {
        "name": "plate", "source": "a test",
        "disc": {"mass": 0.175, "diameter": 0.211, "I_axial": 0.0013, "I_diametral": 0.00066},
        "aero": {"alpha_deg": alpha, "C_L": [0, -0.8, 0.1, 0.8, 0],
                 "C_D": [1.17, 0.8, 0.08, 0.8, 1.17], "C_M": [0, 0, -0.01, 0, 0]},
    }  # fmt: skip
    for key, value in over.items():
        section, _, field = key.partition("__")
        if field:
            data[section] = {**data[section], field: value}
        elif value is None:
            del data[section]
        else:
            data[section] = value
    return data


def test_a_table_file_flies_on_its_tables_alone(tmp_path):
    p = fj.discs.disc_from_dict(_table_file())
    c = p.coefficients
    assert isinstance(c, fj.TableCoefficients) and c.roll_table is None
    assert all(float(getattr(c, n)) == 0 for n in fj.tables.RATE_NAMES)
    assert math.isclose(float(p.disc.area), math.pi * 0.211**2 / 4)
    # "rates": "ultrastar" takes the thesis's short-flight terms, in its convention.
    r = fj.discs.disc_from_dict(_table_file(rates="ultrastar")).coefficients
    assert r.as_dict()["C_Rr"] == 0.00171 and r.as_dict()["C_Rp"] == -0.0055
    assert r.as_dict()["C_Mq"] == -0.005 and r.as_dict()["C_Nr"] == 0.0000071
    path = tmp_path / "plate.json"
    path.write_text(json.dumps(_table_file()))
    assert fj.discs.load_disc(path).coefficients == c


@pytest.mark.parametrize(
    "over, message",
    [
        ({"aero__alpha_deg": [-90, 0, 0, 45, 90]}, r"alpha_deg must be strictly increasing"),
        ({"aero__C_D": [1, 1, 1, 1]}, r"C_D has 4 values for 5 alpha_deg nodes"),
        ({"aero__alpha_deg": [-80, -45, 0, 45, 90]}, r"must cover -90\.\.\.90, got -80\.\.\.90"),
        ({"aero__C_L": [0, -0.8, float("nan"), 0.8, 0]}, r"C_L\[2\] must be a finite number"),
        (
            {"disc": {"mass": 0.175, "diameter": 0.2, "I_axial": 1e-3}},
            r"lacks the key\(s\) I_diametral",
        ),
        ({"aero": None}, r"lacks the key\(s\) aero"),
        ({"rates": {"C_Rr": 0.0}}, r"rates lacks the key\(s\) C_Rp, C_Mq, C_Nr"),
        ({"rates": "paper-bffl8"}, r"has no rate terms of the thesis's form"),
        ({"rates": "nope"}, r"unknown preset 'nope'"),
        ({"extra": 1}, r"unknown key\(s\) 'extra'"),
    ],
)
def test_bad_files_get_one_clear_line(tmp_path, over, message):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(_table_file(**over)))  # json writes NaN for nan
    with pytest.raises(ValueError, match=message) as info:
        fj.discs.load_disc(path)
    assert "\n" not in str(info.value) and "bad.json" in str(info.value)


def test_discs_json_round_trip(tmp_path):
    # Every preset, linear ones included, written by disc_to_json (what `frisbee
    # discs --json` writes) and read back: the same model.
    for name in fj.discs.DISC_PRESETS:
        p = fj.disc_preset(name)
        path = tmp_path / f"{name}.json"
        path.write_text(json.dumps(fj.discs.disc_to_json(p)))
        back = fj.discs.load_disc(path)
        assert (back.name, back.source, back.notes) == (p.name, p.source, p.notes)
        assert jax.tree.map(float, back.disc) == jax.tree.map(float, p.disc)
        if isinstance(p.coefficients, fj.TableCoefficients):
            # degrees and back: the nodes agree to round-off
            np.testing.assert_allclose(back.coefficients.alpha, p.coefficients.alpha, rtol=1e-15)
            assert back.coefficients.C_L == p.coefficients.C_L
            assert back.coefficients.rates() == p.coefficients.rates()
        else:
            assert back.coefficients == p.coefficients


@pytest.mark.slow
def test_fit_recovers_a_table_scale_and_a_rate_term():
    # Noise-free markers of a potts-crowther flight with C_L scaled by 1.05 and a
    # stronger pitch damping; the fit starts from the preset and recovers both (the
    # data come from the same solver, so the optimum is the truth up to round-off).
    from frisbee_jax.markers import DEFAULT_MARKERS, synthesize

    truth = dataclasses.replace(PC.coefficients, C_L_scale=1.05, C_Mq=-0.02)
    y0 = fj.Throw(speed=14.0, launch_angle=0.105, nose=0.087, spin=-50.0, height=1.0)
    data = synthesize(y0.to_state(), truth, PC.disc, markers=DEFAULT_MARKERS, duration=0.5,
                      noise=0.0)  # fmt: skip
    res = fj.fit(data, DEFAULT_MARKERS, PC.coefficients, free=("C_L_scale", "C_Mq"),
                 disc=PC.disc, progress=False)  # fmt: skip
    assert res.status == "successful" and res.rms_m < 1e-8
    assert abs(res.values_dict()["C_L_scale"] / 1.05 - 1) < 1e-6
    assert abs(res.values_dict()["C_Mq"] / -0.02 - 1) < 1e-4
    with pytest.raises(ValueError, match="unknown coefficient.*C_lo.*expected C_L_scale"):
        fj.fit(data, DEFAULT_MARKERS, PC.coefficients, free=("C_lo",), disc=PC.disc)
