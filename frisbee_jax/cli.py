"""The ``frisbee`` command line: a thin shell over the public API.

Subcommands:

* ``frisbee simulate`` — one throw; prints a summary and optionally writes the
  trajectory (CSV), a JSON summary and a figure;
* ``frisbee demo`` — the paper's two flights with both coefficient presets,
  compared with the numbers of the paper's section 4;
* ``frisbee discs`` — the disc presets; its ``--help`` explains every coefficient
  and the coefficients file format.

Exit codes: 0 success; 1 a failed solve (the requested files are still
written) or a file that cannot be written; 2 bad arguments or inputs, reported
as one line ``frisbee: error: ...`` on stderr.

Each subcommand is a pair ``_add_<name>(subparsers)`` / ``_run_<name>(args)``
registered in :data:`_COMMANDS`, so new ones are one entry each.
"""

import argparse
import dataclasses
import json
import math
import os
import re
import sys
import textwrap
from pathlib import Path

import jax
import numpy as np

from . import (
    ALL_COEFFICIENT_NAMES,
    COEFFICIENT_NAMES,
    COEFFICIENT_SETS,
    DEFAULT_DISC,
    DISC_PRESETS,
    FLIGHTS,
    GENERAL_COEFFICIENT_NAMES,
    OPTIONS,
    STATE_NAMES,
    THROW_FIELDS,
    Coefficients,
    ConstantWind,
    Disc,
    Environment,
    LogWind,
    State,
    Throw,
    __version__,
    air_density,
    disc_preset,
    load_coefficients,
    output_times,
    paper_flight,
    simulate,
)
from ._io import presets_summary, trajectory_summary, write_csv, write_json, write_text

__all__ = ["main"]

PROG = "frisbee"

# What an absent `--flight` means for --coefficients table1/reconstructed: the
# coefficient row of this flight (the ultimate disc's typical throw in the paper).
# Without --flight the default disc is DEFAULT_DISC (a --state or --throw release).
DEFAULT_FLIGHT = "bffl8"
# Without --flight the run lasts until landing, or at most this long [s].
FREE_T_END = 10.0
DEFAULT_DT = 0.01
DEFAULT_TOL = 1e-8  # simulate's default rtol and atol
DEFAULT_MAX_STEPS = 10_000  # simulate's default
MAX_OUTPUT_ROWS = 1_000_000
PLOT_SUFFIXES = (".png", ".pdf", ".svg")

RECONSTRUCTED_NOTE = (
    "'reconstructed' is a HYPOTHESIS, not the paper's printed table: the section-4 "
    "reconstruction of conventions.md (fssh3: C_lo = +0.40; bffl8: lift and drag pairs "
    "transposed; both: spin in the C_Rg term scaled by sqrt(d/g)). It reproduces most "
    "section-4 numbers; nothing else confirms it."
)

# The paper's section-4 numbers (None where the paper gives none).
PAPER_SECTION4 = {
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


class CLIError(Exception):
    """A bad argument or input: reported as one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser that raises :class:`CLIError` instead of printing the
    usage and exiting, so that every argument error is one line."""

    def error(self, message):
        raise CLIError(message)


class _Formatter(argparse.RawDescriptionHelpFormatter):
    def __init__(self, prog):
        super().__init__(prog, max_help_position=30, width=100)


def _wrap(prefix: str, text: str, indent: int | None = None, width: int = 92) -> str:
    """``prefix + text``, filled to ``width`` with continuation lines indented by
    ``indent`` (default: the prefix's length)."""
    indent = len(prefix) if indent is None else indent
    return textwrap.fill(
        text, width, initial_indent=prefix, subsequent_indent=" " * indent, break_on_hyphens=False
    )


# ---------------------------------------------------------------------------
# Argument types


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def _positive_float(text: str) -> float:
    value = _finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text!r}")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text!r}")
    return value


def _state(text: str) -> tuple[float, ...]:
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != len(STATE_NAMES):
        raise argparse.ArgumentTypeError(
            f"expected {len(STATE_NAMES)} comma-separated numbers "
            f"({','.join(STATE_NAMES)}), got {len(parts)}"
        )
    values = []
    for name, part in zip(STATE_NAMES, parts, strict=True):
        try:
            values.append(_finite_float(part))
        except argparse.ArgumentTypeError as e:
            raise argparse.ArgumentTypeError(f"{name}: {e}") from None
    return tuple(values)


# A value that starts like a negative number but is not one to argparse
# ("-1.42,-0.40,...", "-1e-8") is taken for an option; the numeric options get it
# glued on ("--state=-1.42,...") so that it reaches their check.
_GLUE_OPTIONS = (
    "--state", "--throw", "--wind", "--air-density", "--altitude", "--temperature",
    "--gravity", "--t-end", "--dt", "--rtol", "--atol", "--max-steps",
)  # fmt: skip
_NEGATIVE = re.compile(r"^-\.?\d")


def _glue_negative_values(argv: list[str]) -> list[str]:
    out, i = [], 0
    while i < len(argv):
        if argv[i] in _GLUE_OPTIONS and i + 1 < len(argv) and _NEGATIVE.match(argv[i + 1]):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


