"""``frisbee sweep``: many throws at once, either a full grid over ``Throw`` fields
(``--vary``) or the release states of a CSV file (``--states``), to a CSV of
outcomes, a short summary and optionally a figure."""

import argparse
import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from .._defaults import THROUGHPUT
from ._common import (
    OUTCOME_CHOICES,
    PROG,
    SUMMARY_WIDTH,
    THROW_DEFAULTS,
    CLIError,
    add_environment_options,
    add_model_options,
    add_quiet_option,
    add_solver_options,
    add_t_end_option,
    command_parser,
    field_spec,
    library_errors,
    named_float,
    once,
    outcome_name,
    positive_int,
    show_progress,
    throw_fields,
    wrap,
    write_outputs,
    writing,
)
from ._help import (
    ENVIRONMENT_HELP,
    MODEL_HELP_NO_FLIGHT,
    OUTCOMES_HELP,
    RECONSTRUCTED_NOTE,
)
from ._names import DEFAULT_DISC, OUTCOME_NAMES, STATE_NAMES, THROW_FIELDS

# NumPy and the library (and JAX) are imported in the functions that
# use them, so that 'frisbee sweep --help' does not import them.
if TYPE_CHECKING:
    import numpy as np

T_END = THROUGHPUT["t_end"]  # [s]
DEFAULT_TOL = THROUGHPUT["rtol"]  # sweep's: looser than simulate's 1e-8, for throughput
MAX_THROWS = 10_000_000
# Throws per compiled call and device: about 0.6 s of work on a quiet core (~1,600
# throws/s with the loop emitter, D23), a few seconds on a slow shared one, so that
# the progress moves and an interrupted sweep loses little; with 64 lanes, 16 throws
# a lane, so the lanes idle little at the end of a chunk.  On the benchmark's 20,000
# throws, two devices: 5.7-6.0 s and lane efficiency 0.93, against 6.3-7.4 s and
# 0.86 with 512 a device (design/decisions.md, D23).
CHUNK_PER_DEVICE = 1024
LANES = 64

_DEFAULTS = ", ".join(f"{k} {v:g}" for k, v in THROW_DEFAULTS.items())
DESCRIPTION = f"""\
Evaluate many throws at once (batched and compiled once, in chunks of --chunk-size, over
every device JAX sees) and write one CSV row of outcomes per throw.

Which throws (exactly one of):
  --vary NAME=START:STOP:N  (repeatable)
                        a full grid over the Throw fields NAME, each taking
                        numpy.linspace(START, STOP, N); rows in C order of the fields in the
                        order given (the first varies slowest).  Fields:
{wrap(" " * 24, ", ".join(THROW_FIELDS) + ".")}
                        --fixed NAME=VALUE[,NAME=VALUE...] (repeatable) sets others; the
                        rest keep the Throw defaults:
{wrap(" " * 24, _DEFAULTS + "; see 'frisbee simulate --help' for their meaning.")}
  --states FILE.csv     release states, one per row: a header naming the 12 state columns
                        {",".join(STATE_NAMES)}
                        in any order (a 'frisbee simulate --csv' file without its t column),
                        then numbers; a row with NaN is kept and marked invalid_input.

{MODEL_HELP_NO_FLIGHT}
  Without --disc/--coefficients: the disc {DEFAULT_DISC}; table1/reconstructed are the bffl8 row.

{ENVIRONMENT_HELP}
{OUTCOMES_HELP}
Output CSV (--csv PATH): the input columns (the varied then the fixed fields, or the 12
state columns), then {",".join(OUTCOME_NAMES)},status
with status landed, not_landed (still in the air at --t-end) or the solver's failure
reason (e.g. invalid_input, max_steps_reached); one row per throw in input order, numbers
in full (round-trip) precision.  A throw that did not land has NaN in every outcome
column (never 0), and the summary counts each status.

Long sweeps lose nothing: each chunk of --chunk-size throws is appended to PATH.part as
soon as it is done (flushed to disk), and the journal PATH.part.json records how much of
it is whole, with a fingerprint of the inputs and settings.  PATH itself appears only when
every throw is done.  After Ctrl-C or a kill, run the same command with --resume: the
finished throws are kept, the rest are flown, and PATH is the file an uninterrupted run
writes.  A --resume of other inputs or settings (throws, model, solver settings, chunk
size or device count, version) is refused; without --resume an interrupted PATH.part is
never overwritten.

--plot PATH (.png, .pdf or .svg) shows --of (default range) over the throws that landed:
a heat map with two varied fields (N > 1; other cells masked, the best marked), a line with
one, otherwise a histogram.  The summary names the best throw (largest --of that landed).

Exit status: 0 success, also when some throws did not land or failed (they are marked per
row and counted); 1 an unwritable file; 2 bad arguments or inputs; 130 interrupted (the
finished throws are kept for --resume).
"""

