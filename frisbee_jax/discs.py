"""Named disc presets and the disc/coefficients file format.

A preset is a coefficient set with the disc it belongs to and where it comes
from.  ``ultrastar`` is the default disc for everything that is not a
reproduction of the paper: Hummel's 2003 short-flight model, exactly as her
thesis code computes it (``design/aerodynamics.md`` §4).

Two file formats.  The **disc file** (:func:`load_disc`, ``--disc PATH.json``) is a
whole disc: ``{"name", "source", "disc": {...}, "aero": {...}, "rates": ...}`` for a
table disc (:class:`~frisbee_jax.TableCoefficients`; the format is documented in
:func:`disc_from_dict` and ``design/aerodynamics.md`` §6), or ``{"name", "source",
"disc": {...}, "coefficients": {...}}`` for a linear disc; :func:`disc_to_json`
writes either, and ``frisbee discs --json`` writes every preset in it.

The **coefficients file** (:func:`load_coefficients`, the older form): either
exactly the paper's eight keys ``C_lo C_la C_do C_da C_Ma C_Ma_dot C_Rg C_Nr``
(optionally ``spin_scale``; the
general terms are then zero), or the full general set: those eight plus
``C_M0 C_Rp C_Mq`` and optionally the options ``spin_scale``, ``spin_down``,
``drag_min``, ``magnus_rate``, ``damping_scale``.  Anything else is an error
naming the missing or unknown keys.  A file holds coefficients only: its disc is
the paper's Table 2 disc.
"""

import dataclasses
import json
import math
import textwrap
from pathlib import Path

from ._checks import Inputs, check_inputs
from ._text import SUMMARY_WIDTH, fill
from .aerodynamics import (
    ALL_COEFFICIENT_NAMES,
    COEFFICIENT_NAMES,
    GENERAL_COEFFICIENT_NAMES,
    OPTIONS,
    Coefficients,
)
from .parameters import Disc
from .presets import COEFFICIENT_SETS, paper_flight
from .tables import RATE_NAMES, RollTable, TableCoefficients

__all__ = [
    "DiscPreset",
    "DISC_PRESETS",
    "DEFAULT_DISC",
    "disc_preset",
    "load_coefficients",
    "coefficients_to_json",
    "coefficients_from_dict",
    "load_disc",
    "disc_from_dict",
    "disc_to_json",
    "ModelChoice",
    "UnknownModel",
    "choose_model",
    "load_disc_spec",
]

DEFAULT_DISC = "ultrastar"
"""The default disc for everything that is not a paper reproduction."""


@dataclasses.dataclass(frozen=True)
class DiscPreset:
    """A named coefficient set.

    Attributes:
        name: registry name.
        coefficients: the aerodynamic model: :class:`Coefficients` (linear, our
            z-up conventions) or :class:`~frisbee_jax.TableCoefficients` (tables).
        disc: mass properties and size [SI].
        source: where the numbers come from.
        notes: caveats (hypotheses, sign mappings, units).
    """

    name: str
    coefficients: Coefficients | TableCoefficients
    disc: Disc
    source: str
    notes: str = ""

    def summary_lines(self, width: int = 92) -> list[str]:
        """The preset as ``frisbee discs`` lists it: its name, source and notes, its
        coefficients and options (a linear disc) or tables and rate terms (a table
        disc), and its mass properties, as lines of at most ``width`` characters."""
        c, d = self.coefficients, self.disc

        def fill(label: str, text: str) -> str:
            indent = " " * len(label)
            return textwrap.fill(text, width, initial_indent=label, subsequent_indent=indent,
                                 break_on_hyphens=False)  # fmt: skip

        def values(names) -> str:
            return "  ".join(f"{n} {float(getattr(c, n)):.6g}" for n in names)

        lines = [self.name, fill("  source        ", self.source)]
        if self.notes:
            lines.append(fill("  notes         ", self.notes))
        if isinstance(c, TableCoefficients):
            deg = [round(math.degrees(a), 6) for a in c.alpha]
            lines += [
                f"  tables        C_L C_D C_M at {len(deg)} angles, {deg[0]:g}...{deg[-1]:g} deg",
                f"  rates         {values(RATE_NAMES)}",
            ]
            roll = c.roll_table
            if roll is not None:
                lines.append(
                    f"                C_R(alpha, J) at {len(roll.alpha)} angles "
                    f"({math.degrees(roll.alpha[0]):g}...{math.degrees(roll.alpha[-1]):g} deg) "
                    f"x {len(roll.advance_ratio)} advance ratios (0...{roll.advance_ratio[-1]:g})"
                )
        else:
            options = "  ".join(f"{n} {v}" for n, v in c.options().items())
            lines += [
                f"  coefficients  {values(COEFFICIENT_NAMES[:4])}",
                f"                {values(COEFFICIENT_NAMES[4:])}",
                f"                {values(GENERAL_COEFFICIENT_NAMES)}",
                f"  options       {options}",
            ]
        lines.append(
            f"  disc          m {float(d.mass):g} kg, I_a {float(d.I_axial):g} kg m^2, "
            f"I_d {float(d.I_diametral):g} kg m^2, d {float(d.diameter):g} m, "
            f"A {float(d.area):g} m^2"
        )
        return lines


