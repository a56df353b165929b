"""Tests of ``frisbee sensitivity``: the JSON layout, numbers equal to
``frisbee_jax.sensitivity``, elasticities, the not-landed exit and one-line errors.

Every run uses one compiled gradient: bffl8's state and reconstructed row (or a
--state with that row), the ground on, t_end 30 s, dt 0.02 s, tolerances 1e-8 (the
command's defaults).  The landing outcomes (range, x_land, t_land, ...) share it;
max_height differentiates the output grid as well and would compile another.
"""

import json
import re

import equinox as eqx
import jax
import numpy as np
import pytest

import frisbee_jax as fj
from frisbee_jax.cli import main
from frisbee_jax.io import json_safe
from frisbee_jax.sensitivity import OUTCOME_ALIASES
from tests.helpers import BFFL8, BFFL8_STATE_ARG, BFFL8_Y0, assert_one_error_line

BASE = ["sensitivity", "--flight", "bffl8", "--coefficients", "reconstructed"]
SETTINGS = dict(t_end=20.0, rtol=1e-8, atol=1e-8, max_steps=10_000)  # the CLI's defaults


def run(tmp_path, capsys, *args, code=0) -> tuple[dict, str, str]:
    js = tmp_path / f"s{len(list(tmp_path.iterdir()))}.json"
    assert main([*BASE, *args, "--json", str(js)]) == code
    out, err = capsys.readouterr()
    return json.loads(js.read_text()), out, err


def api(outcome, y0=BFFL8_Y0, **kwargs) -> dict:
    return fj.sensitivity(outcome, y0, BFFL8.reconstructed, **SETTINGS, **kwargs).as_json()


def test_json_layout_and_numbers_equal_the_api(tmp_path, capsys):
    result, out, err = run(tmp_path, capsys, "--of", "range")
    assert err == ""
    assert list(result) == ["outcome", "value", "gradient", "status", "relative"]
    assert list(result["gradient"]) == ["state", "coefficients"]
    assert list(result["gradient"]["state"]) == list(fj.state.STATE_NAMES)
    assert list(result["gradient"]["coefficients"]) == list(fj.aerodynamics.ALL_COEFFICIENT_NAMES)
    assert result["outcome"] == "range" and result["status"] == "landed"
    assert result["relative"] is False
    # Exact: the same compiled gradient of the same inputs, and JSON round-trips floats.
    assert result == api("range")
    # With the ground on, bffl8 lands after ~0.97 s about 6.6 m from its release.
    assert 6.0 < result["value"] < 7.0
    # The range is measured from the release point and the disc is axisymmetric: it
    # cannot depend on x, y or the spin angle gamma (exactly, not to round-off).
    assert [result["gradient"]["state"][n] for n in ("x", "y", "gamma")] == [0.0, 0.0, 0.0]

    assert re.search(rf"^range\s+{result['value']:.6g} m$", out, re.M), out
    for name in (*fj.state.STATE_NAMES, *fj.aerodynamics.ALL_COEFFICIENT_NAMES):
        group = result["gradient"]["state" if name in fj.state.STATE_NAMES else "coefficients"]
        assert re.search(rf"^  {name}\s+\S+ .*\s{group[name]:.6g}$", out, re.M), name
    assert "elasticity" not in out

    # The command-line aliases name the Outcomes fields (and reuse the compile).
    for alias, field in OUTCOME_ALIASES.items():
        result, _, _ = run(tmp_path, capsys, "--of", alias)
        assert result["outcome"] == field and result == api(field)


def test_relative_gives_elasticities_and_null_where_p_is_zero(tmp_path, capsys):
    plain, _, _ = run(tmp_path, capsys, "--of", "range")
    rel, out, err = run(tmp_path, capsys, "--of", "range", "--relative")
    assert err == "" and rel["relative"] is True and rel["value"] == plain["value"]
    assert rel == api("range", relative=True)
    f, c = plain["value"], BFFL8.reconstructed
    # By hand, (p / f) df/dp; the same float operations up to their order: 1e-15.
    for group, name, p in (("state", "u", BFFL8_Y0[3]), ("coefficients", "C_lo", c.C_lo)):
        expected = float(p) / f * plain["gradient"][group][name]
        assert rel["gradient"][group][name] == pytest.approx(expected, rel=1e-15, abs=0)
    # The general terms of a paper row are zero: elasticity undefined, JSON null...
    assert float(c.C_M0) == 0.0 and rel["gradient"]["coefficients"]["C_M0"] is None
    # ... while its derivative exists (the range does depend on C_M0).
    assert abs(plain["gradient"]["coefficients"]["C_M0"]) > 0.1
    assert re.search(r"^  C_M0\s+0\s+\S+\s+undefined$", out, re.M), out
    assert "largest      u +2.38" in out  # the release speed dominates