_VARY_FORM = "NAME=START:STOP:N"


def vary_spec(text: str) -> "tuple[str, np.ndarray]":
    """``NAME=START:STOP:N`` as ``(name, numpy.linspace(START, STOP, N))``."""
    import numpy as np

    name, parts = field_spec(text, 3, _VARY_FORM, "speed=10:16:3")
    start, stop = named_float(name, parts[0]), named_float(name, parts[1])
    try:
        n = int(parts[2])
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{name}: N {parts[2].strip()!r} is not an integer"
        ) from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"{name}: N must be at least 1, got {n}")
    return name, np.linspace(start, stop, n)


def add(subparsers) -> None:
    p = command_parser(subparsers, "sweep", DESCRIPTION)
    which = p.add_mutually_exclusive_group(required=True)
    which.add_argument(
        "--vary", action="append", type=vary_spec, metavar=_VARY_FORM, help="a grid axis"
    )
    which.add_argument("--states", type=Path, metavar="FILE.csv", help="release states")
    p.add_argument(
        "--fixed",
        action="append",
        type=throw_fields,
        metavar="NAME=VALUE[,...]",
        help="a Throw field that is not varied (with --vary)",
    )
    add_model_options(p, flight=False)
    add_environment_options(p)
    p.add_argument("--csv", type=Path, required=True, metavar="PATH", help="the outcomes CSV")
    p.add_argument("--plot", type=Path, metavar="PATH", help="a figure of --of (.png/.pdf/.svg)")
    p.add_argument(
        "--of",
        type=outcome_name,
        default="range",
        metavar=OUTCOME_CHOICES,
        help="the outcome of the plot and the best throw (default range)",
    )
    p.add_argument(
        "--chunk-size",
        type=positive_int,
        default=None,
        metavar="N",
        help=f"throws per compiled call, appended to the CSV as each is done (default "
        f"{CHUNK_PER_DEVICE} per device, flown {LANES} at a time on each)",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue an interrupted sweep of the same inputs (see above)",
    )
    add_quiet_option(p)
    add_t_end_option(p, default=T_END, help=f"latest landing time [s] (default {T_END:g})")
    add_solver_options(p, tol=DEFAULT_TOL)
    p.set_defaults(run=run)


def _grid(args):
    """(releases, input columns, varied axes) of ``--vary`` and ``--fixed``."""
    from ..throw import Throw

    varied = once(args.vary, "vary")
    fixed = once((kv for group in args.fixed or () for kv in group.items()), "fixed")
    for name in fixed:
        if name in varied:
            raise CLIError(f"argument --fixed: {name} is also varied (--vary {name}=...)")
    n = math.prod(len(axis) for axis in varied.values())
    if n > MAX_THROWS:
        raise CLIError(f"argument --vary: the grid has {n} throws; at most {MAX_THROWS} allowed")
    try:
        throws, columns = Throw.grid(varied, fixed)  # C order: the first field varies slowest
    except ValueError as e:
        raise CLIError(f"argument --vary/--fixed: {e}") from None
    return throws, columns, varied


def _states(path: Path):
    from ..io import read_states_csv

    try:
        states = read_states_csv(path)
    except OSError as e:
        raise CLIError(f"cannot read states file {str(path)!r}: {e.strerror or e}") from None
    except UnicodeDecodeError:
        raise CLIError(f"cannot read states file {str(path)!r}: not UTF-8 text") from None
    except ValueError as e:
        raise CLIError(str(e)) from None
    if len(states) > MAX_THROWS:
        raise CLIError(f"states file {str(path)!r}: {len(states)} rows; at most {MAX_THROWS}")
    return states, dict(zip(STATE_NAMES, states.T, strict=True))