# Hummel (2003), UC Davis MS thesis "Frisbee flight simulation and throw
# biomechanics": Appendix A (simulate_flight.m) and Appendix B (discfltEOM.m),
# as reproduced in the public repository tomjmanuel/FrisbeeSim, files
# simulate_flight_hummel.m and discfltEOM.m.  Every number below is from there:
#
#   simulate_flight_hummel.m, "THE seven COEFFICIENTS estimated from three flights":
#     CLo 0.3331, CLa 1.9124, CDo 0.1769, CDa 0.685, CMo -0.0821, CMa 0.4338,
#     CRr 0.00171 ("for nondimensionalization = sqrt(d/g)");
#   "THE THREE ESTIMATED COEFFICIENTS":
#     CMq -0.005, CRp -0.0055, CNr 0.0000071   "short (three) flights"
#     CMq -1.44E-02, CRp -1.25E-02, CNr -3.41E-05   "long flight f2302";
#   the disc and air: m 0.175, g 9.7935, A 0.057, d = 2*sqrt(A/pi), rho 1.23,
#     Ia 0.002352, Id 0.001219.
#
# The thesis works in z-down axes (x forward, y right); discfltEOM.m's moments are
#   roll  Adp*d*(sqrt(d/g)*CRr*r + CRp*p)  about the in-plane velocity direction,
#   pitch Adp*d*(CMo + CMa*alpha + CMq*q)  about ulat = c3 x uvp (to the right),
#   spin  CNr*r                            about c3 (down), in N m,
# with the raw rates p, q, r [rad/s] about those axes.  The mapping into our z-up
# frames is design/aerodynamics.md §4: pitching moments, pitch rates and the spin
# change sign (ulat = -d2, c3 = -b3, r = -omega3); the roll axis does not.
_THESIS_SEVEN = {"CLo": 0.3331, "CLa": 1.9124, "CDo": 0.1769, "CDa": 0.685,
                 "CMo": -0.0821, "CMa": 0.4338, "CRr": 0.00171}  # fmt: skip
_THESIS_DAMPING = {
    "short": {"CMq": -0.005, "CRp": -0.0055, "CNr": 0.0000071},
    "f2302": {"CMq": -1.44e-2, "CRp": -1.25e-2, "CNr": -3.41e-5},
}
_THESIS_AREA = 0.057  # [m^2]


def _thesis_disc() -> Disc:
    """The disc of Hummel's thesis code: m 0.175 kg, I_a 0.002352 kg m², I_d
    0.001219 kg m², A 0.057 m², d = 2 sqrt(A/π) = 0.2694 m."""
    return Disc(
        mass=0.175,
        I_axial=0.002352,
        I_diametral=0.001219,
        diameter=2.0 * math.sqrt(_THESIS_AREA / math.pi),
        area=_THESIS_AREA,
    )


def _thesis_coefficients(damping: str = "short") -> Coefficients:
    """Hummel's 2003 linear model in our frames, with the damping set ``damping``
    (``"short"``: the three short flights; ``"f2302"``: the long flight)."""
    t, k = _THESIS_SEVEN, _THESIS_DAMPING[damping]
    return Coefficients(
        C_lo=t["CLo"],
        C_la=t["CLa"],
        C_do=t["CDo"],
        C_da=t["CDa"],
        C_Ma=-t["CMa"],  # pitch about ulat = -d2: sign flips (our M2 nose-down)
        C_Ma_dot=0.0,  # the thesis has the separate dampings CRp, CMq instead
        C_Rg=-t["CRr"],  # CRr sqrt(d/g) r with r = -omega3 -> C_Rg sqrt(d/g) omega3
        C_Nr=-k["CNr"],  # CNr r c3 = CNr omega3 b3; ours is -C_Nr omega3 b3
        C_M0=-t["CMo"],  # as C_Ma
        C_Rp=-k["CRp"],  # roll axis unchanged; ours is -C_Rp p_d
        C_Mq=-k["CMq"],  # CMq q ulat = CMq (-q_d)(-d2) = CMq q_d d2; ours -C_Mq q_d d2
        spin_scale="sqrt(d/g)",  # the CRr term's sqrt(d/g)
        spin_down="paper",  # M3 = -C_Nr omega3 in N m, no dynamic pressure
        drag_min="zero_lift",  # CD = CDo + CDa (alpha - alphaeq)^2, alphaeq = -CLo/CLa
        magnus_rate="omega3",  # omegaspin = fd*st + gd
        damping_scale="none",  # CRp, CMq act on the rates in rad/s
    )


_THESIS_SOURCE = (
    "Hummel (2003), UC Davis MS thesis 'Frisbee flight simulation and throw "
    "biomechanics', Appendix A simulate_flight.m and Appendix B discfltEOM.m as "
    "reproduced in the public repository tomjmanuel/FrisbeeSim (files "
    "simulate_flight_hummel.m, discfltEOM.m): the thesis' equations, the seven "
    "coefficients 'estimated from three flights' (CLo 0.3331, CLa 1.9124, CDo "
    "0.1769, CDa 0.685, CMo -0.0821, CMa 0.4338, CRr 0.00171), "
)
_THESIS_DISC_SOURCE = (
    "; its disc (m 0.175 kg, Ia 0.002352, Id 0.001219 kg m^2, A 0.057 m^2, "
    "d = 2 sqrt(A/pi)) and air (rho 1.23 kg/m^3, g 9.7935 m/s^2, the default "
    "Environment)"
)


