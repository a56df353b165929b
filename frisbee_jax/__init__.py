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
from .discs import DEFAULT_DISC as DEFAULT_DISC
from .discs import DISC_PRESETS as DISC_PRESETS
from .discs import DiscPreset as DiscPreset
from .discs import coefficients_from_dict as coefficients_from_dict
from .discs import coefficients_to_json as coefficients_to_json
from .discs import disc_preset as disc_preset
from .discs import load_coefficients as load_coefficients
from .dynamics import EULER_MARGIN as EULER_MARGIN
from .dynamics import vector_field as vector_field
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
    "ALL_COEFFICIENT_NAMES",
    "COEFFICIENT_NAMES",
    "COEFFICIENT_SETS",
    "Coefficients",
    "ConstantWind",
    "DEFAULT_DISC",
    "DISC_PRESETS",
    "Disc",
    "DiscPreset",
    "EULER_MARGIN",
    "Environment",
    "FLIGHTS",
    "GENERAL_COEFFICIENT_NAMES",
    "LogWind",
    "OUTCOME_ALIASES",
    "OUTCOME_NAMES",
    "Outcomes",
    "OPTIONS",
    "PaperFlight",
    "SPIN_SCALES",
    "STATE_NAMES",
    "Sensitivity",
    "SweepResult",
    "STATUS_NAMES",
    "State",
    "THROW_FIELDS",
    "Throw",
    "Trajectory",
    "aero_forces_moments",
    "air_density",
    "coefficients_from_dict",
    "coefficients_to_json",
    "disc_preset",
    "flight_outcomes",
    "load_coefficients",
    "outcomes",
    "output_times",
    "paper_flight",
    "plot_flight",
    "plot_path",
    "plot_states",
    "save_figure",
    "sensitivity",
    "simulate",
    "status_name",
    "sweep",
    "vector_field",
]
