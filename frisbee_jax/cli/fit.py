"""``frisbee fit``: identifies shared aerodynamic coefficients (and each flight's
initial state) from tracked marker positions, as in the paper's section 3."""

import argparse
import sys
import warnings
from pathlib import Path

# The library (and JAX) is imported in the functions that run the command, so that
# 'frisbee fit --help' does not import it.
from ._common import (
    DEFAULT_FLIGHT,
    DEFAULT_TOL,
    PROG,
    CLIError,
    add_environment_options,
    add_markers_option,
    add_model_options,
    add_quiet_option,
    add_solver_options,
    command_parser,
    library_errors,
    markers_from,
    non_negative_float,
    one_line,
    positive_int,
    print_written,
    progress_bar,
    write_outputs,
)
from ._help import ENVIRONMENT_HELP, MARKERS_HELP, RECONSTRUCTED_NOTE
from ._names import (
    ALL_COEFFICIENT_NAMES,
    COEFFICIENT_NAMES,
    DEFAULT_DISC,
    FLIGHT_COLUMNS,
    TABLE_PARAMETER_NAMES,
)

DEFAULT_FREE = COEFFICIENT_NAMES[:5]  # C_lo C_la C_do C_da C_Ma, the paper's first five
DEFAULT_LM_STEPS = 100
DEFAULT_PERTURB = 0.2  # the start of a synth-record fit: 20 % off the recorded values

DESCRIPTION = f"""\
Fit one set of aerodynamic coefficients shared by all the flights, and each flight's
initial 12-state (at its first sample), to tracked marker positions: simulate each
flight (ground off), predict the markers, and minimise the sum of squared position
residuals with Levenberg-Marquardt (exact forward-mode Jacobians through the solver).
Progress goes to stderr; a table of the fitted coefficients with standard errors
(first-order, for independent Gaussian noise), the RMS residual per flight and overall
and the solver status to stdout.

Inputs:
  FLIGHT.csv ...  one flight CSV per flight, header {",".join(FLIGHT_COLUMNS)} (any order):
                  time [s], marker index (0 ... n_markers - 1, the row of the marker
                  file), inertial position [m] (z up); each marker's times increasing.
                  Rows with a NaN are dropped (with a warning).  'frisbee synth' writes
                  such files.

{MARKERS_HELP}\
  'frisbee synth --markers default --write-markers PATH' writes the default layout as a
  marker file, e.g. to edit it.

Unknowns:
  --free C_lo,C_la,...  the coefficients to estimate (default: the paper's first five,
                  {",".join(DEFAULT_FREE)}); 'paper' for the paper's eight, 'all' for
                  every coefficient:
                  {" ".join(ALL_COEFFICIENT_NAMES)}.
                  The others keep their start values.
  Start values (mutually exclusive; they also fix the model's options):
  --disc NAME|PATH.json     a disc preset (its coefficients and mass properties) or a
                  coefficients file; default {DEFAULT_DISC}.
  --coefficients table1|reconstructed|PATH.json
                  a paper set (the {DEFAULT_FLIGHT} row) or a coefficients file, with the Table 2
                  disc.  'reconstructed' is a hypothesis (see 'frisbee simulate --help').
  Synthetic data: without --disc/--coefficients, a flight written by 'frisbee synth'
                  (its record FLIGHT.csv.json beside it) is fitted with the model and the
                  environment that made it (unless --wind/--air-density/... are given),
                  from a start perturbed by --perturb, and the table shows the recorded
                  values beside the fitted ones.
  --perturb F     start the free coefficients at their values times 1 + F, 1 - F, 1 + F,
                  ... in turn (default {DEFAULT_PERTURB:g} for a synth record, else 0).
  The initial states start from the markers (rigid-body fits of the first samples).

{ENVIRONMENT_HELP}
Outputs (written atomically; parent directories are created):
  --json PATH  {{"coefficients": {{name: value}}, "std_errors": {{name: value}},
               "initial_states": [{{x, ..., gamma_dot}}, ...], "rms_m", "rms_per_flight_m": [...],
               "status"}} plus more detail (all coefficients, state errors, correlations,
               non-identifiable directions, ...); null for a non-finite number.
  --plot PATH  measured (symbols) and predicted (lines) marker x-y paths of each flight
               (as the paper's Fig. 3) and the residuals of all flights end to end
               (Fig. 4); .png, .pdf or .svg.

A fit that does not succeed says so: its
status in the table and the JSON, "fit failed" in the figure's title, and exit status 1.

Exit status: 0 success; 1 the fit did not succeed (the files are still written) or an
unwritable file; 2 bad arguments or inputs.
"""