# Potts & Crowther (2002), "Frisbee aerodynamics", AIAA 2002-3150: their wind-tunnel
# data as Hummel's thesis tabulates them for its simulations (Appendix A
# simulate_flight.m, "THE seven COEFFICIENTS from Potts and Crowther (2002)", as
# reproduced in tomjmanuel/FrisbeeSim, simulate_flight_hummel.m).  [deg, value]:
_PC_CL = ((-10, -0.2250), (-3, 0.0), (0, 0.150), (5, 0.4500), (10, 0.7250), (15, 0.9750),
          (20, 1.2000), (25, 1.4500), (30, 1.6750))  # fmt: skip
_PC_CD = ((-10, 0.1500), (-3, 0.0800), (0, 0.1000), (5, 0.1500), (10, 0.2600), (15, 0.3900),
          (20, 0.5700), (25, 0.7500), (30, 0.9200))  # fmt: skip
_PC_CM = ((-10, -0.0380), (-5, -0.0220), (-3, -0.0140), (0, -0.0060), (3, -0.0060),
          (6, -0.0020), (9, 0.0), (12, 0.0100), (15, 0.0220), (20, 0.0440), (23, 0.0600),
          (26, 0.0840), (30, 0.1100))  # fmt: skip
# One alpha grid holds all three tables (the file format): the union of the two
# grids above.  At a node where a coefficient was not measured, its value is the
# thesis's own interpolant there (MATLAB interp1(..., 'spline'), a not-a-knot cubic
# spline through that coefficient's data), rounded to 1e-6; tests/test_tables.py
# recomputes each one.
_PC_UNION_DEG = (-10, -5, -3, 0, 3, 5, 6, 9, 10, 12, 15, 20, 23, 25, 26, 30)
_PC_SAMPLED = {
    "C_L": {-5: -0.081704, 3: 0.32843, 6: 0.508153, 9: 0.672386, 12: 0.828416,
            23: 1.348466, 26: 1.499591},
    "C_D": {-5: 0.076228, 3: 0.124364, 6: 0.167868, 9: 0.23564, 12: 0.308284,
            23: 0.679666, 26: 0.784534},
    "C_M": {5: -0.003328, 10: 0.002478, 25: 0.075522},
}  # fmt: skip
# Beyond the data (|alpha| >= 50 deg) the flow is taken as fully separated and the
# disc as a flat circular plate: a force normal to its plane of the plate's measured
# normal drag, C_N = 1.17 (Hoerner, Fluid-Dynamic Drag, 1965, ch. 3: a circular disc
# normal to the flow), through its centre:
#   C_L = C_N sgn(alpha) cos(alpha),  C_D = C_N |sin(alpha)|,  C_M = 0.
# The spline joins it to the data across 30...50 deg and -10...-50 deg (the stall,
# neither measured nor modelled).  design/aerodynamics.md §7.
_FLAT_PLATE_CN = 1.17
_PC_EXTENSION_DEG = (50, 60, 70, 80, 90)
# The thesis's spin roll-moment table CRr_data(alpha, AdvR) (Potts & Crowther's
# spinning-disc data; same file), rows listed for AdvR = 2, 1.04, 0.69, 0.35, 0.17,
# 0 at the 22 angles CRr_deg = -5...15 (steps of 1) and 30 deg.
_PC_CRR_DEG = (*range(-5, 16), 30)
_PC_CRR_ADVR = (2.0, 1.04, 0.69, 0.35, 0.17, 0.0)
_PC_CRR = (
    (-0.0172, -0.0192, -0.018, -0.0192, -0.018, -0.0172, -0.0172, -0.0168, -0.0188, -0.0164,
     -0.0136, -0.01, -0.0104, -0.0108, -0.0084, -0.008, -0.008, -0.006, -0.0048, -0.0064,
     -0.008, -0.003),
    (-0.0112, -0.0132, -0.012, -0.0132, -0.012, -0.0112, -0.0112, -0.0108, -0.0128, -0.0104,
     -0.0096, -0.0068, -0.0072, -0.0076, -0.0052, -0.0048, -0.0048, -0.0028, -0.0032,
     -0.0048, -0.0064, -0.003),
    (-0.0056, -0.0064, -0.0064, -0.0068, -0.0064, -0.0064, -0.0052, -0.0064, -0.0028,
     -0.0028, -0.004, -0.002, -0.004, -0.002, -0.0016, 0, 0, 0, 0, -0.002, -0.0048, -0.003),
    (-0.0012, -0.0016, -0.0004, -0.0028, -0.0016, -0.0016, -0.0004, 0.0004, 0.0004, 0.0008,
     0.0004, 0.0008, 0.0012, 0.0008, 0.002, 0.0028, 0.0032, 0.0024, 0.0028, 0.0004, -0.0012,
     -0.003),
    (-0.0012, -0.0012, -0.0016, -0.0016, -0.0012, -0.0004, 0.0004, 0.0008, 0.0008, 0.0016,
     0.0004, 0.002, 0.0004, 0.0016, 0.002, 0.002, 0.002, 0.0012, 0.0012, 0, -0.0012, -0.003),
    (-0.0012, -0.0012, -0.0004, -0.0008, -0.0008, -0.0008, 0.0004, 0.0004, 0.0004, 0.0008,
     0.0004, 0.0008, -0.0004, 0, 0, 0.0004, 0, 0, 0.0004, -0.002, -0.0012, -0.003),
)  # fmt: skip


