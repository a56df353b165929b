"""``frisbee discs``: the disc presets; its ``--help`` explains every coefficient,
the disc file and the coefficients file; ``--plot`` draws coefficient curves."""

import json
from pathlib import Path

from ._common import (
    command_parser,
    library_errors,
    wrap,
    write_outputs,
)
from ._names import (
    ALL_COEFFICIENT_NAMES,
    BFFL8_TABLE1,
    COEFFICIENT_NAMES,
    DEFAULT_DISC,
    DISC_PRESET_NAMES,
    GENERAL_COEFFICIENT_NAMES,
    OPTIONS,
)

# The library (and JAX) is imported in run(), so that 'frisbee discs --help' does
# not import it.

# Meaning and unit of every coefficient and option, from the Coefficients docstring.
COEFFICIENT_HELP = {
    "C_lo": "lift coefficient at zero angle of attack [-]",
    "C_la": "lift slope C_l_alpha [1/rad]",
    "C_do": "drag coefficient at the drag minimum [-]",
    "C_da": "quadratic drag coefficient C_d_alpha [1/rad^2]",
    "C_Ma": "pitching-moment slope C_M_alpha [1/rad]; positive: nose-down with alpha",
    "C_Ma_dot": "the paper's shared pitch and roll damping C_M_alpha' [s]; positive damps",
    "C_Rg": "spin ('rolling Magnus') roll moment C_R_gamma [s; - with spin_scale sqrt(d/g)]",
    "C_Nr": "spin-down; positive slows the spin [N m s with spin_down paper; - with "
    "dynamic_pressure]",
    "C_M0": "pitching moment at zero angle of attack [-]; positive: nose-down",
    "C_Rp": "additional roll damping on the roll rate p_d, scaled by damping_scale [-; s with "
    "damping_scale none]; positive damps",
    "C_Mq": "additional pitch damping on the pitch rate q_d, scaled by damping_scale [-; s "
    "with damping_scale none]; positive damps",
}
OPTION_HELP = {
    "spin_scale": "the spin rate in the C_Rg term is multiplied by sigma: none (sigma = 1, as "
    "printed) or sqrt(d/g) (sigma = sqrt(d/g) [s], Hummel's later nondimensionalisation; part "
    "of the hypothetical section-4 reconstruction)",
    "spin_down": "paper: M3 = -C_Nr omega3 [N m], no dynamic pressure (also Hummel's 2003 "
    "thesis code); dynamic_pressure: M3 = -q A d C_Nr sqrt(d/g) omega3",
    "drag_min": "zero_alpha: C_d = C_do + C_da alpha^2 (as printed); zero_lift: C_d = C_do + "
    "C_da (alpha - alpha0)^2 with the zero-lift angle alpha0 = -C_lo/C_la",
    "magnus_rate": "the spin in the C_Rg term: gamma_dot (the Euler rate, as printed; not "
    "invariant under a rotation of the throw about the vertical) or omega3 (the physical "
    "spin phi' sin(theta) + gamma'; used by the general presets)",
    "damping_scale": "the rates of the C_Rp and C_Mq dampings are multiplied by kappa: "
    "sqrt(d/g) (kappa = sqrt(d/g) [s], nondimensional rates) or none (kappa = 1, the rates "
    "in rad/s, as Hummel's 2003 thesis code and the ultrastar presets)",
}