# ---------------------------------------------------------------------------
# simulate


def _field_defaults(module) -> dict:
    # The declared defaults as Python numbers: an instance made at import time would
    # hold float32 values (x64 is switched on only in main).
    return {f.name: f.default for f in dataclasses.fields(module)}


_ENVIRONMENT_DEFAULTS = _field_defaults(Environment)
DEFAULT_AIR_DENSITY = _ENVIRONMENT_DEFAULTS["air_density"]  # Table 2 [kg/m³]
DEFAULT_GRAVITY = _ENVIRONMENT_DEFAULTS["gravity"]  # Table 2 [m/s²]
_THROW_UNITS = {
    "speed": "m/s", "launch_angle": "rad", "heading": "rad", "nose": "rad", "roll": "rad",
    "spin": "rad/s", "height": "m", "x": "m", "y": "m", "phi_dot": "rad/s",
    "theta_dot": "rad/s", "spin_angle": "rad",
}  # fmt: skip
_THROW_DEFAULTS = {name: _field_defaults(Throw)[name] for name in THROW_FIELDS}
_SUMMARY_WIDTH = 100  # the printed summary's line width
_THROW_EXAMPLE = "speed=14,launch_angle=0.1,nose=0.05,roll=0,spin=-60,height=1.0"

_SIMULATE_DESCRIPTION = f"""\
Simulate one throw of the Hubbard & Hummel model and print a short summary.

Which throw:
  --flight fssh3|bffl8  the paper's release state (Table 3), its coefficient row (table1)
                        and the section-4 duration (fssh3 0.5 s, bffl8 1.0 s), with the
                        ground OFF as in the paper (bffl8 ends slightly below z = 0).
                        --state/--throw, --t-end, --disc/--coefficients and --ground
                        override parts of it.
  --state or --throw without --flight
                        your release, with the disc --disc {DEFAULT_DISC} by default, the ground
                        ON and --t-end {FREE_T_END:g} s by default: it simulates until landing.
  none of them          the same as --flight {DEFAULT_FLIGHT}.

  --state x,y,z,u,v,w,phi,theta,gamma,phi_dot,theta_dot,gamma_dot
                        the raw 12-state (the paper's Table 3 form).
  --throw KEY=VALUE,... a release as a person describes it, e.g.
                        --throw {_THROW_EXAMPLE}
                        Keys (any subset; the others take the defaults in brackets):
                          speed         release speed [m/s] ({_THROW_DEFAULTS["speed"]:g})
                          launch_angle  elevation of the velocity above horizontal [rad] \
({_THROW_DEFAULTS["launch_angle"]:g})
                          heading       azimuth of the velocity, from +x towards +y [rad] \
({_THROW_DEFAULTS["heading"]:g})
                          nose          angle of attack at release, nose up [rad] \
({_THROW_DEFAULTS["nose"]:g})
                          roll          bank about the velocity [rad] ({_THROW_DEFAULTS["roll"]:g}):
                                        roll > 0 = right edge down; for a right-hand
                                        backhand (RHBH) roll < 0 is hyzer, > 0 anhyzer
                          spin          spin rate about the disc axis [rad/s] \
({_THROW_DEFAULTS["spin"]:g}): spin < 0 =
                                        clockwise seen from above (a right-hand backhand),
                                        spin > 0 = a right-hand forehand
                          height        release height z [m] ({_THROW_DEFAULTS["height"]:g})
                          x, y          release position [m] (0, 0)
                          phi_dot, theta_dot
                                        wobble: Euler rates at release [rad/s] (0, 0)
                          spin_angle    gamma at release [rad] (0; no effect on the flight)
                        Angles are in radians.

Which disc (mutually exclusive):
  --disc NAME|PATH.json a disc preset (its coefficients AND its mass properties), one of
{_wrap(" " * 24, ", ".join(DISC_PRESETS) + ";")}
                        default {DEFAULT_DISC} without --flight ('frisbee discs' lists them);
                        or a coefficients file (with the Table 2 disc).
  --coefficients table1|reconstructed|PATH.json
                        table1: the paper's Table 1 exactly as printed (the default with
                        --flight), the row of --flight ({DEFAULT_FLIGHT} without it).  It cannot
                        reproduce section 4 (bffl8's C_do = 5.07 brakes at ~73 m/s^2).
                        reconstructed: A HYPOTHESIS, NOT the paper's printed table: the
                        section-4 reconstruction of conventions.md (fssh3: C_lo = +0.40;
                        bffl8: lift and drag pairs transposed; both: spin in the C_Rg term
                        scaled by sqrt(d/g)).  It reproduces most section-4 numbers; nothing
                        else confirms it.
                        PATH.json: a coefficients file (with the Table 2 disc).
  A coefficients file is a JSON object with either the paper's eight keys
  {" ".join(COEFFICIENT_NAMES)} (Table 1 units) and optionally
  "spin_scale", or the full general set (those plus {" ".join(GENERAL_COEFFICIENT_NAMES)} and
  optionally the options {", ".join(OPTIONS)}).  'frisbee discs --help'
  explains every key; 'frisbee discs --json PATH' writes the presets in this format.

Air and gravity (defaults: the paper's Table 2, rho {DEFAULT_AIR_DENSITY:g} kg/m^3, \
g {DEFAULT_GRAVITY:g} m/s^2, still air):
  --wind SPEED,DIRECTION_DEG
                        a uniform wind of SPEED [m/s] blowing TOWARDS the heading
                        DIRECTION_DEG [degrees, from +x towards +y]: with a throw along +x,
                        0 = tailwind, 180 = headwind, 90 = blowing to the thrower's left.
  --wind SPEED,DIRECTION_DEG,log:REF_HEIGHT,ROUGHNESS
                        a logarithmic boundary layer: SPEED at REF_HEIGHT [m] (10 is the
                        meteorological standard), roughness length ROUGHNESS [m] (about 0.03
                        for short grass), zero at and below ROUGHNESS.
  --air-density RHO     air density [kg/m^3]; or
  --altitude M, --temperature C
                        the dry-air density at altitude M [m] (default 0) and temperature
                        C [deg C] (default: the standard atmosphere's at that altitude), with
                        the standard atmosphere's pressure.
  --gravity G           [m/s^2].

Outputs (written atomically; parent directories are created):
  --csv     header t,{",".join(STATE_NAMES)};
            one row per multiple of --dt from 0 to the end, and on landing a last row at
            the exact landing time; numbers in full (round-trip) precision.
  --json    {{"landed", "landing": {{"t", "x", "y"}} or null, "final_state": {{...}}, "status"}}
  --plot    the state histories and the path (.png, .pdf or .svg).

Units: SI, angles in rad (but --wind's direction in degrees), rates in rad/s; z up;
(u, v, w) in the non-spinning frame B.
Exit status: 0 success; 1 failed solve (files still written) or unwritable file;
2 bad arguments or inputs.
"""


