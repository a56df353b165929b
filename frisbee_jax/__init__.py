"""frisbee_jax: a differentiable Frisbee flight simulator in JAX.

The model is Hubbard & Hummel, "Simulation of Frisbee Flight", with the
conventions of ``design/equations.md``.  Enable float64 yourself
(``jax.config.update("jax_enable_x64", True)``) for physics and gradient work;
importing this package does not change JAX's configuration.
"""

from .aerodynamics import COEFFICIENT_NAMES as COEFFICIENT_NAMES
from .aerodynamics import SPIN_SCALES as SPIN_SCALES
from .aerodynamics import Coefficients as Coefficients
from .aerodynamics import aero_forces_moments as aero_forces_moments
from .dynamics import EULER_MARGIN as EULER_MARGIN
from .dynamics import vector_field as vector_field
from .parameters import Disc as Disc
from .parameters import Environment as Environment
from .plot import plot_flight as plot_flight
from .plot import plot_path as plot_path
from .plot import plot_states as plot_states
from .plot import save_figure as save_figure
from .presets import COEFFICIENT_SETS as COEFFICIENT_SETS
from .presets import FLIGHTS as FLIGHTS
from .presets import PaperFlight as PaperFlight
from .presets import paper_flight as paper_flight
from .simulation import STATUS_NAMES as STATUS_NAMES
from .simulation import Trajectory as Trajectory
from .simulation import output_times as output_times
from .simulation import simulate as simulate
from .simulation import status_name as status_name
from .state import STATE_NAMES as STATE_NAMES
from .state import State as State

__version__ = "0.1.0"

__all__ = [
    "COEFFICIENT_NAMES",
    "COEFFICIENT_SETS",
    "Coefficients",
    "Disc",
    "EULER_MARGIN",
    "Environment",
    "FLIGHTS",
    "PaperFlight",
    "STATE_NAMES",
    "STATUS_NAMES",
    "SPIN_SCALES",
    "State",
    "Trajectory",
    "aero_forces_moments",
    "output_times",
    "paper_flight",
    "plot_flight",
    "plot_path",
    "plot_states",
    "save_figure",
    "simulate",
    "status_name",
    "vector_field",
]
