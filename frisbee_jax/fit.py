"""Identification of aerodynamic coefficients from tracked marker positions.

The paper's method (section 3): simulate the flight, predict the positions of
the markers on the disc (``markers.py``), and adjust the coefficients and the
initial state until the predictions match the measurements.  Following its
suggestion, :func:`fit` estimates **one set of coefficients shared by many
flights**, each flight with its own initial state.

Unknowns: the free coefficients (the others stay at ``start_coefficients``) and
the 12-state of each flight k at its first measured time t_k0.  With flight k
measured at the times t_kj, the residuals are

    r_kji = p_i(y_k(t_kj − t_k0); c) − p̂_kji    [m, one per coordinate],

the simulated minus the measured position of marker i, stacked over flights, and
the fit minimises ``Σ r²`` with Levenberg–Marquardt (``optimistix``).  The
flights are simulated (ground off, at their measured times, each from t = 0 at
its first sample, which matters only for a time-dependent wind) in one ``vmap``,
padded to the longest.

Jacobians are exact: forward-mode derivatives through the ODE solve
(``simulate(adjoint="forward")``).  The residual function has a custom JVP that
computes each flight's Jacobian block with ``jax.jacfwd`` with respect to the
shared coefficients and *that flight's* state only (n_free + 12 tangents per
flight, not n_free + 12 n_flights), and applies the block-sparse Jacobian.
The unknowns are scaled (``p / scale``, see :func:`_coefficient_scales`) so that the
columns of the Jacobian are of comparable size (coefficients by
``max(|start|, typical magnitude)``, states by 1 m, 1 m/s, 1 rad, 10 rad/s).

Starting states come from the markers (:func:`~frisbee_jax.markers.estimate_initial_state`):
the rigid-body pose at each early sample by the Kabsch (orthogonal Procrustes) fit
of the body-frame marker layout to the measured positions, giving the centre of
mass and R_NC; then φ, θ, γ from R_NC, and all rates from the slope of a
quadratic fitted to the first few samples.

:func:`fit` runs in three steps: :func:`_build` checks the inputs and packs the
flights into padded arrays (:class:`_Flights`, one leading axis per flight) and the
scaled starting point; :func:`_solve` runs the compiled Levenberg–Marquardt solve;
:func:`_statistics` turns its end point and Jacobian into the :class:`FitResult`.

Uncertainty: with J the Jacobian at the optimum (taken from the solver's final
state, so no extra solve), SSR the sum of squared
residuals, n the number of residuals and m the number of unknowns,
``cov = s² (JᵀJ)⁺`` with ``s² = SSR / (n − m)``, the pseudo-inverse by SVD.
Directions with a singular value below ``rcond`` times the largest are reported
as non-identifiable (the standard errors of the parameters in them are then
meaningless; the pseudo-inverse only keeps them finite).  These are
first-order (Gauss–Newton) errors for independent Gaussian noise of equal σ.

Progress (off unless asked for): optimistix runs the whole solve inside ``jit``;
a ``verbose`` hook on the solver, built for the ``progress`` callable of the fit
(no module state), reports each Levenberg–Marquardt step through
``jax.debug.callback`` (the RMS residual of the last accepted step).  The RMS at
the start is computed in the same compiled solve.

References:
    Hubbard, M. and Hummel, S. A., "Simulation of Frisbee Flight", section 3.
"""

import dataclasses
import functools
import math
import sys
import time
from typing import NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx
from jaxtyping import Bool, Float

from . import _exported
from .aerodynamics import COEFFICIENT_NAMES, Coefficients
from .io import json_safe
from .markers import MarkerData, check_markers, estimate_initial_state, marker_positions
from .parameters import Disc, Environment
from .settings import ACCURATE, SolveSettings
from .simulation import resolve_settings, simulate
from .state import STATE_NAMES, State

__all__ = ["FitResult", "fit", "perturbed"]

# Typical magnitudes [SI] below which a coefficient's scale is not taken from its
# start value (a start of 0 must still give a usable scale).
_COEFFICIENT_FLOOR = {
    "C_lo": 0.1, "C_la": 0.1, "C_do": 0.01, "C_da": 0.1, "C_Ma": 0.01, "C_Ma_dot": 1e-3,
    "C_Rg": 1e-3, "C_Nr": 1e-6, "C_M0": 0.01, "C_Rp": 1e-3, "C_Mq": 1e-3,
    # a table disc's (tables.py): its table scales and the thesis's C_Rr
    "C_L_scale": 0.1, "C_D_scale": 0.1, "C_M_scale": 0.1, "C_R_scale": 0.1, "C_Rr": 1e-3,
}  # fmt: skip
# Scales of the 12 state components: m, m/s, rad, rad/s.
_STATE_SCALE = np.array([1.0] * 9 + [10.0] * 3)


