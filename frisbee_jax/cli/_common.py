"""The shared parsing of the ``frisbee`` subcommands: the one-line-error parser,
error types, argument types, defaults, and the release / model / environment /
solver option groups.  Their resolution into public objects is in
:mod:`._resolve`, the shared help text in :mod:`._help`.  No physics here.
"""

import argparse
import contextlib
import functools
import os
import re
from pathlib import Path

from .._defaults import ACCURATE  # the solver defaults, as plain numbers
from .._text import SUMMARY_WIDTH as SUMMARY_WIDTH  # the printed summary's line width
from .._text import UNITS, fill
from .._wind_spec import finite_number, named_number, parse_wind_spec

# Literal copies of the library's names: building the parsers imports no JAX.  The
# library itself (and JAX) is imported where a value is converted or a command runs.
from ._names import (
    DEFAULT_DISC,
    ENVIRONMENT_DEFAULTS,
    FLIGHTS,
    OUTCOME_ALIASES,
    STATE_NAMES,
    THROW_FIELDS,
)
from ._names import THROW_DEFAULTS as THROW_DEFAULTS

PROG = "frisbee"
THROW_UNITS = UNITS  # of the Throw fields (and of the states and outcomes)
wrap = fill  # prefix + text, filled to a width (92), continuation lines indented

# What an absent `--flight` means for --coefficients table1/reconstructed: the
# coefficient row of this flight (the ultimate disc's typical throw in the paper).
# Without --flight the default disc is DEFAULT_DISC (a --state or --throw release).
DEFAULT_FLIGHT = "bffl8"
DEFAULT_TOL = ACCURATE["rtol"]  # simulate's, sensitivity's and fit's rtol and atol
DEFAULT_MAX_STEPS = ACCURATE["max_steps"]
PLOT_SUFFIXES = (".png", ".pdf", ".svg")


class CLIError(Exception):
    """A bad argument or input: reported as one line, exit code 2."""


class WriteError(Exception):
    """A file that could not be written: exit code 1."""


class Parser(argparse.ArgumentParser):
    """An ArgumentParser that raises :class:`CLIError` instead of printing the
    usage and exiting, so that every argument error is one line."""

    def error(self, message):
        raise CLIError(message)


class Formatter(argparse.RawDescriptionHelpFormatter):
    def __init__(self, prog):
        super().__init__(prog, max_help_position=30, width=100)


def command_parser(subparsers, name: str, description: str):
    """The parser of the command ``name``: its one-line help, the one of 'frisbee --help'
    (written once, in ``frisbee_jax.cli._COMMAND_HELP``), and its ``description``
    ('frisbee NAME --help'), laid out by :class:`Formatter`."""
    from . import _COMMAND_HELP  # the package: imported by the time a command is added

    return subparsers.add_parser(
        name, help=_COMMAND_HELP[name], description=description, formatter_class=Formatter
    )


def enable_float64() -> None:
    """The CLI is an application: float64 for every computation it runs."""
    import jax

    jax.config.update("jax_enable_x64", True)


def one_line(message) -> str:
    return " ".join(str(message).split())


@contextlib.contextmanager
def writing(default_name=""):
    """Turns an ``OSError`` while writing outputs into a :class:`WriteError`."""
    try:
        yield
    except OSError as e:
        raise WriteError(f"cannot write {e.filename or default_name}: {e.strerror or e}") from None


@contextlib.contextmanager
def library_errors(ground: bool = False):
    """Turns a ``ValueError`` of the library (a bad input) into a :class:`CLIError`;
    with ``ground``, one about the ground hints at ``--no-ground``."""
    try:
        yield
    except ValueError as e:
        hint = " or switch the ground off (--no-ground)" if ground and "ground" in str(e) else ""
        raise CLIError(f"{e}{hint}") from None


def write_outputs(*outputs) -> list[str]:
    """Writes each ``(path, write)`` whose path is given, as ``write(path)``; returns
    the paths written."""
    written = []
    with writing():
        for path, write in outputs:
            if path is not None:
                write(path)
                written.append(str(path))
    return written


def print_written(written: list[str]) -> None:
    """The summary's ``wrote`` line, if anything was written."""
    if written:
        print("wrote        " + ", ".join(written))


