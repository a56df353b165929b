"""Resolution of the shared options into public :mod:`frisbee_jax` objects (the
coefficients and disc, the environment, the release) and the summary lines that
describe them."""

import dataclasses

import numpy as np

from .. import Environment, State, Throw, air_density, paper_flight
from .._wind_spec import WindSpec
from ..discs import ModelChoice, UnknownModel, choose_model
from ._common import (
    DEFAULT_AIR_DENSITY,
    DEFAULT_FLIGHT,
    DEFAULT_GRAVITY,
    SUMMARY_WIDTH,
    CLIError,
    wrap,
)


def aero(args, flight_name: str = DEFAULT_FLIGHT, flight_mode: bool = False) -> ModelChoice:
    """The coefficients and disc chosen by ``--disc`` / ``--coefficients``
    (:func:`frisbee_jax.discs.choose_model`: a paper set is the row of
    ``flight_name``; with neither option, Table 1 in flight mode and the default
    disc otherwise)."""
    try:
        return choose_model(args.disc, args.coefficients, flight_name, flight_mode)
    except UnknownModel as e:
        raise CLIError(f"argument --{e.option}: {e}") from None
    except ValueError as e:
        raise CLIError(str(e)) from None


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


def _vector(state: State) -> np.ndarray:
    """The 12-vector of a concrete state, read on the host (``State.to_array`` would
    load one more small program in every run of the command)."""
    return np.array(list(state.as_dict().values()), float)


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
        state0 = _vector(throw.to_state())
        label = "throw from --throw"
    elif args.state is not None:
        state0 = np.asarray(args.state, float)
        label = "state from --state"
    else:
        state0 = _vector(paper_flight(flight_name).state0)
        label = f"flight {flight_name}"
    if args.flight is not None and (args.state is not None or args.throw is not None):
        label += f" (flight {flight_name} otherwise)"
    ground = getattr(args, "ground", None)
    ground = (not flight_mode) if ground is None else ground
    return Release(state0, throw, flight_mode, flight_name, label, ground)


def resolve(args) -> tuple[Release, ModelChoice, Environment, list[str]]:
    """The release, model and environment of a command with ``--flight`` and the
    summary lines that describe them."""
    rel = release(args)
    model = aero(args, rel.flight_name, rel.flight_mode)
    env, lines = environment(args)
    return rel, model, env, context_lines(args, model, lines, rel)


def context_lines(
    args, model: ModelChoice, environment_lines, rel: Release | None = None
) -> list[str]:
    """The summary lines of the release (a --throw), the model, the wind and the air."""
    wind = []
    if args.wind is not None:
        wind = [wind_line(args.wind, rel.state0) if rel else f"wind         {args.wind.describe()}"]
    throw = [rel.throw.summary_line()] if rel is not None and rel.throw is not None else []
    return [*throw, *model.lines, *wind, *environment_lines]


def wind_line(spec: WindSpec, state0) -> str:
    release = Throw.from_state(State.from_array(state0))
    relative = spec.relative(float(release.heading), float(release.launch_angle))
    return wrap("", f"wind         {spec.describe()}{relative}", indent=13, width=SUMMARY_WIDTH)
