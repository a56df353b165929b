"""``frisbee sensitivity``: one flight outcome and its gradient with respect to
the 12 initial-state components and the 11 coefficients, or with
``--relative`` the elasticities ∂ log f / ∂ log p."""

import sys
from pathlib import Path

from .._defaults import ACCURATE
from ._common import (
    DEFAULT_FLIGHT,
    DEFAULT_TOL,
    OUTCOME_CHOICES,
    PROG,
    add_environment_options,
    add_model_options,
    add_quiet_option,
    add_release_options,
    add_solver_options,
    add_t_end_option,
    command_parser,
    library_errors,
    outcome_name,
    print_written,
    progress_bar,
    wrap,
    write_outputs,
)
from ._help import (
    ENVIRONMENT_HELP,
    MODEL_HELP,
    OUTCOMES_HELP,
    RECONSTRUCTED_NOTE,
    RELEASE_FORMS_HELP,
)
from ._names import ALL_COEFFICIENT_NAMES, DEFAULT_DISC, TABLE_PARAMETER_NAMES

# The library (and JAX) is imported in run(), so that 'frisbee sensitivity --help'
# does not import it.

T_END = ACCURATE["t_end"]  # [s]: the latest landing time
N_LARGEST = 6  # elasticities listed by size

_INTRO = (
    "The value of one flight outcome and its derivatives with respect to every "
    "initial-state component (x ... gamma_dot) and every coefficient ("
    + " ".join(ALL_COEFFICIENT_NAMES)
    + "; of a table disc, its table scales and rate terms: "
    + " ".join(TABLE_PARAMETER_NAMES)
    + "): one forward-mode Jacobian through the solve, including the moving landing "
    f"time.  The throw always runs to the ground (at most --t-end, default {T_END:g} s)."
)
DESCRIPTION = f"""\
{wrap("", _INTRO)}

Which throw:
  --flight fssh3|bffl8  the paper's release state (Table 3) and coefficient row (table1), but
                        with the ground ON and up to {T_END:g} s, so that it lands.
  --state or --throw without --flight
                        your release, with the disc --disc {DEFAULT_DISC} by default.
  none of them          the same as --flight {DEFAULT_FLIGHT}.

{RELEASE_FORMS_HELP}
{MODEL_HELP}
{ENVIRONMENT_HELP}
{OUTCOMES_HELP}
--relative: the elasticities (p / f) df/dp = d log f / d log p, the relative change of the
outcome per relative change of p (dimensionless, so they can be compared across
parameters); 'undefined' (JSON null) where p = 0 or f = 0.

--json PATH writes {{"outcome": NAME, "value": f, "gradient": {{"state": {{x: ..., ...}},
"coefficients": {{C_lo: ..., ...}}}}, "status": "landed"|"not_landed"|<failure>,
"relative": true|false}} (with --relative the gradient holds the elasticities).

Progress (the gradients done and the time so far; the first compiles the solve, about
20 s) goes to stderr when it is a terminal, unless --quiet.

Exit status: 0 success; 1 the throw did not land (or the solve failed; the JSON is still
written) or an unwritable file; 2 bad arguments or inputs.
"""


def add(subparsers) -> None:
    p = command_parser(subparsers, "sensitivity", DESCRIPTION)
    add_release_options(
        p, f"one of the paper's flights (default without --state/--throw: {DEFAULT_FLIGHT})"
    )
    add_model_options(p)
    p.add_argument(
        "--of",
        required=True,
        type=outcome_name,
        metavar=OUTCOME_CHOICES,
        help="the outcome (see above)",
    )
    p.add_argument("--relative", action="store_true", help="elasticities d log f / d log p")
    p.add_argument("--json", type=Path, metavar="PATH", help="write the result as JSON")
    add_environment_options(p)
    add_t_end_option(p, default=T_END, help=f"latest landing time [s] (default {T_END:g})")
    add_solver_options(p, tol=DEFAULT_TOL)
    add_quiet_option(p)
    p.set_defaults(run=run)


def run(args) -> int:
    from ..io import json_safe, write_json
    from ..sensitivity import sensitivity
    from ..simulation import Status
    from ._resolve import resolve

    rel, model, env, context = resolve(args)
    settings = dict(t_end=args.t_end, rtol=args.rtol, atol=args.atol, max_steps=args.max_steps)
    inputs = (args.of, rel.state0, model.coefficients, model.disc, env)
    with library_errors(), progress_bar(args, 1 + args.relative, "sensitivity", "gradient") as bar:
        grad = sensitivity(*inputs, **settings)
        if bar is not None:
            bar.set(1)
        # Same shapes: the second call reuses the compiled gradient.
        rela = sensitivity(*inputs, relative=True, **settings) if args.relative else None
        if bar is not None and rela is not None:
            bar.set(2)

    lines = [
        f"{rel.label}; {model.label}; ground on; t_end {args.t_end:g} s",
        *context,
        *grad.summary_lines(rel.state0, model.coefficients, rela, largest=N_LARGEST),
    ]
    if args.coefficients == "reconstructed":
        lines.append("note: " + RECONSTRUCTED_NOTE)
    print("\n".join(lines))

    write = lambda path: write_json(path, json_safe((rela or grad).as_json()))  # noqa: E731
    print_written(write_outputs((args.json, write)))
    if grad.status != "landed":
        why = Status.from_label(grad.status).message
        print(f"{PROG}: solve failed: {grad.status}: {why}", file=sys.stderr)
        return 1
    return 0
