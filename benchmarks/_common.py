"""Shared pieces of the benchmark scripts (not a test module, not part of the package).

* float64 on (the benchmarks' setting; the package itself never enables it);
* :func:`random_throws`: the seeded spread of releases every benchmark uses;
* :func:`numpy_vector_field`: a NumPy port of the paper's 12-state equations of
  motion with the package's aerodynamics (general model, constant wind) for the
  SciPy baseline, checked against ``frisbee_jax.dynamics.paper_vector_field`` (the
  package's internal field pulled back to the 12-state);
* timing helpers (warm-up, repeats, medians) and a report of the machine load.
"""

import math
import os
import statistics
import sys
import time

import jax

if os.environ.get("FRISBEE_BENCH_FLOAT32") != "1":
    jax.config.update("jax_enable_x64", True)

import diffrax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import frisbee_jax as fj  # noqa: E402

RTOL = ATOL = 1e-6
T_END = 20.0
SEED = 20240607

# The spread of releases: uniform in each range, seeded.
THROW_RANGES = {
    "speed": (8.0, 25.0),  # [m/s]
    "launch_angle": (0.0, 0.4),  # [rad]
    "nose": (-0.1, 0.3),  # [rad]
    "roll": (-0.5, 0.5),  # [rad]
    "spin": (-120.0, -20.0),  # [rad/s]
    "height": (0.8, 1.8),  # [m]
}


def ultrastar():
    """The default disc: ``(coefficients, disc)`` of the ``ultrastar`` preset."""
    preset = fj.disc_preset("ultrastar")
    return preset.coefficients, preset.disc


def random_throws(n: int, seed: int = SEED) -> fj.Throw:
    """``n`` seeded random releases (a Throw whose every field has shape (n,)).

    Every field is given as a full array: ``sweep`` vmaps ``Throw.to_state`` over
    all fields, so a Throw with some scalar (default) fields cannot be swept.
    """
    rng = np.random.default_rng(seed)
    drawn = {k: rng.uniform(lo, hi, n) for k, (lo, hi) in THROW_RANGES.items()}
    default = fj.Throw()
    fields = {
        f: drawn.get(f, np.full(n, float(getattr(default, f)))) for f in fj.throw.THROW_FIELDS
    }
    return fj.Throw(**fields)


def release_states(throws: fj.Throw, dtype=None) -> np.ndarray:
    """The (n, 12) release states of a batched Throw, as a NumPy array."""
    y0 = jax.jit(jax.vmap(lambda t: t.to_state().to_array()))(throws)
    return np.asarray(y0, dtype=dtype)


def tree_cast(tree, dtype):
    """Every array leaf of ``tree`` as ``dtype`` (static fields untouched)."""
    return jax.tree.map(lambda x: jnp.asarray(x, dtype), tree)


# ---------------------------------------------------------------------------
# NumPy port of the 12-state equations (design/equations.md §4) and aero_forces_moments
# (aerodynamics.py), general model, constant wind.  Scalar maths with `math`:
# the fastest straightforward Python for one 12-vector.

_TINY_SPEED2 = 1e-20


def numpy_parameters(coefficients, disc, environment):
    """Plain-float parameters for :func:`numpy_vector_field`."""
    c = {n: float(getattr(coefficients, n)) for n in fj.aerodynamics.ALL_COEFFICIENT_NAMES}
    c.update(coefficients.options())
    p = {n: float(getattr(disc, n)) for n in ("mass", "I_axial", "I_diametral", "diameter", "area")}
    p["rho"] = float(environment.air_density)
    p["g"] = float(environment.gravity)
    wind = environment.wind
    if not isinstance(wind, fj.ConstantWind):
        raise TypeError("the NumPy port supports ConstantWind only")
    speed, direction = float(wind.speed), float(wind.direction)
    p["wind"] = (speed * math.cos(direction), speed * math.sin(direction), 0.0)
    return c, p


def _safe_hypot(*xs):
    r2 = sum(x * x for x in xs)
    ok = r2 > _TINY_SPEED2
    return (math.sqrt(r2) if ok else 0.0), ok


