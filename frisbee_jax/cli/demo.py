"""``frisbee demo``: a maximal-range throw designed by gradient descent on the
default disc (the headline feature), then the paper's two flights with both
coefficient presets, compared with the numbers of the paper's section 4."""

import concurrent.futures
import sys
import time
from pathlib import Path

# The library (and JAX) is imported in the functions that run the command, so that
# 'frisbee demo --help' does not import it.
from ._common import (
    PROG,
    SUMMARY_WIDTH,
    THROW_UNITS,
    command_parser,
    wrap,
    writing,
)
from ._help import RECONSTRUCTED_NOTE
from ._names import DEFAULT_DISC, FLIGHTS

# The demo's design: a maximal-range throw on the default disc, a strong backhand
# (20 m/s, spin -80 rad/s along +x) with the angles and the height free in their
# default bounds; a small budget, because the design is the slowest part of the demo.
DESIGN_FREE = ("launch_angle", "nose", "roll", "height")
DESIGN_FIXED = {"speed": 20.0, "spin": -80.0, "heading": 0.0}
DESIGN_STARTS = 4
DESIGN_STEPS = 40
DESIGN_TOL = 1e-6
DESIGN_DT = 0.05  # [s]

_FIXED_TEXT = ", ".join(f"{k} {v:g} {THROW_UNITS[k]}" for k, v in DESIGN_FIXED.items())
_DESIGN_TEXT = (
    f"Design a maximal-range throw by gradient descent through the solver on the default "
    f"disc {DEFAULT_DISC} ({_FIXED_TEXT} fixed; "
    f"{', '.join(DESIGN_FREE)} free; {DESIGN_STARTS} starts x {DESIGN_STEPS} steps, rtol = atol "
    f"= {DESIGN_TOL:g}), compared with a random search of the same number of flights "
    "('frisbee design' does this for any objective).  Writes design_range.json and "
    "design_range.png (the flight and the convergence) into DIR.  --no-design skips it (it "
    "is the slowest part of the demo)."
)

DESCRIPTION = f"""\
{wrap("", _DESIGN_TEXT)}

Then simulate the paper's two flights (fssh3 for 0.5 s, bffl8 for 1.0 s, ground off, as in
section 4) with both coefficient sets, table1 (as printed) and reconstructed, and compare
them with the numbers of the paper's section 4.

Writes into DIR: <flight>_<set>.csv (101 rows each: every 5 ms for fssh3, every 10 ms for
bffl8, so that all runs of one set share one compiled solver), <flight>_states.png and
<flight>_path.png (both sets overlaid; --degrees draws the angles in degrees), and
summary.txt (the printed table).

{RECONSTRUCTED_NOTE}
"""


def add(subparsers) -> None:
    p = command_parser(subparsers, "demo", DESCRIPTION)
    p.add_argument(
        "--out",
        type=Path,
        default=Path("frisbee-output"),
        metavar="DIR",
        help="output directory (default: frisbee-output)",
    )
    p.add_argument(
        "--no-design",
        dest="design",
        action="store_false",
        help="skip the designed maximal-range throw (the paper's flights only)",
    )
    p.add_argument("--degrees", action="store_true", help="angles in the figures in degrees")
    p.set_defaults(run=run)


def _design_range():
    """The demo's design (see DESIGN_*), its objective and the designed flight."""
    from .. import Environment, Range, design_throw, disc_preset

    preset = disc_preset(DEFAULT_DISC)
    objective = Range()
    print(
        f"{PROG} demo: designing a maximal-range throw on the {DEFAULT_DISC} disc "
        f"({DESIGN_STARTS} starts x {DESIGN_STEPS} steps, then a random search of the same "
        "budget), and simulating the paper's flights meanwhile; the first run compiles "
        "its solves: about 20 s, a rerun 7 s",
        file=sys.stderr,
        flush=True,
    )
    # The solver settings not given are design_throw's (t_end 20 s, 4096 steps).
    result = design_throw(
        objective, preset.coefficients, preset.disc, Environment(), free=DESIGN_FREE,
        fixed=DESIGN_FIXED, starts=DESIGN_STARTS, steps=DESIGN_STEPS, dt=DESIGN_DT,
        rtol=DESIGN_TOL, atol=DESIGN_TOL, progress=sys.stderr.isatty(),
    )  # fmt: skip
    trajectory = result.flight(preset.coefficients, preset.disc, Environment())  # see run()
    return result, objective, trajectory