# The options of every command that name a file (or, for --out, a directory) to write.
OUTPUT_OPTIONS = ("csv", "json", "plot", "write_markers")
OUTPUT_DIRECTORY_OPTIONS = ("out",)


def _check_writable(option: str, path: Path, directory: bool) -> None:
    """Raises :class:`CLIError` unless ``path`` can be written: it is not a directory
    (for a file) or a file (for a directory), and its nearest existing ancestor is a
    writable directory (so that the missing parents can be created)."""
    flag = f"argument --{option.replace('_', '-')}"
    if path.exists():
        if directory and not path.is_dir():
            raise CLIError(f"{flag}: {str(path)!r} is a file, not a directory")
        if not directory and path.is_dir():
            raise CLIError(f"{flag}: {str(path)!r} is a directory; give a file name")
    parent = path if directory else path.parent
    ancestor = parent
    while not ancestor.exists():
        if ancestor.parent == ancestor:
            break
        ancestor = ancestor.parent
    if ancestor.exists() and not ancestor.is_dir():
        raise CLIError(f"{flag}: cannot create {str(parent)!r}: {str(ancestor)!r} is a file")
    if ancestor.exists() and not os.access(ancestor, os.W_OK | os.X_OK):
        raise CLIError(f"{flag}: cannot write in {str(ancestor)!r} (permission denied)")


def check_output_paths(args) -> None:
    """Checks every output path of a parsed command before any work starts, so that a
    long computation never ends in a path that cannot be written."""
    for name in OUTPUT_OPTIONS + OUTPUT_DIRECTORY_OPTIONS:
        path = getattr(args, name, None)
        if isinstance(path, Path):
            _check_writable(name, path, directory=name in OUTPUT_DIRECTORY_OPTIONS)
    check_plot_path(getattr(args, "plot", None))


def check_plot_path(path: Path | None) -> None:
    if path is not None and path.suffix.lower() not in PLOT_SUFFIXES:
        raise CLIError(
            f"argument --plot: cannot tell the figure format from {str(path)!r}; "
            f"use a name ending in {', '.join(PLOT_SUFFIXES)}"
        )


# ---------------------------------------------------------------------------
# Argument types


def _argument_type(parse):
    """``parse`` with its ``ValueError`` (one line) as argparse's ``ArgumentTypeError``."""

    @functools.wraps(parse)
    def typed(*args):
        try:
            return parse(*args)
        except ValueError as e:
            raise argparse.ArgumentTypeError(str(e)) from None

    return typed


finite_float = _argument_type(finite_number)  # a finite number
named_float = _argument_type(named_number)  # the same, its message prefixed with a name


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None


def _checked(parse, ok, need: str):
    """The argument type ``parse`` that also requires ``ok(value)``."""

    def checked(text: str):
        value = parse(text)
        if not ok(value):
            raise argparse.ArgumentTypeError(f"must be {need}, got {text!r}")
        return value

    return checked


positive_float = _checked(finite_float, lambda v: v > 0, "positive")
non_negative_float = _checked(finite_float, lambda v: v >= 0, ">= 0")
positive_int = _checked(_integer, lambda v: v > 0, "positive")
seed_int = _checked(_integer, lambda v: v >= 0, ">= 0")


def field_spec(text: str, n: int, form: str, example: str) -> tuple[str, list[str]]:
    """``NAME=A:B[:...]`` (``n`` parts) over the Throw fields, as ``(name, parts)``."""
    name, sep, spec = (s.strip() for s in text.partition("="))
    parts = spec.split(":")
    if not sep or len(parts) != n:
        raise argparse.ArgumentTypeError(f"{text!r} is not {form} (e.g. {example})")
    if name not in THROW_FIELDS:
        raise argparse.ArgumentTypeError(
            f"unknown field {name!r}; expected one of {', '.join(THROW_FIELDS)}"
        )
    return name, parts


def once(pairs, option: str) -> dict:
    """``{name: value}`` of ``pairs``, a :class:`CLIError` for a name given twice."""
    out = {}
    for name, value in pairs:
        if name in out:
            raise CLIError(f"argument --{option}: {name} is given twice")
        out[name] = value
    return out