class FitResult(eqx.Module):
    """The outcome of :func:`fit`: a pytree of arrays (the coefficients and the states
    in the package's own Modules), the names, counts and status as static fields.

    Attributes:
        coefficients: the fitted coefficients, in the type of the start coefficients
            (free ones estimated, others as given).
        values: the estimates of the free coefficients, in the order of ``free``,
            shape (n_free,) [each coefficient's own unit].
        std_errors: their standard errors, shape (n_free,) [same units].
        correlation: their correlation matrix, shape (n_free, n_free) [-] (NaN where
            a standard error is zero).
        initial_states: each flight's state at its first time, a
            :class:`~frisbee_jax.State` whose fields have shape (n_flights,) [m, m/s,
            rad, rad/s]; :meth:`initial_state` gives one flight's.
        initial_state_std_errors: their standard errors, a State likewise.
        t0: per flight, the time of the first sample (where the state applies) [s],
            shape (n_flights,).
        rms_m: RMS residual over all flights [m], a 0-d array.
        rms_per_flight_m: RMS residual of each flight [m], shape (n_flights,).
        rms_start_m: RMS residual at the starting guess [m], a 0-d array.
        sigma_m: the noise estimate s = sqrt(SSR / (n − m)) [m], a 0-d array.
        simulation_ok: per flight, whether its simulation at the optimum succeeded
            (finite residuals; with the ground off a failure is an Euler-set
            singularity or the step budget), shape (n_flights,).
        null_singular_values: the relative singular values s_i / s_max of the
            directions in parameter space the data cannot resolve, shape (k,) [-].
        null_directions: those directions, unit vectors in scaled units with
            components in the order of ``unknowns``, shape (k, n_parameters);
            :attr:`non_identifiable` lists them by name.
        residuals: per flight, simulated minus measured positions [m], an array of
            shape (n_rows, 3) in the row order of the flight's :class:`MarkerData`.
        free: names of the estimated coefficients (static).
        unknowns: names of all the unknowns, the free coefficients then
            ``flight{k}.{state name}`` (static).
        n_residuals, n_parameters: n and m (static).
        status: optimistix's result, ``"successful"`` or its message (static).
        lm_steps: Levenberg–Marquardt steps taken, accepted and rejected (static).
        seconds: wall time [s] (static).
    """

    coefficients: Coefficients
    values: Float[np.ndarray, " free"]
    std_errors: Float[np.ndarray, " free"]
    correlation: Float[np.ndarray, "free free"]
    initial_states: State
    initial_state_std_errors: State
    t0: Float[np.ndarray, " flights"]
    rms_m: Float[np.ndarray, ""]
    rms_per_flight_m: Float[np.ndarray, " flights"]
    rms_start_m: Float[np.ndarray, ""]
    sigma_m: Float[np.ndarray, ""]
    simulation_ok: Bool[np.ndarray, " flights"]
    null_singular_values: Float[np.ndarray, " k"]
    null_directions: Float[np.ndarray, "k unknowns"]
    residuals: list[Float[np.ndarray, "rows 3"]]
    free: tuple[str, ...] = eqx.field(static=True)
    unknowns: tuple[str, ...] = eqx.field(static=True)
    n_residuals: int = eqx.field(static=True)
    n_parameters: int = eqx.field(static=True)
    status: str = eqx.field(static=True)
    lm_steps: int = eqx.field(static=True)
    seconds: float = eqx.field(static=True)

    def values_dict(self) -> dict[str, float]:
        """``{name: estimate}`` of the free coefficients."""
        return {n: float(v) for n, v in zip(self.free, self.values, strict=True)}

    def std_errors_dict(self) -> dict[str, float]:
        """``{name: standard error}`` of the free coefficients."""
        return {n: float(s) for n, s in zip(self.free, self.std_errors, strict=True)}

    def correlation_dict(self) -> dict[str, dict[str, float]]:
        """``{name: {name: correlation}}`` of the free coefficients."""
        return {
            a: {b: float(self.correlation[i, j]) for j, b in enumerate(self.free)}
            for i, a in enumerate(self.free)
        }

    def initial_state(self, k: int) -> State:
        """Flight ``k``'s fitted :class:`~frisbee_jax.State` at its first time ``t0[k]``."""
        return jax.tree.map(lambda x: x[k], self.initial_states)

    @property
    def non_identifiable(self) -> list[dict]:
        """The directions the data cannot resolve, each ``{"relative_singular_value":
        s_i / s_max, "direction": {name: component}}`` (the components above 0.01 of
        the unit vector in scaled units)."""
        return [
            {
                "relative_singular_value": float(rel),
                "direction": {
                    self.unknowns[i]: float(v[i]) for i in np.flatnonzero(np.abs(v) > 0.01)
                },
            }
            for rel, v in zip(self.null_singular_values, self.null_directions, strict=True)
        ]

    def as_json(self) -> dict:
        """A JSON-ready summary (non-finite numbers as ``None``)."""
        n_flights = len(self.t0)
        return json_safe(
            {
                "coefficients": self.values_dict(),
                "std_errors": self.std_errors_dict(),
                "all_coefficients": {**self.coefficients.as_dict(), **self.coefficients.options()},
                "initial_states": [self.initial_state(k).as_dict() for k in range(n_flights)],
                "initial_state_std_errors": [
                    jax.tree.map(lambda x, k=k: x[k], self.initial_state_std_errors).as_dict()
                    for k in range(n_flights)
                ],
                "t0": [float(t) for t in self.t0],
                "rms_m": float(self.rms_m),
                "rms_per_flight_m": [float(r) for r in self.rms_per_flight_m],
                "rms_start_m": float(self.rms_start_m),
                "sigma_m": float(self.sigma_m),
                "n_residuals": self.n_residuals,
                "n_parameters": self.n_parameters,
                "status": self.status,
                "lm_steps": self.lm_steps,
                "simulation_ok": [bool(ok) for ok in self.simulation_ok],
                "correlation": self.correlation_dict(),
                "non_identifiable": self.non_identifiable,
                "seconds": self.seconds,
            }
        )

    def summary_lines(self, start: Coefficients, names, truth=None) -> list[str]:
        """The fit as ``frisbee fit`` tabulates it: each free coefficient's start value,
        estimate, standard error and relative error (and with ``truth``, ``{name:
        value}`` of synthetic data, the true value and the estimate's distance from it
        in standard errors); the RMS residual of each flight (labelled by ``names``,
        e.g. the files), overall and at the start; the status and the non-identifiable
        directions."""
        head = f"{'coefficient':<12}{'start':>14}{'fitted':>14}{'std error':>13}{'rel. error':>12}"
        lines = [head + (f"{'recorded':>14}{'fit error':>11}" if truth else "")]
        values, errors = self.values_dict(), self.std_errors_dict()
        for name in self.free:
            value, err = values[name], errors[name]
            finite = math.isfinite(err)
            rel = f"{abs(err / value):12.2%}" if value != 0 and finite else f"{'-':>12}"
            line = f"{name:<12}{float(getattr(start, name)):>14.6g}{value:>14.6g}"
            line += f" ± {err:<10.3g}{rel}"
            if truth:
                off = (value - truth[name]) / err if err > 0 and finite else math.nan
                line += f"{truth[name]:>14.6g}{off:>+10.2f}σ"
            lines.append(line)
        lines.append("")
        width = max(len(str(n)) for n in names)
        for k, (name, rms) in enumerate(zip(names, self.rms_per_flight_m, strict=True)):
            ok = "" if self.simulation_ok[k] else "  (simulation failed)"
            lines.append(f"flight {k:<3} {str(name):<{width}}  RMS {float(rms):.4g} m{ok}")
        lines += [
            f"overall      RMS {float(self.rms_m):.4g} m (start {float(self.rms_start_m):.4g} m; "
            f"noise estimate {float(self.sigma_m):.4g} m) from {self.n_residuals} residuals, "
            f"{self.n_parameters} unknowns",
            f"status       {self.status} after {self.lm_steps} LM steps ({self.seconds:.1f} s)",
        ]
        for direction in self.non_identifiable:
            parts = ", ".join(f"{n} {v:+.2f}" for n, v in direction["direction"].items())
            lines.append(
                f"warning      non-identifiable direction (relative singular value "
                f"{direction['relative_singular_value']:.2g}): {parts}"
            )
        return lines


