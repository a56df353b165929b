"""frisbee_jax: a differentiable Frisbee flight simulator in JAX.

The model is Hubbard & Hummel, "Simulation of Frisbee Flight", with the
conventions of ``design/equations.md`` and the general aerodynamics of
``design/aerodynamics.md``.  Enable float64 yourself
(``jax.config.update("jax_enable_x64", True)``) for physics and gradient work;
importing this package does not change JAX's configuration.
"""

from .aerodynamics import ALL_COEFFICIENT_NAMES as ALL_COEFFICIENT_NAMES
from .aerodynamics import COEFFICIENT_NAMES as COEFFICIENT_NAMES
from .aerodynamics import GENERAL_COEFFICIENT_NAMES as GENERAL_COEFFICIENT_NAMES
from .aerodynamics import OPTIONS as OPTIONS
from .aerodynamics import SPIN_SCALES as SPIN_SCALES
from .aerodynamics import Coefficients as Coefficients
from .aerodynamics import aero_forces_moments as aero_forces_moments
from .design import DEFAULT_BOUNDS as DEFAULT_BOUNDS
from .design import DESIGN_FIELDS as DESIGN_FIELDS
from .design import DesignResult as DesignResult
from .design import design_throw as design_throw
from .discs import DEFAULT_DISC as DEFAULT_DISC
from .discs import DISC_PRESETS as DISC_PRESETS
from .discs import DiscPreset as DiscPreset
from .discs import coefficients_from_dict as coefficients_from_dict
from .discs import coefficients_to_json as coefficients_to_json
from .discs import disc_preset as disc_preset
from .discs import load_coefficients as load_coefficients
from .dynamics import EULER_MARGIN as EULER_MARGIN
from .dynamics import vector_field as vector_field
from .fit import FitResult as FitResult
from .fit import estimate_initial_state as estimate_initial_state
from .fit import fit as fit
from .markers import DEFAULT_MARKERS as DEFAULT_MARKERS
from .markers import FLIGHT_COLUMNS as FLIGHT_COLUMNS
from .markers import MarkerData as MarkerData
from .markers import default_markers as default_markers
from .markers import marker_positions as marker_positions
from .markers import read_flight_csv as read_flight_csv
from .markers import read_markers_json as read_markers_json
from .markers import synthesize as synthesize
from .markers import write_flight_csv as write_flight_csv
from .markers import write_markers_json as write_markers_json
from .objectives import Combined as Combined
from .objectives import Constraint as Constraint
from .objectives import Curve as Curve
from .objectives import Hover as Hover
from .objectives import Objective as Objective
from .objectives import Range as Range
from .objectives import Target as Target
from .outcomes import OUTCOME_NAMES as OUTCOME_NAMES
from .outcomes import Outcomes as Outcomes
from .outcomes import flight_outcomes as flight_outcomes
from .outcomes import outcomes as outcomes
from .parameters import Disc as Disc
from .parameters import Environment as Environment
from .parameters import air_density as air_density
from .plot import plot_flight as plot_flight
from .plot import plot_path as plot_path
from .plot import plot_states as plot_states
from .plot import save_figure as save_figure
from .presets import COEFFICIENT_SETS as COEFFICIENT_SETS
from .presets import FLIGHTS as FLIGHTS
from .presets import PaperFlight as PaperFlight
from .presets import paper_flight as paper_flight
from .sensitivity import OUTCOME_ALIASES as OUTCOME_ALIASES
from .sensitivity import Sensitivity as Sensitivity
from .sensitivity import resolve_outcome as resolve_outcome
from .sensitivity import sensitivity as sensitivity
from .simulation import STATUS_NAMES as STATUS_NAMES
from .simulation import Trajectory as Trajectory
from .simulation import output_times as output_times
from .simulation import simulate as simulate
from .simulation import status_name as status_name
from .state import STATE_NAMES as STATE_NAMES
from .state import State as State
from .sweep import SweepResult as SweepResult
from .sweep import sweep as sweep
from .throw import THROW_FIELDS as THROW_FIELDS
from .throw import Throw as Throw
from .wind import ConstantWind as ConstantWind
from .wind import LogWind as LogWind

__version__ = "0.2.0"

__all__ = [
    "aero_forces_moments",
    "air_density",
    "ALL_COEFFICIENT_NAMES",
    "COEFFICIENT_NAMES",
    "COEFFICIENT_SETS",
    "Coefficients",
    "coefficients_from_dict",
    "coefficients_to_json",
    "Combined",
    "ConstantWind",
    "Constraint",
    "Curve",
    "DEFAULT_BOUNDS",
    "DEFAULT_DISC",
    "DEFAULT_MARKERS",
    "default_markers",
    "DESIGN_FIELDS",
    "design_throw",
    "DesignResult",
    "Disc",
    "disc_preset",
    "DISC_PRESETS",
    "DiscPreset",
    "Environment",
    "estimate_initial_state",
    "EULER_MARGIN",
    "fit",
    "FitResult",
    "FLIGHT_COLUMNS",
    "flight_outcomes",
    "FLIGHTS",
    "GENERAL_COEFFICIENT_NAMES",
    "Hover",
    "load_coefficients",
    "LogWind",
    "marker_positions",
    "MarkerData",
    "Objective",
    "OPTIONS",
    "OUTCOME_ALIASES",
    "OUTCOME_NAMES",
    "Outcomes",
    "outcomes",
    "output_times",
    "paper_flight",
    "PaperFlight",
    "plot_flight",
    "plot_path",
    "plot_states",
    "Range",
    "read_flight_csv",
    "read_markers_json",
    "resolve_outcome",
    "save_figure",
    "Sensitivity",
    "sensitivity",
    "simulate",
    "SPIN_SCALES",
    "State",
    "STATE_NAMES",
    "status_name",
    "STATUS_NAMES",
    "sweep",
    "SweepResult",
    "synthesize",
    "Target",
    "Throw",
    "THROW_FIELDS",
    "Trajectory",
    "vector_field",
    "write_flight_csv",
    "write_markers_json",
]
