"""Help-text blocks and units shared by the ``frisbee`` subcommands' descriptions
(built from :mod:`._names`, so without JAX)."""

import textwrap

from ._common import (
    DEFAULT_AIR_DENSITY,
    DEFAULT_FLIGHT,
    DEFAULT_GRAVITY,
    THROW_DEFAULTS,
    THROW_EXAMPLE,
    wrap,
)
from ._names import (
    DEFAULT_DISC,
    DISC_PRESET_NAMES,
    OUTCOME_ALIASES,
)

RECONSTRUCTED_NOTE = (
    "'reconstructed' is a HYPOTHESIS, not the paper's printed table: the section-4 "
    "reconstruction of conventions.md (fssh3: C_lo = +0.40; bffl8: lift and drag pairs "
    "transposed; both: spin in the C_Rg term scaled by sqrt(d/g)). It reproduces most "
    "section-4 numbers; nothing else confirms it."
)

_D = THROW_DEFAULTS
_THROW_KEYS = f"""\
speed         release speed [m/s] ({_D["speed"]:g})
launch_angle  elevation of the velocity above horizontal [rad] ({_D["launch_angle"]:g})
heading       azimuth of the velocity, from +x towards +y [rad] ({_D["heading"]:g})
nose          angle of attack at release, nose up [rad] ({_D["nose"]:g})
roll          bank about the velocity [rad] ({_D["roll"]:g}):
              roll > 0 = right edge down; for a right-hand
              backhand (RHBH) roll < 0 is hyzer, > 0 anhyzer
spin          spin rate about the disc axis [rad/s] ({_D["spin"]:g}): spin < 0 =
              clockwise seen from above (a right-hand backhand),
              spin > 0 = a right-hand forehand
height        release height z [m] ({_D["height"]:g})
x, y          release position [m] (0, 0)
phi_dot, theta_dot
              wobble: Euler rates at release [rad/s] (0, 0)
spin_angle    gamma at release [rad] (0; no effect on the flight)
"""

RELEASE_FORMS_HELP = f"""\
  --state x,y,z,u,v,w,phi,theta,gamma,phi_dot,theta_dot,gamma_dot
                        the raw 12-state (the paper's Table 3 form).
  --throw KEY=VALUE,... a release as a person describes it, e.g.
                        --throw {THROW_EXAMPLE}
                        Keys (any subset; the others take the defaults in brackets):
{textwrap.indent(_THROW_KEYS, " " * 26)}                        Angles are in radians.
"""


def model_help(flight: bool) -> str:
    """The "Which disc" block, for a command with (``flight``) or without ``--flight``."""
    if flight:
        default_disc = f"default {DEFAULT_DISC} without --flight"
        table1 = (
            "table1: the paper's Table 1 exactly as printed (the default with\n"
            f"                        --flight), the row of --flight ({DEFAULT_FLIGHT} without it)."
        )
    else:
        default_disc = f"default {DEFAULT_DISC}"
        table1 = f"table1: the paper's Table 1 exactly as printed, the {DEFAULT_FLIGHT} row."
    return f"""\
Which disc (mutually exclusive):
  --disc NAME|PATH.json a disc preset (its coefficients AND its mass properties), one of
{wrap(" " * 24, ", ".join(DISC_PRESET_NAMES) + ";")}
                        {default_disc} ('frisbee discs' lists them);
                        or a disc file (PATH.json, or PATH.json:NAME for one disc of a
                        'frisbee discs --json' file), or a coefficients file (with the
                        Table 2 disc).
  --coefficients table1|reconstructed|PATH.json
                        {table1}  It cannot
                        reproduce section 4 (bffl8's C_do = 5.07 brakes at ~73 m/s^2).
                        reconstructed: A HYPOTHESIS, NOT the paper's printed table: the
                        section-4 reconstruction of design/conventions.md (fssh3: C_lo =
                        +0.40; bffl8: lift and drag pairs transposed; both: spin in the C_Rg
                        term scaled by sqrt(d/g)).  It reproduces most section-4 numbers;
                        nothing else confirms it.
                        PATH.json: a coefficients file (with the Table 2 disc).
  'frisbee discs --help' explains the coefficients file, every key and the disc file;
  'frisbee discs --json PATH' writes every preset as a disc file.
"""


MODEL_HELP = model_help(flight=True)
"""The "Which disc" block of the commands with ``--flight``."""
MODEL_HELP_NO_FLIGHT = model_help(flight=False)
"""The same for ``sweep`` and ``design``, which have no ``--flight``."""


ENVIRONMENT_HELP = f"""\
Air and gravity (defaults: the paper's Table 2, rho {DEFAULT_AIR_DENSITY:g} kg/m^3, \
g {DEFAULT_GRAVITY:g} m/s^2, still air):
  --wind SPEED,DIRECTION_DEG
                        a uniform wind of SPEED [m/s] blowing TOWARDS the heading
                        DIRECTION_DEG [degrees, from +x towards +y]: with a throw along +x,
                        0 = tailwind, 180 = headwind, 90 = blowing to the thrower's left.
  --wind SPEED,DIRECTION_DEG,log:REF_HEIGHT,ROUGHNESS
                        a logarithmic boundary layer: SPEED at REF_HEIGHT [m] (10 is the
                        meteorological standard), roughness length ROUGHNESS [m] (about 0.03
                        for short grass): ln(1 + z/ROUGHNESS), zero at the ground.
  --air-density RHO     air density [kg/m^3]; or
  --altitude M, --temperature C
                        the dry-air density at altitude M [m] (default 0) and temperature
                        C [deg C] (default: the standard atmosphere's at that altitude), with
                        the standard atmosphere's pressure.
  --gravity G           [m/s^2].
"""


OUTCOMES_HELP = f"""\
Outcomes (--of; {", ".join(f"{a} = {n}" for a, n in OUTCOME_ALIASES.items())}):
  t_land          time of landing [s] (the exact, root-found ground contact)
  x_land, y_land  landing point [m]
  range           horizontal distance from the release point to the landing point [m]
  max_height      highest z of the centre of mass [m], the largest maximum of cubic
                  interpolants over every solver step (exact to the solver's tolerance)
  lateral         signed distance of the landing point from the line of the release's
                  horizontal velocity, positive to the left [m]
  heading_change  change of the heading of the horizontal velocity, positive = a left
                  turn seen from above [rad]
  time_aloft      time in the air [s] (the same as t_land)
  A throw still in the air at --t-end is 'not_landed': 'frisbee sensitivity' reports
  its outcomes at --t-end; 'frisbee sweep' writes NaN for every outcome of a throw
  that did not land, with its status beside them.
"""


MARKERS_HELP = """\
Markers (--markers, required):
  PATH.json   a marker file {"markers": [[x, y, z], ...]}: the body-frame (C) positions
              of the reflective markers [m], marker i = row i.
  default     three markers 120 deg apart on a circle of radius 0.1 m, 0.01 m above the
              centre of mass, marker 0 on the body axis c1.
"""