# ------------------------------------------------------------------- the problem


def _coefficient_scales(start_coefficients: Coefficients, free: tuple[str, ...]) -> np.ndarray:
    """Scales of the free coefficients: ``max(|start value|, typical magnitude)``.

    The fit optimises ``p / scale``; states use fixed scales (1 m, 1 m/s, 1 rad,
    10 rad/s).
    """
    return np.array(
        [max(abs(float(getattr(start_coefficients, n))), _COEFFICIENT_FLOOR[n]) for n in free]
    )


class _Flights(NamedTuple):
    """The flights, padded to the longest: a leading axis of one entry per flight
    (mapped over by ``vmap``), then the times or the rows of the flight."""

    ts: jax.Array  # output times from the flight's first sample [s], (n_f, n_times_max)
    t_end: jax.Array  # the flight's last time [s], (n_f,)
    t_index: jax.Array  # the output time of each row, (n_f, n_rows_max)
    m_index: jax.Array  # the marker of each row, (n_f, n_rows_max)
    measured: jax.Array  # measured positions [m], (n_f, n_rows_max, 3)
    weight: jax.Array  # 1 on a measured row, 0 on padding, (n_f, n_rows_max)


class _Shared(NamedTuple):
    """What every flight's residuals share: the fixed model and the scales."""

    fixed: Coefficients  # the start coefficients; the free ones are replaced
    c_scale: jax.Array  # scales of the free coefficients, (n_free,)
    s_scale: jax.Array  # scales of the 12 state components, (12,)
    markers: jax.Array  # body-frame marker positions [m], (n_markers, 3)
    disc: Disc
    environment: Environment