def _flat_plate(alpha_deg: float) -> tuple[float, float, float]:
    """(C_L, C_D, C_M) of the flat-plate extension at ``alpha_deg``."""
    a = math.radians(alpha_deg)
    return (
        _FLAT_PLATE_CN * math.copysign(math.cos(a), a),
        _FLAT_PLATE_CN * abs(math.sin(a)),
        0.0,
    )


def _potts_crowther_tables() -> tuple[list[float], dict[str, list[float]]]:
    """The alpha grid [deg] and the three tables of the ``potts-crowther`` preset."""
    measured = {"C_L": dict(_PC_CL), "C_D": dict(_PC_CD), "C_M": dict(_PC_CM)}
    alpha = [-a for a in reversed(_PC_EXTENSION_DEG)] + list(_PC_UNION_DEG)
    alpha += list(_PC_EXTENSION_DEG)
    tables = {name: [] for name in ("C_L", "C_D", "C_M")}
    for a in alpha:
        plate = _flat_plate(a)
        for k, name in enumerate(tables):
            if a in _PC_UNION_DEG:
                value = measured[name].get(a, _PC_SAMPLED[name].get(a))
            else:
                value = plate[k]
            tables[name].append(float(value))
    return [float(a) for a in alpha], tables


def _potts_crowther_roll_table() -> RollTable:
    """The thesis's CRr_data as a :class:`RollTable` (advance ratios ascending)."""
    order = sorted(range(len(_PC_CRR_ADVR)), key=lambda j: _PC_CRR_ADVR[j])
    return RollTable(
        alpha=[math.radians(a) for a in _PC_CRR_DEG],
        advance_ratio=[_PC_CRR_ADVR[j] for j in order],
        C_R=[[_PC_CRR[j][i] for j in order] for i in range(len(_PC_CRR_DEG))],
    )


def _potts_crowther() -> TableCoefficients:
    alpha, tables = _potts_crowther_tables()
    k = _THESIS_DAMPING["f2302"]
    return TableCoefficients(
        alpha=[math.radians(a) for a in alpha],
        **tables,
        C_Rr=0.0,  # the table C_R(alpha, J) replaces the constant CRr (CoefUsed = 2)
        C_Rp=k["CRp"],
        C_Mq=k["CMq"],
        C_Nr=k["CNr"],
        roll_table=_potts_crowther_roll_table(),
    )


_PC_SOURCE = (
    "Potts & Crowther (2002), 'Frisbee aerodynamics', AIAA 2002-3150: the wind-tunnel "
    "C_L, C_D, C_M (-10...30 deg) and the spin roll moment C_R(alpha, J) as tabulated in "
    "Hummel (2003), UC Davis MS thesis, Appendix A simulate_flight.m (CoefUsed = 2), "
    "reproduced in tomjmanuel/FrisbeeSim; the thesis's long-flight dampings (CRp "
    "-1.25E-02, CMq -1.44E-02, CNr -3.41E-05, the file's active set), disc and air.  "
    "Beyond the data (|alpha| >= 50 deg) a flat circular plate, C_N = 1.17 (Hoerner "
    "1965), C_M = 0, joined by the spline across the stall"
)


