"""Traced programs kept across processes as serialised ``jax.export`` programs.

A process that calls a jitted solve pays for tracing it (diffrax's loop, the
events, the root find: 2–5 s on a laptop core) before XLA compiles it, and JAX's
persistent compilation cache saves only the compile.  :func:`call` saves the
trace too: the first call exports the traced function (``jax.export``) and puts
the serialised program into a *store*; a later process with the same store
deserialises it and runs it, and never traces the solve (XLA's compile of it
then comes from the compilation cache).

The store is off unless one is given with :func:`use_store` (the command line
gives its checked cache directory, ``cli/_cache.py``, whose entries carry a
digest of their key and contents: a damaged entry is a miss).  The library never
turns it on by itself and never writes files of its own accord.

When an entry may be used: its key is the SHA-256 of everything the traced
program depends on —

* the function's name and the static arguments (``repr``);
* the tree structure, shapes and dtypes of the array arguments;
* the source of this package (every ``.py`` file) and the versions of JAX,
  jaxlib and the libraries it traces through (diffrax, equinox, lineax,
  optimistix, interpax);
* the JAX settings read while tracing (x64, dtype promotion, the default
  backend) and ``EQX_ON_ERROR``.

A program that runs on one device and makes no custom call is also kept as XLA's
executable itself (``executable-...`` beside ``export-...``), written by the process
that traced and compiled it: a later process loads and runs it (0.08 s for the solve
of ``frisbee simulate``) without deserialising the export, lowering its call, hashing
it for JAX's compilation cache and loading the cached executable (0.16 s;
design/decisions.md D41).  An executable is written only from a compile of this
process: one that JAX read from its own cache serialises without its code and fails
to run (JAX's ``/jax/compilation_cache/cache_hits`` event tells them apart).  An
executable that does not load or run is marked, and the export runs instead.

jax.export's check that every custom call keeps its meaning across jaxlib versions is
lifted for jaxlib's QR kernels that it does not cover (:data:`_SAME_VERSION_CALLS`):
an entry is only ever read by the versions that wrote it.

Anything else (traced arguments under ``jit``/``vmap``/``grad``, a leaf that is
not an array, a store that cannot be read, an entry that does not deserialise or
does not match) falls back to calling the function as usual, so the store can
make a call faster but never change its result.  A program that jax.export
cannot take (one with host callbacks: equinox's checks under
``EQX_ON_ERROR=raise``) gets an entry that says so, so that later processes trace
it once, as without a store, not twice.
"""

import contextlib
import contextvars
import hashlib
import importlib.metadata
import os
import pickle
import threading
import zlib
from pathlib import Path

_LIBRARIES = ("jax", "jaxlib", "diffrax", "equinox", "lineax", "optimistix", "interpax")
_PREFIX = "export-"

_store = None  # an object with get(key) -> bytes | None and put(key, bytes)
_loaded: dict[str, object] = {}  # key -> the jitted call of a loaded program
_keys: dict[tuple, str] = {}  # what a key was made of -> the key
_UNEXPORTABLE = object()  # in _loaded: a program jax.export cannot take
_UNEXPORTABLE_ENTRY = b"frisbee_jax: not exportable\n"  # its entry in the store
_EXECUTABLE = "executable-"  # the prefix of an executable's key, instead of _PREFIX
_UNLOADABLE_ENTRY = b"frisbee_jax: executable does not run\n"  # a marked executable
_CACHE_HIT = "/jax/compilation_cache/cache_hits"  # JAX's event (jax.monitoring)
_hits = threading.local()  # .count: JAX cache hits of this thread's compiles
_unloadable: set[str] = set()  # keys whose stored executable failed to run here
_fingerprint: str | None = None
# jaxlib's LAPACK kernels that jax.export does not promise to keep compatible from one
# jaxlib to the next (applying a QR factorisation's reflectors: optimistix's
# Levenberg-Marquardt through lineax's QR, in `frisbee fit`).  A stored program is
# only ever read by the JAX and jaxlib that wrote it (the key holds their versions), so
# it needs no such promise; jax.export refuses the kernel unless told so.
_SAME_VERSION_CALLS = ("lapack_sormqr_ffi", "lapack_dormqr_ffi", "lapack_cunmqr_ffi",
                       "lapack_zunmqr_ffi")  # fmt: skip
