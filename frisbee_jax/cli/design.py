"""``frisbee design``: a release designed by gradient descent through the solver
(:func:`frisbee_jax.design_throw`) for one objective, written as JSON and
optionally as a figure of the designed flight and the convergence
(:func:`frisbee_jax.plot.plot_design`).  The summary lines, the progress bar and
the re-simulated flight are the library's (:class:`~frisbee_jax.DesignResult`)."""

import argparse
import sys
import time
from pathlib import Path

from .. import _defaults
from .._defaults import DESIGN
from ._common import (
    PROG,
    SUMMARY_WIDTH,
    THROW_UNITS,
    CLIError,
    add_environment_options,
    add_model_options,
    add_quiet_option,
    add_solver_options,
    add_t_end_option,
    command_parser,
    field_spec,
    finite_float,
    library_errors,
    named_float,
    non_negative_float,
    once,
    positive_float,
    positive_int,
    print_written,
    seed_int,
    show_progress,
    throw_fields,
    wrap,
    write_outputs,
)
from ._help import ENVIRONMENT_HELP, MODEL_HELP_NO_FLIGHT, RECONSTRUCTED_NOTE
from ._names import DEFAULT_BOUNDS, DEFAULT_DISC, DESIGN_FIELDS, THROW_FIELDS

# The library (and JAX) is imported in the functions that use it, so that
# 'frisbee design --help' does not import it.

OBJECTIVES = ("range", "target", "curve", "hover")

T_END = DESIGN["t_end"]  # [s]
DEFAULT_MAX_STEPS = DESIGN["max_steps"]  # the solver's step budget of every flight
DEFAULT_STARTS = 8
DEFAULT_STEPS = 100
# The successive halving of the starts (design/decisions.md D21), the library's defaults.
DEFAULT_PRUNE_EVERY = _defaults.PRUNING["prune_every"]
DEFAULT_PRUNE_TO = _defaults.PRUNING["prune_to"]
DEFAULT_TOL = DESIGN["rtol"]  # looser than simulate's: every step is a derivative solve
DEFAULT_DT = DESIGN["dt"]  # [s]

# Which objective options each objective requires and accepts.
_REQUIRED = {"range": (), "target": ("x", "y"), "curve": ("direction",),
             "hover": ("x", "y", "radius")}  # fmt: skip
_OPTIONAL = {"range": (), "target": ("flight_time",), "curve": ("min_range",),
             "hover": ("z_min",)}  # fmt: skip
