"""The paper's data: initial states (Table 3), coefficients (Table 1) and the
section-4 reconstruction.

``table1`` is the paper's Table 1 exactly as printed.  It cannot reproduce the
numbers of the paper's section 4 (bffl8's C_do = 5.07 decelerates the disc at
about 73 m/s²).  ``reconstructed`` is a **hypothesis** that reproduces almost
every section-4 number (``design/conventions.md``, section 7):

* fssh3: C_lo = +0.40 instead of −0.40;
* bffl8: the lift pair and the drag pair transposed
  (C_lo 0.28, C_lα 1.17, C_do 0.077, C_dα 5.07);
* both: the spin rate in the C_Rγ term scaled by σ = sqrt(d/g)
  (``Coefficients.spin_scale = "sqrt(d/g)"``), the nondimensionalisation of
  Hummel's later work.

Nothing confirms it beyond the fit; use ``table1`` when you mean the paper as printed.
"""

import dataclasses

from .aerodynamics import Coefficients
from .state import STATE_NAMES, State

__all__ = [
    "FLIGHTS",
    "COEFFICIENT_SETS",
    "PaperFlight",
    "paper_flight",
    "SECTION4",
    "section4_lines",
]

FLIGHTS: tuple[str, ...] = ("fssh3", "bffl8")
"""The paper's two flights."""

COEFFICIENT_SETS: tuple[str, ...] = ("table1", "reconstructed")
"""Names of the coefficient presets of each flight."""

# Table 3, in the order of STATE_NAMES.
_TABLE3 = {
    "fssh3": (-0.71, -0.52, 1.13, 3.03, -0.45, -2.25, -0.066, -0.34, 3.01, -3.03, -0.76, -8.91),
    "bffl8": (-1.42, -0.40, 0.81, 8.40, -0.15, -1.23, -0.08, -0.25, 4.40, -6.33, 0.37, -37.1),
}
# Table 1: C_lo, C_la, C_do, C_da, C_Ma, C_Ma_dot [s], C_Rg [s], C_Nr [N m s].
_TABLE1 = {
    "fssh3": (-0.40, 1.89, 0.83, 0.83, -0.16, 0.029, 0.012, 0.000074),
    "bffl8": (1.17, 0.28, 5.07, 0.077, 0.22, 0.025, -0.0030, -0.00000025),
}
# Section 4 simulates fssh3 for 0.5 s and bffl8 for 1.0 s, through z = 0.
_DURATION = {"fssh3": 0.5, "bffl8": 1.0}


def _reconstructed(flight: str) -> tuple[float, ...]:
    C_lo, C_la, C_do, C_da, *moments = _TABLE1[flight]
    if flight == "fssh3":
        C_lo = -C_lo
    else:
        C_lo, C_la, C_do, C_da = C_la, C_lo, C_da, C_do
    return (C_lo, C_la, C_do, C_da, *moments)


@dataclasses.dataclass(frozen=True)
class PaperFlight:
    """One of the paper's flights.

    Attributes:
        name: ``"fssh3"`` or ``"bffl8"``.
        state0: release state from Table 3.
        duration: simulated time of section 4 [s] (run with the ground off).
        table1: Table 1 coefficients as printed (σ = 1).
        reconstructed: the section-4 reconstruction (a hypothesis, see the module
            docstring), with ``spin_scale="sqrt(d/g)"``.
    """

    name: str
    state0: State
    duration: float
    table1: Coefficients
    reconstructed: Coefficients

    def coefficients(self, which: str) -> Coefficients:
        """The coefficient preset ``which`` (one of :data:`COEFFICIENT_SETS`)."""
        if which not in COEFFICIENT_SETS:
            expected = ", ".join(COEFFICIENT_SETS)
            raise ValueError(f"unknown coefficient preset {which!r}; expected one of {expected}")
        return getattr(self, which)


def paper_flight(name: str) -> PaperFlight:
    """The paper's flight ``name`` (``"fssh3"`` or ``"bffl8"``).

    Raises:
        ValueError: for an unknown flight name.
    """
    if name not in FLIGHTS:
        raise ValueError(f"unknown flight {name!r}; expected one of {', '.join(FLIGHTS)}")
    return PaperFlight(
        name=name,
        state0=State(*_TABLE3[name]),
        duration=_DURATION[name],
        table1=Coefficients(*_TABLE1[name], spin_scale="none"),
        reconstructed=Coefficients(*_reconstructed(name), spin_scale="sqrt(d/g)"),
    )