def _throw(text: str) -> dict[str, float]:
    values: dict[str, float] = {}
    for part in text.split(","):
        key, sep, value = (s.strip() for s in part.partition("="))
        if not sep:
            raise argparse.ArgumentTypeError(
                f"{part.strip()!r} is not KEY=VALUE (e.g. {_THROW_EXAMPLE})"
            )
        if key not in THROW_FIELDS:
            raise argparse.ArgumentTypeError(
                f"unknown key {key!r}; expected some of {', '.join(THROW_FIELDS)}"
            )
        if key in values:
            raise argparse.ArgumentTypeError(f"{key} is given twice")
        try:
            values[key] = _finite_float(value)
        except argparse.ArgumentTypeError as e:
            raise argparse.ArgumentTypeError(f"{key}: {e}") from None
    return values


@dataclasses.dataclass(frozen=True)
class _WindSpec:
    speed: float  # [m/s], at ref_height for a log profile
    direction_deg: float  # heading the wind blows towards [deg]
    ref_height: float | None = None  # [m]; None: a constant wind
    roughness: float | None = None  # [m]

    def wind(self):
        direction = math.radians(self.direction_deg)
        if self.ref_height is None:
            return ConstantWind(self.speed, direction)
        return LogWind(
            ref_speed=self.speed,
            ref_height=self.ref_height,
            roughness=self.roughness,
            direction=direction,
        )

    def describe(self) -> str:
        where = f"towards {self.direction_deg:g} deg from +x"
        if self.ref_height is None:
            return f"constant {self.speed:g} m/s {where}"
        return (
            f"log profile {self.speed:g} m/s at {self.ref_height:g} m (roughness "
            f"{self.roughness:g} m) {where}"
        )


_WIND_FORMS = "SPEED,DIRECTION_DEG or SPEED,DIRECTION_DEG,log:REF_HEIGHT,ROUGHNESS"


def _wind(text: str) -> _WindSpec:
    parts = [p.strip() for p in text.split(",")]
    log = len(parts) == 4 and parts[2].startswith("log:")
    if len(parts) != 2 and not log:
        raise argparse.ArgumentTypeError(f"expected {_WIND_FORMS}, got {text!r}")
    if log:
        parts[2] = parts[2][len("log:") :]
    names = ("speed", "direction", "reference height", "roughness")
    values = []
    for name, part in zip(names, parts, strict=False):
        try:
            values.append(_finite_float(part))
        except argparse.ArgumentTypeError as e:
            raise argparse.ArgumentTypeError(f"{name}: {e}") from None
    if values[0] < 0:
        raise argparse.ArgumentTypeError(f"speed must be >= 0, got {parts[0]!r}")
    if not log:
        return _WindSpec(values[0], values[1])
    ref_height, roughness = values[2], values[3]
    if not roughness > 0:
        raise argparse.ArgumentTypeError(f"roughness must be positive, got {parts[3]!r}")
    if not ref_height > roughness:
        raise argparse.ArgumentTypeError(
            f"reference height {ref_height:g} m must exceed the roughness {roughness:g} m"
        )
    return _WindSpec(values[0], values[1], ref_height, roughness)