_OBJECTIVE_OPTIONS = ("x", "y", "radius", "z_min", "direction", "flight_time", "min_range")
_BOUNDS_TEXT = ", ".join(f"{k} {lo:g}:{hi:g}" for k, (lo, hi) in DEFAULT_BOUNDS.items())
_BUDGET_TEXT = wrap(
    "Budget: ",
    f"--starts N starts (default {DEFAULT_STARTS}) of at most --steps N steps (default "
    f"{DEFAULT_STEPS}; it stops earlier once no start improves), --seed S for the starts and "
    f"the random search.  Every --prune-every K steps (default {DEFAULT_PRUNE_EVERY}; 0: never) "
    f"the worse half of the starts is dropped and no longer solved, down to {DEFAULT_PRUNE_TO} "
    "starts: a design solves about half the flights of all its starts to the end.  The first step "
    "compiles the forward-mode solve: 10-30 s on two cores; a later run takes it "
    "from the cache.",
    indent=0,
    width=88,
)
DESCRIPTION = f"""\
Design a release by gradient descent through the solver: several random starts at once
(Adam on the free Throw fields, each kept inside its bounds by a smooth sigmoid map),
each step a forward-mode derivative of the whole flight to the exact landing.  The best
start is re-simulated and compared with a random search of the same number of flights
in the same bounds.

Objectives (positional):
  range                 maximise the horizontal distance from release to landing [m].
  target --x X --y Y [--flight-time T]
                        land at (X, Y) [m]: minimise the squared miss [m^2]
                        (plus 10 (t_land - T)^2 with a flight time T [s]).
  curve --direction left|right [--min-range R]
                        maximise the heading change of the flight to that side [rad]
                        (left = counter-clockwise from above); with R [m], a quadratic
                        penalty below range R.
  hover --x X --y Y --radius R [--z-min Z]
                        maximise the time [s] spent within R [m] of (X, Y) horizontally
                        at height z >= Z [m] (default 0.5) before landing.

Design variables (Throw fields; see 'frisbee simulate --help' for their meaning):
  --free NAME,...       the fields to optimise; default: those of
{wrap(" " * 24, ", ".join(DESIGN_FIELDS) + " that are not fixed.")}
  --fix NAME=VALUE[,...]
                        (repeatable) fields held at exactly VALUE; every other field
                        that is not free keeps its Throw default.
  --bounds NAME=LO:HI   (repeatable) bounds of a free field; defaults:
{wrap(" " * 24, _BOUNDS_TEXT + ".")}
                        x, y, phi_dot, theta_dot, spin_angle have none: give --bounds
                        to free them.

{MODEL_HELP_NO_FLIGHT}
  Without --disc/--coefficients: the disc {DEFAULT_DISC}; table1/reconstructed are the bffl8 row.

{ENVIRONMENT_HELP}
{_BUDGET_TEXT}

Outputs (written atomically):
  --json PATH           {{"objective", "value", "loss", "throw": {{field: value}},
                        "state0": {{12 states}}, "outcome": {{t_land, x_land, y_land, range,
                        ...}}, "random_search_best", "history" (best loss per step),
                        "status", ...}}; non-finite numbers are null.
  --plot PATH           the designed flight (top view, side view along the ground track,
                        with the target or the hover region), the convergence and the
                        designed flight's state histories (.png, .pdf or .svg); --degrees
                        draws its angles in degrees.

Exit status: 0 success; 1 no start produced a valid flight (the JSON and figure are still
written) or an unwritable file; 2 bad arguments or inputs.
"""


def bounds_spec(text: str) -> tuple[str, tuple[float, float]]:
    """``NAME=LO:HI`` as ``(name, (lo, hi))``."""
    name, parts = field_spec(text, 2, "NAME=LO:HI", "speed=10:25")
    lo, hi = named_float(name, parts[0]), named_float(name, parts[1])
    if not lo < hi:
        raise argparse.ArgumentTypeError(f"{name}: LO must be below HI, got {lo:g}:{hi:g}")
    return name, (lo, hi)


def field_list(text: str) -> tuple[str, ...]:
    """``NAME,...`` over the Throw fields."""
    names = tuple(s.strip() for s in text.split(","))
    for name in names:
        if name not in THROW_FIELDS:
            raise argparse.ArgumentTypeError(
                f"unknown field {name!r}; expected some of {', '.join(THROW_FIELDS)}"
            )
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise argparse.ArgumentTypeError(f"{', '.join(repeated)} given twice")
    return names