def _flight_residuals(pc, ps, flight: _Flights, shared: _Shared, free, settings):
    """Residuals [m] of one flight (one entry of :class:`_Flights`), shape
    (n_rows_max, 3), from scaled unknowns; zero on padding rows.  A failed simulation
    gives non-finite residuals there, which LM rejects as a step."""
    c = pc * shared.c_scale
    coefficients = eqx.tree_at(
        lambda k: tuple(getattr(k, n) for n in free),
        shared.fixed,
        tuple(c[i] for i in range(len(free))),
    )
    y0 = ps * shared.s_scale
    traj = simulate(
        y0, coefficients, shared.disc, shared.environment, settings=settings,
        t_end=flight.t_end, ts=flight.ts, ground=False,
    )  # fmt: skip
    positions = marker_positions(traj.ys, shared.markers)
    r = positions[flight.t_index, flight.m_index] - flight.measured
    return jnp.where(flight.weight[:, None] > 0, r, 0.0)


@functools.lru_cache(maxsize=16)
def _solver(free: tuple[str, ...], settings: SolveSettings, show=None, n_residuals: int = 0):
    """The jitted LM solve of one problem structure (cached: new data of the same
    shapes do not recompile), reporting each LM step to ``show(step, accepted,
    rms_m)`` when given (from inside jit, so a new ``show`` compiles anew)."""
    verbose = False if show is None else functools.partial(_lm_verbose, show, n_residuals)

    def flight_jacobian(pc, ps, flight, shared):
        def f(pc_, ps_):
            r = _flight_residuals(pc_, ps_, flight, shared, free, settings)
            return r, r

        (J_c, J_s), r = jax.jacfwd(f, argnums=(0, 1), has_aux=True)(pc, ps)
        return r, J_c, J_s

    # Residuals with a custom JVP: each flight's Jacobian block is taken with
    # respect to the shared coefficients and its own state only, so that forward
    # mode costs n_free + 12 tangents per flight.  Under optimistix's
    # jax.linearize the blocks are computed once per step (they depend on the
    # primal only) and the linear map is two einsums.
    @jax.custom_jvp
    def residuals(p, data):
        pc, ps = p
        flights, shared = data

        def one(ps_k, flight):
            return _flight_residuals(pc, ps_k, flight, shared, free, settings)

        return jax.vmap(one)(ps, flights).reshape(-1)

    @residuals.defjvp
    def residuals_jvp(primals, tangents):
        (pc, ps), (flights, shared) = primals
        dpc, dps = tangents[0]
        jac = jax.vmap(flight_jacobian, in_axes=(None, 0, 0, None))
        r, J_c, J_s = jac(pc, ps, flights, shared)
        dr = jnp.einsum("krxc,c->krx", J_c, dpc) + jnp.einsum("krxs,ks->krx", J_s, dps)
        return r.reshape(-1), dr.reshape(-1)

    @eqx.filter_jit
    def solve(p0, data, lm_rtol, lm_atol, max_steps_lm):
        solver = optx.LevenbergMarquardt(rtol=lm_rtol, atol=lm_atol, verbose=verbose)
        sol = optx.least_squares(
            residuals, solver, p0, args=data, max_steps=max_steps_lm, throw=False
        )
        # The solver's state holds the residuals and the linearisation at the last
        # accepted point, which is sol.value: no extra solve for the covariance.
        f_info = sol.state.f_info
        return (
            jnp.sum(residuals(p0, data) ** 2),  # at the start, for rms_start_m
            sol.value,
            sol.result,
            sol.stats["num_steps"],
            f_info.residual,
            f_info.jac.as_matrix(),
        )

    return solve