def _registry() -> dict[str, DiscPreset]:
    presets = {}
    for flight in ("fssh3", "bffl8"):
        f = paper_flight(flight)
        presets[f"paper-{flight}"] = DiscPreset(
            f"paper-{flight}",
            f.table1,
            Disc(),
            f"Hubbard & Hummel, Simulation of Frisbee Flight, Table 1 row {flight} "
            "(as printed) with the Table 2 disc",
            "cannot reproduce the paper's section 4 (see design/equations.md §8)",
        )
        presets[f"paper-{flight}-reconstructed"] = DiscPreset(
            f"paper-{flight}-reconstructed",
            f.reconstructed,
            Disc(),
            f"reconstruction of Table 1 row {flight} from the paper's section 4",
            "HYPOTHESIS: "
            + ("C_lo sign flipped" if flight == "fssh3" else "lift and drag pairs transposed")
            + ", sigma = sqrt(d/g) in the C_Rg term; nothing confirms it beyond the fit",
        )
    presets["ultrastar"] = DiscPreset(
        "ultrastar",
        _thesis_coefficients("short"),
        _thesis_disc(),
        _THESIS_SOURCE + "and its short-flight damping set (CMq -0.005, CRp -0.0055, "
        "CNr 0.0000071)" + _THESIS_DISC_SOURCE,
        "the thesis' short-flight model exactly, mapped from its z-down axes into "
        "ours (design/aerodynamics.md): CRp and CMq on the rates in rad/s, only CRr "
        "on sqrt(d/g) times the spin; spin-down CNr*r in N m; drag minimum at the "
        "zero-lift angle.  The short-flight CNr is positive in the thesis' "
        "convention: it spins the disc up, by 0.3 % per second",
    )
    presets["ultrastar-f2302"] = DiscPreset(
        "ultrastar-f2302",
        _thesis_coefficients("f2302"),
        _thesis_disc(),
        _THESIS_SOURCE + "and its long-flight damping set 'long flight f2302' "
        "(CMq -1.44E-02, CRp -1.25E-02, CNr -3.41E-05)" + _THESIS_DISC_SOURCE,
        "the thesis code's CoefUsed = 1 branch (the seven short-flight "
        "coefficients) with its long-flight dampings; the thesis' own f2302 "
        "simulation uses CoefUsed = 2, Potts and Crowther's tabulated curves, which "
        "this linear model does not represent",
    )
    presets["potts-crowther"] = DiscPreset(
        "potts-crowther",
        _potts_crowther(),
        _thesis_disc(),
        _PC_SOURCE,
        "tabulated: within -10...30 deg the thesis's data; -50...-10 and 30...50 deg are "
        "the spline's bridge to the flat-plate model (extrapolation); the roll table "
        "covers -5...30 deg and 0...2 in advance ratio and is held at its edges beyond "
        "(design/aerodynamics.md §7)",
    )
    return presets


DISC_PRESETS: tuple[str, ...] = (
    "ultrastar",
    "ultrastar-f2302",
    "potts-crowther",
    "paper-fssh3",
    "paper-bffl8",
    "paper-fssh3-reconstructed",
    "paper-bffl8-reconstructed",
)
"""Names of the disc presets."""


def disc_preset(name: str) -> DiscPreset:
    """The preset ``name`` (one of :data:`DISC_PRESETS`).

    Raises:
        ValueError: for an unknown name.

    Example::

        >>> import frisbee_jax as fj
        >>> preset = fj.disc_preset("ultrastar")
        >>> preset.name, float(preset.disc.mass)
        ('ultrastar', 0.175)
        >>> fj.disc_preset("frisbee")
        Traceback (most recent call last):
        ...
        ValueError: unknown disc 'frisbee'; expected one of ...
    """
    if name not in DISC_PRESETS:
        raise ValueError(f"unknown disc {name!r}; expected one of {', '.join(DISC_PRESETS)}")
    return _registry()[name]


def _shown(v) -> str:
    text = json.dumps(v)
    return text if len(text) <= 40 else text[:37] + "..."


def _finite_number(v) -> bool:
    # bool is an int in Python, but `true` is not a coefficient.
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    try:
        return math.isfinite(v)
    except OverflowError:  # an integer too large for a float
        return False


def coefficients_from_dict(data, where: str = "coefficients") -> Coefficients:
    """Builds :class:`Coefficients` from a dict in the file format (module docstring).

    Args:
        data: the parsed JSON object.
        where: how to name the source in error messages.

    Raises:
        ValueError: one line naming the problem: missing or unknown keys, a value
            that is not a finite number, a bad option value.
    """
    if not isinstance(data, dict):
        raise ValueError(f"{where} must hold a JSON object, got {type(data).__name__}")
    general = bool(set(data) & (set(GENERAL_COEFFICIENT_NAMES) | set(OPTIONS) - {"spin_scale"}))
    required = ALL_COEFFICIENT_NAMES if general else COEFFICIENT_NAMES
    allowed = (*required, *(OPTIONS if general else ("spin_scale",)))
    missing = [k for k in required if k not in data]
    if missing:
        kind = "the general set" if general else "the paper's eight coefficients"
        raise ValueError(f"{where} lacks the key(s) {', '.join(missing)} (for {kind})")
    unknown = [k for k in data if k not in allowed]
    if unknown:
        raise ValueError(
            f"{where} has unknown key(s) {', '.join(map(repr, unknown))}; "
            f"expected {', '.join(allowed)}"
        )
    values = {}
    for name in required:
        if not _finite_number(data[name]):
            raise ValueError(f"{where}: {name} must be a finite number, got {_shown(data[name])}")
        values[name] = float(data[name])
    options = {name: data[name] for name in OPTIONS if name in data}
    try:
        return Coefficients(**values, **options)  # which checks the options
    except ValueError as e:
        raise ValueError(f"{where}: {e}") from None


def load_coefficients(path: str | Path) -> Coefficients:
    """Reads a coefficients (disc) file: JSON in the format of the module docstring.

    Raises:
        ValueError: one line naming the problem, for an unreadable file,
            malformed JSON or bad contents.
    """
    from .io import read_json_file  # here: io imports this module

    where = f"coefficients file {str(path)!r}"
    return coefficients_from_dict(read_json_file(path, where), where=where)


def coefficients_to_json(coefficients: Coefficients) -> dict:
    """The file-format dict of ``coefficients`` (the general set, with options)."""
    return {**coefficients.as_dict(), **coefficients.options()}


