"""The ``frisbee`` command line: a thin shell over the public API.

Subcommands:

* ``frisbee simulate`` — one throw; prints a summary and optionally writes the
  trajectory (CSV), a JSON summary and a figure;
* ``frisbee demo`` — the paper's two flights with both coefficient presets,
  compared with the numbers of the paper's section 4.

Exit codes: 0 success; 1 a failed solve (the requested files are still
written) or a file that cannot be written; 2 bad arguments or inputs, reported
as one line ``frisbee: error: ...`` on stderr.

Each subcommand is a pair ``_add_<name>(subparsers)`` / ``_run_<name>(args)``
registered in :data:`_COMMANDS`, so new ones are one entry each.
"""

import argparse
import math
import re
import sys
from pathlib import Path

import jax
import numpy as np

from . import (
    COEFFICIENT_NAMES,
    COEFFICIENT_SETS,
    FLIGHTS,
    STATE_NAMES,
    __version__,
    output_times,
    paper_flight,
    simulate,
)
from ._io import trajectory_summary, write_csv, write_json, write_text
from .discs import load_coefficients

__all__ = ["main"]

PROG = "frisbee"

# What `--flight` is absent means for table1/reconstructed: the coefficient row of
# this flight (the ultimate disc's typical throw in the paper).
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
_GLUE_OPTIONS = ("--state", "--t-end", "--dt", "--rtol", "--atol", "--max-steps")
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

_SIMULATE_DESCRIPTION = f"""\
Simulate one throw of the Hubbard & Hummel model and print a short summary.

Which throw:
  --flight fssh3|bffl8  the paper's release state (Table 3), its coefficient row and the
                        section-4 duration (fssh3 0.5 s, bffl8 1.0 s), with the ground OFF
                        as in the paper (bffl8 ends slightly below z = 0).  --state,
                        --t-end, --coefficients and --ground override parts of it.
  --state without --flight
                        your release state, with the {DEFAULT_FLIGHT} coefficient row for
                        table1/reconstructed, the ground ON and --t-end {FREE_T_END:g} s by
                        default: it simulates until landing.
  neither               the same as --flight {DEFAULT_FLIGHT}.

Coefficient sets (--coefficients):
  table1                the paper's Table 1 exactly as printed (default).  It cannot
                        reproduce section 4 (bffl8's C_do = 5.07 brakes at ~73 m/s^2).
  reconstructed         A HYPOTHESIS, NOT the paper's printed table: the section-4
                        reconstruction of conventions.md (fssh3: C_lo = +0.40; bffl8: lift
                        and drag pairs transposed; both: spin in the C_Rg term scaled by
                        sqrt(d/g)).  It reproduces most section-4 numbers; nothing else
                        confirms it.
  PATH.json             a JSON object with exactly the keys
                        {" ".join(COEFFICIENT_NAMES)} (numbers, Table 1 units:
                        C_Ma_dot and C_Rg in s, C_Nr in N m s) and optionally
                        "spin_scale": "none" (default) or "sqrt(d/g)".

Outputs (written atomically; parent directories are created):
  --csv     header t,{",".join(STATE_NAMES)};
            one row per multiple of --dt from 0 to the end, and on landing a last row at
            the exact landing time; numbers in full (round-trip) precision.
  --json    {{"landed", "landing": {{"t", "x", "y"}} or null, "final_state": {{...}}, "status"}}
  --plot    the state histories and the path (.png, .pdf or .svg).

Units: SI, angles in rad, rates in rad/s; z up; (u, v, w) in the non-spinning frame B.
Exit status: 0 success; 1 failed solve (files still written) or unwritable file;
2 bad arguments or inputs.
"""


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
        help=f"one of the paper's flights (default when --state is absent: {DEFAULT_FLIGHT})",
    )
    p.add_argument(
        "--coefficients",
        default="table1",
        metavar="{table1,reconstructed,PATH.json}",
        help="coefficient set (default: table1; 'reconstructed' is a hypothesis, see above)",
    )
    p.add_argument(
        "--state",
        type=_state,
        metavar="x,y,z,u,v,w,phi,theta,gamma,phi_dot,theta_dot,gamma_dot",
        help="release state: 12 comma-separated numbers [m, m/s, rad, rad/s]",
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


def _coefficients(spec: str, flight_name: str):
    """The coefficient set named by ``--coefficients`` and a label for it."""
    if spec in COEFFICIENT_SETS:
        return paper_flight(flight_name).coefficients(spec), f"{spec} ({flight_name} row)"
    path = Path(spec)
    if not path.exists() and path.suffix.lower() != ".json":
        raise CLIError(
            f"argument --coefficients: {spec!r} is neither {' nor '.join(COEFFICIENT_SETS)} "
            "nor an existing JSON file"
        )
    try:
        return load_coefficients(path), f"from {spec}"
    except ValueError as e:
        raise CLIError(str(e)) from None


def _check_plot_path(path: Path | None) -> None:
    if path is not None and path.suffix.lower() not in PLOT_SUFFIXES:
        raise CLIError(
            f"argument --plot: cannot tell the figure format from {str(path)!r}; "
            f"use a name ending in {', '.join(PLOT_SUFFIXES)}"
        )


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
        f"spin         gamma_dot {s0['gamma_dot']:.4g} -> {sf['gamma_dot']:.4g} rad/s",
        f"final angles phi = {sf['phi']:.4f} rad, theta = {sf['theta']:.4f} rad",
    ]
    return lines


def _run_simulate(args) -> int:
    flight_mode = args.flight is not None or args.state is None
    flight_name = args.flight or DEFAULT_FLIGHT
    flight = paper_flight(flight_name)
    coefficients, coeff_label = _coefficients(args.coefficients, flight_name)
    state0 = np.asarray(flight.state0.to_array() if args.state is None else args.state, float)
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
            coefficients,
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

    throw = f"flight {flight_name}" if args.state is None else "state from --state"
    if args.state is not None and args.flight is not None:
        throw += f" (flight {flight_name} otherwise)"
    header = (
        f"{throw}; coefficients {coeff_label}; ground {'on' if ground else 'off'}; "
        f"t_end {t_end:g} s"
    )
    lines = _summary_lines(trajectory, state0, header)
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
# main

_COMMANDS = (_add_simulate, _add_demo)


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


if __name__ == "__main__":
    sys.exit(main())