def free_names(text: str) -> tuple[str, ...] | str:
    """``--free``: comma-separated coefficient names (of a linear or a table disc),
    ``paper`` or ``all`` (the keyword itself: resolved against the disc in ``run``)."""
    if text.strip() in ("all", "paper"):
        return text.strip()
    names = tuple(n.strip() for n in text.split(","))
    known = ALL_COEFFICIENT_NAMES + TABLE_PARAMETER_NAMES
    unknown = [n for n in names if n not in known]
    if unknown:
        raise argparse.ArgumentTypeError(
            f"unknown coefficient(s) {', '.join(map(repr, unknown))}; expected some of "
            f"{','.join(ALL_COEFFICIENT_NAMES)} (a linear disc), "
            f"{','.join(TABLE_PARAMETER_NAMES)} (a table disc), 'paper' or 'all'"
        )
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise argparse.ArgumentTypeError(f"{', '.join(repeated)} given more than once")
    return names


def add(subparsers) -> None:
    p = command_parser(subparsers, "fit", DESCRIPTION)
    p.add_argument("flights", nargs="+", type=Path, metavar="FLIGHT.csv", help="flight CSV(s)")
    add_markers_option(p)
    p.add_argument(
        "--free",
        type=free_names,
        default=DEFAULT_FREE,
        metavar="C_lo,C_la,...|paper|all",
        help=f"coefficients to estimate (default {','.join(DEFAULT_FREE)})",
    )
    add_model_options(
        p,
        disc_help=f"start: disc preset or coefficients file (default {DEFAULT_DISC})",
        coefficients_help="start: paper coefficient set (bffl8 row) or file",
    )
    add_environment_options(p)
    add_solver_options(p, tol=DEFAULT_TOL)
    p.add_argument(
        "--max-lm-steps",
        type=positive_int,
        default=DEFAULT_LM_STEPS,
        metavar="N",
        help=f"Levenberg-Marquardt step budget (default {DEFAULT_LM_STEPS})",
    )
    p.add_argument(
        "--perturb",
        type=non_negative_float,
        metavar="F",
        help=f"start the free coefficients F off their values, alternating +/- (default "
        f"{DEFAULT_PERTURB:g} from a synth record, else 0)",
    )
    p.add_argument("--json", type=Path, metavar="PATH", help="write the fit as JSON")
    p.add_argument("--plot", type=Path, metavar="PATH", help="write a figure (.png/.pdf/.svg)")
    add_quiet_option(p)
    p.set_defaults(run=run)


def _read_flights(paths, n_markers: int) -> list:
    from ..io import read_flight_csv

    flights = []
    for path in paths:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                flights.append(read_flight_csv(path, n_markers))
            except ValueError as e:
                raise CLIError(str(e)) from None
            except OSError as e:
                raise CLIError(
                    f"cannot read flight file {str(path)!r}: {e.strerror or e}"
                ) from None
        for w in caught:
            print(f"{PROG}: warning: {one_line(w.message)}", file=sys.stderr)
    return flights


def _resolve_free(free, coefficients) -> tuple[str, ...]:
    """``--free`` against the disc's own parameters: ``all`` is every one of them,
    ``paper`` the paper's eight (a linear disc only); a name the disc does not have is
    an error."""
    names = tuple(coefficients.parameter_names)
    linear = names == ALL_COEFFICIENT_NAMES
    if free == "all":
        return names
    if free == "paper":
        if not linear:
            raise CLIError("--free paper: a table disc has no paper coefficients; "
                           f"its parameters are {','.join(names)}")  # fmt: skip
        return COEFFICIENT_NAMES
    if free == DEFAULT_FREE and not linear:
        raise CLIError(f"a table disc needs --free: some of {','.join(names)}")
    missing = [n for n in free if n not in names]
    if missing:
        kind = "linear" if linear else "table"
        raise CLIError(f"--free {','.join(missing)}: not a parameter of this {kind} disc "
                       f"(its parameters: {','.join(names)})")  # fmt: skip
    return tuple(free)


