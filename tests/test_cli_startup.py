"""A CLI that starts at once: ``frisbee --help`` and ``frisbee COMMAND --help``
import no JAX (the lazy package, the parsers' literal names), and the CLI's
persistent compilation cache, which a stale or corrupt entry must never turn
into a wrong answer or a crash.

Cheap by design: one subprocess for all the jax-free ``--help`` runs, and three
``frisbee simulate`` subprocesses in all for the cache.
"""

import dataclasses
import importlib
import json
import os
import subprocess
import sys
import textwrap
import types
from pathlib import Path

import jax
import pytest

import frisbee_jax as fj
import frisbee_jax.cli as cli
from frisbee_jax.cli import _cache, _names, _parser
from frisbee_jax.outcomes import OUTCOME_NAMES
from frisbee_jax.sensitivity import OUTCOME_ALIASES

ROOT = Path(__file__).resolve().parent.parent
HEAVY = ("jax", "equinox", "matplotlib")


def _clean_env(**extra) -> dict:
    env = {
        k: v
        for k, v in os.environ.items()
        if not k.startswith(("JAX_", "XLA_", "EQX_", "FRISBEE_")) and k != "XDG_CACHE_HOME"
    }
    env["MPLBACKEND"] = "Agg"
    return env | extra


def _python(code: str, **env) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True, text=True, timeout=300, cwd=ROOT, env=_clean_env(**env),
    )  # fmt: skip


# ---------------------------------------------------------------------------
# --help without JAX

_HELP_LOOP = """
    import json, sys
    heavy = {heavy!r}
    loaded = lambda: sorted(m for m in heavy if m in sys.modules)
    report = {{}}
    import frisbee_jax
    report["import frisbee_jax"] = loaded()
    import frisbee_jax.cli as cli
    report["import frisbee_jax.cli"] = loaded()
    for argv in {argvs!r}:
        code = cli.main(argv)
        report[" ".join(argv)] = [code, *loaded()]
    print(json.dumps(report))
"""


def _help_report(argvs) -> dict:
    proc = _python(_HELP_LOOP.format(heavy=HEAVY, argvs=argvs))
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.splitlines()[-1])


def test_help_of_every_command_imports_no_jax():
    argvs = [["--help"], ["--version"], *([c, "--help"] for c in cli._COMMAND_HELP)]
    report = _help_report(argvs)
    expected = {"import frisbee_jax": [], "import frisbee_jax.cli": []}
    expected |= {" ".join(a): [0] for a in argvs}
    assert report == expected  # [exit code, *heavy modules loaded so far]


def test_the_entry_point_ends_at_once_with_its_whole_output_and_status(capsys):
    # After a command that imported JAX, the entry point ends the process without
    # Python's teardown (0.3-0.4 s): stdout whole, the status kept, no exit handler run.
    assert cli.main(["discs"]) == 0
    listing = capsys.readouterr().out
    proc = subprocess.run(
        [sys.executable, "-m", "frisbee_jax.cli", "discs"],
        capture_output=True, text=True, timeout=300, cwd=ROOT, env=_clean_env(),
    )  # fmt: skip
    assert (proc.returncode, proc.stdout) == (0, listing), proc.stderr
    proc = _python("""
        import atexit, sys
        import jax
        from frisbee_jax.cli import main
        atexit.register(print, "teardown")
        sys.argv = ["frisbee", "discs", "--no-such-option"]
        main()
        print("not reached")
    """)
    assert proc.returncode == 2 and "unrecognized arguments: --no-such-option" in proc.stderr
    assert proc.stdout == ""