# ---------------------------------------------------------------- disc files

_DISC_KEYS = ("mass", "diameter", "area", "I_axial", "I_diametral")
_AERO_KEYS = ("alpha_deg", "C_L", "C_D", "C_M")
_ROLL_KEYS = ("alpha_deg", "advance_ratio", "C_R")


def _keys(data, where: str, required, optional=()) -> None:
    """One line for a non-object, a missing key or an unknown key."""
    if not isinstance(data, dict):
        raise ValueError(f"{where} must be a JSON object, got {type(data).__name__}")
    missing = [k for k in required if k not in data]
    if missing:
        raise ValueError(f"{where} lacks the key(s) {', '.join(missing)}")
    unknown = [k for k in data if k not in (*required, *optional)]
    if unknown:
        raise ValueError(
            f"{where} has unknown key(s) {', '.join(map(repr, unknown))}; "
            f"expected {', '.join((*required, *optional))}"
        )


def _number(v, where: str) -> float:
    if not _finite_number(v):
        raise ValueError(f"{where} must be a finite number, got {_shown(v)}")
    return float(v)


def _numbers(v, where: str) -> list[float]:
    if not isinstance(v, list):
        raise ValueError(f"{where} must be a list of numbers, got {_shown(v)}")
    out = []
    for i, x in enumerate(v):
        if not _finite_number(x):
            raise ValueError(f"{where}[{i}] must be a finite number, got {_shown(x)}")
        out.append(float(x))
    return out


def _increasing(values: list[float], where: str) -> None:
    for i in range(1, len(values)):
        if not values[i] > values[i - 1]:
            raise ValueError(
                f"{where} must be strictly increasing, but entry {i} ({values[i]:g}) "
                f"follows {values[i - 1]:g}"
            )


def _disc_from_dict(data, where: str) -> Disc:
    _keys(data, where, ("mass", "diameter", "I_axial", "I_diametral"), ("area",))
    v = {k: _number(data[k], f"{where}: {k}") for k in _DISC_KEYS if k in data}
    v.setdefault("area", math.pi * v["diameter"] ** 2 / 4)
    disc = Disc(**v)
    try:
        check_inputs(Inputs(disc=disc))  # the rules every disc meets
    except ValueError as e:
        raise ValueError(f"{where}: {e}") from None
    return disc


def _roll_table_from_dict(data, where: str) -> RollTable:
    _keys(data, where, _ROLL_KEYS)
    alpha = _numbers(data["alpha_deg"], f"{where}: alpha_deg")
    J = _numbers(data["advance_ratio"], f"{where}: advance_ratio")
    _increasing(alpha, f"{where}: alpha_deg")
    _increasing(J, f"{where}: advance_ratio")
    if not J or J[0] != 0:
        raise ValueError(f"{where}: advance_ratio must start at 0")
    rows = data["C_R"]
    if not isinstance(rows, list) or len(rows) != len(alpha):
        raise ValueError(f"{where}: C_R must be a list of {len(alpha)} rows (one per alpha_deg)")
    values = []
    for i, row in enumerate(rows):
        row = _numbers(row, f"{where}: C_R[{i}]")
        if len(row) != len(J):
            raise ValueError(f"{where}: C_R[{i}] has {len(row)} values for {len(J)} advance ratios")
        values.append(row)
    try:
        return RollTable(alpha=[math.radians(a) for a in alpha], advance_ratio=J, C_R=values)
    except ValueError as e:
        raise ValueError(f"{where}: {e}") from None


def _rates_of_preset(name: str, where: str) -> dict:
    """The rate terms of the preset ``name``, as TableCoefficients fields."""
    if name not in DISC_PRESETS:
        raise ValueError(
            f"{where}: unknown preset {name!r}; expected one of {', '.join(DISC_PRESETS)}"
        )
    c = disc_preset(name).coefficients
    if isinstance(c, TableCoefficients):
        return {**{n: float(getattr(c, n)) for n in RATE_NAMES}, "roll_table": c.roll_table}
    thesis_form = dict(spin_scale="sqrt(d/g)", spin_down="paper", magnus_rate="omega3",
                       damping_scale="none")  # fmt: skip
    if c.options() | thesis_form != c.options() or float(c.C_Ma_dot) != 0:
        raise ValueError(
            f"{where}: preset {name!r} has no rate terms of the thesis's form "
            "(it uses the paper's shared damping or other options)"
        )
    # The thesis's signs (design/aerodynamics.md §4): ours = -thesis for each.
    return {"C_Rr": -float(c.C_Rg), "C_Rp": -float(c.C_Rp), "C_Mq": -float(c.C_Mq),
            "C_Nr": -float(c.C_Nr), "roll_table": None}  # fmt: skip


def _rates_from(data, where: str) -> dict:
    if isinstance(data, str):
        return _rates_of_preset(data, where)
    _keys(data, where, RATE_NAMES, ("C_R_table",))
    out = {n: _number(data[n], f"{where}: {n}") for n in RATE_NAMES}
    table = data.get("C_R_table")
    out["roll_table"] = (
        None if table is None else _roll_table_from_dict(table, f"{where}: C_R_table")
    )
    return out