# Progress from inside jit: optimistix calls the solver's verbose hook at each LM
# step; the hook passes the step through jax.debug.callback.  At step 0 optimistix
# reports the loss at the starting point ("this step"), afterwards that of the last
# accepted step.
def _lm_verbose(show, n_residuals, **kwargs):
    jax.debug.callback(
        functools.partial(_report_step, show, n_residuals),
        kwargs["num_steps"][1],
        kwargs["accepted_steps"][1],
        kwargs["loss_this_step"][1],
        kwargs["loss_last_accepted_step"][1],
    )


def _report_step(show, n_residuals, step, accepted, loss_this, loss_accepted):
    step = int(step)
    loss = float(loss_this if step == 0 else loss_accepted)
    show(step, int(accepted), math.sqrt(2 * loss / n_residuals))


def _print_step(step, accepted, rms):
    """``progress=True``: one line per LM step on stderr (a fixed function, so that
    the compiled solve is reused from one fit to the next)."""
    print(f"fit: LM step {step} ({accepted} accepted): RMS {rms:.4g} m", file=sys.stderr,
          flush=True)  # fmt: skip


def _status_string(result) -> str:
    for name in ("successful", "nonlinear_max_steps_reached", "nonlinear_divergence", "nonfinite"):
        if bool(result == getattr(optx.RESULTS, name)):
            return name
    return optx.RESULTS[result] or "failed"


# ------------------------------------------------------------------- uncertainty


def _covariance(J: np.ndarray, ssr: float, rcond: float):
    """``(cov, s², non_identifiable)`` from the Jacobian J (n × m) by SVD."""
    n, m = J.shape
    s2 = ssr / (n - m)
    U, sv, Vt = np.linalg.svd(J, full_matrices=False)
    keep = sv > rcond * sv[0] if sv.size and sv[0] > 0 else np.zeros_like(sv, bool)
    inv = np.where(keep, 1.0 / np.where(keep, sv, 1.0) ** 2, 0.0)
    cov = s2 * (Vt.T * inv) @ Vt
    null = [(float(sv[i] / sv[0]) if sv[0] > 0 else 0.0, Vt[i]) for i in np.flatnonzero(~keep)]
    return cov, s2, null


def _correlation(cov: np.ndarray) -> np.ndarray:
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(sd, sd)
    return np.where(np.outer(sd, sd) > 0, corr, np.nan)


# ------------------------------------------------------------------------- fit


def _pack(flights, n_markers: int) -> _Flights:
    """The flights as padded NumPy arrays (:class:`_Flights`)."""
    per = []
    for data in flights:
        times, t_index = np.unique(data.times, return_inverse=True)
        if times.shape[0] < 2:
            raise ValueError("each flight needs samples at two or more times")
        if data.marker.size and (data.marker.min() < 0 or data.marker.max() >= n_markers):
            raise ValueError(f"marker indices must lie in 0 to {n_markers - 1}")
        per.append((times, t_index, data))
    T = max(p[0].shape[0] for p in per)
    R = max(len(p[2]) for p in per)
    out = {k: [] for k in _Flights._fields}
    for times, t_index, data in per:
        ts = times - times[0]
        out["ts"].append(np.concatenate([ts, np.full(T - ts.shape[0], ts[-1])]))
        out["t_end"].append(ts[-1])
        pad = R - len(data)
        out["t_index"].append(np.concatenate([t_index, np.zeros(pad, int)]))
        out["m_index"].append(np.concatenate([data.marker, np.zeros(pad, int)]))
        out["measured"].append(np.concatenate([data.xyz, np.zeros((pad, 3))]))
        out["weight"].append(np.concatenate([np.ones(len(data)), np.zeros(pad)]))
    return _Flights(**{k: np.stack(v) for k, v in out.items()})