def test_the_modules_of_stored_programs_import_no_solver_library():
    # A warm command runs its stored programs (frisbee_jax/_exported.py) without tracing;
    # diffrax (0.2 s of imports) is imported only where a solve is traced, interpax
    # (70 ms) only where a table is.
    proc = _python("""
        import sys
        import frisbee_jax.design, frisbee_jax.engine, frisbee_jax.outcomes
        import frisbee_jax.sensitivity, frisbee_jax.simulation, frisbee_jax.sweep
        libraries = ("diffrax", "optimistix", "lineax", "interpax")
        print(sorted(m for m in libraries if m in sys.modules))
    """)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1] == "[]"


def test_placeholder_help_is_each_modules_own():
    parser = cli._parser()  # every command's own parser: every module imported
    (subparsers,) = [a for a in parser._actions if a.dest == "command"]
    own = {a.dest: a.help for a in subparsers._choices_actions}
    assert own == cli._COMMAND_HELP
    assert list(own) == list(cli._COMMAND_HELP)  # the order of 'frisbee --help'
    assert cli._parser(commands=()).format_help() == parser.format_help()
    assert all(hasattr(m, "add") and hasattr(m, "run") for m in cli._COMMANDS)


def test_parser_names_are_the_librarys():
    throw = {f.name: f.default for f in dataclasses.fields(fj.Throw)}
    environment = {f.name: f.default for f in dataclasses.fields(fj.Environment)}
    bffl8 = fj.paper_flight("bffl8").table1
    library = {
        "ALL_COEFFICIENT_NAMES": fj.aerodynamics.ALL_COEFFICIENT_NAMES,
        "COEFFICIENT_NAMES": fj.aerodynamics.COEFFICIENT_NAMES,
        "GENERAL_COEFFICIENT_NAMES": fj.aerodynamics.GENERAL_COEFFICIENT_NAMES,
        "TABLE_PARAMETER_NAMES": fj.tables.TABLE_PARAMETER_NAMES,
        "OPTIONS": fj.aerodynamics.OPTIONS,
        "DEFAULT_DISC": fj.discs.DEFAULT_DISC,
        "DISC_PRESET_NAMES": tuple(fj.discs.DISC_PRESETS),
        "FLIGHTS": fj.presets.FLIGHTS,
        "BFFL8_TABLE1": {n: float(getattr(bffl8, n)) for n in fj.aerodynamics.COEFFICIENT_NAMES},
        "STATE_NAMES": fj.state.STATE_NAMES,
        "FLIGHT_COLUMNS": fj.io.FLIGHT_COLUMNS,
        "OUTCOME_NAMES": OUTCOME_NAMES,
        "OUTCOME_ALIASES": OUTCOME_ALIASES,
        "THROW_FIELDS": fj.throw.THROW_FIELDS,
        "THROW_DEFAULTS": {name: throw[name] for name in fj.throw.THROW_FIELDS},
        "ENVIRONMENT_DEFAULTS": {k: environment[k] for k in ("air_density", "gravity")},
        "DESIGN_FIELDS": fj.design.DESIGN_FIELDS,
        "DEFAULT_BOUNDS": fj.design.DEFAULT_BOUNDS,
    }
    copies = {k: v for k, v in vars(_names).items() if k.isupper()}
    assert set(copies) == set(library)
    for name, value in library.items():
        assert copies[name] == value and type(copies[name]) is type(value), (
            f"frisbee_jax/cli/_names.py: {name} is no longer the library's value; "
            f"copy it: {value!r}"
        )


# The public API (issue 14, item 6): the names a user types every day.  Adding or
# removing one is a change of the API: change it here and in design/architecture.md.
PUBLIC = (
    "Throw", "State", "Disc", "Environment", "air_density", "ConstantWind", "LogWind",
    "Coefficients", "TableCoefficients", "SolveSettings", "disc_preset", "paper_flight",
    "simulate", "Trajectory", "Status", "outcomes", "Outcomes", "sweep", "SweepResult",
    "design_throw", "DesignResult", "Range", "Target", "Hover", "Curve", "Constraint",
    "sensitivity", "Sensitivity", "fit", "FitResult", "plot_flight",
)  # fmt: skip


