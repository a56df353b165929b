"""Resolution of the shared options into public :mod:`frisbee_jax` objects (the
coefficients and disc, the environment, the release) and the summary lines that
describe them."""

import dataclasses
import math
from pathlib import Path

import numpy as np

from .. import (
    Coefficients,
    Disc,
    Environment,
    State,
    Throw,
    air_density,
    disc_preset,
    paper_flight,
)
from ..discs import DEFAULT_DISC, DISC_PRESETS, load_coefficients, load_disc
from ..presets import COEFFICIENT_SETS
from ._common import (
    DEFAULT_AIR_DENSITY,
    DEFAULT_FLIGHT,
    DEFAULT_GRAVITY,
    SUMMARY_WIDTH,
    CLIError,
    WindSpec,
    wrap,
)


def _is_file_spec(spec: str) -> bool:
    """Whether a --disc/--coefficients value that names no preset means a file
    (``PATH.json``, or ``PATH.json:NAME`` for one disc of a ``discs --json`` file)."""
    path = Path(_split_disc_spec(spec)[0])
    return path.exists() or path.suffix.lower() == ".json"


def _split_disc_spec(spec: str) -> tuple[str, str | None]:
    """``PATH.json:NAME`` -> (PATH.json, NAME); anything else -> (spec, None)."""
    head, sep, name = spec.rpartition(":")
    if sep and head.lower().endswith(".json") and name and not Path(spec).exists():
        return head, name
    return spec, None


def load_disc_spec(spec: str):
    """The :class:`~frisbee_jax.discs.DiscPreset` of a ``--disc`` file spec."""
    path, name = _split_disc_spec(spec)
    try:
        return load_disc(Path(path), name)
    except ValueError as e:
        raise CLIError(str(e)) from None


def _load_file(spec: str) -> Coefficients:
    try:
        return load_coefficients(Path(spec))
    except ValueError as e:
        raise CLIError(str(e)) from None


@dataclasses.dataclass(frozen=True)
class Aero:
    coefficients: Coefficients
    disc: Disc
    label: str  # for the header line
    lines: tuple[str, ...] = ()  # extra summary lines


def aero(args, flight_name: str = DEFAULT_FLIGHT, flight_mode: bool = False) -> Aero:
    """The coefficients and disc chosen by ``--disc`` / ``--coefficients``: a paper
    set is the row of ``flight_name``; with neither option, Table 1 in flight mode
    and the default disc otherwise."""
    if args.disc is None and (args.coefficients is not None or flight_mode):
        spec = args.coefficients or "table1"
        if spec in COEFFICIENT_SETS:
            coefficients = paper_flight(flight_name).coefficients(spec)
            return Aero(coefficients, Disc(), f"coefficients {spec} ({flight_name} row)")
        if not _is_file_spec(spec):
            raise CLIError(
                f"argument --coefficients: {spec!r} is neither {' nor '.join(COEFFICIENT_SETS)} "
                "nor an existing JSON file"
            )
        return Aero(_load_file(spec), Disc(), f"coefficients from {spec}")
    spec = DEFAULT_DISC if args.disc is None else args.disc
    if spec in DISC_PRESETS:
        preset = disc_preset(spec)
        lines = [wrap("disc         ", f"{preset.name}: {preset.source}", width=SUMMARY_WIDTH)]
        if preset.notes:
            lines.append(wrap("disc notes   ", preset.notes, width=SUMMARY_WIDTH))
        return Aero(preset.coefficients, preset.disc, f"disc {spec}", tuple(lines))
    if not _is_file_spec(spec):
        raise CLIError(
            f"argument --disc: unknown disc {spec!r}; expected one of "
            f"{', '.join(DISC_PRESETS)} or a JSON disc file"
        )
    preset = load_disc_spec(spec)
    lines = [wrap("disc         ", f"{preset.name}: {preset.source}", width=SUMMARY_WIDTH)]
    return Aero(preset.coefficients, preset.disc, f"disc from {spec}", tuple(lines))


def environment(args) -> tuple[Environment, list[str]]:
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


@dataclasses.dataclass(frozen=True)
class Release:
    state0: np.ndarray  # (12,) float64
    throw: Throw | None  # the --throw release, if given
    flight_mode: bool  # --flight given, or no release at all
    flight_name: str  # the flight of --flight (DEFAULT_FLIGHT without it)
    label: str  # for the header line
    ground: bool  # --ground / --no-ground, by default on without --flight


def release(args) -> Release:
    """The release of ``--flight`` / ``--state`` / ``--throw``: with none of them,
    the state of ``--flight`` (default :data:`DEFAULT_FLIGHT`)."""
    flight_mode = args.flight is not None or (args.state is None and args.throw is None)
    flight_name = args.flight or DEFAULT_FLIGHT
    throw = None
    if args.throw is not None:
        try:
            throw = Throw(**args.throw)
        except ValueError as e:
            raise CLIError(f"argument --throw: {e}") from None
        state0 = np.asarray(throw.to_state().to_array(), float)
        label = "throw from --throw"
    elif args.state is not None:
        state0 = np.asarray(args.state, float)
        label = "state from --state"
    else:
        state0 = np.asarray(paper_flight(flight_name).state0.to_array(), float)
        label = f"flight {flight_name}"
    if args.flight is not None and (args.state is not None or args.throw is not None):
        label += f" (flight {flight_name} otherwise)"
    ground = getattr(args, "ground", None)
    ground = (not flight_mode) if ground is None else ground
    return Release(state0, throw, flight_mode, flight_name, label, ground)


def resolve(args) -> tuple[Release, Aero, Environment, list[str]]:
    """The release, model and environment of a command with ``--flight`` and the
    summary lines that describe them."""
    rel = release(args)
    model = aero(args, rel.flight_name, rel.flight_mode)
    env, lines = environment(args)
    return rel, model, env, context_lines(args, model, lines, rel)


def context_lines(args, model: Aero, environment_lines, rel: Release | None = None) -> list[str]:
    """The summary lines of the release (a --throw), the model, the wind and the air."""
    wind = []
    if args.wind is not None:
        wind = [wind_line(args.wind, rel.state0) if rel else f"wind         {args.wind.describe()}"]
    throw = [rel.throw.summary_line()] if rel is not None and rel.throw is not None else []
    return [*throw, *model.lines, *wind, *environment_lines]


def wind_line(spec: WindSpec, state0) -> str:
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
    return wrap("", line, indent=13, width=SUMMARY_WIDTH)
