"""The ``frisbee`` command line: a thin shell over the public API.

Subcommands, one module each:

* ``frisbee simulate`` (:mod:`.simulate`) — one throw; prints a summary and
  optionally writes the trajectory (CSV), a JSON summary and a figure;
* ``frisbee demo`` (:mod:`.demo`) — the paper's two flights with both coefficient
  presets, compared with the numbers of the paper's section 4;
* ``frisbee discs`` (:mod:`.discs`) — the disc presets; its ``--help`` explains
  every coefficient and the coefficients file format;
* ``frisbee sensitivity`` (:mod:`.sensitivity`) — the gradient (or elasticities)
  of one flight outcome with respect to the release and every coefficient;
* ``frisbee sweep`` (:mod:`.sweep`) — a grid of throws or a file of release
  states, batched, to a CSV of outcomes and a figure;
* ``frisbee design`` (:mod:`.design`) — a release designed by gradient descent
  through the solver (range, target, curve, hover), to JSON and a figure.

The shared options and their resolution live in :mod:`._common`.

Exit codes: 0 success; 1 a failed solve (the requested files are still
written) or a file that cannot be written; 2 bad arguments or inputs, reported
as one line ``frisbee: error: ...`` on stderr.

Each subcommand module has ``add(subparsers)``, which registers its parser with
``run(args) -> int`` as the default ``run``; :data:`_COMMANDS` lists them.
"""

import os
import sys

from .. import __version__
from . import demo, design, discs, fit, sensitivity, simulate, sweep, synth
from ._common import (
    PROG,
    CLIError,
    Formatter,
    Parser,
    WriteError,
    enable_float64,
    glue_negative_values,
    one_line,
)

__all__ = ["main"]

_COMMANDS = (simulate, demo, discs, sensitivity, sweep, design, synth, fit)


def _parser() -> Parser:
    parser = Parser(
        prog=PROG,
        description=(
            "frisbee_jax: a differentiable Frisbee flight simulator (Hubbard & Hummel, "
            "'Simulation of Frisbee Flight').  Run 'frisbee COMMAND --help' for details."
        ),
        formatter_class=Formatter,
        allow_abbrev=False,
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for command in _COMMANDS:
        command.add(subparsers)
    for p in subparsers.choices.values():
        p.allow_abbrev = False
    return parser


def main(argv: list[str] | None = None) -> int:
    """Runs the ``frisbee`` command line; returns the exit status."""
    enable_float64()
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        args = _parser().parse_args(glue_negative_values(argv))
        return args.run(args)
    except SystemExit as e:  # --help and --version
        return e.code if isinstance(e.code, int) else 0
    except CLIError as e:
        print(f"{PROG}: error: {one_line(e)}", file=sys.stderr)
        return 2
    except WriteError as e:
        print(f"{PROG}: error: {one_line(e)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader of stdout went away ('frisbee discs | head'): not an error of
        # ours.  Point stdout at /dev/null so that Python's exit flush stays quiet.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