def disc_from_dict(data, where: str = "disc file") -> DiscPreset:
    """A :class:`DiscPreset` from a disc-file object.

    A **table disc**::

        {"name": "...", "source": "...",
         "disc": {"mass": 0.175, "diameter": 0.211, "area": 0.035,
                  "I_axial": 0.0013, "I_diametral": 0.00066},
         "aero": {"alpha_deg": [-90, ..., 90], "C_L": [...], "C_D": [...], "C_M": [...]},
         "rates": {"C_Rr": 0, "C_Rp": 0, "C_Mq": 0, "C_Nr": 0}}

    SI units; ``area`` is optional (default π d²/4).  ``alpha_deg`` [deg] is strictly
    increasing and covers −90…90; the three lists have its length; the conventions
    are those of :class:`~frisbee_jax.TableCoefficients` (C_M positive nose-up).
    ``rates`` is optional: without it every rate term is zero; ``"rates": "NAME"``
    takes the preset NAME's rate terms; an object names all four of
    :data:`~frisbee_jax.tables.RATE_NAMES` (the thesis's convention) and optionally
    ``"C_R_table": {"alpha_deg", "advance_ratio", "C_R"}`` (a
    :class:`~frisbee_jax.tables.RollTable`, ``C_R[i][j]`` at ``alpha_deg[i]``,
    ``advance_ratio[j]``).  ``notes`` (a string) is optional.

    A **linear disc** has ``"coefficients"`` (a coefficients-file object,
    :func:`coefficients_from_dict`) instead of ``aero`` and ``rates``.

    Raises:
        ValueError: one line naming the problem.
    """
    if not isinstance(data, dict):
        raise ValueError(f"{where} must hold a JSON object, got {type(data).__name__}")
    linear = "coefficients" in data and "aero" not in data
    body = ("coefficients",) if linear else ("aero",)
    _keys(
        data, where, ("name", "source", "disc", *body), ("notes",) if linear else ("rates", "notes")
    )
    for key in ("name", "source", "notes"):
        if key in data and not isinstance(data[key], str):
            raise ValueError(f"{where}: {key} must be a string, got {_shown(data[key])}")
    disc = _disc_from_dict(data["disc"], f"{where}: disc")
    notes = data.get("notes", "")
    if linear:
        c = coefficients_from_dict(data["coefficients"], f"{where}: coefficients")
        return DiscPreset(data["name"], c, disc, data["source"], notes)
    aero = data["aero"]
    _keys(aero, f"{where}: aero", _AERO_KEYS)
    alpha = _numbers(aero["alpha_deg"], f"{where}: aero: alpha_deg")
    _increasing(alpha, f"{where}: aero: alpha_deg")
    tables = {}
    for name in _AERO_KEYS[1:]:
        tables[name] = _numbers(aero[name], f"{where}: aero: {name}")
        if len(tables[name]) != len(alpha):
            raise ValueError(
                f"{where}: aero: {name} has {len(tables[name])} values for "
                f"{len(alpha)} alpha_deg nodes"
            )
    if not alpha or alpha[0] > -90 or alpha[-1] < 90:
        shown = f"{alpha[0]:g}...{alpha[-1]:g}" if alpha else "nothing"
        raise ValueError(f"{where}: aero: alpha_deg must cover -90...90, got {shown}")
    rates = {n: 0.0 for n in RATE_NAMES} | {"roll_table": None}
    if "rates" in data:
        rates = _rates_from(data["rates"], f"{where}: rates")
    try:
        c = TableCoefficients(alpha=[math.radians(a) for a in alpha], **tables, **rates)
    except ValueError as e:
        raise ValueError(f"{where}: {e}") from None
    return DiscPreset(data["name"], c, disc, data["source"], notes)


def load_disc(path: str | Path, name: str | None = None) -> DiscPreset:
    """Reads a disc file (:func:`disc_from_dict`).

    A file of ``frisbee discs --json`` holds several discs keyed by name: pass
    ``name`` to pick one.  A coefficients file (:func:`load_coefficients`' format)
    is read too, with the paper's Table 2 disc.

    Raises:
        ValueError: one line naming the problem.
    """
    from .io import read_json_file  # here: io imports this module

    where = f"disc file {str(path)!r}"
    data = read_json_file(path, where)
    if name is not None:
        if not isinstance(data, dict) or name not in data:
            known = ", ".join(data) if isinstance(data, dict) else "none"
            raise ValueError(f"{where} has no disc {name!r} (it has: {known})")
        return disc_from_dict(data[name], f"{where}, disc {name!r}")
    if isinstance(data, dict) and "disc" not in data and not (set(data) & {"aero", "name"}):
        c = coefficients_from_dict(data, where=where)
        return DiscPreset(Path(path).stem, c, Disc(), f"coefficients file {path}")
    return disc_from_dict(data, where)