SECTION4 = {
    "fssh3": {"x_travel": 1.62, "drop": 1.04, "spin_change": -0.10},
    "bffl8": {
        "x_travel": 6.71,
        "drop": 0.84,
        "spin0": -37.1,
        "spin1": -35.4,
        "phi": 0.29,
        "theta": -0.21,
    },
}
"""The numbers of the paper's section 4 for each flight (a key missing where the paper
gives none): x travel and drop [m], the spin γ' at the start and the end [rad/s] or
its relative change, φ and θ at the end [rad]."""


def section4_flights(n_times: int = 101) -> dict:
    """Each of the paper's flights with each coefficient set as section 4 flies them
    (the ground off, for the flight's duration), on ``n_times`` output times from 0 to
    the end (so that the flights of one set share one compiled solve):
    ``{(flight, set): (y0, trajectory)}``, the input of :func:`section4_lines`."""
    import numpy as np

    from .simulation import output_times, simulate  # here: simulation is heavier

    results = {}
    for which in COEFFICIENT_SETS:
        for name in FLIGHTS:
            flight = paper_flight(name)
            y0 = np.asarray(flight.state0.to_array(), float)
            ts = output_times(flight.duration, flight.duration / (n_times - 1))
            trajectory = simulate(
                y0, flight.coefficients(which), t_end=flight.duration, ts=ts, ground=False
            )
            results[name, which] = (y0, trajectory)
    return results


def _fmt(x, spec: str = ".2f") -> str:
    return "-" if x is None else format(x, spec)


def section4_lines(results, note: str) -> list[str]:
    """The table of ``frisbee demo``: for each flight, the paper's section-4 numbers
    (:data:`SECTION4`), then those of each coefficient set, from ``results``:
    ``{(flight, set): (y0, trajectory)}`` of every flight of :data:`FLIGHTS` and set of
    :data:`COEFFICIENT_SETS` (a :class:`~frisbee_jax.Trajectory` flown from the
    12-state ``y0``); ``note``, the caveat of the reconstruction, ends it."""
    head = (
        f"{'flight':<7}{'coefficients':<16}{'status':<15}{'x travel':>9}{'drop':>7}"
        f"{'spin gamma_dot':>18}{'change':>8}{'phi':>7}{'theta':>7}"
    )
    lines = [head, f"{'':<38}{'[m]':>9}{'[m]':>7}{'[rad/s]':>18}{'':>8}{'[rad]':>7}{'[rad]':>7}"]
    for flight_name in FLIGHTS:
        paper = SECTION4[flight_name]
        s0, s1 = paper.get("spin0"), paper.get("spin1")
        spin = f"{s0:.2f} -> {s1:.2f}" if s0 is not None else "-"
        change = paper.get("spin_change")
        if change is None and s0 is not None:
            change = s1 / s0 - 1
        prefix = "~" if "spin_change" in paper else ""
        lines.append(
            f"{flight_name:<7}{'paper (sec. 4)':<16}{'':<15}"
            f"{_fmt(paper.get('x_travel')):>9}{_fmt(paper.get('drop')):>7}{spin:>18}"
            f"{prefix + _fmt(change, '.1%'):>8}"
            f"{_fmt(paper.get('phi')):>7}{_fmt(paper.get('theta')):>7}"
        )
        for which in COEFFICIENT_SETS:
            y0, trajectory = results[flight_name, which]
            y0 = dict(zip(STATE_NAMES, map(float, y0), strict=True))
            y1 = dict(zip(STATE_NAMES, map(float, trajectory.y_final), strict=True))
            spin = f"{y0['gamma_dot']:.2f} -> {y1['gamma_dot']:.2f}"
            change = y1["gamma_dot"] / y0["gamma_dot"] - 1
            label = which + ("*" if which == "reconstructed" else "")
            lines.append(
                f"{flight_name:<7}{label:<16}{trajectory.status_name:<15}"
                f"{y1['x'] - y0['x']:>9.2f}{y0['z'] - y1['z']:>7.2f}{spin:>18}"
                f"{change:>8.1%}{y1['phi']:>7.2f}{y1['theta']:>7.2f}"
            )
    lines.append(
        "x travel = x(end) - x(0); drop = z(0) - z(end); change = gamma_dot(end)/gamma_dot(0) - 1."
    )
    lines.append("* " + note)
    return lines