def add(subparsers) -> None:
    p = command_parser(subparsers, "design", DESCRIPTION)
    p.add_argument("objective", choices=OBJECTIVES, help="what to optimise (see above)")
    what = p.add_argument_group("objective options")
    what.add_argument("--x", type=finite_float, metavar="X", help="target / region x [m]")
    what.add_argument("--y", type=finite_float, metavar="Y", help="target / region y [m]")
    what.add_argument("--radius", type=positive_float, metavar="R", help="hover radius [m]")
    what.add_argument("--z-min", type=finite_float, metavar="Z", help="hover floor [m] (0.5)")
    what.add_argument("--direction", choices=("left", "right"), help="curve direction")
    what.add_argument(
        "--flight-time", type=positive_float, metavar="T", help="target flight time [s]"
    )
    what.add_argument(
        "--min-range", type=non_negative_float, metavar="R", help="curve minimum range [m]"
    )
    var = p.add_argument_group("design variables")
    var.add_argument("--free", type=field_list, metavar="NAME,...", help="fields to optimise")
    var.add_argument(
        "--fix", action="append", type=throw_fields, metavar="NAME=VALUE[,...]",
        help="a field held fixed (repeatable)",
    )  # fmt: skip
    var.add_argument(
        "--bounds", action="append", type=bounds_spec, metavar="NAME=LO:HI",
        help="bounds of a free field (repeatable)",
    )  # fmt: skip
    add_model_options(p, flight=False)
    add_environment_options(p)
    budget = p.add_argument_group("budget and solver")
    budget.add_argument(
        "--starts", type=positive_int, default=DEFAULT_STARTS, metavar="N",
        help=f"random starts optimised together (default {DEFAULT_STARTS})",
    )  # fmt: skip
    budget.add_argument(
        "--steps", type=positive_int, default=DEFAULT_STEPS, metavar="N",
        help=f"most optimiser steps (default {DEFAULT_STEPS})",
    )  # fmt: skip
    budget.add_argument(
        "--prune-every", type=seed_int, default=DEFAULT_PRUNE_EVERY, metavar="K",
        help=f"drop the worse half of the starts every K steps, down to {DEFAULT_PRUNE_TO} "
        f"(default {DEFAULT_PRUNE_EVERY}; 0: keep them all)",
    )  # fmt: skip
    budget.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (0)")
    add_t_end_option(budget, default=T_END, help=f"latest landing time [s] (default {T_END:g})")
    add_solver_options(budget, tol=DEFAULT_TOL, dt=DEFAULT_DT, max_steps=DEFAULT_MAX_STEPS,
                       dt_help="output grid of the objectives [s]")  # fmt: skip
    p.add_argument("--json", type=Path, required=True, metavar="PATH", help="the result")
    p.add_argument("--plot", type=Path, metavar="PATH", help="a figure (.png/.pdf/.svg)")
    p.add_argument("--degrees", action="store_true", help="angles in the figure in degrees")
    add_quiet_option(p)
    p.set_defaults(run=run)


def _option(name: str) -> str:
    return "--" + name.replace("_", "-")


def build_objective(args):
    """The objective of the positional argument and its options."""
    kind = args.objective
    for name in _REQUIRED[kind]:
        if getattr(args, name) is None:
            raise CLIError(f"the {kind} objective requires {_option(name)}")
    allowed = _REQUIRED[kind] + _OPTIONAL[kind]
    for name in _OBJECTIVE_OPTIONS:
        if name not in allowed and getattr(args, name) is not None:
            users = [k for k in OBJECTIVES if name in _REQUIRED[k] + _OPTIONAL[k]]
            raise CLIError(
                f"argument {_option(name)}: not used by the {kind} objective "
                f"(only by {' and '.join(users)})"
            )
    from .. import Curve, Hover, Range, Target

    if kind == "range":
        return Range()
    if kind == "target":
        return Target(x=args.x, y=args.y, flight_time=args.flight_time)
    if kind == "curve":
        return Curve(direction=args.direction, min_range=args.min_range)
    z_min = {} if args.z_min is None else {"z_min": args.z_min}
    return Hover(x=args.x, y=args.y, radius=args.radius, **z_min)