def disc_to_json(preset: DiscPreset) -> dict:
    """The disc-file object of ``preset`` (:func:`disc_from_dict` reads it back).

    A table disc's scales are multiplied into its tables."""
    d = preset.disc
    out = {"name": preset.name, "source": preset.source}
    if preset.notes:
        out["notes"] = preset.notes
    out["disc"] = {k: float(getattr(d, k)) for k in _DISC_KEYS}
    c = preset.coefficients
    if not isinstance(c, TableCoefficients):
        out["coefficients"] = coefficients_to_json(c)
        return out
    scale = {n: float(getattr(c, f"{n}_scale")) for n in ("C_L", "C_D", "C_M", "C_R")}
    out["aero"] = {
        "alpha_deg": [math.degrees(a) for a in c.alpha],
        **{n: [v * scale[n] for v in getattr(c, n)] for n in ("C_L", "C_D", "C_M")},
    }
    rates = c.rates()
    if "C_R_table" in rates:
        rates["C_R_table"]["C_R"] = [
            [v * scale["C_R"] for v in r] for r in rates["C_R_table"]["C_R"]
        ]
    out["rates"] = rates
    return out


# ---------------------------------------------------------------------------
# A model named by a disc or coefficients spec (the command line's --disc and
# --coefficients)


class UnknownModel(ValueError):
    """A disc or coefficients spec that names neither a preset nor a file
    (:func:`choose_model`); ``option`` says which of the two (``"disc"`` or
    ``"coefficients"``)."""

    def __init__(self, option: str, message: str):
        super().__init__(message)
        self.option = option


@dataclasses.dataclass(frozen=True)
class ModelChoice:
    """The model that :func:`choose_model` resolves.

    Attributes:
        coefficients: the aerodynamic model.
        disc: mass properties and size.
        label: what was chosen, for a header line (``disc ultrastar``,
            ``coefficients table1 (bffl8 row)``, ``disc from PATH``).
        lines: the summary lines that describe the disc (its source and notes).
    """

    coefficients: Coefficients | TableCoefficients
    disc: Disc
    label: str
    lines: tuple[str, ...] = ()


def _split_disc_spec(spec: str) -> tuple[str, str | None]:
    """``PATH.json:NAME`` -> (PATH.json, NAME); anything else -> (spec, None)."""
    head, sep, name = spec.rpartition(":")
    if sep and head.lower().endswith(".json") and name and not Path(spec).exists():
        return head, name
    return spec, None


def _is_file_spec(spec: str) -> bool:
    """Whether a spec that names no preset means a file (``PATH.json``, or
    ``PATH.json:NAME`` for one disc of a ``frisbee discs --json`` file)."""
    path = Path(_split_disc_spec(spec)[0])
    return path.exists() or path.suffix.lower() == ".json"


def load_disc_spec(spec: str) -> DiscPreset:
    """The disc of a disc-file spec: ``PATH.json``, or ``PATH.json:NAME`` for the
    disc ``NAME`` of a file of several (:func:`load_disc`).

    Raises:
        ValueError: one line naming the problem.
    """
    path, name = _split_disc_spec(spec)
    return load_disc(Path(path), name)


def _source_line(preset: DiscPreset, width: int) -> str:
    return fill("disc         ", f"{preset.name}: {preset.source}", width=width)


def choose_model(
    disc: str | None = None,
    coefficients: str | None = None,
    flight: str = "bffl8",
    flight_mode: bool = False,
    width: int = SUMMARY_WIDTH,
) -> ModelChoice:
    """The coefficients and disc of a disc spec or a coefficients spec (at most one).

    ``disc``: a preset of :data:`DISC_PRESETS` or a disc file (:func:`load_disc_spec`);
    ``coefficients``: a paper set (``table1``, ``reconstructed``: the row of
    ``flight``) or a coefficients file, with the Table 2 disc.  With neither: Table 1
    when ``flight_mode`` (a paper flight), else :data:`DEFAULT_DISC`.  ``width``: of
    the summary lines.

    Raises:
        UnknownModel: a spec that is neither a preset nor a file.
        ValueError: a file that cannot be read (one line naming the problem).
    """
    if disc is None and (coefficients is not None or flight_mode):
        spec = coefficients or "table1"
        if spec in COEFFICIENT_SETS:
            c = paper_flight(flight).coefficients(spec)
            return ModelChoice(c, Disc(), f"coefficients {spec} ({flight} row)")
        if not _is_file_spec(spec):
            raise UnknownModel(
                "coefficients",
                f"{spec!r} is neither {' nor '.join(COEFFICIENT_SETS)} nor an existing JSON file",
            )
        return ModelChoice(load_coefficients(Path(spec)), Disc(), f"coefficients from {spec}")
    spec = DEFAULT_DISC if disc is None else disc
    if spec in DISC_PRESETS:
        preset = disc_preset(spec)
        lines = [_source_line(preset, width)]
        if preset.notes:
            lines.append(fill("disc notes   ", preset.notes, width=width))
        return ModelChoice(preset.coefficients, preset.disc, f"disc {spec}", tuple(lines))
    if not _is_file_spec(spec):
        raise UnknownModel(
            "disc",
            f"unknown disc {spec!r}; expected one of {', '.join(DISC_PRESETS)} or a JSON disc file",
        )
    preset = load_disc_spec(spec)
    return ModelChoice(
        preset.coefficients, preset.disc, f"disc from {spec}", (_source_line(preset, width),)
    )
