"""``frisbee synth``: synthetic marker-tracking data of one throw, to a flight CSV
that ``frisbee fit`` reads (``t,marker,x,y,z``)."""

import math
import sys
from pathlib import Path

from ._common import (
    DEFAULT_FLIGHT,
    DEFAULT_TOL,
    PROG,
    CLIError,
    add_environment_options,
    add_ground_options,
    add_markers_option,
    add_model_options,
    add_quiet_option,
    add_release_options,
    add_solver_options,
    command_parser,
    library_errors,
    markers_from,
    non_negative_float,
    positive_float,
    print_written,
    progress_bar,
    seed_int,
    write_outputs,
)
from ._help import (
    ENVIRONMENT_HELP,
    MARKERS_HELP,
    MODEL_HELP,
    RECONSTRUCTED_NOTE,
    RELEASE_FORMS_HELP,
)
from ._names import DEFAULT_DISC, FLIGHT_COLUMNS

# The library (and JAX) is imported in the function that runs the command, so that
# 'frisbee synth --help' does not import it.

DEFAULT_RATE = 120.0  # [Hz], the paper's camera
DEFAULT_NOISE = 0.001  # [m]
FREE_DURATION = 1.0  # [s], without --flight
MAX_SAMPLES = 1_000_000  # sample times

WRITE_MARKERS_HELP = """\
  --write-markers PATH writes the layout in use as a marker file (with --markers default:
  the default layout), e.g. to edit it or to pass it to 'frisbee fit --markers'.
"""

DESCRIPTION = f"""\
Synthetic tracking data: the simulated positions of body-fixed markers at --rate Hz,
plus Gaussian noise of standard deviation --noise [m] on every coordinate.

Which throw:
  --flight fssh3|bffl8  the paper's release state (Table 3), its coefficient row (table1)
                        and the section-4 duration (fssh3 0.5 s, bffl8 1.0 s), with the
                        ground OFF, as 'frisbee fit' simulates.
  --state or --throw without --flight
                        your release, with the disc --disc {DEFAULT_DISC} by default, the ground
                        ON (samples after landing are left out) and --duration
                        {FREE_DURATION:g} s by default.
  none of them          the same as --flight {DEFAULT_FLIGHT}.

{RELEASE_FORMS_HELP}
{MODEL_HELP}
{ENVIRONMENT_HELP}
{MARKERS_HELP}{WRITE_MARKERS_HELP}
Output (written atomically; parent directories are created):
  --csv PATH  a flight CSV with the header {",".join(FLIGHT_COLUMNS)}: time [s] (k / rate),
              marker index, inertial position [m] (z up); ordered by time, then marker;
              numbers in full (round-trip) precision.  With --noise 0 and the same solver
              tolerances, 'frisbee fit' reproduces it exactly.
              Beside it, PATH.json records what made the data: the model (--disc /
              --coefficients and their values), the environment, the release, the markers,
              the sampling and the solver settings; 'frisbee fit PATH' starts from that
              model and environment unless told otherwise.

Exit status: 0 success; 1 no sample could be simulated, or an unwritable file;
2 bad arguments or inputs.
"""


def add(subparsers) -> None:
    p = command_parser(subparsers, "synth", DESCRIPTION)
    add_markers_option(p)
    p.add_argument(
        "--write-markers",
        type=Path,
        metavar="PATH",
        help="write the marker layout in use as a marker file",
    )
    add_release_options(
        p, f"one of the paper's flights (default without --state/--throw: {DEFAULT_FLIGHT})"
    )
    add_model_options(p)
    add_ground_options(p, "leave out the samples after landing (default without --flight)")
    add_environment_options(p)
    p.add_argument(
        "--rate",
        type=positive_float,
        default=DEFAULT_RATE,
        metavar="HZ",
        help=f"sampling rate [Hz] (default {DEFAULT_RATE:g})",
    )
    p.add_argument(
        "--noise",
        type=non_negative_float,
        default=DEFAULT_NOISE,
        metavar="M",
        help=f"noise standard deviation per coordinate [m] (default {DEFAULT_NOISE:g})",
    )
    p.add_argument(
        "--seed", type=seed_int, default=0, metavar="N", help="seed of the noise (default 0)"
    )
    p.add_argument(
        "--duration",
        type=positive_float,
        metavar="T",
        help=f"record length [s] (default: the flight's; {FREE_DURATION:g} without --flight)",
    )
    add_solver_options(p, tol=DEFAULT_TOL)
    p.add_argument(
        "--csv", type=Path, metavar="PATH", help="write the flight CSV (and its record PATH.json)"
    )
    add_quiet_option(p)
    p.set_defaults(run=run)


def run(args) -> int:

    from ..io import (
        synth_record,
        synth_record_path,
        write_flight_csv,
        write_json,
        write_markers_json,
    )
    from ..markers import synthesize
    from ..presets import paper_flight
    from ._resolve import resolve

    if args.csv is None and args.write_markers is None:
        raise CLIError("nothing to write: give --csv PATH (and/or --write-markers PATH)")
    markers, markers_label = markers_from(args.markers)
    write_markers = (args.write_markers, lambda path: write_markers_json(path, markers))
    if args.csv is None:
        write_outputs(write_markers)
        print(f"wrote        {args.write_markers} ({markers.shape[0]} markers)")
        return 0

    rel, model, env, context = resolve(args)
    ground = rel.ground
    if args.duration is not None:
        duration = args.duration
    else:
        duration = paper_flight(rel.flight_name).duration if rel.flight_mode else FREE_DURATION
    n_times = math.floor(duration * args.rate * (1 + 1e-12)) + 1
    if n_times > MAX_SAMPLES:
        raise CLIError(
            f"argument --rate: {args.rate:g} Hz over {duration:g} s gives {n_times} sample "
            f"times; at most {MAX_SAMPLES} are allowed"
        )
    with library_errors(ground), progress_bar(args, 1, "synth", "flight") as bar:
        data = synthesize(
            rel.state0, model.coefficients, model.disc, env, markers, rate=args.rate,
            duration=duration, noise=args.noise, seed=args.seed, ground=ground, rtol=args.rtol,
            atol=args.atol, max_steps=args.max_steps,
        )  # fmt: skip
        if bar is not None:
            bar.set(1)

    lines = [
        f"{rel.label}; {model.label}; ground {'on' if ground else 'off'}; duration {duration:g} s",
        *context,
        f"markers      {markers.shape[0]} ({markers_label})",
        *data.sampling_lines(markers.shape[0], n_times, args.rate, args.noise, args.seed, ground),
    ]
    if args.coefficients == "reconstructed":
        lines.append("note: " + RECONSTRUCTED_NOTE)
    print("\n".join(lines))
    if len(data) == 0:
        print(f"{PROG}: synth failed: no sample could be simulated", file=sys.stderr)
        return 1

    record = synth_record(
        args.csv, disc=args.disc, coefficients=args.coefficients, flight=rel.flight_name,
        flight_mode=rel.flight_mode, model=model, environment=env, wind=args.wind,
        release_label=rel.label, state0=rel.state0, markers=markers,
        sampling={"rate": args.rate, "duration": duration, "noise": args.noise,
                  "seed": args.seed, "ground": ground},
        solver={"rtol": args.rtol, "atol": args.atol, "max_steps": args.max_steps},
    )  # fmt: skip
    print_written(write_outputs(
        (args.csv, lambda path: write_flight_csv(path, data)),
        (synth_record_path(args.csv), lambda path: write_json(path, record)),
        write_markers,
    ))  # fmt: skip
    return 0