# True while this thread runs a stored program that has no custom call (below).
_no_custom_calls = contextvars.ContextVar("frisbee_jax_no_custom_calls", default=False)


def use_store(store) -> None:
    """Keeps exported programs in ``store`` (``get(key) -> bytes | None``,
    ``put(key, data)``) from now on in this process; ``None`` turns it off."""
    global _store
    _store = store
    _loaded.clear()
    _unloadable.clear()
    if store is not None:
        _skip_ffi_setup_without_custom_calls()
        _listen_for_cache_hits()


def _listen_for_cache_hits() -> None:
    """Counts, per thread, the compiles that JAX read from its persistent cache."""
    import jax

    if getattr(_listen_for_cache_hits, "done", False):
        return

    def listener(event, **kwargs):
        if event == _CACHE_HIT:
            _hits.count = getattr(_hits, "count", 0) + 1

    jax.monitoring.register_event_listener(listener)
    _listen_for_cache_hits.done = True


def _skip_ffi_setup_without_custom_calls() -> None:
    """Lets a stored program with no custom call run without JAX's CPU FFI setup.

    When JAX lowers the call of a deserialised program for the CPU it first sets up
    the handlers of LAPACK's custom calls (``jax._src.export._export.
    _ensure_backends_initialized``), which imports SciPy's LAPACK: 0.1 s of every
    warm command, 7 % of a warm ``frisbee simulate``.  The flight programs make no
    custom call at all (no linear algebra, no FFT, no callback), so they need no
    handler: :class:`_Run` marks such a program's calls, and the setup is skipped
    during them.  A program with a custom call, or any call made by other code, sets
    the handlers up as before.  Left alone if this JAX has no such function.
    """
    from jax._src.export import _export

    setup = getattr(_export, "_ensure_backends_initialized", None)
    if setup is None or getattr(setup, "_frisbee_jax", False):
        return

    def ensure_backends_initialized(platforms):
        if not _no_custom_calls.get():
            setup(platforms)

    ensure_backends_initialized._frisbee_jax = True
    _export._ensure_backends_initialized = ensure_backends_initialized


class _Run:
    """The jitted call of a stored program; ``custom_calls``: whether its serialised
    form may hold one.  MLIR bytecode names every operation it uses, so a program
    whose bytes never spell ``custom_call`` has none; the test errs the safe way, as
    the bytes also hold source locations, where the words can stand in a name."""

    def __init__(self, jitted, custom_calls: bool):
        self.jitted, self.custom_calls = jitted, custom_calls

    def __call__(self, *leaves):
        token = _no_custom_calls.set(not self.custom_calls)
        try:
            return self.jitted(*leaves)
        finally:
            _no_custom_calls.reset(token)


def _source_fingerprint() -> str:
    """SHA-256 of the package's source and of the versions of what it traces through."""
    global _fingerprint
    if _fingerprint is None:
        h = hashlib.sha256()
        root = Path(__file__).resolve().parent
        for path in sorted(root.rglob("*.py")):
            h.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes())
        for name in _LIBRARIES:
            try:
                version = importlib.metadata.version(name)
            except importlib.metadata.PackageNotFoundError:
                version = "-"
            h.update(f"{name}={version}\0".encode())
        _fingerprint = h.hexdigest()
    return _fingerprint