def _design_block(result, objective) -> list[str]:
    head = wrap(
        "",
        f"Throw design: maximal range on the {DEFAULT_DISC} disc by gradient descent through "
        f"the solver ({_FIXED_TEXT} fixed; {', '.join(DESIGN_FREE)} free)",
        width=SUMMARY_WIDTH,
    )
    return [head, *result.summary_lines(objective, DESIGN_STEPS)]


def run(args) -> int:
    from .. import Environment, Throw, disc_preset
    from ..design import designed_flight
    from ..io import json_safe, write_csv, write_json, write_text
    from ..plot import plot_design, plot_path, plot_states, save_figure
    from ..presets import COEFFICIENT_SETS, section4_flights, section4_lines

    out: Path = args.out
    start = time.perf_counter()

    # The paper's flights (101 output times: one compiled solve per coefficient set),
    # then the solve of the designed flight's figure (on a stand-in release), on a
    # thread of their own, started first: these solves are traced and compiled while
    # the design traces and compiles its own (one core each), not after.
    def paper_flights():
        results = section4_flights()
        if args.design:
            preset = disc_preset(DEFAULT_DISC)
            designed_flight(Throw(), preset.coefficients, preset.disc, Environment())
        return results

    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        paper = pool.submit(paper_flights)
        design = _design_range() if args.design else None
        results = paper.result()

    written = []
    with writing(out):
        for flight_name in FLIGHTS:
            states = path = None
            title = f"{flight_name}: Table 1 as printed vs the reconstruction (hypothesis)"
            for which in COEFFICIENT_SETS:
                _, trajectory = results[flight_name, which]
                csv = out / f"{flight_name}_{which}.csv"
                write_csv(csv, trajectory.rows())
                written.append(csv.name)
                label = which + (" (hypothesis)" if which == "reconstructed" else " (as printed)")
                states = plot_states(
                    trajectory, title=title, label=label, fig=states, degrees=args.degrees
                )
                path = plot_path(trajectory, title=title, label=label, fig=path, ground=False)
            for kind, fig in (("states", states), ("path", path)):
                name = f"{flight_name}_{kind}.png"
                save_figure(fig, out / name)
                written.append(name)
        table = section4_lines(results, RECONSTRUCTED_NOTE)
        if design is not None:
            result, objective, trajectory = design
            write_json(out / "design_range.json", json_safe(result.as_json()))
            title = f"{PROG} demo: maximal-range throw on the {DEFAULT_DISC} disc"
            fig = plot_design(result, objective, trajectory, title=title, degrees=args.degrees)
            save_figure(fig, out / "design_range.png")
            written += ["design_range.json", "design_range.png"]
            table = [*_design_block(result, objective), "", *table]
        write_text(out / "summary.txt", "\n".join(table) + "\n")
        written.append("summary.txt")

    print("\n".join(table))
    print(f"wrote into {out}: {', '.join(written)}")
    print(f"time         {time.perf_counter() - start:.1f} s")
    if design is not None and design[0].throw is None:
        print(f"{PROG}: design failed: {design[0].status}", file=sys.stderr)
        return 1
    failed = [
        f"{f} {w}: {t.status_name}"
        for (f, w), (_, t) in results.items()
        if t.status_name not in ("landed", "reached_t_end")
    ]
    if failed:
        print(f"{PROG}: solve failed: {'; '.join(failed)}", file=sys.stderr)
        return 1
    return 0