def _discs_description() -> str:
    coefficient_lines = [
        wrap(f"  {name:<10}", COEFFICIENT_HELP[name]) for name in ALL_COEFFICIENT_NAMES
    ]
    option_lines = [
        f"  {name:<13} {' | '.join(OPTIONS[name])} (default {OPTIONS[name][0]})\n"
        + wrap(" " * 14, OPTION_HELP[name])
        for name in OPTIONS
    ]
    example = json.dumps(BFFL8_TABLE1)
    return f"""\
List the disc presets of 'frisbee simulate --disc NAME': their source, caveats,
coefficients and options.  --json PATH writes them as {{name: disc file}}: each entry
is a complete disc file (below), which '--disc PATH:NAME' reads back, or which you
can copy into its own file.  --plot PATH draws C_L, C_D and C_M over -90...90 deg of
every preset, or of the discs given with --disc.

Disc file (the PATH.json of '--disc PATH.json'; design/aerodynamics.md section 6):
  {{"name": "...", "source": "...",
   "disc": {{"mass": 0.175, "diameter": 0.211, "area": 0.035,
            "I_axial": 0.0013, "I_diametral": 0.00066}},
   "aero": {{"alpha_deg": [-90, ..., 90], "C_L": [...], "C_D": [...], "C_M": [...]}},
   "rates": {{"C_Rr": 0, "C_Rp": 0, "C_Mq": 0, "C_Nr": 0}}}}
  SI units; "area" is optional (default pi d^2/4).  alpha_deg is strictly increasing
  and covers -90...90; alpha is the angle between the air-relative velocity and the
  disc plane, positive when the air meets the underside; C_L is perpendicular to
  that velocity, positive towards the disc's top; C_D is along it; C_M is the
  pitching moment about the centre, positive nose-up; forces on q A, the moment on
  q A d.  The tables are C^2 cubic splines (not-a-knot ends).  "rates" is optional
  (without it every rate term is zero), a preset's name ("rates": "ultrastar"), or
  all four of, in the convention of Hummel's thesis (z down; r = spin, positive
  for a right-hand backhand):
    C_Rr  roll moment q A d C_Rr sqrt(d/g) r [-], positive rolls the right side down
    C_Rp  roll damping q A d C_Rp p, p the roll rate [rad/s], [s]; negative damps
    C_Mq  pitch damping q A d C_Mq q, q the nose-up pitch rate [rad/s], [s];
          negative damps
    C_Nr  spin moment C_Nr r [N m s]; negative slows the spin
  optionally with "C_R_table": {{"alpha_deg": [...], "advance_ratio": [0, ...],
  "C_R": [[...], ...]}}, a roll moment q A d C_R(alpha, J) with J = d r / (2 V)
  (C_R[i][j] at alpha_deg[i], advance_ratio[j]).  A linear disc has
  "coefficients" (a coefficients file, below) instead of "aero" and "rates".

Coefficients (SI, our z-up frames: M1 about the flight direction d1, positive rolls the
right edge down; M2 about d2 pointing left, positive is nose-down; q = rho V^2 / 2):
{chr(10).join(coefficient_lines)}

Options (static model choices; strings):
{chr(10).join(option_lines)}

Coefficients file (the PATH.json of 'frisbee simulate --disc PATH.json' or
'frisbee simulate --coefficients PATH.json', and of the same options of the other
commands): a JSON object with either
  * exactly the paper's eight keys {" ".join(COEFFICIENT_NAMES)}
    (Table 1 units), optionally with "spin_scale"; the general terms are then zero and
    the other options at their defaults, i.e. the paper's model, e.g.
{wrap("    ", example)}
  * or the full general set: those eight plus {" ".join(GENERAL_COEFFICIENT_NAMES)}, optionally
    with the options {", ".join(OPTIONS)}.
Values are finite JSON numbers; a missing or unknown key is an error naming it.  A file
is used with the paper's Table 2 disc (m 0.175 kg, I_a 0.00197 kg m^2, I_d 0.00138 kg m^2,
d 0.269 m, A 0.057 m^2).
"""


def add(subparsers) -> None:
    p = command_parser(subparsers, "discs", _discs_description())
    p.add_argument("--json", type=Path, metavar="PATH", help="write the presets as JSON")
    p.add_argument(
        "--plot", type=Path, metavar="PATH",
        help="draw the coefficient curves (.png, .pdf or .svg)",
    )  # fmt: skip
    p.add_argument(
        "--disc", action="append", metavar="NAME|PATH.json",
        help="a disc to plot (repeatable; default every preset)",
    )  # fmt: skip
    p.set_defaults(run=run)


def run(args) -> int:
    from ..discs import disc_preset, disc_to_json, load_disc_spec
    from ..io import write_json
    from ..plot import plot_coefficients, save_figure

    presets = [disc_preset(name) for name in DISC_PRESET_NAMES]
    chosen = presets
    if args.disc:
        with library_errors():
            chosen = [
                disc_preset(s) if s in DISC_PRESET_NAMES else load_disc_spec(s) for s in args.disc
            ]
    lines = []
    for preset in chosen:
        head, *rest = preset.summary_lines()
        lines += [head + (" (default without --flight)" if head == DEFAULT_DISC else ""), *rest, ""]
    print("\n".join(lines[:-1]))
    for path, write in (
        (args.json, lambda path: write_json(path, {p.name: disc_to_json(p) for p in presets})),
        (args.plot, lambda path: save_figure(plot_coefficients(chosen, title="coefficient curves"),
                                             path)),
    ):  # fmt: skip
        if write_outputs((path, write)):
            print(f"wrote {path}")
    return 0
