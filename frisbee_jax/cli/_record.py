"""The record that ``frisbee synth`` writes beside its flight CSV (``PATH.json`` for
``PATH``) and ``frisbee fit`` reads: the model, environment, release, markers and
sampling that made the data, so that a fit of synthetic data starts from the model
that made it (and can say how close it came to the truth).

The model is recorded as the options that chose it (``--disc``, ``--coefficients``,
the flight) together with its coefficient values, so that ``fit`` rebuilds the same
model object and can check that the values still agree.
"""

import dataclasses
import math
from pathlib import Path

from ._common import CLIError, WindSpec

FORMAT = "frisbee synth record"
VERSION = 1


def record_path(csv: Path) -> Path:
    """The record of the flight CSV ``csv``: ``csv`` with ``.json`` appended."""
    return csv.with_name(csv.name + ".json")


def coefficient_values(coefficients) -> dict[str, float]:
    from .. import ALL_COEFFICIENT_NAMES

    names = getattr(coefficients, "parameter_names", ALL_COEFFICIENT_NAMES)
    return {n: float(getattr(coefficients, n)) for n in names}


def synth_record(args, rel, model, env, markers, *, duration: float, ground: bool) -> dict:
    """The record of a ``frisbee synth`` run (JSON-ready)."""
    from ..state import STATE_NAMES

    wind = None if args.wind is None else dataclasses.asdict(args.wind)
    files = {}
    for option in ("disc", "coefficients"):
        spec = getattr(args, option)
        if spec is not None and Path(spec).exists():
            files[option] = str(Path(spec).resolve())
    return {
        "format": FORMAT,
        "version": VERSION,
        "data": args.csv.name,
        "model": {
            "disc": args.disc,
            "coefficients": args.coefficients,
            "flight": rel.flight_name,
            "flight_mode": rel.flight_mode,
            "files": files,
            "label": model.label,
            "values": coefficient_values(model.coefficients),
        },
        "environment": {
            "air_density": float(env.air_density),
            "gravity": float(env.gravity),
            "wind": wind,
        },
        "release": {
            "label": rel.label,
            "state0": dict(zip(STATE_NAMES, map(float, rel.state0), strict=True)),
        },
        "markers": [[float(v) for v in row] for row in markers],
        "sampling": {
            "rate": args.rate,
            "duration": duration,
            "noise": args.noise,
            "seed": args.seed,
            "ground": ground,
        },  # fmt: skip
        "solver": {"rtol": args.rtol, "atol": args.atol, "max_steps": args.max_steps},
    }


def read_record(csv: Path) -> dict | None:
    """The record beside the flight CSV ``csv``, or None when there is none."""
    import json

    path = record_path(csv)
    if not path.exists():
        return None
    where = f"synth record {str(path)!r}"
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise CLIError(f"cannot read {where}: {e}") from None
    if not (isinstance(record, dict) and record.get("format") == FORMAT):
        raise CLIError(f"{where} is not a record of 'frisbee synth'; move it away to fit {csv}")
    if record.get("version") != VERSION:
        raise CLIError(f"{where} has version {record.get('version')!r}; expected {VERSION}")
    try:
        _check_shape(record)
    except (KeyError, TypeError, ValueError) as e:
        raise CLIError(f"{where} is malformed ({e}); move it away to fit {csv}") from None
    return record


def _check_shape(record: dict) -> None:
    model, env = record["model"], record["environment"]
    for key in ("disc", "coefficients", "flight", "flight_mode", "values"):
        model[key]  # noqa: B018 (a KeyError names the missing key)
    for key in ("air_density", "gravity"):
        if not math.isfinite(float(env[key])):
            raise ValueError(f"environment {key} is not finite")
    if env.get("wind") is not None:
        WindSpec(**env["wind"])


def same_setup(a: dict, b: dict) -> bool:
    """Whether two records have the same model and environment."""
    keys = ("disc", "coefficients", "flight", "flight_mode", "values")
    return {k: a["model"][k] for k in keys} == {k: b["model"][k] for k in keys} and (
        a["environment"] == b["environment"]
    )


def model_args(record: dict):
    """An options namespace for :func:`._resolve.aero` that rebuilds the recorded
    model (a recorded file is looked for as given, then where it was at synth time)."""
    import argparse

    model = record["model"]
    specs = {}
    for option in ("disc", "coefficients"):
        spec = model[option]
        if spec is not None and not Path(spec).exists() and option in model.get("files", {}):
            spec = model["files"][option]
        specs[option] = spec
    return argparse.Namespace(**specs), model["flight"], bool(model["flight_mode"])


def environment_from(record: dict):
    """The recorded environment."""
    from .. import Environment

    env = record["environment"]
    wind = {} if env.get("wind") is None else {"wind": WindSpec(**env["wind"]).wind()}
    return Environment(air_density=env["air_density"], gravity=env["gravity"], **wind)