def _add_simulate(subparsers) -> None:
    p = subparsers.add_parser(
        "simulate",
        help="simulate one throw",
        description=_SIMULATE_DESCRIPTION,
        formatter_class=_Formatter,
    )
    p.add_argument(
        "--flight",
        choices=FLIGHTS,
        help=f"one of the paper's flights (default without --state/--throw: {DEFAULT_FLIGHT})",
    )
    release = p.add_mutually_exclusive_group()
    release.add_argument(
        "--state",
        type=_state,
        metavar="x,y,z,u,v,w,phi,theta,gamma,phi_dot,theta_dot,gamma_dot",
        help="release state: 12 comma-separated numbers [m, m/s, rad, rad/s]",
    )
    release.add_argument(
        "--throw",
        type=_throw,
        metavar="KEY=VALUE,...",
        help=f"release as speed, angles, spin, height (see above), e.g. {_THROW_EXAMPLE}",
    )
    aero = p.add_mutually_exclusive_group()
    aero.add_argument(
        "--disc",
        metavar="NAME|PATH.json",
        help=f"disc preset or coefficients file (default without --flight: {DEFAULT_DISC})",
    )
    aero.add_argument(
        "--coefficients",
        metavar="{table1,reconstructed,PATH.json}",
        help="paper coefficient set or file (default with --flight: table1; "
        "'reconstructed' is a hypothesis, see above)",
    )
    p.add_argument(
        "--t-end",
        type=_positive_float,
        metavar="T",
        help=f"duration [s] (default: the flight's; {FREE_T_END:g} without --flight)",
    )
    ground = p.add_mutually_exclusive_group()
    ground.add_argument(
        "--no-ground",
        dest="ground",
        action="store_false",
        default=None,
        help="fly through z = 0 (default with --flight)",
    )
    ground.add_argument(
        "--ground",
        dest="ground",
        action="store_true",
        default=None,
        help="stop at the exact landing z = 0 (default without --flight)",
    )
    p.add_argument(
        "--wind",
        type=_wind,
        metavar="SPEED,DIR_DEG[,log:REF_HEIGHT,ROUGHNESS]",
        help="wind [m/s] blowing towards DIR_DEG [deg from +x towards +y] (default: none)",
    )
    p.add_argument(
        "--air-density",
        type=_positive_float,
        metavar="RHO",
        help=f"air density [kg/m^3] (default {DEFAULT_AIR_DENSITY:g})",
    )
    p.add_argument(
        "--altitude",
        type=_finite_float,
        metavar="M",
        help="altitude [m] for the air density (standard atmosphere)",
    )
    p.add_argument(
        "--temperature",
        type=_finite_float,
        metavar="C",
        help="air temperature [deg C] for the air density",
    )
    p.add_argument(
        "--gravity",
        type=_positive_float,
        metavar="G",
        help=f"gravitational acceleration [m/s^2] (default {DEFAULT_GRAVITY:g})",
    )
    p.add_argument(
        "--dt",
        type=_positive_float,
        default=DEFAULT_DT,
        metavar="DT",
        help=f"output spacing [s] (default {DEFAULT_DT:g})",
    )
    p.add_argument(
        "--rtol",
        type=_positive_float,
        default=DEFAULT_TOL,
        metavar="R",
        help=f"relative tolerance of the solver (default {DEFAULT_TOL:g})",
    )
    p.add_argument(
        "--atol",
        type=_positive_float,
        default=DEFAULT_TOL,
        metavar="A",
        help=f"absolute tolerance of the solver (default {DEFAULT_TOL:g})",
    )
    p.add_argument(
        "--max-steps",
        type=_positive_int,
        default=DEFAULT_MAX_STEPS,
        metavar="N",
        help=f"solver step budget (default {DEFAULT_MAX_STEPS})",
    )
    p.add_argument("--csv", type=Path, metavar="PATH", help="write the trajectory as CSV")
    p.add_argument("--json", type=Path, metavar="PATH", help="write a JSON summary")
    p.add_argument("--plot", type=Path, metavar="PATH", help="write a figure (.png/.pdf/.svg)")
    p.set_defaults(run=_run_simulate)


def _is_file_spec(spec: str) -> bool:
    """Whether a --disc/--coefficients value that names no preset means a file."""
    path = Path(spec)
    return path.exists() or path.suffix.lower() == ".json"


def _load_file(spec: str) -> Coefficients:
    try:
        return load_coefficients(Path(spec))
    except ValueError as e:
        raise CLIError(str(e)) from None


@dataclasses.dataclass(frozen=True)
class _Aero:
    coefficients: Coefficients
    disc: Disc
    label: str  # for the header line
    lines: tuple[str, ...] = ()  # extra summary lines


