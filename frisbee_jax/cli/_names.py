"""The library's names and defaults that the ``frisbee`` parsers and help texts
need, as plain literals, so that building the parsers (``frisbee --help``,
``frisbee COMMAND --help``) imports no JAX.

Each is a copy of the library's value (noted beside it); ``tests/test_cli_startup.py``
checks every one against the library, so a change there fails that test until
it is copied here.  Code that runs a command uses the library's own values.
"""

# frisbee_jax.aerodynamics
COEFFICIENT_NAMES = ("C_lo", "C_la", "C_do", "C_da", "C_Ma", "C_Ma_dot", "C_Rg", "C_Nr")
GENERAL_COEFFICIENT_NAMES = ("C_M0", "C_Rp", "C_Mq")
ALL_COEFFICIENT_NAMES = COEFFICIENT_NAMES + GENERAL_COEFFICIENT_NAMES
TABLE_PARAMETER_NAMES = (
    "C_L_scale",
    "C_D_scale",
    "C_M_scale",
    "C_R_scale",
    "C_Rr",
    "C_Rp",
    "C_Mq",
    "C_Nr",
)
OPTIONS = {
    "spin_scale": ("none", "sqrt(d/g)"),
    "spin_down": ("paper", "dynamic_pressure"),
    "drag_min": ("zero_alpha", "zero_lift"),
    "magnus_rate": ("gamma_dot", "omega3"),
    "damping_scale": ("sqrt(d/g)", "none"),
}

# frisbee_jax.discs: DEFAULT_DISC and the names of DISC_PRESETS
DEFAULT_DISC = "ultrastar"
DISC_PRESET_NAMES = (
    "ultrastar",
    "ultrastar-f2302",
    "potts-crowther",
    "paper-fssh3",
    "paper-bffl8",
    "paper-fssh3-reconstructed",
    "paper-bffl8-reconstructed",
)

# frisbee_jax.presets: FLIGHTS, and the bffl8 row of Table 1 (the example of a
# coefficients file in 'frisbee discs --help')
FLIGHTS = ("fssh3", "bffl8")
BFFL8_TABLE1 = {
    "C_lo": 1.17, "C_la": 0.28, "C_do": 5.07, "C_da": 0.077, "C_Ma": 0.22,
    "C_Ma_dot": 0.025, "C_Rg": -0.003, "C_Nr": -2.5e-07,
}  # fmt: skip

# frisbee_jax.state, frisbee_jax.io
STATE_NAMES = (
    "x", "y", "z", "u", "v", "w", "phi", "theta", "gamma", "phi_dot", "theta_dot", "gamma_dot",
)  # fmt: skip
FLIGHT_COLUMNS = ("t", "marker", "x", "y", "z")

# frisbee_jax.outcomes, frisbee_jax.sensitivity
OUTCOME_NAMES = (
    "t_land", "x_land", "y_land", "range", "max_height", "lateral", "heading_change", "time_aloft",
)  # fmt: skip
OUTCOME_ALIASES = {"landing_x": "x_land", "landing_y": "y_land", "flight_time": "t_land"}

# frisbee_jax.throw: THROW_FIELDS and the declared defaults of the Throw fields
THROW_DEFAULTS = {
    "speed": 14.0, "launch_angle": 0.1, "heading": 0.0, "nose": 0.05, "roll": 0.0,
    "spin": -60.0, "height": 1.0, "x": 0.0, "y": 0.0, "phi_dot": 0.0, "theta_dot": 0.0,
    "spin_angle": 0.0,
}  # fmt: skip
THROW_FIELDS = tuple(THROW_DEFAULTS)

# frisbee_jax.parameters: the declared defaults of Environment (the paper's Table 2)
ENVIRONMENT_DEFAULTS = {"air_density": 1.23, "gravity": 9.7935}

# frisbee_jax.design
DESIGN_FIELDS = ("speed", "launch_angle", "heading", "nose", "roll", "spin", "height")
DEFAULT_BOUNDS = {
    "speed": (5.0, 30.0), "launch_angle": (-0.8, 0.8), "heading": (-0.8, 0.8),
    "nose": (-0.8, 0.8), "roll": (-0.8, 0.8), "spin": (-150.0, 150.0), "height": (0.5, 2.0),
}  # fmt: skip
