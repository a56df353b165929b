"""The ``frisbee`` command line: a thin shell over the public API that parses,
calls the library and writes.  One module per subcommand (:data:`_COMMAND_HELP`
lists them), each with ``add(subparsers)``, which registers its parser with
``run(args) -> int`` as the default ``run``; what they share is in the private
modules (options and helpers in :mod:`._common`, their resolution in
:mod:`._resolve`, help blocks in :mod:`._help`).  No command imports another.

Exit codes: 0 success; 1 a failed solve (the requested files are still written) or
a file that cannot be written; 2 bad arguments or inputs, reported as one line
``frisbee: error: ...`` on stderr; 130 interrupted.

Start-up: ``frisbee --help`` and ``frisbee COMMAND --help`` import no JAX: only the
module of the command given is imported (the others get a placeholder parser with
their one-line help), and the parsers take the library's names from :mod:`._names`.
As the process's entry point (``argv`` None), ``main`` also sets
``EQX_ON_ERROR=nan`` (unless set), turns on JAX's persistent compilation cache
(:mod:`._cache`) and, for ``frisbee sweep``, exposes one host device per core;
``main([...])`` called from Python leaves them to the caller.  The entry point also
ends the process as soon as a command is done, without Python's slow teardown of
JAX (:func:`_exit_now`, design/decisions.md D25).
"""

import importlib
import os
import sys

from .. import __version__, _defaults
from ._common import (
    PROG,
    CLIError,
    Formatter,
    Parser,
    WriteError,
    check_output_paths,
    enable_float64,
    glue_negative_values,
    one_line,
)

__all__ = ["main"]

# Each command (its module's name) and its one-line help in 'frisbee --help', in
# the listed order; each command's parser takes its help from here
# (_common.command_parser).
_COMMAND_HELP = {
    "simulate": "simulate one throw",
    "demo": "a designed maximal-range throw; the paper's flights vs section 4",
    "discs": "list the disc presets; --help explains every coefficient",
    "sensitivity": "gradient of a flight outcome w.r.t. the release and every coefficient",
    "sweep": "many throws at once (a grid or a states file) to a CSV of outcomes",
    "design": "design a throw by gradient descent (range, target, curve, hover)",
    "synth": "synthetic marker-tracking data of one throw (flight CSV)",
    "fit": "identify the coefficients from tracked marker positions",
}


def _command_module(name: str):
    return importlib.import_module(f".{name}", __name__)


def __getattr__(name: str):
    if name == "_COMMANDS":  # the command modules, all imported (for tests)
        return tuple(_command_module(command) for command in _COMMAND_HELP)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


CACHE_HELP = """\
The compiled and traced solves are cached on disk, so that a command runs faster the
second time: in $FRISBEE_CACHE_DIR if set, else $XDG_CACHE_HOME/frisbee_jax, else
~/.cache/frisbee_jax (one subdirectory per frisbee_jax and JAX version; every entry is
checked, and a damaged one is made again).  FRISBEE_NO_CACHE=1 turns the cache off."""