def _key(name: str, treedef, leaves, static) -> str:
    import jax

    avals = tuple(
        (tuple(x.shape), str(x.dtype), bool(getattr(x, "weak_type", False))) for x in leaves
    )
    config = (jax.config.jax_enable_x64, jax.config.jax_numpy_dtype_promotion)
    memo = (name, treedef, avals, static, config)  # a design step calls this every step
    try:
        return _keys[memo]
    except (KeyError, TypeError):  # TypeError: an unhashable static part
        pass
    parts = [
        name,
        _source_fingerprint(),
        repr(static),
        str(treedef),
        repr(avals),
        repr(config),
        jax.default_backend(),
        os.environ.get("EQX_ON_ERROR", ""),
    ]
    digest = hashlib.sha256("\0".join(parts).encode()).hexdigest()[:40]
    key = f"{_PREFIX}{name.rsplit('.', 1)[-1].strip('_')}-{digest}"
    with contextlib.suppress(TypeError):
        _keys[memo] = key
    return key


def _callable(exported, data: bytes, leaves, n_out: int):
    """The jitted call of ``exported`` (serialised as ``data``) if it takes ``leaves``
    and returns ``n_out`` arrays, else None."""
    import jax

    avals = [(tuple(a.shape), a.dtype) for a in exported.in_avals]
    if avals != [(tuple(x.shape), x.dtype) for x in leaves] or len(exported.out_avals) != n_out:
        return None
    return _Run(jax.jit(exported.call), custom_calls=b"custom_call" in data)


def call(name: str, fn, args: tuple, static, out_treedef):
    """``fn(*args)``, through the store when one is set.

    ``args``: the array arguments (pytrees of concrete arrays); ``static``: whatever
    else the traced program depends on (its ``repr`` is part of the key: the static
    arguments that ``fn`` closes over); ``out_treedef``: the tree structure of the
    result, to rebuild it from the exported program's flat outputs.
    """
    if _store is None:
        return fn(*args)
    import jax

    leaves, treedef = jax.tree.flatten(args)
    if not all(isinstance(x, jax.Array) and not isinstance(x, jax.core.Tracer) for x in leaves):
        return fn(*args)
    leaves = _committed(leaves)
    key = _key(name, treedef, leaves, static)
    run = _loaded.get(key)
    if run is None:
        run = _load_executable(key, leaves, out_treedef.num_leaves)
    if run is None:
        run = _load(key, leaves, out_treedef.num_leaves)
    if run is None:
        run = _export(key, fn, treedef, leaves, out_treedef)
    if run is None or run is _UNEXPORTABLE:
        _loaded[key] = _UNEXPORTABLE
        return fn(*args)
    _loaded[key] = run
    try:
        out = run(*leaves)
    except Exception:
        if not isinstance(run, _Executable):
            raise
        # A stored executable that does not run: marked, and the export runs instead.
        del _loaded[key]
        _unloadable.add(key)  # in this process, even if the mark cannot be written
        with contextlib.suppress(Exception):
            _store.put(_executable_key(key), _UNLOADABLE_ENTRY)
        return call(name, fn, args, static, out_treedef)
    return jax.tree.unflatten(out_treedef, out)


class _Executable:
    """A stored program's XLA executable, loaded (``jax.stages.Compiled``)."""

    def __init__(self, compiled):
        self.compiled = compiled

    def __call__(self, *leaves):
        return self.compiled(*leaves)


def _executable_key(key: str) -> str:
    return _EXECUTABLE + key[len(_PREFIX) :]


def _one_device(leaves) -> bool:
    """Whether this process has one device and ``leaves`` live on it: the programs
    kept as executables (an executable is bound to its devices)."""
    import jax

    return len(jax.devices()) == 1 and all(len(x.sharding.device_set) == 1 for x in leaves)


def _load_executable(key: str, leaves, n_out: int):
    """The stored executable of ``key`` if there is a usable one, else None."""
    if key in _unloadable or not _one_device(leaves):
        return None
    try:
        data = _store.get(_executable_key(key))
        if data is None or data == _UNLOADABLE_ENTRY:
            return None
        payload, in_tree, out_tree = pickle.loads(zlib.decompress(data))
        if in_tree.num_leaves != len(leaves) or out_tree.num_leaves != n_out:
            return None
        from jax.experimental import serialize_executable

        return _Executable(serialize_executable.deserialize_and_load(payload, in_tree, out_tree))
    except Exception:  # unreadable, or not an executable of this JAX: the export runs
        return None