def _aero(args, flight_name: str, flight_mode: bool) -> _Aero:
    """The coefficients and disc chosen by ``--disc`` / ``--coefficients``."""
    if args.disc is None and (args.coefficients is not None or flight_mode):
        spec = args.coefficients or "table1"
        if spec in COEFFICIENT_SETS:
            coefficients = paper_flight(flight_name).coefficients(spec)
            return _Aero(coefficients, Disc(), f"coefficients {spec} ({flight_name} row)")
        if not _is_file_spec(spec):
            raise CLIError(
                f"argument --coefficients: {spec!r} is neither {' nor '.join(COEFFICIENT_SETS)} "
                "nor an existing JSON file"
            )
        return _Aero(_load_file(spec), Disc(), f"coefficients from {spec}")
    spec = DEFAULT_DISC if args.disc is None else args.disc
    if spec in DISC_PRESETS:
        preset = disc_preset(spec)
        lines = [_wrap("disc         ", f"{preset.name}: {preset.source}", width=_SUMMARY_WIDTH)]
        if preset.notes:
            lines.append(_wrap("disc notes   ", preset.notes, width=_SUMMARY_WIDTH))
        return _Aero(preset.coefficients, preset.disc, f"disc {spec}", tuple(lines))
    if not _is_file_spec(spec):
        raise CLIError(
            f"argument --disc: unknown disc {spec!r}; expected one of "
            f"{', '.join(DISC_PRESETS)} or a JSON coefficients file"
        )
    return _Aero(_load_file(spec), Disc(), f"disc from {spec}")


def _environment(args) -> tuple[Environment, list[str]]:
    """The environment of ``--wind``, the air options and ``--gravity``, and the
    summary lines for whatever is not the default."""
    from_atmosphere = args.altitude is not None or args.temperature is not None
    if args.air_density is not None and from_atmosphere:
        other = "--altitude" if args.altitude is not None else "--temperature"
        raise CLIError(f"argument {other}: not allowed with argument --air-density")
    lines = []
    rho = DEFAULT_AIR_DENSITY if args.air_density is None else args.air_density
    if from_atmosphere:
        altitude = 0.0 if args.altitude is None else args.altitude
        try:
            rho = air_density(altitude, args.temperature)
        except ValueError as e:
            option = "--altitude" if "altitude" in str(e) else "--temperature"
            raise CLIError(f"argument {option}: {e}") from None
        temperature = (
            "standard temperature" if args.temperature is None else (f"{args.temperature:g} deg C")
        )
        lines.append(
            f"air          rho = {rho:.4f} kg/m^3 (altitude {altitude:g} m, {temperature}, "
            "standard-atmosphere pressure)"
        )
    elif args.air_density is not None:
        lines.append(f"air          rho = {rho:g} kg/m^3")
    gravity = DEFAULT_GRAVITY if args.gravity is None else args.gravity
    if args.gravity is not None:
        lines.append(f"gravity      g = {gravity:g} m/s^2")
    wind = {} if args.wind is None else {"wind": args.wind.wind()}
    return Environment(air_density=rho, gravity=gravity, **wind), lines


def _wind_line(spec: _WindSpec, state0) -> str:
    line = f"wind         {spec.describe()}"
    release = Throw.from_state(State.from_array(state0))
    launch = float(release.launch_angle)
    if spec.speed > 0 and math.isfinite(launch) and abs(launch) < 1.5:
        # Components relative to the horizontal release heading, for a human reader.
        relative = math.radians(spec.direction_deg) - float(release.heading)
        along, across = spec.speed * math.cos(relative), spec.speed * math.sin(relative)
        kind = "tailwind" if along >= 0 else "headwind"
        side = "" if abs(across) < 0.005 else " from the right" if across > 0 else " from the left"
        at = "" if spec.ref_height is None else f" at {spec.ref_height:g} m"
        line += f"; {kind} {abs(along):.2f} m/s, crosswind{side} {abs(across):.2f} m/s{at}"
    return _wrap("", line, indent=13, width=_SUMMARY_WIDTH)


def _check_plot_path(path: Path | None) -> None:
    if path is not None and path.suffix.lower() not in PLOT_SUFFIXES:
        raise CLIError(
            f"argument --plot: cannot tell the figure format from {str(path)!r}; "
            f"use a name ending in {', '.join(PLOT_SUFFIXES)}"
        )


def _omega3(y) -> float:
    # The spin rate about the disc axis, phi' sin(theta) + gamma' (the Throw's spin).
    return float(Throw.from_state(State.from_array(np.asarray(y, float))).spin)


def _summary_lines(trajectory, state0, header: str) -> list[str]:
    y0 = [float(v) for v in state0]
    yf = [float(v) for v in trajectory.y_final]
    s0, sf = dict(zip(STATE_NAMES, y0, strict=True)), dict(zip(STATE_NAMES, yf, strict=True))
    lines = [
        header,
        f"status       {trajectory.status_name} at t = {float(trajectory.t_final):.4g} s "
        f"({int(trajectory.n_steps)} solver steps)",
    ]
    if bool(trajectory.landed):
        lines.append(f"landing      x = {sf['x']:.4f} m, y = {sf['y']:.4f} m")
    else:
        lines.append(f"final point  x = {sf['x']:.4f} m, y = {sf['y']:.4f} m, z = {sf['z']:.4f} m")
    lines += [
        f"x travel     {sf['x'] - s0['x']:.4f} m (y drift {sf['y'] - s0['y']:.4f} m)",
        f"drop         {s0['z'] - sf['z']:.4f} m (z {s0['z']:.4f} -> {sf['z']:.4f} m)",
        f"spin         gamma_dot {s0['gamma_dot']:.4g} -> {sf['gamma_dot']:.4g} rad/s "
        f"(spin rate omega3 {_omega3(y0):.4g} -> {_omega3(yf):.4g} rad/s)",
        f"final angles phi = {sf['phi']:.4f} rad, theta = {sf['theta']:.4f} rad",
    ]
    return lines