@dataclasses.dataclass(frozen=True)
class _Problem:
    """A checked fit problem (:func:`_build`): the data, the model and the start."""

    free: tuple[str, ...]
    start_coefficients: Coefficients
    flights: _Flights  # NumPy, for the statistics
    data: tuple[_Flights, _Shared]  # JAX arrays, the solve's arguments
    p0: tuple[jax.Array, jax.Array]  # scaled start: (coefficients, states (n_f, 12))
    c_scale: np.ndarray
    t0s: list[float]
    n_rows: list[int]  # rows of each flight's MarkerData
    n_residuals: int
    n_parameters: int
    dtype: np.dtype

    @property
    def n_flights(self) -> int:
        return len(self.t0s)


def _build(
    flights, markers, start_coefficients: Coefficients, free, disc, environment, initial_states
) -> _Problem:
    """Checks the inputs of :func:`fit` and packs them into a :class:`_Problem`."""
    if isinstance(flights, MarkerData):
        flights = [flights]
    flights = list(flights)
    if not flights:
        raise ValueError("fit needs at least one flight")
    m = check_markers(markers)
    known = start_coefficients.parameter_names  # ALL_COEFFICIENT_NAMES, or a table disc's
    free = known if free == "all" else tuple(free)
    unknown = [n for n in free if n not in known]
    if unknown:
        raise ValueError(
            f"unknown coefficient(s) {', '.join(unknown)}; expected {', '.join(known)}"
        )
    if len(set(free)) != len(free):
        raise ValueError("free coefficients must not repeat")
    disc = Disc() if disc is None else disc
    environment = Environment() if environment is None else environment
    dtype = jnp.result_type(float)
    n_f = len(flights)

    if initial_states is None:
        estimates = [estimate_initial_state(d, m) for d in flights]
        y0s = np.stack([e[0] for e in estimates])
        t0s = [e[1] for e in estimates]
    else:
        if len(initial_states) != n_f:
            raise ValueError(f"initial_states has {len(initial_states)} entries for {n_f} flights")
        y0s = np.stack(
            [
                np.asarray(s.to_array() if isinstance(s, State) else s, dtype=float)
                for s in initial_states
            ]
        )
        if y0s.shape != (n_f, 12):
            raise ValueError(f"each initial state needs 12 components, got shape {y0s.shape}")
        t0s = [float(np.min(d.times)) for d in flights]

    packed = _pack(flights, m.shape[0])
    n_res = int(packed.weight.sum()) * 3
    n_par = len(free) + 12 * n_f
    if n_res <= n_par:
        raise ValueError(f"{n_res} residuals cannot determine {n_par} unknowns")

    c_scale = _coefficient_scales(start_coefficients, free)
    c0 = np.array([float(getattr(start_coefficients, n)) for n in free])
    to = functools.partial(jnp.asarray, dtype=dtype)
    as_jax = _Flights(
        ts=to(packed.ts), t_end=to(packed.t_end), t_index=jnp.asarray(packed.t_index),
        m_index=jnp.asarray(packed.m_index), measured=to(packed.measured),
        weight=to(packed.weight),
    )  # fmt: skip
    shared = _Shared(
        fixed=jax.tree.map(to, start_coefficients), c_scale=to(c_scale),
        s_scale=to(_STATE_SCALE), markers=to(m), disc=jax.tree.map(to, disc),
        environment=jax.tree.map(to, environment),
    )  # fmt: skip
    return _Problem(
        free=free,
        start_coefficients=start_coefficients,
        flights=packed,
        data=(as_jax, shared),
        p0=(to(c0 / c_scale).reshape(len(free)), to(y0s / _STATE_SCALE)),
        c_scale=c_scale,
        t0s=t0s,
        n_rows=[len(d) for d in flights],
        n_residuals=n_res,
        n_parameters=n_par,
        dtype=dtype,
    )