def _compiled_and_kept(key: str, run: "_Run", leaves):
    """``run`` compiled for ``leaves`` in this process and its executable put in the
    store (unless JAX read it from its own cache), as an :class:`_Executable`."""
    _hits.count = 0
    token = _no_custom_calls.set(True)
    try:
        compiled = run.jitted.lower(*leaves).compile()
    finally:
        _no_custom_calls.reset(token)
    if _hits.count == 0:
        from jax.experimental import serialize_executable

        with contextlib.suppress(Exception):
            # Compressed (1.1 MB -> 0.2 MB for the solve of `frisbee simulate`).
            data = zlib.compress(pickle.dumps(serialize_executable.serialize(compiled)), 1)
            _store.put(_executable_key(key), data)
    return _Executable(compiled)


def _committed(leaves: list) -> list:
    """``leaves`` with the arrays not yet committed to a device committed to it.

    A program's results are committed to their device and fresh arrays are not, and
    ``jit`` compiles a call of each kind of its own: a design's first step (fresh
    arrays) and its later steps (the first step's results) loaded the same step
    program twice, 0.3 s each time.  Committed, every call runs one compiled program.
    Left alone where some leaf spans several devices or the committed ones disagree
    (``jit`` places the uncommitted ones itself there).
    """
    import jax

    devices = [x.sharding.device_set for x in leaves]
    if any(len(d) != 1 for d in devices):
        return leaves
    committed = {d for x, (d,) in zip(leaves, devices, strict=True) if x.committed}
    if len(committed) > 1 or all(x.committed for x in leaves):
        return leaves
    target = next(iter(committed)) if committed else next(iter(devices[0]))
    moved = jax.device_put([x for x in leaves if not x.committed], target)
    it = iter(moved)
    return [x if x.committed else next(it) for x in leaves]


def _load(key: str, leaves, n_out: int):
    import jax

    try:
        data = _store.get(key)
        if data is None:
            return None
        if data == _UNEXPORTABLE_ENTRY:
            return _UNEXPORTABLE
        return _callable(jax.export.deserialize(bytearray(data)), data, leaves, n_out)
    except Exception:  # unreadable, or not a program of this JAX: trace it again
        return None


def _export(key: str, fn, treedef, leaves, out_treedef):
    import jax

    def flat(*args):
        out = fn(*jax.tree.unflatten(treedef, args))
        out_leaves, tree = jax.tree.flatten(out)
        if tree != out_treedef:
            raise TypeError(f"unexpected result structure {tree}")
        # Strongly typed: a deserialised program's results are (its avals do not keep
        # weak types), so that this process and a later one get the same arrays and
        # compile the same programs for what they do with them.
        return [jax.numpy.asarray(x, x.dtype) for x in out_leaves]

    try:
        # Arrays sharded over several devices (a sweep's chunk) keep their sharding.
        specs = [
            jax.ShapeDtypeStruct(x.shape, x.dtype, sharding=x.sharding)
            if len(x.sharding.device_set) > 1
            else jax.ShapeDtypeStruct(x.shape, x.dtype)
            for x in leaves
        ]
        checks = [jax.export.DisabledSafetyCheck.custom_call(t) for t in _SAME_VERSION_CALLS]
        exported = jax.export.export(jax.jit(flat), disabled_checks=checks)(*specs)
        data = bytes(exported.serialize())
    except Exception:
        # A program jax.export cannot take (a host callback: equinox's checks with
        # EQX_ON_ERROR=raise, ...): remembered, so later processes trace it only once.
        data, exported = _UNEXPORTABLE_ENTRY, None
    try:
        _store.put(key, data)
    except Exception:
        pass  # not kept: the program still runs
    if exported is None:
        return _UNEXPORTABLE
    run = _callable(exported, data, leaves, out_treedef.num_leaves)
    if run is None or run.custom_calls or not _one_device(leaves):
        return run
    try:
        return _compiled_and_kept(key, run, leaves)
    except Exception:
        return run