def add_ground_options(p, ground_help: str) -> None:
    """--no-ground / --ground (default None: the command decides from --flight)."""
    ground = p.add_mutually_exclusive_group()
    ground.add_argument(
        "--no-ground",
        dest="ground",
        action="store_false",
        default=None,
        help="fly through z = 0 (default with --flight)",
    )
    ground.add_argument(
        "--ground", dest="ground", action="store_true", default=None, help=ground_help
    )


def state_vector(text: str) -> tuple[float, ...]:
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != len(STATE_NAMES):
        raise argparse.ArgumentTypeError(
            f"expected {len(STATE_NAMES)} comma-separated numbers "
            f"({','.join(STATE_NAMES)}), got {len(parts)}"
        )
    return tuple(named_float(n, part) for n, part in zip(STATE_NAMES, parts, strict=True))


THROW_EXAMPLE = "speed=14,launch_angle=0.1,nose=0.05,roll=0,spin=-60,height=1.0"


def throw_fields(text: str) -> dict[str, float]:
    """``KEY=VALUE,...`` over the Throw fields, as ``{key: float}``."""
    values: dict[str, float] = {}
    for part in text.split(","):
        key, sep, value = (s.strip() for s in part.partition("="))
        if not sep:
            raise argparse.ArgumentTypeError(
                f"{part.strip()!r} is not KEY=VALUE (e.g. {THROW_EXAMPLE})"
            )
        if key not in THROW_FIELDS:
            raise argparse.ArgumentTypeError(
                f"unknown key {key!r}; expected some of {', '.join(THROW_FIELDS)}"
            )
        if key in values:
            raise argparse.ArgumentTypeError(f"{key} is given twice")
        values[key] = named_float(key, value)
    return values