class _Solution(NamedTuple):
    """The end of the LM solve (:func:`_solve`), as NumPy where the statistics need it."""

    start_ss: float  # sum of squared residuals at the start [m²]
    p: tuple  # the scaled unknowns at the end
    status: str
    steps: int
    residuals: np.ndarray  # at the end, flat (with the padding rows)
    jacobian: np.ndarray  # at the end, scaled units (with the padding rows)


def _solve(
    problem: _Problem, settings: SolveSettings, show, lm_rtol, lm_atol, max_steps_lm
) -> _Solution:
    """The compiled LM solve of ``problem``, reporting each step to ``show``."""
    solve = _solver(problem.free, settings, show, problem.n_residuals if show is not None else 0)
    lm = (float(lm_rtol), float(lm_atol), int(max_steps_lm))
    if show is None:
        # Through the store of traced programs when the command line set one up
        # (_exported.py): a later `frisbee fit --quiet` runs the solve without tracing
        # it (3 s of a warm run).  A solve that reports its steps calls back to the
        # host from inside its loop, which no stored program can hold: traced each time.
        out = jax.tree.structure((0, problem.p0, optx.RESULTS.successful, 0, 0, 0))
        start_ss, p, result, steps, r, J = _exported.call(
            "fit.solve", lambda p0, data: solve(p0, data, *lm), (problem.p0, problem.data),
            (problem.free, settings, lm), out,
        )  # fmt: skip
    else:
        start_ss, p, result, steps, r, J = solve(problem.p0, problem.data, *lm)
    r, J = np.asarray(r), np.asarray(J)
    jax.effects_barrier()  # every step reported before the summary
    return _Solution(float(start_ss), p, _status_string(result), int(steps), r, J)


def _statistics(
    problem: _Problem, solution: _Solution, rcond: float, start_time: float
) -> FitResult:
    """The :class:`FitResult` of a solve: the values, the first-order covariance and
    the residuals per flight."""
    free, n_f = problem.free, problem.n_flights
    n_res, n_par = problem.n_residuals, problem.n_parameters
    weight, c_scale = problem.flights.weight, problem.c_scale
    # Keep the real rows of the Jacobian (scaled units); padding rows are zero.
    rows = np.repeat(weight.reshape(-1) > 0, 3)
    r = solution.residuals.reshape(n_f, -1, 3)
    J = solution.jacobian[rows]
    n_c = len(free)
    ssr = float(np.sum(r**2))
    if np.all(np.isfinite(J)) and math.isfinite(ssr):
        cov_scaled, s2, null = _covariance(J, ssr, rcond)
    else:  # a failed simulation at the end point: no uncertainty to report
        cov_scaled, s2, null = np.full((n_par, n_par), np.nan), math.nan, []
    scale = np.concatenate([c_scale, np.tile(_STATE_SCALE, n_f)])
    cov = cov_scaled * np.outer(scale, scale)
    std = np.sqrt(np.clip(np.diag(cov), 0.0, None))

    p = solution.p
    pc, ps = np.asarray(p[0]) * c_scale, np.asarray(p[1]) * _STATE_SCALE
    names = list(free) + [f"flight{k}.{s}" for k in range(n_f) for s in STATE_NAMES]
    coefficients = eqx.tree_at(
        lambda c: tuple(getattr(c, n) for n in free),
        problem.start_coefficients,
        tuple(jnp.asarray(v, problem.dtype) for v in pc),
    )
    corr = _correlation(cov[:n_c, :n_c])
    per_flight_ss = np.sum(r**2, axis=(1, 2))
    per_flight_n = weight.sum(axis=1) * 3
    return FitResult(
        coefficients=coefficients,
        values=pc,
        std_errors=std[:n_c],
        correlation=corr,
        initial_states=State.from_array(ps),
        initial_state_std_errors=State.from_array(std[n_c:].reshape(n_f, 12)),
        t0=np.array([float(t) for t in problem.t0s]),
        rms_m=np.asarray(math.sqrt(ssr / n_res)),
        rms_per_flight_m=np.array(
            [math.sqrt(float(a) / b) for a, b in zip(per_flight_ss, per_flight_n, strict=True)]
        ),
        rms_start_m=np.asarray(math.sqrt(solution.start_ss / n_res)),
        sigma_m=np.asarray(math.sqrt(s2)),
        simulation_ok=np.array([bool(np.all(np.isfinite(r[k]))) for k in range(n_f)]),
        null_singular_values=np.array([rel for rel, _ in null], dtype=float),
        null_directions=np.array([v for _, v in null], dtype=float).reshape(-1, n_par),
        residuals=[r[k, : problem.n_rows[k]] for k in range(n_f)],
        free=free,
        unknowns=tuple(names),
        n_residuals=n_res,
        n_parameters=n_par,
        status=solution.status,
        lm_steps=solution.steps,
        seconds=time.perf_counter() - start_time,
    )


