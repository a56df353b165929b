"""frisbee_jax: a differentiable Frisbee flight simulator in JAX.

The model is Hubbard & Hummel, "Simulation of Frisbee Flight", with the
conventions of ``design/equations.md`` and the general aerodynamics of
``design/aerodynamics.md``.  Enable float64 yourself
(``jax.config.update("jax_enable_x64", True)``) for physics and gradient work;
importing this package does not change JAX's configuration.

The public names are imported lazily (PEP 562): ``import frisbee_jax`` costs next
to nothing, and the first use of a name imports its submodule (and so JAX), which
keeps ``frisbee --help`` fast.  ``_EXPORTS`` below is the one list of them.
"""

import importlib
import sys
import types

__version__ = "0.2.0"

# Every public name and the submodule that defines it: the one place to add or
# remove a public name (``__all__`` and ``dir()`` follow it).
_EXPORTS = {
    "ALL_COEFFICIENT_NAMES": "aerodynamics",
    "COEFFICIENT_NAMES": "aerodynamics",
    "GENERAL_COEFFICIENT_NAMES": "aerodynamics",
    "OPTIONS": "aerodynamics",
    "SPIN_SCALES": "aerodynamics",
    "Coefficients": "aerodynamics",
    "aero_forces_moments": "aerodynamics",
    "DEFAULT_BOUNDS": "design",
    "DESIGN_FIELDS": "design",
    "DesignResult": "design",
    "design_throw": "design",
    "DEFAULT_DISC": "discs",
    "DISC_PRESETS": "discs",
    "DiscPreset": "discs",
    "coefficients_from_dict": "discs",
    "coefficients_to_json": "discs",
    "disc_preset": "discs",
    "load_coefficients": "discs",
    "load_disc": "discs",
    "disc_from_dict": "discs",
    "disc_to_json": "discs",
    "TableCoefficients": "tables",
    "RollTable": "tables",
    "TABLE_PARAMETER_NAMES": "tables",
    "RATE_NAMES": "tables",
    "FitResult": "fit",
    "fit": "fit",
    "FLIGHT_COLUMNS": "io",
    "read_flight_csv": "io",
    "read_markers_json": "io",
    "write_flight_csv": "io",
    "write_markers_json": "io",
    "DEFAULT_MARKERS": "markers",
    "MarkerData": "markers",
    "default_markers": "markers",
    "estimate_initial_state": "markers",
    "marker_positions": "markers",
    "synthesize": "markers",
    "Combined": "objectives",
    "Constraint": "objectives",
    "Curve": "objectives",
    "Hover": "objectives",
    "Objective": "objectives",
    "Range": "objectives",
    "Target": "objectives",
    "OUTCOME_NAMES": "outcomes",
    "Outcomes": "outcomes",
    "flight_outcomes": "outcomes",
    "outcomes": "outcomes",
    "Disc": "parameters",
    "Environment": "parameters",
    "air_density": "parameters",
    "plot_flight": "plot",
    "SolveSettings": "settings",
    "plot_path": "plot",
    "plot_coefficients": "_plot_discs",
    "plot_states": "plot",
    "save_figure": "plot",
    "COEFFICIENT_SETS": "presets",
    "FLIGHTS": "presets",
    "PaperFlight": "presets",
    "paper_flight": "presets",
    "OUTCOME_ALIASES": "sensitivity",
    "Sensitivity": "sensitivity",
    "resolve_outcome": "sensitivity",
    "sensitivity": "sensitivity",
    "STATUS_NAMES": "simulation",
    "Status": "simulation",
    "Trajectory": "simulation",
    "output_times": "simulation",
    "simulate": "simulation",
    "status_name": "simulation",
    "STATE_NAMES": "state",
    "State": "state",
    "SweepResult": "sweep",
    "sweep": "sweep",
    "THROW_FIELDS": "throw",
    "Throw": "throw",
    "ConstantWind": "wind",
    "LogWind": "wind",
}

__all__ = sorted(_EXPORTS, key=lambda name: (name.lower(), name))


def __getattr__(name: str):
    submodule = _EXPORTS.get(name)
    if submodule is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{submodule}", __name__), name)
    globals()[name] = value  # later look-ups are plain attribute reads
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})


class _Package(types.ModuleType):
    """The package's module type: importing a submodule binds it as an attribute
    of the package, which for a public name that is also its submodule's name
    (``fit``, ``outcomes``, ``sensitivity``, ``sweep``) would hide the function
    behind the module.  Bind the public object instead, as the eager imports
    this replaces did; the module stays in ``sys.modules``."""

    def __setattr__(self, name: str, value) -> None:
        if (
            isinstance(value, types.ModuleType)
            and _EXPORTS.get(name) == name
            and value.__name__ == f"{__name__}.{name}"
        ):
            value = getattr(value, name)
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