def _recorded_setup(args):
    """The synth record shared by the flights, or None (some flight has none, or the
    model is given): raises CLIError for flights made with different models."""
    from ..io import read_synth_record, same_synth_setup, synth_record_path

    with library_errors():
        records = [read_synth_record(path) for path in args.flights]
    given = [r for r in records if r is not None]
    if not given or args.disc is not None or args.coefficients is not None:
        return None
    if len(given) < len(records):
        missing = next(p for p, r in zip(args.flights, records, strict=True) if r is None)
        raise CLIError(
            f"{missing} has no synth record ({synth_record_path(missing).name}) but other flights "
            "have: give the start model with --disc or --coefficients"
        )
    if not all(same_synth_setup(given[0], r) for r in given[1:]):
        raise CLIError(
            "the flights were synthesised with different models or environments: give the "
            "start model with --disc or --coefficients"
        )
    return given[0]


def _environment_given(args) -> bool:
    options = ("wind", "air_density", "altitude", "temperature", "gravity")
    return any(getattr(args, o) is not None for o in options)


def run(args) -> int:
    import numpy as np

    from .. import fit
    from ..fit import perturbed
    from ..io import synth_record_environment, synth_record_model, write_json
    from ..plot import plot_fit, save_figure
    from ._resolve import aero, environment

    markers, markers_label = markers_from(args.markers)
    record = _recorded_setup(args)
    notes = []
    if record is None:
        model = aero(args, DEFAULT_FLIGHT, flight_mode=False)
    else:
        disc, coefficients, flight, flight_mode = synth_record_model(record)
        model = aero(argparse.Namespace(disc=disc, coefficients=coefficients), flight, flight_mode)
        if model.coefficients.as_dict() != record["model"]["values"]:
            notes.append(
                f"warning      the model {model.label} differs from the one recorded by "
                "'frisbee synth' (its values changed since)"
            )
        recorded_markers = np.asarray(record["markers"], dtype=float)
        if recorded_markers.shape != markers.shape or not np.allclose(recorded_markers, markers):
            notes.append("warning      --markers differs from the markers recorded by synth")
    if record is not None and not _environment_given(args):
        env = synth_record_environment(record)
        environment_lines = ["environment  as recorded by synth"]
    else:
        env, environment_lines = environment(args)
    perturb = args.perturb
    if perturb is None:
        perturb = DEFAULT_PERTURB if record is not None else 0.0
    args.free = _resolve_free(args.free, model.coefficients)
    start = perturbed(model.coefficients, args.free, perturb)
    truth = None if record is None else record["model"]["values"]
    flights = _read_flights(args.flights, markers.shape[0])

    origin = " (recorded by synth)" if record is not None else ""
    shift = f", perturbed by {perturb:g}" if perturb else ""
    header = (
        f"{len(flights)} flight(s); start {model.label}{origin}{shift}; free {','.join(args.free)}"
    )
    lines = [
        header,
        *model.lines,
        *environment_lines,
        f"markers      {markers.shape[0]} ({markers_label})",
        *notes,
    ]
    if model.label.endswith("reconstructed (bffl8 row)") or args.coefficients == "reconstructed":
        lines.append("note: " + RECONSTRUCTED_NOTE)
    print("\n".join(lines), flush=True)
    with library_errors(), progress_bar(args, args.max_lm_steps, "fit", "LM step") as bar:

        def show(step, accepted, rms):
            bar.set(step + 1, f"RMS {rms:.4g} m, {accepted} accepted")

        result = fit(
            flights, markers, start, free=args.free, disc=model.disc, environment=env,
            rtol=args.rtol, atol=args.atol, max_steps=args.max_steps,
            max_steps_lm=args.max_lm_steps, progress=False if bar is None else show,
        )  # fmt: skip
    print("\n".join(["", *result.summary_lines(start, args.flights, truth)]))

    title = f"{PROG} fit: {header}"  # plot_fit adds "fit failed: ..." to a failure
    print_written(write_outputs(
        (args.json, lambda path: write_json(path, result.as_json())),
        (args.plot, lambda path: save_figure(plot_fit(flights, result, args.flights, title=title),
                                             path)),
    ))  # fmt: skip
    if result.status != "successful":
        print(f"{PROG}: fit failed: {result.status}", file=sys.stderr)
        return 1
    return 0
