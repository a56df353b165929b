"""The library in JAX's default precision: float32, x64 off (issue 14, item 7).

The suite runs in float64 (``tests/conftest.py``); a user who has not enabled x64
gets float32 throughout.  One subprocess (x64 is fixed per process) flies a throw to
the ground, reports a flight to t_end and takes a derivative (forward mode), all in
float32 and under strict dtype promotion; the range is compared with the same throw in float64.  The
whole suite can also run in float32, ``FRISBEE_TEST_X64=0`` (meant for a core subset:
many tests compare with float64 references at tolerances float32 does not reach).
"""

import json
import math
import os
import subprocess
import sys
import textwrap

import frisbee_jax as fj

SCRIPT = textwrap.dedent(
    """
    import json
    import jax
    jax.config.update("jax_numpy_dtype_promotion", "strict")
    import jax.numpy as jnp
    import frisbee_jax as fj
    from frisbee_jax.state import IU

    disc = fj.disc_preset("ultrastar")
    throw = fj.Throw(speed=14, launch_angle=0.1, nose=0.05, roll=0, spin=-60, height=1.0)
    flight = fj.paper_flight("bffl8")
    traj = fj.simulate(flight.state0, flight.reconstructed, t_end=flight.duration, ground=False)
    # The outcomes and d range / d speed in one forward-mode solve (one compile).
    y0 = throw.to_state().to_array()
    o, tangent = jax.jvp(
        lambda u: fj.outcomes(y0.at[IU].set(u), disc.coefficients, disc.disc, adjoint="forward"),
        (y0[IU],), (jnp.float32(1.0),),
    )
    grad = tangent.range
    print(json.dumps({
        "x64": jax.config.jax_enable_x64,
        "dtypes": sorted({str(o.range.dtype), str(traj.ys.dtype), str(grad.dtype)}),
        "status": o.status_label, "range": float(o.range), "lateral": float(o.lateral),
        "traj_status": traj.status_name, "x_final": float(traj.final_state.x),
        "finite": bool(jnp.all(jnp.isfinite(traj.ys))), "grad": float(grad),
    }))
    """
)

THROW = fj.Throw(speed=14, launch_angle=0.1, nose=0.05, roll=0, spin=-60, height=1.0)


def test_core_flight_in_float32():
    env = {k: v for k, v in os.environ.items() if k != "JAX_ENABLE_X64"}
    proc = subprocess.run(
        [sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=300, env=env
    )
    assert proc.returncode == 0, proc.stderr
    r = json.loads(proc.stdout.splitlines()[-1])
    assert r["x64"] is False and r["dtypes"] == ["float32"]
    assert r["status"] == "landed" and r["traj_status"] == "reached_t_end" and r["finite"]
    disc = fj.disc_preset("ultrastar")
    o = fj.outcomes(THROW, disc.coefficients, disc.disc)
    # Measured 1.4e-5 m at the default tolerances (1e-8); benchmarks/README.md gives
    # 7e-4 m for sweeps at rtol 1e-6.
    assert abs(r["range"] - float(o.range)) < 1e-4
    assert abs(r["lateral"] - float(o.lateral)) < 1e-4
    assert abs(r["x_final"] - 5.29610) < 1e-4  # bffl8, as in float64 (5.30 m)
    assert math.isfinite(r["grad"]) and r["grad"] > 0  # range grows with the forward velocity u