def numpy_vector_field(t, y, c, p):
    """``dy/dt`` of the 12-state (the paper's Euler-angle equations)."""
    _, _, _, u, v, w, phi, theta, _, phi_dot, theta_dot, gamma_dot = y
    m, I_a, I_d, g = p["mass"], p["I_axial"], p["I_diametral"], p["g"]
    rho, A, d = p["rho"], p["area"], p["diameter"]
    s_phi, c_phi = math.sin(phi), math.cos(phi)
    s_th, c_th = math.sin(theta), math.cos(theta)

    # aero_forces_moments: air-relative velocity v - T(phi, theta)^T W.
    W0, W1, W2 = p["wind"]
    ua = u - (c_th * W0 + s_phi * s_th * W1 - c_phi * s_th * W2)
    va = v - (c_phi * W1 + s_phi * W2)
    wa = w - (s_th * W0 - s_phi * c_th * W1 + c_phi * c_th * W2)
    s, s_ok = _safe_hypot(ua, va)
    V, V_ok = _safe_hypot(ua, va, wa)
    cb = ua / s if s_ok else 0.0
    sb = va / s if s_ok else 0.0
    alpha = math.atan2(-wa, s) if V_ok else 0.0

    C_l = c["C_lo"] + c["C_la"] * alpha
    alpha_drag = alpha + c["C_lo"] / c["C_la"] if c["drag_min"] == "zero_lift" else alpha
    C_d = c["C_do"] + c["C_da"] * alpha_drag**2
    k = 0.5 * rho * A * V
    F_d1 = k * (-C_l * wa - C_d * s)
    F_d3 = k * (C_l * s - C_d * wa)

    omega1 = phi_dot * c_th
    omega2 = theta_dot
    omega3 = phi_dot * s_th + gamma_dot
    qAd = 0.5 * rho * V**2 * A * d
    sigma = math.sqrt(d / (g if g > 0 else 1.0))
    spin_sigma = sigma if c["spin_scale"] == "sqrt(d/g)" else 1.0
    magnus_spin = omega3 if c.get("magnus_rate", "gamma_dot") == "omega3" else gamma_dot
    M1 = qAd * c["C_Rg"] * spin_sigma * magnus_spin
    M2 = qAd * (c["C_M0"] + c["C_Ma"] * alpha)
    damp_sigma = sigma if c.get("damping_scale", "sqrt(d/g)") == "sqrt(d/g)" else 1.0
    k_iso = c["C_Ma_dot"] + 0.5 * damp_sigma * (c["C_Rp"] + c["C_Mq"])
    k_aniso = 0.5 * damp_sigma * (c["C_Rp"] - c["C_Mq"])
    p_d = omega1 * cb + omega2 * sb
    q_d = -omega1 * sb + omega2 * cb
    damp1 = -qAd * (k_iso * omega1 + k_aniso * (p_d * cb + q_d * sb))
    damp2 = -qAd * (k_iso * omega2 + k_aniso * (p_d * sb - q_d * cb))
    if c["spin_down"] == "dynamic_pressure":
        M3 = -qAd * c["C_Nr"] * sigma * omega3
    else:
        M3 = -c["C_Nr"] * omega3
    Fa0, Fa1, Fa2 = F_d1 * cb, F_d1 * sb, F_d3
    Mb0 = M1 * cb - M2 * sb + damp1
    Mb1 = M1 * sb + M2 * cb + damp2

    # dynamics.vector_field
    F0 = Fa0 + m * g * c_phi * s_th
    F1 = Fa1 - m * g * s_phi
    F2 = Fa2 - m * g * c_phi * c_th
    du = F0 / m - theta_dot * w + phi_dot * s_th * v
    dv = F1 / m - phi_dot * s_th * u + phi_dot * c_th * w
    dw = F2 / m - phi_dot * c_th * v + theta_dot * u
    phi_dd = (Mb0 + 2 * I_d * phi_dot * theta_dot * s_th - I_a * theta_dot * omega3) / (I_d * c_th)
    theta_dd = (Mb1 - I_d * phi_dot**2 * s_th * c_th + I_a * phi_dot * c_th * omega3) / I_d
    gamma_dd = M3 / I_a - phi_dd * s_th - phi_dot * theta_dot * c_th
    dx = u * c_th + w * s_th
    dy = u * s_th * s_phi + v * c_phi - w * c_th * s_phi
    dz = -u * s_th * c_phi + v * s_phi + w * c_th * c_phi
    return np.array(
        [dx, dy, dz, du, dv, dw, phi_dot, theta_dot, gamma_dot, phi_dd, theta_dd, gamma_dd]
    )