def _release_line(throw: Throw) -> str:
    values = throw.as_dict()
    main = THROW_FIELDS[:7]  # speed ... height; the others only when not at their default
    shown = [k for k in THROW_FIELDS if k in main or values[k] != _THROW_DEFAULTS[k]]
    text = ", ".join(f"{k} {values[k]:g} {_THROW_UNITS[k]}" for k in shown)
    return _wrap("release      ", text, width=_SUMMARY_WIDTH)


def _run_simulate(args) -> int:
    flight_mode = args.flight is not None or (args.state is None and args.throw is None)
    flight_name = args.flight or DEFAULT_FLIGHT
    flight = paper_flight(flight_name)
    aero = _aero(args, flight_name, flight_mode)
    environment, environment_lines = _environment(args)
    throw = None
    if args.throw is not None:
        throw = Throw(**args.throw)
        state0 = np.asarray(throw.to_state().to_array(), float)
    elif args.state is not None:
        state0 = np.asarray(args.state, float)
    else:
        state0 = np.asarray(flight.state0.to_array(), float)
    ground = (not flight_mode) if args.ground is None else args.ground
    if args.t_end is not None:
        t_end = args.t_end
    else:
        t_end = flight.duration if flight_mode else FREE_T_END
    n_rows = math.floor(t_end / args.dt) + 1
    if n_rows > MAX_OUTPUT_ROWS:
        raise CLIError(
            f"argument --dt: {args.dt:g} s gives {n_rows} output rows over {t_end:g} s; "
            f"at most {MAX_OUTPUT_ROWS} are allowed"
        )
    _check_plot_path(args.plot)

    try:
        trajectory = simulate(
            state0,
            aero.coefficients,
            aero.disc,
            environment,
            t_end=t_end,
            dt=args.dt,
            ground=ground,
            rtol=args.rtol,
            atol=args.atol,
            max_steps=args.max_steps,
        )
    except ValueError as e:
        hint = " (--no-ground)" if ground and "ground" in str(e) else ""
        raise CLIError(f"{e}{hint}") from None

    if args.throw is not None:
        release = "throw from --throw"
    elif args.state is not None:
        release = "state from --state"
    else:
        release = f"flight {flight_name}"
    if args.flight is not None and (args.state is not None or args.throw is not None):
        release += f" (flight {flight_name} otherwise)"
    header = f"{release}; {aero.label}; ground {'on' if ground else 'off'}; t_end {t_end:g} s"
    lines = _summary_lines(trajectory, state0, header)
    lines[1:1] = [
        *([_release_line(throw)] if throw is not None else []),
        *aero.lines,
        *([_wind_line(args.wind, state0)] if args.wind is not None else []),
        *environment_lines,
    ]
    if args.coefficients == "reconstructed":
        lines.append("note: " + RECONSTRUCTED_NOTE)
    print("\n".join(lines))

    _write_outputs(args, trajectory, title=f"frisbee: {header}")
    if trajectory.status_name not in ("landed", "reached_t_end"):
        print(f"{PROG}: solve failed: {trajectory.status_name}", file=sys.stderr)
        return 1
    return 0


class _WriteError(Exception):
    """A file that could not be written: exit code 1."""


def _write_outputs(args, trajectory, *, title: str) -> None:
    written = []
    try:
        if args.csv is not None:
            write_csv(args.csv, trajectory.rows())
            written.append(str(args.csv))
        if args.json is not None:
            write_json(args.json, trajectory_summary(trajectory))
            written.append(str(args.json))
        if args.plot is not None:
            from .plot import plot_flight, save_figure

            save_figure(plot_flight(trajectory, title=title), args.plot)
            written.append(str(args.plot))
    except OSError as e:
        raise _WriteError(f"cannot write {e.filename or ''}: {e.strerror or e}") from None
    if written:
        print("wrote        " + ", ".join(written))


# ---------------------------------------------------------------------------
# demo

_DEMO_DESCRIPTION = f"""\
Simulate the paper's two flights (fssh3 for 0.5 s, bffl8 for 1.0 s, ground off, as in
section 4) with both coefficient sets, table1 (as printed) and reconstructed, and compare
them with the numbers of the paper's section 4.

Writes into DIR: <flight>_<set>.csv (101 rows each: every 5 ms for fssh3, every 10 ms for
bffl8, so that all runs of one set share one compiled solver), <flight>_states.png and
<flight>_path.png (both sets overlaid), and summary.txt (the printed table).

{RECONSTRUCTED_NOTE}
"""


def _add_demo(subparsers) -> None:
    p = subparsers.add_parser(
        "demo",
        help="the paper's flights with both coefficient sets vs section 4",
        description=_DEMO_DESCRIPTION,
        formatter_class=_Formatter,
    )
    p.add_argument(
        "--out",
        type=Path,
        default=Path("frisbee-output"),
        metavar="DIR",
        help="output directory (default: frisbee-output)",
    )
    p.set_defaults(run=_run_demo)