def outcome_name(text: str) -> str:
    """An outcome name or alias, resolved to the ``Outcomes`` field."""
    from ..sensitivity import resolve_outcome

    try:
        return resolve_outcome(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


OUTCOME_CHOICES = f"range|{'|'.join(OUTCOME_ALIASES)}|max_height|..."


# --wind: its parsing and description are the library's (jax-free).
wind_spec = _argument_type(parse_wind_spec)


# A value that starts like a negative number but is not one to argparse
# ("-1.42,-0.40,...", "-1e-8") is taken for an option; the numeric options get it
# glued on ("--state=-1.42,...") so that it reaches their check.
_GLUE_OPTIONS = (
    "--state", "--throw", "--wind", "--air-density", "--altitude", "--temperature",
    "--gravity", "--t-end", "--dt", "--rtol", "--atol", "--max-steps", "--chunk-size",
    "--x", "--y", "--z-min", "--flight-time", "--min-range", "--radius", "--seed",
)  # fmt: skip
_NEGATIVE = re.compile(r"^-\.?\d")


def glue_negative_values(argv: list[str]) -> list[str]:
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
# Defaults


# The declared defaults as Python numbers (from _names): an instance made at import
# time would hold float32 values (x64 is switched on only in main).
DEFAULT_AIR_DENSITY = ENVIRONMENT_DEFAULTS["air_density"]  # Table 2 [kg/m³]
DEFAULT_GRAVITY = ENVIRONMENT_DEFAULTS["gravity"]  # Table 2 [m/s²]
# ---------------------------------------------------------------------------
# Option groups


def add_release_options(p, flight_help: str) -> None:
    """``--flight`` and the mutually exclusive ``--state`` / ``--throw``."""
    p.add_argument("--flight", choices=FLIGHTS, help=flight_help)
    release = p.add_mutually_exclusive_group()
    release.add_argument(
        "--state",
        type=state_vector,
        metavar="x,y,z,u,v,w,phi,theta,gamma,phi_dot,theta_dot,gamma_dot",
        help="release state: 12 comma-separated numbers [m, m/s, rad, rad/s]",
    )
    release.add_argument(
        "--throw",
        type=throw_fields,
        metavar="KEY=VALUE,...",
        help=f"release as speed, angles, spin, height (see above), e.g. {THROW_EXAMPLE}",
    )


def add_model_options(
    p, *, flight: bool = True, disc_help: str | None = None, coefficients_help: str | None = None
) -> None:
    """The mutually exclusive ``--disc`` / ``--coefficients`` (of a command with or
    without ``--flight``)."""
    if not flight:
        disc_help = disc_help or f"disc preset or coefficients file (default {DEFAULT_DISC})"
        coefficients_help = coefficients_help or (
            "paper coefficient set (the bffl8 row) or file; 'reconstructed' is a hypothesis, "
            "see above"
        )
    aero = p.add_mutually_exclusive_group()
    aero.add_argument(
        "--disc",
        metavar="NAME|PATH.json",
        help=disc_help
        or f"disc preset or coefficients file (default without --flight: {DEFAULT_DISC})",
    )
    aero.add_argument(
        "--coefficients",
        metavar="{table1,reconstructed,PATH.json}",
        help=coefficients_help
        or "paper coefficient set or file (default with --flight: table1; "
        "'reconstructed' is a hypothesis, see above)",
    )


def add_environment_options(p) -> None:
    """``--wind``, ``--air-density`` / ``--altitude`` / ``--temperature``, ``--gravity``."""
    p.add_argument(
        "--wind",
        type=wind_spec,
        metavar="SPEED,DIR_DEG[,log:REF_HEIGHT,ROUGHNESS]",
        help="wind [m/s] blowing towards DIR_DEG [deg from +x towards +y] (default: none)",
    )
    p.add_argument(
        "--air-density",
        type=positive_float,
        metavar="RHO",
        help=f"air density [kg/m^3] (default {DEFAULT_AIR_DENSITY:g})",
    )
    p.add_argument(
        "--altitude",
        type=finite_float,
        metavar="M",
        help="altitude [m] for the air density (standard atmosphere)",
    )
    p.add_argument(
        "--temperature",
        type=finite_float,
        metavar="C",
        help="air temperature [deg C] for the air density",
    )
    p.add_argument(
        "--gravity",
        type=positive_float,
        metavar="G",
        help=f"gravitational acceleration [m/s^2] (default {DEFAULT_GRAVITY:g})",
    )


def add_t_end_option(p, *, default: float | None, help: str) -> None:
    p.add_argument("--t-end", type=positive_float, default=default, metavar="T", help=help)


def add_solver_options(
    p, *, tol: float, dt: float | None = None, dt_help: str = "", max_steps=DEFAULT_MAX_STEPS
) -> None:
    """``--dt`` (when ``dt`` is given), ``--rtol``, ``--atol`` and ``--max-steps``."""
    if dt is not None:
        p.add_argument(
            "--dt",
            type=positive_float,
            default=dt,
            metavar="DT",
            help=f"{dt_help} (default {dt:g})",
        )
    for name, what in (("rtol", "relative"), ("atol", "absolute")):
        p.add_argument(
            f"--{name}",
            type=positive_float,
            default=tol,
            metavar=name[0].upper(),
            help=f"{what} tolerance of the solver (default {tol:g})",
        )
    p.add_argument(
        "--max-steps",
        type=positive_int,
        default=max_steps,
        metavar="N",
        help=f"solver step budget (default {max_steps})",
    )


# ---------------------------------------------------------------------------
# Marker layouts (synth and fit)


def markers_from(spec: str):
    """The markers of ``--markers`` (a file or ``default``) and a label."""
    from ..io import read_markers_json
    from ..markers import default_markers

    if spec == "default":
        return default_markers(), "default layout"
    try:
        return read_markers_json(Path(spec)), spec
    except ValueError as e:
        raise CLIError(f"argument --markers: {e}") from None


def add_markers_option(p) -> None:
    p.add_argument(
        "--markers",
        required=True,
        metavar="PATH.json|default",
        help="marker file, or 'default' for the default layout (see above)",
    )


# ---------------------------------------------------------------------------
# Progress (sweep, design, fit, sensitivity, synth)


def add_quiet_option(p) -> None:
    p.add_argument(
        "--quiet",
        action="store_true",
        help="no progress on stderr (shown only when stderr is a terminal)",
    )


def show_progress(args) -> bool:
    """Whether to show progress bars: stderr is a terminal and ``--quiet`` is not given."""
    import sys

    return not getattr(args, "quiet", False) and sys.stderr.isatty()


@contextlib.contextmanager
def progress_bar(args, total: int | None, desc: str, unit: str = "it"):
    """A :class:`~frisbee_jax._progress.ProgressBar` when :func:`show_progress`, else
    None; closed when the block ends."""
    if not show_progress(args):
        yield None
        return
    from .._progress import ProgressBar

    with ProgressBar(total, desc, unit) as bar:
        yield bar
