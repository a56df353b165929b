"""What ``frisbee design`` and ``frisbee demo`` share: the design defaults, the
designed flight re-simulated for the figure, the summary lines and the progress
line on stderr."""

import math
import sys

from .._defaults import DESIGN
from ._common import SUMMARY_WIDTH, wrap

DEFAULT_MAX_STEPS = DESIGN["max_steps"]  # the reverse pass checkpoints this budget
T_END = DESIGN["t_end"]  # [s]
PLOT_DT = 0.01  # [s], output spacing of the re-simulated flight in the figure


def designed_flight(result, coefficients, disc, env, *, t_end, rtol, atol, max_steps):
    """The designed release re-simulated on a fine grid (``PLOT_DT``) for the figure."""
    from .. import simulate

    return simulate(
        result.throw.to_state().to_array(), coefficients, disc, env,
        t_end=t_end, dt=PLOT_DT, ground=True, rtol=rtol, atol=atol, max_steps=max_steps,
    )  # fmt: skip


def _g(x, spec=".6g") -> str:
    return "-" if x is None or not math.isfinite(x) else format(x, spec)


def design_lines(result, objective, starts: int, steps: int) -> list[str]:
    """The summary lines of a design: the value vs the random search, the designed
    release, its landing and the status."""
    what, unit = objective.label, objective.unit
    rs = result.random_search_best
    rs_text = (
        f"{_g(float(rs.value))} {unit} (best of {rs.n} random throws in the same bounds)"
        if rs is not None
        else "- (no random search)"
    )
    better = ""
    if rs is not None and rs.throw is not None and math.isfinite(result.loss):
        better = (
            "; gradient descent is better"
            if float(result.loss) < float(rs.loss)
            else ("; the random search is better")
        )
    n_ok = sum(s == "ok" for s in result.start_status)
    failed = [s for s in result.start_status if s != "ok"]
    lines = [
        f"{what:<12} {_g(float(result.value))} {unit} (gradient descent: {starts} starts, "
        f"{result.steps} steps of at most {steps})",
        wrap("random       ", rs_text + better, width=SUMMARY_WIDTH),
        wrap("stopped      ", result.stopped, width=SUMMARY_WIDTH),
    ]
    if result.throw is not None:
        from ._resolve import release_line

        lines.append(release_line(result.throw))
        o = result.outcome_dict()
        landing = (
            f"t = {_g(o['t_land'], '.4f')} s, x = {_g(o['x_land'], '.4f')} m, "
            f"y = {_g(o['y_land'], '.4f')} m; range {_g(o['range'], '.4f')} m, max height "
            f"{_g(o['max_height'], '.4f')} m, heading change {_g(o['heading_change'], '.4f')} rad"
        )
        lines.append(wrap("landing      ", landing, width=SUMMARY_WIDTH))
        if "miss_distance" in o:
            lines.append(f"miss         {_g(o['miss_distance'], '.4f')} m from the target")
        if "time_inside_exact" in o:
            lines.append(
                f"time inside  {_g(o['time_inside_exact'], '.4f')} s (exact, from the output "
                "grid; the objective's value is its smooth version)"
            )
    status = f"status       {result.status}; starts: {n_ok} ok"
    if failed:
        counts = {s: failed.count(s) for s in dict.fromkeys(failed)}
        status += ", " + ", ".join(f"{v} {k}" for k, v in counts.items())
    lines.append(status)
    return lines


def progress_printer(objective, steps: int, enabled: bool | None = None):
    """A ``design_throw`` progress callable and its ``done()``: a progress bar on stderr
    with the steps, the best objective value so far and the time left of the step
    budget; nothing unless ``enabled`` (default: stderr is a terminal)."""
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return (lambda i, best: None), (lambda: None)
    from .._progress import ProgressBar

    bar = ProgressBar(steps, "design", "step")
    bar.set(0, "the first step compiles")
    label = objective.value_label

    def show(i: int, best: float) -> None:
        bar.set(i, f"best {label} {_g(objective.value_of_loss(best))}")

    return show, bar.close