def _fmt(x, spec: str = ".2f") -> str:
    return "-" if x is None else format(x, spec)


def _demo_table(results) -> list[str]:
    head = (
        f"{'flight':<7}{'coefficients':<16}{'status':<15}{'x travel':>9}{'drop':>7}"
        f"{'spin gamma_dot':>18}{'change':>8}{'phi':>7}{'theta':>7}"
    )
    lines = [head, f"{'':<38}{'[m]':>9}{'[m]':>7}{'[rad/s]':>18}{'':>8}{'[rad]':>7}{'[rad]':>7}"]
    for flight_name in FLIGHTS:
        paper = PAPER_SECTION4[flight_name]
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
    lines.append("* " + RECONSTRUCTED_NOTE)
    return lines


def _run_demo(args) -> int:
    out: Path = args.out
    results = {}
    for which in COEFFICIENT_SETS:
        for flight_name in FLIGHTS:
            flight = paper_flight(flight_name)
            y0 = np.asarray(flight.state0.to_array(), float)
            # 101 output times for both flights: one compiled solve per coefficient set.
            ts = output_times(flight.duration, flight.duration / 100)
            trajectory = simulate(
                y0, flight.coefficients(which), t_end=flight.duration, ts=ts, ground=False
            )
            results[flight_name, which] = (y0, trajectory)

    from .plot import plot_path, plot_states, save_figure

    written = []
    try:
        for flight_name in FLIGHTS:
            states = path = None
            title = f"{flight_name}: Table 1 as printed vs the reconstruction (hypothesis)"
            for which in COEFFICIENT_SETS:
                _, trajectory = results[flight_name, which]
                csv = out / f"{flight_name}_{which}.csv"
                write_csv(csv, trajectory.rows())
                written.append(csv.name)
                label = which + (" (hypothesis)" if which == "reconstructed" else " (as printed)")
                states = plot_states(trajectory, title=title, label=label, fig=states)
                path = plot_path(trajectory, title=title, label=label, fig=path)
            for kind, fig in (("states", states), ("path", path)):
                name = f"{flight_name}_{kind}.png"
                save_figure(fig, out / name)
                written.append(name)
        table = _demo_table(results)
        write_text(out / "summary.txt", "\n".join(table) + "\n")
        written.append("summary.txt")
    except OSError as e:
        raise _WriteError(f"cannot write {e.filename or out}: {e.strerror or e}") from None

    print("\n".join(table))
    print(f"wrote into {out}: {', '.join(written)}")
    failed = [
        f"{f} {w}: {t.status_name}"
        for (f, w), (_, t) in results.items()
        if t.status_name not in ("landed", "reached_t_end")
    ]
    if failed:
        print(f"{PROG}: solve failed: {'; '.join(failed)}", file=sys.stderr)
        return 1
    return 0


# ---------------------------------------------------------------------------
# discs

# Meaning and unit of every coefficient and option, from the Coefficients docstring.
COEFFICIENT_HELP = {
    "C_lo": "lift coefficient at zero angle of attack [-]",
    "C_la": "lift slope C_l_alpha [1/rad]",
    "C_do": "drag coefficient at the drag minimum [-]",
    "C_da": "quadratic drag coefficient C_d_alpha [1/rad^2]",
    "C_Ma": "pitching-moment slope C_M_alpha [1/rad]; positive: nose-down with alpha",
    "C_Ma_dot": "the paper's shared pitch and roll damping C_M_alpha' [s]; positive damps",
    "C_Rg": "spin ('rolling Magnus') roll moment C_R_gamma [s; - with spin_scale sqrt(d/g)]",
    "C_Nr": "spin-down; positive slows the spin [N m s with spin_down paper; - with "
    "dynamic_pressure]",
    "C_M0": "pitching moment at zero angle of attack [-]; positive: nose-down",
    "C_Rp": "additional roll damping on the nondimensional roll rate sqrt(d/g) p_d [-]; "
    "positive damps",
    "C_Mq": "additional pitch damping on the nondimensional pitch rate sqrt(d/g) q_d [-]; "
    "positive damps",
}
OPTION_HELP = {
    "spin_scale": "the spin rate in the C_Rg term is multiplied by sigma: none (sigma = 1, as "
    "printed) or sqrt(d/g) (sigma = sqrt(d/g) [s], Hummel's later nondimensionalisation; part "
    "of the hypothetical section-4 reconstruction)",
    "spin_down": "paper: M3 = -C_Nr omega3; dynamic_pressure: M3 = -q A d C_Nr sqrt(d/g) omega3",
    "drag_min": "zero_alpha: C_d = C_do + C_da alpha^2 (as printed); zero_lift: C_d = C_do + "
    "C_da (alpha - alpha0)^2 with the zero-lift angle alpha0 = -C_lo/C_la",
}