def check_numpy_port(coefficients, disc, environment, n=8, seed=1) -> float:
    """Max relative difference of the NumPy port from the package's field at ``n``
    random states (positions, velocities, angles and rates of flight size).
    Raises AssertionError above 1e-12."""
    rng = np.random.default_rng(seed)
    c, p = numpy_parameters(coefficients, disc, environment)
    scale = np.array([10, 5, 2, 20, 5, 5, 0.5, 0.5, 3, 5, 5, 80.0])
    from frisbee_jax.dynamics import Model, paper_vector_field

    model = Model(*tree_cast((coefficients, disc, environment), jnp.float64))
    f = jax.jit(lambda t, y: paper_vector_field(t, y, model))
    worst = 0.0
    for _ in range(n):
        y = rng.uniform(-1, 1, 12) * scale
        t = float(rng.uniform(0, 3))
        ref = np.asarray(f(jnp.float64(t), jnp.asarray(y)))
        got = numpy_vector_field(t, y, c, p)
        worst = max(worst, float(np.max(np.abs(got - ref) / (np.abs(ref) + 1e-300))))
    if worst > 1e-12:
        raise AssertionError(f"NumPy port differs from the package by {worst:.3g} (rel)")
    return worst


# ---------------------------------------------------------------------------
# Timing.


def block(x):
    return jax.block_until_ready(x)


def timed(fn, *, repeats=5, warmup=1):
    """Runs ``fn()`` ``warmup`` times untimed, then ``repeats`` times; returns the
    list of wall times [s] and the last result."""
    out = None
    for _ in range(warmup):
        out = block(fn())
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        out = block(fn())
        times.append(time.perf_counter() - start)
    return times, out


def compare(fns, *, repeats=5, warmup=1, verbose=True):
    """Times several zero-argument functions round-robin (A B C A B C …), so that
    a change of the machine's load hits all of them alike.

    Returns ``(wall, cpu, results)``: ``{name: [wall seconds, …]}``,
    ``{name: [process CPU seconds, …]}`` (all threads of this process: on an
    oversubscribed machine it is steadier than the wall time, and cpu/wall shows
    how many cores a run kept busy) and ``{name: last result}``.
    """
    results = {}
    for name, fn in fns.items():
        start = time.perf_counter()
        for _ in range(warmup):
            results[name] = block(fn())
        if verbose:
            print(f"   warm-up {name}: {time.perf_counter() - start:.2f} s", flush=True)
    wall = {name: [] for name in fns}
    cpu = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            start, start_cpu = time.perf_counter(), time.process_time()
            results[name] = block(fn())
            wall[name].append(time.perf_counter() - start)
            cpu[name].append(time.process_time() - start_cpu)
    return wall, cpu, results


def median(xs):
    return statistics.median(xs)


def fmt_times(times) -> str:
    """``median (min–max, n)`` of a list of seconds, for the raw-time lines."""
    if len(times) == 1:
        return f"{times[0]:.4g} s"
    return (
        f"median {median(times):.4g} s (min {min(times):.4g}, max {max(times):.4g}, n={len(times)})"
    )


def load_line() -> str:
    """The 1/5/15-minute load average and the core count (shared-machine context)."""
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f} {five:.2f} {fifteen:.2f} on {os.cpu_count()} cores"


def header(title: str) -> None:
    print(f"== {title}")
    print(
        f"   jax {jax.__version__}, diffrax {diffrax.__version__}, "
        f"devices {jax.devices()}, x64 {jax.config.jax_enable_x64}"
    )
    print(f"   {load_line()}")
    sys.stdout.flush()
