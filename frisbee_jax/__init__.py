"""frisbee_jax: a differentiable Frisbee flight simulator in JAX.

The model is Hubbard & Hummel, "Simulation of Frisbee Flight", with the
conventions of ``design/equations.md`` and the general aerodynamics of
``design/aerodynamics.md``.  Enable float64 yourself
(``jax.config.update("jax_enable_x64", True)``) for physics and gradient work;
importing this package does not change JAX's configuration.

The package's own names are the ones used every day: the inputs of a flight
(``Throw``, ``State``, ``Disc``, ``Environment``, ``Coefficients``,
``TableCoefficients``, ``SolveSettings``, the winds, ``air_density``), the drivers
and their results (``simulate``/``Trajectory``/``Status``, ``outcomes``/``Outcomes``,
``sweep``/``SweepResult``, ``design_throw``/``DesignResult`` with the objectives
``Range``, ``Target``, ``Hover``, ``Curve``, ``Constraint``,
``sensitivity``/``Sensitivity``, ``fit``/``FitResult``), the presets
(``disc_preset``, ``paper_flight``) and ``plot_flight``.  ``__all__`` lists them.

Everything else lives in its module, which is an attribute of the package::

    import frisbee_jax as fj

    fj.aerodynamics.COEFFICIENT_NAMES     # the paper's eight coefficients
    fj.discs.load_disc("my-driver.json")  # a disc file; fj.discs.DISC_PRESETS
    fj.markers.default_markers()          # the tracking markers; fj.io, the files
    fj.plot.save_figure(fig, "f.png")     # plot_states, plot_path, plot_design, ...

``fit``, ``outcomes``, ``sensitivity`` and ``sweep`` are the functions as attributes
of the package, so the rest of those four modules is imported with ``from``:
``from frisbee_jax.outcomes import OUTCOME_NAMES, flight_outcomes`` (``import
frisbee_jax.outcomes as m`` binds the function too).  A former
top-level name says where it went (``fj.STATE_NAMES`` raises an AttributeError
naming ``frisbee_jax.state``).

The names and modules are imported lazily (PEP 562): ``import frisbee_jax`` costs
next to nothing, and the first use of a name or module imports it (and so JAX),
which keeps ``frisbee --help`` fast.  ``_EXPORTS`` below is the one list of them.
"""

import importlib
import sys
import types

__version__ = "0.3.0"

# Every public name and the submodule that defines it: the one place to add or
# remove a public name (``__all__`` and ``dir()`` follow it).
_EXPORTS = {
    "Throw": "throw",
    "State": "state",
    "Disc": "parameters",
    "Environment": "parameters",
    "air_density": "parameters",
    "ConstantWind": "wind",
    "LogWind": "wind",
    "Coefficients": "aerodynamics",
    "TableCoefficients": "tables",
    "SolveSettings": "settings",
    "disc_preset": "discs",
    "paper_flight": "presets",
    "simulate": "simulation",
    "Trajectory": "simulation",
    "Status": "simulation",
    "outcomes": "outcomes",
    "Outcomes": "outcomes",
    "sweep": "sweep",
    "SweepResult": "sweep",
    "design_throw": "design",
    "DesignResult": "design",
    "Range": "objectives",
    "Target": "objectives",
    "Hover": "objectives",
    "Curve": "objectives",
    "Constraint": "objectives",
    "sensitivity": "sensitivity",
    "Sensitivity": "sensitivity",
    "fit": "fit",
    "FitResult": "fit",
    "plot_flight": "plot",
}

__all__ = sorted(_EXPORTS, key=lambda name: (name.lower(), name))

# The public submodules, attributes of the package once imported (``fj.discs``);
# ``fit``, ``outcomes``, ``sensitivity`` and ``sweep`` stay the functions.
_SUBMODULES = frozenset(
    {
        "aerodynamics", "cli", "design", "discs", "dynamics", "engine", "fit",
        "frames", "io", "markers", "objectives", "outcomes", "parameters", "plot",
        "presets", "sensitivity", "settings", "simulation", "state", "sweep",
        "tables", "throw", "wind",
    }
)  # fmt: skip

# The names that were public here before the API was cut to the names above, and
# the modules they are in: an AttributeError that says where to find them.
_MOVED = {
    **dict.fromkeys(
        ("ALL_COEFFICIENT_NAMES", "COEFFICIENT_NAMES", "GENERAL_COEFFICIENT_NAMES",
         "OPTIONS", "SPIN_SCALES", "aero_forces_moments"),
        "aerodynamics",
    ),
    **dict.fromkeys(("DEFAULT_BOUNDS", "DESIGN_FIELDS"), "design"),
    **dict.fromkeys(
        ("DEFAULT_DISC", "DISC_PRESETS", "DiscPreset", "coefficients_from_dict",
         "coefficients_to_json", "load_coefficients", "load_disc", "disc_from_dict",
         "disc_to_json"),
        "discs",
    ),
    **dict.fromkeys(("RollTable", "TABLE_PARAMETER_NAMES", "RATE_NAMES"), "tables"),
    **dict.fromkeys(
        ("FLIGHT_COLUMNS", "read_flight_csv", "read_markers_json", "write_flight_csv",
         "write_markers_json"),
        "io",
    ),
    **dict.fromkeys(
        ("DEFAULT_MARKERS", "MarkerData", "default_markers", "estimate_initial_state",
         "marker_positions", "synthesize"),
        "markers",
    ),
    **dict.fromkeys(("Combined", "Objective"), "objectives"),
    **dict.fromkeys(("OUTCOME_NAMES", "flight_outcomes"), "outcomes"),
    **dict.fromkeys(("plot_coefficients", "plot_path", "plot_states", "save_figure"), "plot"),
    **dict.fromkeys(("COEFFICIENT_SETS", "FLIGHTS", "PaperFlight"), "presets"),
    **dict.fromkeys(("OUTCOME_ALIASES", "resolve_outcome"), "sensitivity"),
    **dict.fromkeys(("STATUS_NAMES", "output_times", "status_name"), "simulation"),
    "STATE_NAMES": "state",
    "THROW_FIELDS": "throw",
}  # fmt: skip


def __getattr__(name: str):
    submodule = _EXPORTS.get(name)
    if submodule is not None:
        value = getattr(importlib.import_module(f".{submodule}", __name__), name)
    elif name in _SUBMODULES:
        value = importlib.import_module(f".{name}", __name__)
    elif name in _MOVED:
        home = f"{__name__}.{_MOVED[name]}"
        raise AttributeError(
            f"{name!r} is no longer a name of {__name__!r}: it is in {home!r} "
            f"(from {home} import {name})"
        )
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value  # later look-ups are plain attribute reads
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS, *_SUBMODULES})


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