def design_variables(args) -> tuple[tuple[str, ...], dict, dict]:
    """``(free, fixed, bounds)`` of ``--free``, ``--fix`` and ``--bounds``, checked."""
    from .._checks import rule_error  # the height is the release's z

    fixed = once((kv for group in args.fix or () for kv in group.items()), "fix")
    bounds = once(args.bounds or (), "bounds")
    free = args.free if args.free is not None else tuple(f for f in DESIGN_FIELDS if f not in fixed)
    both = [n for n in free if n in fixed]
    if args.free is not None and both:
        raise CLIError(f"argument --fix: {', '.join(both)} cannot be both free (--free) and fixed")
    if not free:
        raise CLIError("argument --fix: nothing to design: every design field is fixed")
    for name in bounds:
        if name not in free:
            raise CLIError(f"argument --bounds: {name} is not free (bounds apply to free fields)")
    for name in free:
        if name not in bounds and name not in DEFAULT_BOUNDS:
            raise CLIError(
                f"argument --free: {name} has no default bounds; give --bounds {name}=LO:HI"
            )
    lowest = {"--fix: height": fixed.get("height"), "--bounds: height LO": bounds.get("height")}
    for what, z in lowest.items():
        z = z[0] if isinstance(z, tuple) else z
        why = None if z is None else rule_error("release_above_ground", z=z)
        if why is not None:
            raise CLIError(f"argument {what}: {why}")
    return free, fixed, bounds


def _describe_variables(free, fixed, bounds) -> str:
    merged = {**DEFAULT_BOUNDS, **bounds}
    text = "free " + ", ".join(
        f"{n} {merged[n][0]:g}:{merged[n][1]:g} {THROW_UNITS[n]}" for n in free
    )
    if fixed:
        text += "; fixed " + ", ".join(f"{n} {v:g} {THROW_UNITS[n]}" for n, v in fixed.items())
    return text


def design_throw(*args, **kwargs):
    """:func:`frisbee_jax.design_throw`, imported when it is first called (a module
    attribute, so that a test can replace it)."""
    from .. import design_throw

    return design_throw(*args, **kwargs)


def run(args) -> int:
    from ..io import json_safe, write_json
    from ..plot import plot_design, save_figure
    from ._resolve import aero, context_lines, environment

    objective = build_objective(args)
    free, fixed, bounds = design_variables(args)
    model = aero(args)
    env, environment_lines = environment(args)

    start = time.perf_counter()
    if show_progress(args):
        print(
            f"{PROG} design: {objective.name}, {args.starts} starts x at most {args.steps} "
            "steps, then a random search of the same budget (the first step compiles the "
            "solve: 10-30 s; a rerun takes it from the cache)",
            file=sys.stderr,
            flush=True,
        )
    solver = dict(t_end=args.t_end, rtol=args.rtol, atol=args.atol, max_steps=args.max_steps)
    with library_errors():
        result = design_throw(
            objective, model.coefficients, model.disc, env, free=free, fixed=fixed,
            bounds=bounds, starts=args.starts, steps=args.steps, seed=args.seed, dt=args.dt,
            prune_every=args.prune_every or None, progress=show_progress(args), **solver,
        )  # fmt: skip
    ok = result.throw is not None

    def figure(path):
        flight = result.flight(model.coefficients, model.disc, env, **solver)
        title = f"{PROG} design {objective.name}: {model.label}"
        fig = plot_design(result, objective, flight, title=title, degrees=args.degrees,
                          environment=env)  # fmt: skip
        save_figure(fig, path)

    written = write_outputs(
        (args.json, lambda path: write_json(path, json_safe(result.as_json()))),
        (args.plot, figure),
    )
    variables = f"{objective.name}; {_describe_variables(free, fixed, bounds)}"
    lines = [
        wrap("design       ", variables, width=SUMMARY_WIDTH),
        f"model        {model.label}; dt {args.dt:g} s, t_end {args.t_end:g} s; "
        f"rtol {args.rtol:g}, atol {args.atol:g}; seed {args.seed}",
        *context_lines(args, model, environment_lines),
        *result.summary_lines(objective, args.steps),
    ]
    if args.coefficients == "reconstructed":
        lines.append(wrap("note: ", RECONSTRUCTED_NOTE, indent=6, width=SUMMARY_WIDTH))
    lines.append(f"time         {result.seconds:.1f} s for the design, "
                 f"{time.perf_counter() - start:.1f} s in all")  # fmt: skip
    print("\n".join(lines))
    print_written(written)
    if not ok:
        print(f"{PROG}: design failed: {result.status}", file=sys.stderr)
        return 1
    return 0