def test_the_public_names():
    assert fj.__all__ == sorted(PUBLIC, key=lambda n: (n.lower(), n))
    assert fj.__all__ == sorted(fj._EXPORTS, key=lambda n: (n.lower(), n))
    assert set(fj.__all__) | fj._SUBMODULES <= set(dir(fj))
    for name in fj.__all__:
        assert getattr(fj, name) is getattr(sys.modules[f"frisbee_jax.{fj._EXPORTS[name]}"], name)
    # A public name that is also its submodule's name is the function, although
    # the submodule is imported (which binds it on the package).
    for name in ("fit", "outcomes", "sensitivity", "sweep"):
        assert callable(fj.__dict__[name]) and not isinstance(fj.__dict__[name], types.ModuleType)
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        fj.nonexistent  # noqa: B018


def test_the_other_modules_are_attributes_of_the_package():
    for name in fj._SUBMODULES - {"fit", "outcomes", "sensitivity", "sweep"}:
        module = getattr(fj, name)
        assert module is sys.modules[f"frisbee_jax.{name}"], name
    assert fj.markers.default_markers is sys.modules["frisbee_jax.markers"].default_markers
    assert fj.aerodynamics.COEFFICIENT_NAMES[0] == "C_lo"


def test_a_name_that_moved_says_where_it_is():
    assert not set(fj._MOVED) & set(fj._EXPORTS)
    for name, module in fj._MOVED.items():
        home = f"frisbee_jax.{module}"
        assert hasattr(sys.modules.get(home) or importlib.import_module(home), name), name
        with pytest.raises(AttributeError) as info:
            getattr(fj, name)
        assert str(info.value) == (
            f"{name!r} is no longer a name of 'frisbee_jax': it is in {home!r} "
            f"(from {home} import {name})"
        )
    assert not hasattr(fj, "STATE_NAMES") and fj.state.STATE_NAMES[0] == "x"


# ---------------------------------------------------------------------------
# The compilation cache: directory, failures, entries


def test_cache_directory_from_the_environment(tmp_path):
    home = Path.home() / ".cache" / "frisbee_jax"
    assert _cache.cache_root({}) == home
    assert _cache.cache_root({"XDG_CACHE_HOME": str(tmp_path)}) == tmp_path / "frisbee_jax"
    assert _cache.cache_root({"XDG_CACHE_HOME": "relative"}) == home
    mine = {"FRISBEE_CACHE_DIR": str(tmp_path / "c"), "XDG_CACHE_HOME": "/x"}
    assert _cache.cache_root(mine) == tmp_path / "c"
    assert _cache.cache_root(mine | {"FRISBEE_NO_CACHE": "0"}) == tmp_path / "c"
    assert _cache.cache_root(mine | {"FRISBEE_NO_CACHE": "1"}) is None
    version = _cache.version_dir(tmp_path).name
    assert version == f"{fj.__version__}-jax{jax.__version__}"
    # ... as 'frisbee --help' tells the user.
    text = " ".join(_parser(commands=()).format_help().split())
    for part in ("$FRISBEE_CACHE_DIR", "$XDG_CACHE_HOME/frisbee_jax", "~/.cache/frisbee_jax",
                 "FRISBEE_NO_CACHE=1"):  # fmt: skip
        assert part in text, part