def run(args) -> int:
    import jax
    import numpy as np

    from .._resumable import ChunkedTable
    from ..plot import plot_sweep, save_figure
    from ..sweep import TABLE_OUTPUTS, fingerprint, sweep
    from ._resolve import aero, context_lines, environment

    if args.states is not None and args.fixed:
        raise CLIError("argument --fixed: not allowed with argument --states")
    model = aero(args)
    env, environment_lines = environment(args)
    if args.states is not None:
        releases, columns = _states(args.states)
        varied = None
        what = f"states from {args.states}"
    elif len(args.vary) == 1:
        releases, columns, varied = _grid(args)
        what = f"{len(args.vary[0][1])} values of {args.vary[0][0]}"
    else:
        releases, columns, varied = _grid(args)
        shape = " x ".join(str(len(a)) for a in varied.values())
        what = f"{shape} grid of {', '.join(varied)}"
    n = len(next(iter(columns.values())))

    start = time.perf_counter()
    header = (*columns, *TABLE_OUTPUTS)
    inputs = np.column_stack(list(columns.values()))
    n_devices = len(jax.devices())
    chunk_size = args.chunk_size or CHUNK_PER_DEVICE * n_devices
    settings = (args.t_end, args.rtol, args.atol, args.max_steps)
    prints = fingerprint(header, inputs, model.coefficients, model.disc, env, settings,
                                chunk_size, n_devices, LANES)  # fmt: skip
    with library_errors(), writing():
        table = ChunkedTable(args.csv, header, n, prints, resume=args.resume)
    if args.resume and table.resumed == 0:
        print(f"{PROG}: nothing to resume for {args.csv}: starting at the first throw",
              file=sys.stderr)  # fmt: skip
    kept = table.kept_rows()  # an interrupted run's, before the new rows are appended

    try:
        with writing():
            result = sweep(
                releases, model.coefficients, model.disc, env, chunk_size=chunk_size,
                lanes=LANES, t_end=args.t_end, rtol=args.rtol, atol=args.atol,
                max_steps=args.max_steps, progress=show_progress(args), start=table.rows_done,
                on_chunk=lambda chunk: table.append(chunk.rows(inputs)),
            )  # fmt: skip
    except ValueError as e:
        table.discard_if_empty()
        raise CLIError(str(e)) from None
    except KeyboardInterrupt:
        print(
            f"{PROG}: interrupted: {table.rows_done} of {n} throws are kept in {table.part}; "
            "run the same command with --resume to continue",
            file=sys.stderr,
        )
        return 130
    with writing():
        table.finish()

    result = result.after_rows(kept)  # every throw, for the summary and the figure
    figure = plot_sweep(result, args.of, columns, varied, title=what) if args.plot else None
    written = [str(args.csv), *write_outputs((args.plot, lambda p: save_figure(figure, p)))]

    shown = list(varied) if varied is not None else list(STATE_NAMES)
    lines = [
        f"sweep        {n} throws: {what}",
        f"model        {model.label}; t_end {args.t_end:g} s; rtol {args.rtol:g}, "
        f"atol {args.atol:g}",
        *context_lines(args, model, environment_lines),
        *result.summary_lines(args.of, {k: columns[k] for k in shown}, width=SUMMARY_WIDTH),
    ]
    if args.coefficients == "reconstructed":
        lines.append(wrap("note: ", RECONSTRUCTED_NOTE, indent=6, width=SUMMARY_WIDTH))
    if table.resumed:
        lines.append(f"resumed      at row {table.resumed + 1}: {table.resumed} throws kept "
                     "from the interrupted run")  # fmt: skip
    lines += [
        f"time         {result.seconds:.1f} s for the sweep ({result.n_chunks} chunk(s) of "
        f"{result.chunk_size} on {result.n_devices} device(s), lane efficiency "
        f"{result.lane_efficiency:.2f}), {time.perf_counter() - start:.1f} s in all",
        "wrote        " + ", ".join(written),
    ]
    print("\n".join(lines))
    failures = result.failures()
    if failures:
        reasons = ", ".join(f"{k} {v}" for k, v in failures.items())
        print(f"{PROG}: {sum(failures.values())} of {n} throws failed ({reasons}); see the "
              "status column", file=sys.stderr)  # fmt: skip
    return 0