def _discs_description() -> str:
    coefficient_lines = [
        _wrap(f"  {name:<10}", COEFFICIENT_HELP[name]) for name in ALL_COEFFICIENT_NAMES
    ]
    option_lines = [
        f"  {name:<12}{' | '.join(OPTIONS[name])} (default {OPTIONS[name][0]})\n"
        + _wrap(" " * 14, OPTION_HELP[name])
        for name in OPTIONS
    ]
    example = json.dumps(
        {n: float(getattr(paper_flight("bffl8").table1, n)) for n in COEFFICIENT_NAMES}
    )
    return f"""\
List the disc presets of 'frisbee simulate --disc NAME': their source, caveats,
coefficients and options.  --json PATH writes them as
{{name: {{"source", "notes", "coefficients": {{...}}}}}}, where each "coefficients" object is
a complete coefficients file: copy one into its own file to start from a preset.

Coefficients (SI, our z-up frames: M1 about the flight direction d1, positive rolls the
right edge down; M2 about d2 pointing left, positive is nose-down; q = rho V^2 / 2):
{chr(10).join(coefficient_lines)}

Options (static model choices; strings):
{chr(10).join(option_lines)}

Coefficients file (--disc PATH.json or --coefficients PATH.json): a JSON object with
either
  * exactly the paper's eight keys {" ".join(COEFFICIENT_NAMES)}
    (Table 1 units), optionally with "spin_scale"; the general terms are then zero and
    the other options at their defaults, i.e. the paper's model, e.g.
{_wrap("    ", example)}
  * or the full general set: those eight plus {" ".join(GENERAL_COEFFICIENT_NAMES)}, optionally
    with the options {", ".join(OPTIONS)}.
Values are finite JSON numbers; a missing or unknown key is an error naming it.  A file
is used with the paper's Table 2 disc (m 0.175 kg, I_a 0.00197 kg m^2, I_d 0.00138 kg m^2,
d 0.269 m, A 0.057 m^2).
"""


def _add_discs(subparsers) -> None:
    p = subparsers.add_parser(
        "discs",
        help="list the disc presets; --help explains every coefficient",
        description=_discs_description(),
        formatter_class=_Formatter,
    )
    p.add_argument("--json", type=Path, metavar="PATH", help="write the presets as JSON")
    p.set_defaults(run=_run_discs)


def _preset_lines(preset) -> list[str]:
    c, disc = preset.coefficients, preset.disc
    values = c.as_dict()
    paper = "  ".join(f"{n} {values[n]:.6g}" for n in COEFFICIENT_NAMES[:4])
    paper2 = "  ".join(f"{n} {values[n]:.6g}" for n in COEFFICIENT_NAMES[4:])
    general = "  ".join(f"{n} {values[n]:.6g}" for n in GENERAL_COEFFICIENT_NAMES)
    options = "  ".join(f"{n} {v}" for n, v in c.options().items())
    default = " (default without --flight)" if preset.name == DEFAULT_DISC else ""
    return [
        f"{preset.name}{default}",
        _wrap("  source        ", preset.source),
        *([_wrap("  notes         ", preset.notes)] if preset.notes else []),
        f"  coefficients  {paper}",
        f"                {paper2}",
        f"                {general}",
        f"  options       {options}",
        f"  disc          m {float(disc.mass):g} kg, I_a {float(disc.I_axial):g} kg m^2, "
        f"I_d {float(disc.I_diametral):g} kg m^2, d {float(disc.diameter):g} m, "
        f"A {float(disc.area):g} m^2",
    ]


def _run_discs(args) -> int:
    presets = [disc_preset(name) for name in DISC_PRESETS]
    lines = []
    for preset in presets:
        lines += [*_preset_lines(preset), ""]
    print("\n".join(lines[:-1]))
    if args.json is not None:
        try:
            write_json(args.json, presets_summary(presets))
        except OSError as e:
            raise _WriteError(f"cannot write {e.filename or ''}: {e.strerror or e}") from None
        print(f"wrote {args.json}")
    return 0


# ---------------------------------------------------------------------------
# main

_COMMANDS = (_add_simulate, _add_demo, _add_discs)


def _parser() -> _Parser:
    parser = _Parser(
        prog=PROG,
        description=(
            "frisbee_jax: a differentiable Frisbee flight simulator (Hubbard & Hummel, "
            "'Simulation of Frisbee Flight').  Run 'frisbee COMMAND --help' for details."
        ),
        formatter_class=_Formatter,
        allow_abbrev=False,
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for add in _COMMANDS:
        add(subparsers)
    for p in subparsers.choices.values():
        p.allow_abbrev = False
    return parser


def _one_line(message: str) -> str:
    return " ".join(str(message).split())


def main(argv: list[str] | None = None) -> int:
    """Runs the ``frisbee`` command line; returns the exit status."""
    # The CLI is an application: float64 for every computation it runs.
    jax.config.update("jax_enable_x64", True)
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        args = _parser().parse_args(_glue_negative_values(argv))
        return args.run(args)
    except SystemExit as e:  # --help and --version
        return e.code if isinstance(e.code, int) else 0
    except CLIError as e:
        print(f"{PROG}: error: {_one_line(e)}", file=sys.stderr)
        return 2
    except _WriteError as e:
        print(f"{PROG}: error: {_one_line(e)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader of stdout went away ('frisbee discs | head'): not an error of
        # ours.  Point stdout at /dev/null so that Python's exit flush stays quiet.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