def test_unusable_cache_directory_warns_once_and_runs_without(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(_cache, "_warned", False)
    configured = jax.config.jax_compilation_cache_dir
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    assert _cache.enable_compilation_cache({"FRISBEE_CACHE_DIR": str(blocker)}) is None
    assert _cache.enable_compilation_cache({"FRISBEE_CACHE_DIR": str(blocker)}) is None
    err = capsys.readouterr().err
    assert err.count("frisbee: warning: cannot use the compilation cache directory") == 1
    assert jax.config.jax_compilation_cache_dir == configured  # left alone


def test_checked_entries(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(_cache, "_warned", False)
    cache = _cache._file_cache_class()(tmp_path)
    payload = os.urandom(1000)
    assert cache.get("jit_f-1") is None
    cache.put("jit_f-1", payload)
    cache.put("jit_g-2", payload[::-1])
    assert cache.get("jit_f-1") == payload
    files = {p.name: p for p in tmp_path.iterdir()}
    assert set(files) == {"jit_f-1.entry", "jit_g-2.entry"}  # no temporary file left
    # Another key's entry under this name, then a truncated one: misses, deleted.
    files["jit_f-1.entry"].write_bytes(files["jit_g-2.entry"].read_bytes())
    assert cache.get("jit_f-1") is None and not files["jit_f-1.entry"].exists()
    files["jit_g-2.entry"].write_bytes(files["jit_g-2.entry"].read_bytes()[:-1])
    assert cache.get("jit_g-2") is None and not files["jit_g-2.entry"].exists()
    # A write that fails: one warning, then no more writes.
    gone = _cache._file_cache_class()(tmp_path / "gone")
    gone.put("jit_f-1", payload)
    gone.put("jit_f-1", payload)
    assert capsys.readouterr().err.count("cannot write the compilation cache") == 1


SIMULATE = ["simulate", "--flight", "bffl8", "--coefficients", "reconstructed"]


def _simulate(tmp_path: Path, cache_root: Path, n: int) -> tuple[dict, str]:
    out = tmp_path / f"out{n}.json"
    proc = subprocess.run(
        [sys.executable, "-m", "frisbee_jax.cli", *SIMULATE, "--json", str(out)],
        capture_output=True, text=True, timeout=600, cwd=ROOT,
        env=_clean_env(FRISBEE_CACHE_DIR=str(cache_root)),
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "compilation cache" not in proc.stderr, proc.stderr
    summary = proc.stdout.replace(str(out), "OUT")
    return json.loads(out.read_text()), summary


def _entries(directory: Path) -> dict[str, Path]:
    return {p.name: p for p in directory.iterdir()}


def _all_valid(entries: dict[str, Path]) -> bool:
    return all(
        name.endswith(".entry") and _cache.unframe(name[: -len(".entry")], p.read_bytes())
        for name, p in entries.items()
    )


@pytest.mark.slow
def test_corrupt_or_misnamed_cache_entries_give_the_same_answer(tmp_path):
    root = tmp_path / "cache"
    directory = _cache.version_dir(root)
    # 1. A cold run fills the cache.
    first, summary = _simulate(tmp_path, root, 1)
    entries = _entries(directory)
    assert len(entries) >= 4 and _all_valid(entries)
    names = set(entries)
    # The traced solve is stored too (frisbee_jax/_exported.py), damaged below with the rest.
    assert [n for n in names if n.startswith("export-solve-")], names

    # 2. Every entry damaged, one of three ways: truncated to half (a write cut short),
    # random bytes of the same length, or the valid entry of another computation under
    # this name (which JAX's own file cache would load and run; "another version").
    ordered = sorted(entries.values())
    contents = [p.read_bytes() for p in ordered]
    for i, p in enumerate(ordered):
        damaged = (contents[i][: len(contents[i]) // 2], os.urandom(len(contents[i])))
        p.write_bytes(damaged[i % 3] if i % 3 < 2 else contents[i - 1])
    assert _simulate(tmp_path, root, 2) == (first, summary)
    entries = _entries(directory)
    assert set(entries) == names and _all_valid(entries)

    # 3. Warm: every compilation is read from the cache, nothing is written.
    before = {n: (p.stat().st_mtime_ns, p.stat().st_size) for n, p in entries.items()}
    assert _simulate(tmp_path, root, 3) == (first, summary)
    entries = _entries(directory)
    assert {n: (p.stat().st_mtime_ns, p.stat().st_size) for n, p in entries.items()} == before