def test_the_result_is_a_module_of_arrays():
    """A Sensitivity is an equinox Module: the value, a State of derivatives and the
    model's own coefficients type of derivatives, all arrays; names and status static.
    An undefined elasticity is NaN in the arrays, None in the dict views and JSON."""
    c = BFFL8.reconstructed
    plain = fj.sensitivity("range", BFFL8_Y0, c, **SETTINGS)
    rel = fj.sensitivity("range", BFFL8_Y0, c, relative=True, **SETTINGS)
    for s in (plain, rel):
        assert isinstance(s, eqx.Module) and isinstance(s.state, fj.State)
        assert type(s.coefficients) is type(c) and s.coefficients.options() == c.options()
        leaves = jax.tree.leaves(s)
        assert len(leaves) == 1 + 12 + len(fj.aerodynamics.ALL_COEFFICIENT_NAMES)
        assert all(isinstance(x, jax.Array) and x.shape == () for x in leaves)
    assert plain.undefined == () and not plain.relative
    assert float(plain.coefficients.C_lo) == plain.coefficients_dict()["C_lo"]
    assert "C_M0" in rel.undefined and np.isnan(float(rel.coefficients.C_M0))
    assert rel.coefficients_dict()["C_M0"] is None
    assert float(rel.state.u) == pytest.approx(
        float(BFFL8_Y0[3]) / float(plain.value) * float(plain.state.u), rel=1e-15
    )
    doubled = jax.tree.map(lambda x: 2 * x, plain)
    assert float(doubled.state.u) == 2 * float(plain.state.u)
    assert (doubled.outcome, doubled.status, doubled.relative) == ("range", "landed", False)
    assert plain.as_json()["gradient"] == {
        "state": plain.state_dict(),
        "coefficients": plain.coefficients_dict(),
    }


def test_not_landed_writes_the_json_and_exits_1(tmp_path, capsys):
    high = np.array(BFFL8_Y0)
    high[2] = 300.0  # a disc falls at a few m/s: still in the air after 20 s
    state = ",".join(repr(float(v)) for v in high)
    result, out, err = run(tmp_path, capsys, "--state", state, "--of", "range", code=1)
    assert err == "frisbee: solve failed: not_landed: the disc was still in the air at t_end\n"
    assert result["status"] == "not_landed" and "status       not_landed" in out
    # No outcome, so no derivatives: null (NaN), never the value at t_end or a zero.
    assert result["value"] is None
    gradient = result["gradient"]
    assert all(v is None for part in gradient.values() for v in part.values())
    assert "range        nan m" in out
    assert json_safe(result) == json_safe(api("range", y0=high))


STATE_UNDERGROUND = BFFL8_STATE_ARG.replace("0.81,", "-0.01,")


@pytest.mark.parametrize(
    "args, fragment",
    [
        ([], "the following arguments are required: --of"),
        (["--of", "distance"], "argument --of: unknown outcome 'distance'; expected one of"),
        (["--of", "range", "--state", STATE_UNDERGROUND], "initial z = -0.01 m is at or below"),
        (["--of", "range", "--rtol", "0"], "argument --rtol: must be positive"),
        (["--of", "range", "--t-end", "-1"], "argument --t-end: must be positive"),
        (["--of", "range", "--disc", "ultrastar"], "not allowed with argument --coefficients"),
    ],
)
def test_bad_arguments_give_one_line_and_exit_2(tmp_path, capsys, args, fragment):
    js = tmp_path / "never.json"
    assert main([*BASE, *args, "--json", str(js)]) == 2
    out, err = capsys.readouterr()
    assert_one_error_line(err, fragment)
    assert out == "" and not js.exists()