def _parser(commands=None) -> Parser:
    """The parser, with the full parsers of ``commands`` (default: all; their modules
    imported) and a placeholder with the one-line help for every other command."""
    if commands is None:
        commands = tuple(_COMMAND_HELP)
    parser = Parser(
        prog=PROG,
        description=(
            "frisbee_jax: a differentiable Frisbee flight simulator (Hubbard & Hummel, "
            "'Simulation of Frisbee Flight').  Run 'frisbee COMMAND --help' for details."
        ),
        epilog=CACHE_HELP,
        formatter_class=Formatter,
        allow_abbrev=False,
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, summary in _COMMAND_HELP.items():
        if name in commands:
            _command_module(name).add(subparsers)
        else:
            subparsers.add_parser(name, help=summary)
    for p in subparsers.choices.values():
        p.allow_abbrev = False
    return parser


def _command(argv: list[str]) -> str | None:
    """The command that ``argv`` names: its first argument that is not an option
    (the top-level options take no values)."""
    return next((a for a in argv if not a.startswith("-")), None)


def _equinox_checks_to_nan() -> None:
    """Equinox's runtime checks (``eqx.error_if``) are host callbacks by default
    (``EQX_ON_ERROR=raise``), and JAX's persistent cache refuses executables with
    host callbacks; with ``EQX_ON_ERROR=nan`` a failed check gives NaN instead.
    Equinox reads the variable once, when it is first imported."""
    if "equinox" not in sys.modules:
        os.environ.setdefault("EQX_ON_ERROR", "nan")


WHOLE_LOOP_KERNELS = ("xla_cpu_small_while_loop_byte_threshold", "1000000000")
"""XLA's CPU backend option that compiles each of a program's while loops, the solver's
loop among them, into one kernel when the loop's bytes accessed per iteration are under
the threshold (here: every loop).  By default (1,024 bytes) the loop runs as a sequence
of XLA's thunks, one call through XLA's runtime for every operation of every step
(design/decisions.md D28)."""


def _xla_flags(command: str | None, flags: str, cores: int) -> str:
    """``XLA_FLAGS`` for ``command``, set before JAX starts (flags already in ``flags``
    win; ``cores``: the cores this process may run on).

    - Every command compiles with XLA's CPU loop emitter
      (``--xla_cpu_use_fusion_emitters=false``).  The one-throw commands compile a few
      solves and run each once or a few hundred times, so XLA's compile time is most
      of their wall time, and the loop emitter compiles these programs about 1.6x
      faster than the fusion emitters (design/decisions.md, D18).  The sweep engine's
      program also *runs* faster with it: a warm 20,000-throw ``frisbee sweep`` took
      8.6-8.9 s against 10.7-12.0 s, a cold one 12.9 s against 17.3 s (D23).
    - Every command compiles its loops into single kernels (:data:`WHOLE_LOOP_KERNELS`):
      a design's steps ran 4x faster, a sweep 1.4x (D28).
    - ``sweep`` shards its blocks over ``jax.devices()``; on a CPU host JAX shows one
      device unless told otherwise before it starts, so the sweep would use one
      core: expose one host device per core.
    """
    wanted = {"--xla_cpu_use_fusion_emitters": "false"}
    if command == "sweep":
        wanted["--xla_force_host_platform_device_count"] = max(1, cores)
    for flag, value in wanted.items():
        if flag not in flags:
            flags = f"{flags} {flag}={value}".strip()
    return with_backend_option(flags, *WHOLE_LOOP_KERNELS)


def with_backend_option(flags: str, key: str, value: str) -> str:
    """``flags`` with ``key=value`` among XLA's ``--xla_backend_extra_options`` (a
    comma-separated list), unless ``flags`` already set ``key``."""
    if key in flags:
        return flags
    tokens = flags.split()
    for i, token in enumerate(tokens):
        if token.startswith("--xla_backend_extra_options="):
            tokens[i] = f"{token},{key}={value}"
            return " ".join(tokens)
    return " ".join([*tokens, f"--xla_backend_extra_options={key}={value}"])


def _run_programs_inline() -> None:
    """Each compiled single-device program runs on the thread that calls it (JAX's
    ``jax_cpu_enable_async_dispatch`` off; JAX reads it when its CPU backend starts, so
    this is called before anything runs).  A design solves its starts on several threads
    (``design_throw(workers=...)``), and their calls run side by side only this way:
    dispatched asynchronously, two threads' design steps ran at 1.4x the speed of
    one thread, inline at 2x (design/decisions.md D22).  Nothing else changes: a
    single call waits for its result either way, and a sweep's programs span several
    devices, which the setting does not touch."""
    import jax

    jax.config.update("jax_cpu_enable_async_dispatch", False)


def _no_tracebacks_in_programs() -> None:
    """The programs the command line compiles carry no Python tracebacks in their
    source locations (JAX's ``jax_traceback_in_locations_limit`` 0, unless
    ``JAX_TRACEBACK_IN_LOCATIONS_LIMIT`` is set): the operations keep their names,
    not the stack of every one.  The tracebacks were a third of the stored program
    of ``frisbee simulate``'s solve (121 kB, 75 kB without them) and a sixth of its
    cached executable, which a warm command reads and loads: 0.76 s against 0.79 s
    (medians of 10 alternating warm runs).  Python's own tracebacks are unchanged."""
    import jax

    if "JAX_TRACEBACK_IN_LOCATIONS_LIMIT" not in os.environ:
        jax.config.update("jax_traceback_in_locations_limit", 0)


def main(argv: list[str] | None = None) -> int:
    """Runs the ``frisbee`` command line; returns the exit status.

    As the process's entry point (``argv`` None), once a command that imported JAX
    is done, it ends the process at once with that status (:func:`_exit_now`)."""
    entry_point = argv is None
    if entry_point:
        _collect_garbage_rarely()
    code = _main(argv)
    if entry_point and "jax" in sys.modules:
        _exit_now(code)
    return code


def _collect_garbage_rarely() -> None:
    """Python's cyclic garbage collector runs after every 100,000 net allocations
    instead of 700, and scans its oldest generation a tenth as often.  Tracing a
    solve allocates millions of short-lived objects among the hundreds of thousands
    that JAX's modules keep, and with the default thresholds the collector walked
    them all again and again: 0.45 s of a cold ``frisbee simulate``, 1.0 s of a cold
    ``frisbee design range``, 0.15 s of a warm run (design/decisions.md D26).  The
    process is short-lived and its cycles are freed all the same, in fewer passes."""
    import gc

    gc.set_threshold(100_000, 50, 100)


def _exit_now(code: int) -> None:
    """Flushes stdout and stderr and ends the process with ``code``, skipping Python's
    teardown.  After a command's work is done and written (every file of ours is
    written whole and closed, every thread pool closed), what is left is JAX's
    clean-up and the interpreter's: releasing the compiled programs, the CPU
    client and its threads, and every module, 0.3-0.4 s of each command measured
    here (a warm ``frisbee simulate`` ended 0.3 s after its last line), which does
    nothing for the user.  A command that fails with an unexpected exception takes
    Python's usual way out, with its traceback."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe or stream: nothing left to say
            pass
    os._exit(code)


def _main(argv: list[str] | None) -> int:
    entry_point = argv is None
    argv = sys.argv[1:] if argv is None else list(argv)
    if entry_point:
        _equinox_checks_to_nan()  # before a command module can import equinox
        if "jax" not in sys.modules:  # XLA reads its flags once, when JAX starts
            os.environ["XLA_FLAGS"] = _xla_flags(
                _command(argv), os.environ.get("XLA_FLAGS", ""), _defaults.cores()
            )
    try:
        argv = glue_negative_values(argv)
        args = _parser(commands=(_command(argv),)).parse_args(argv)  # one module imported
        check_output_paths(args)  # before any work: a finished result is never lost
        # After the parse: --help, --version and argument errors import no JAX.
        if entry_point:
            from ._cache import enable_compilation_cache

            _run_programs_inline()
            _no_tracebacks_in_programs()
            enable_compilation_cache()
        enable_float64()
        return args.run(args)
    except SystemExit as e:  # --help and --version
        return e.code if isinstance(e.code, int) else 0
    except CLIError as e:
        print(f"{PROG}: error: {one_line(e)}", file=sys.stderr)
        return 2
    except WriteError as e:
        print(f"{PROG}: error: {one_line(e)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader of stdout went away ('frisbee discs | head'): not an error of
        # ours.  Point stdout at /dev/null so that Python's exit flush stays quiet.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
