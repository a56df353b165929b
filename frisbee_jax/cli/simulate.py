"""``frisbee simulate``: one throw; prints a summary and optionally writes the
trajectory (CSV), a JSON summary and a figure."""

import math
import sys
from pathlib import Path

# The library (and JAX) is imported in the functions that run the command, so that
# 'frisbee simulate --help' does not import it.
# Without --flight the run lasts until landing, or at most this long [s].
from .._defaults import ACCURATE
from ._common import (
    DEFAULT_FLIGHT,
    DEFAULT_TOL,
    PROG,
    CLIError,
    add_environment_options,
    add_ground_options,
    add_model_options,
    add_release_options,
    add_solver_options,
    add_t_end_option,
    command_parser,
    library_errors,
    print_written,
    write_outputs,
)
from ._help import (
    ENVIRONMENT_HELP,
    MODEL_HELP,
    RECONSTRUCTED_NOTE,
    RELEASE_FORMS_HELP,
)
from ._names import DEFAULT_DISC, STATE_NAMES

FREE_T_END = ACCURATE["t_end"]
DEFAULT_DT = ACCURATE["dt"]
MAX_OUTPUT_ROWS = 1_000_000

DESCRIPTION = f"""\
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

{RELEASE_FORMS_HELP}
{MODEL_HELP}
{ENVIRONMENT_HELP}
Outputs (written atomically; parent directories are created):
  --csv     header t,{",".join(STATE_NAMES)};
            one row per multiple of --dt from 0 to the end, and on landing a last row at
            the exact landing time; numbers in full (round-trip) precision.
  --json    {{"landed", "landing": {{"t", "x", "y"}} or null, "final_state": {{...}}, "status"}}
  --plot    the path (top view; side view along the ground track, with the ground when
            it is on) and the state histories, the speed and the angle of attack (.png,
            .pdf or .svg); --degrees draws the angles in degrees.

Units: SI, angles in rad (but --wind's direction in degrees), rates in rad/s; z up;
(u, v, w) in the non-spinning frame B.
Exit status: 0 success; 1 failed solve (files still written) or unwritable file;
2 bad arguments or inputs.
"""


def add(subparsers) -> None:
    p = command_parser(subparsers, "simulate", DESCRIPTION)
    add_release_options(
        p, f"one of the paper's flights (default without --state/--throw: {DEFAULT_FLIGHT})"
    )
    add_model_options(p)
    add_t_end_option(
        p,
        default=None,
        help=f"duration [s] (default: the flight's; {FREE_T_END:g} without --flight)",
    )
    add_ground_options(p, "stop at the exact landing z = 0 (default without --flight)")
    add_environment_options(p)
    add_solver_options(p, tol=DEFAULT_TOL, dt=DEFAULT_DT, dt_help="output spacing [s]")
    p.add_argument("--csv", type=Path, metavar="PATH", help="write the trajectory as CSV")
    p.add_argument("--json", type=Path, metavar="PATH", help="write a JSON summary")
    p.add_argument("--plot", type=Path, metavar="PATH", help="write a figure (.png/.pdf/.svg)")
    p.add_argument("--degrees", action="store_true", help="angles in the figure in degrees")
    p.set_defaults(run=run)


def run(args) -> int:
    from ..presets import paper_flight
    from ..simulation import Status, simulate
    from ._resolve import resolve

    rel, model, env, context = resolve(args)
    ground = rel.ground
    if args.t_end is not None:
        t_end = args.t_end
    else:
        t_end = paper_flight(rel.flight_name).duration if rel.flight_mode else FREE_T_END
    n_rows = math.floor(t_end / args.dt) + 1
    if n_rows > MAX_OUTPUT_ROWS:
        raise CLIError(
            f"argument --dt: {args.dt:g} s gives {n_rows} output rows over {t_end:g} s; "
            f"at most {MAX_OUTPUT_ROWS} are allowed"
        )
    with library_errors(ground):
        trajectory = simulate(
            rel.state0, model.coefficients, model.disc, env, t_end=t_end, dt=args.dt,
            ground=ground, rtol=args.rtol, atol=args.atol, max_steps=args.max_steps,
        )  # fmt: skip

    on_off = f"ground {'on' if ground else 'off'}"
    lines = [f"{rel.label}; {model.label}; {on_off}; t_end {t_end:g} s", *context]
    lines += trajectory.summary_lines(rel.state0)
    if args.coefficients == "reconstructed":
        lines.append("note: " + RECONSTRUCTED_NOTE)
    print("\n".join(lines))

    # The figure's title names what is not in its release line (which it adds).
    title = "; ".join([*([rel.label] if rel.flight_mode else []), model.label, on_off])
    print_written(_write_outputs(args, trajectory, f"{PROG} simulate: {title}", env, ground))
    # The status as a Python value: its test as JAX operations on the concrete result
    # would be two more small programs to load.
    status = Status(int(trajectory.status))
    if not status.succeeded:
        print(f"{PROG}: solve failed: {status.label}: {status.message}", file=sys.stderr)
        return 1
    return 0


def _write_outputs(args, trajectory, title: str, env, ground: bool) -> list[str]:
    from ..io import trajectory_summary, write_csv, write_json
    from ..plot import plot_flight, save_figure

    def figure(path):
        fig = plot_flight(trajectory, title=title, ground=ground, degrees=args.degrees,
                          environment=env)  # fmt: skip
        save_figure(fig, path)

    return write_outputs(
        (args.csv, lambda path: write_csv(path, trajectory.rows())),
        (args.json, lambda path: write_json(path, trajectory_summary(trajectory))),
        (args.plot, figure),
    )
