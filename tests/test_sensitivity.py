"""The Sensitivity result's own methods (the gradients themselves: test_outcomes.py,
test_tables.py and tests/test_cli_sensitivity.py)."""

import numpy as np

import frisbee_jax as fj


def test_summary_lines_tabulate_the_derivatives_and_the_elasticities():
    # The lines of 'frisbee sensitivity': the status and the value, the derivatives
    # by state component (with its unit) and by coefficient, the elasticities beside
    # them ('undefined' where p = 0 or f = 0) and the largest of those by size.
    c = fj.paper_flight("bffl8").coefficients("table1")
    grad = fj.Sensitivity(value=np.asarray(12.5), state=fj.State.from_array(np.ones(12)),
                          coefficients=c, outcome="range", status="landed")  # fmt: skip
    state0 = np.arange(12.0)
    lines = grad.summary_lines(state0, c)
    assert lines[:4] == ["status       landed", "range        12.5 m", "",
                         "derivatives df/dp of f = range [m per unit of p]"]  # fmt: skip
    assert lines[4].split() == ["state", "p", "df/dp"]
    assert lines[5].split() == ["x", "0", "m", "1"]
    assert lines[14].split()[:3] == ["phi_dot", "9", "rad/s"]
    assert lines[17].split() == ["coefficient", "p", "df/dp"]
    assert lines[18].split() == ["C_lo", "1.17", "1.17"]  # the coefficients as gradients
    assert len(lines) == 18 + len(c.parameter_names)
    rel = fj.Sensitivity(value=np.asarray(12.5), state=fj.State.from_array(np.arange(12.0)),
                         coefficients=c, outcome="range", status="landed", relative=True,
                         undefined=("x",))  # fmt: skip
    lines = grad.summary_lines(state0, c, rel, largest=2)
    assert lines[3].endswith("; elasticities (p/f) df/dp [-]")
    assert lines[4].split()[-1] == "elasticity" and lines[5].split()[-1] == "undefined"
    assert lines[-1] == "largest      gamma_dot +11, theta_dot +10"