def fit(
    flights,
    markers,
    start_coefficients: Coefficients,
    *,
    free=COEFFICIENT_NAMES,
    disc: Disc | None = None,
    environment: Environment | None = None,
    initial_states=None,
    settings: SolveSettings | None = None,
    max_steps_lm: int = 100,
    lm_rtol: float = 1e-8,
    lm_atol: float = 1e-10,
    rcond: float = 1e-10,
    progress=False,
    **overrides,
) -> FitResult:
    """Fits shared coefficients and per-flight initial states to marker tracks.

    Args:
        flights: one :class:`~frisbee_jax.markers.MarkerData` or a sequence of them.
        markers: body-frame marker positions [m], shape (n_markers, 3).
        start_coefficients: the starting guess; coefficients not in ``free`` keep
            these values, and its static options define the model.
        free: names of the coefficients to estimate (from the start coefficients'
            ``parameter_names``: :data:`~frisbee_jax.aerodynamics.ALL_COEFFICIENT_NAMES`, or for a
            table disc :data:`~frisbee_jax.tables.TABLE_PARAMETER_NAMES`, its table scales
            and rate terms), or ``"all"``; default the paper's eight.
        disc, environment: the model (``None``: Table 2 defaults).
        initial_states: per flight, a starting state (:class:`State` or 12-vector)
            at its first time; default :func:`estimate_initial_state`.
        settings: the solver settings (default :data:`~frisbee_jax.settings.ACCURATE`);
            the fit always differentiates in forward mode (``adjoint="forward"``).
        max_steps_lm: Levenberg–Marquardt step budget.
        lm_rtol, lm_atol: LM termination: both the scaled unknowns and the
            residuals [m] change by less than ``atol + rtol |value|``.
        rcond: relative singular value below which a direction is non-identifiable.
        progress: ``False`` (the default) for silence; ``True`` for a line on
            stderr per Levenberg–Marquardt step; or a callable ``progress(step,
            accepted_steps, rms_m)`` called at each step (from inside the compiled
            solve: a new callable compiles the solve anew, so pass the same one to
            fits of the same shapes).

    Returns:
        A :class:`FitResult`.

    Raises:
        ValueError: for unknown or repeated free names, no flights, bad markers,
            a flight with fewer than two times, wrong initial states, or fewer
            residuals than unknowns.
    """
    start_time = time.perf_counter()
    problem = _build(flights, markers, start_coefficients, free, disc, environment, initial_states)
    settings, _ = resolve_settings(settings, ACCURATE, **overrides)
    settings = settings.replace(adjoint="forward", dt=None)
    show = _print_step if progress is True else (progress or None)
    if show is not None and not callable(show):
        raise ValueError(f"progress must be a bool or a callable, got {progress!r}")
    if progress is True:
        print(
            f"fit: {problem.n_flights} flight(s), {len(problem.free)} coefficient(s) and "
            f"{12 * problem.n_flights} state components from {problem.n_residuals} residuals",
            file=sys.stderr,
            flush=True,
        )
    solution = _solve(problem, settings, show, lm_rtol, lm_atol, max_steps_lm)
    result = _statistics(problem, solution, rcond, start_time)
    if progress is True:
        print(
            f"fit: {result.status} after {result.lm_steps} LM steps; RMS {result.rms_m:.4g} m "
            f"(start {result.rms_start_m:.4g} m)",
            file=sys.stderr,
            flush=True,
        )
    return result


def perturbed(coefficients, free, fraction: float):
    """``coefficients`` with the ``free`` ones times 1 + ``fraction``, 1 − ``fraction``,
    1 + ``fraction``, … in turn (a start off the true values, for a fit of synthetic
    data); ``coefficients`` itself when ``fraction`` is 0."""
    changes = {
        name: float(getattr(coefficients, name)) * (1 + fraction * (-1) ** i)
        for i, name in enumerate(free)
    }
    return dataclasses.replace(coefficients, **changes) if fraction else coefficients
