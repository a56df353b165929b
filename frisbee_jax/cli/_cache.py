"""JAX's persistent compilation cache for the ``frisbee`` command line.

The command line compiles the same solves on every run; JAX can keep the compiled
executables on disk.  :func:`enable_compilation_cache` turns that on for the
process (the CLI's entry point only: the library never changes JAX's
configuration):

* directory: ``$FRISBEE_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/frisbee_jax``,
  else ``~/.cache/frisbee_jax``; the entries go into the subdirectory
  ``<frisbee_jax version>-jax<jax version>``, so that versions never share them;
* ``FRISBEE_NO_CACHE`` set to anything but ``""`` or ``"0"`` turns it off;
* every compiled computation is stored (``jax_persistent_cache_min_compile_time_secs
  = 0``, ``jax_persistent_cache_min_entry_size_bytes = 0``); XLA's own GPU caches,
  which JAX would put in the same directory, stay off;
* a directory that cannot be created or written: one warning on stderr, and the
  command runs without the cache.  A failed write later: one warning, no more
  writes;
* a JAX cache configured by the user (``JAX_COMPILATION_CACHE_DIR``) is left as it
  is, JAX's own;
* the traced solves are kept in the same directory, as checked entries too
  (``export-*.entry``, ``frisbee_jax/_exported.py``): a warm run neither traces nor
  compiles them.

Why JAX's own file cache is not used as it is: JAX trusts its entries.  An entry
that does not decompress (truncated, overwritten) gives a warning and a
recompile, but stays, so every later run recompiles it and warns again; and an
entry under the wrong name (copied, or a file system mix-up) is loaded and run
as the executable of another computation: a wrong answer or a crash.  So the
CLI gives JAX a cache of its own (:class:`CheckedFileCache`, through JAX's
internal cache interface): each entry carries a SHA-256 digest of its key and
its contents, an entry that fails the check is deleted and counts as a miss (JAX
recompiles and stores a good one), and entries are written atomically.  A JAX
without that interface runs the CLI without the cache.
"""

import contextlib
import hashlib
import os
import sys
import tempfile
from pathlib import Path

from .. import __version__
from ._common import PROG

_MAGIC = b"frisbee_jax compilation cache entry v1\n"
_DIGEST_SIZE = hashlib.sha256().digest_size
_SUFFIX = ".entry"
_warned = False


def _warn(message: str) -> None:
    global _warned
    if not _warned:
        _warned = True
        print(f"{PROG}: warning: {message}", file=sys.stderr)


def _digest(key: str, payload: bytes) -> bytes:
    return hashlib.sha256(_MAGIC + key.encode() + b"\0" + payload).digest()


def frame(key: str, payload: bytes) -> bytes:
    """The file contents of the entry ``payload`` under ``key``."""
    return _MAGIC + _digest(key, payload) + payload


def unframe(key: str, data: bytes) -> bytes | None:
    """The payload of the file contents ``data`` of ``key``'s entry, or None when
    they are not a complete entry made for ``key``."""
    head = len(_MAGIC) + _DIGEST_SIZE
    if len(data) < head or not data.startswith(_MAGIC):
        return None
    payload = data[head:]
    return payload if data[len(_MAGIC) : head] == _digest(key, payload) else None


def cache_root(environ=os.environ) -> Path | None:
    """The cache directory of the environment, without the version subdirectory;
    None with ``FRISBEE_NO_CACHE`` or when no home directory is known."""
    if environ.get("FRISBEE_NO_CACHE", "") not in ("", "0"):
        return None
    if environ.get("FRISBEE_CACHE_DIR"):
        return Path(environ["FRISBEE_CACHE_DIR"]).expanduser()
    xdg = environ.get("XDG_CACHE_HOME", "")
    if os.path.isabs(xdg):  # the XDG spec: a relative path is to be ignored
        return Path(xdg) / "frisbee_jax"
    try:
        return Path.home() / ".cache" / "frisbee_jax"
    except RuntimeError:
        return None


def version_dir(root: Path) -> Path:
    """The subdirectory of ``root`` for this frisbee_jax and this JAX."""
    import jax

    return root / f"{__version__}-jax{jax.__version__}"


def _file_cache_class():
    """:class:`CheckedFileCache`, a subclass of JAX's internal cache interface."""
    from jax._src.compilation_cache_interface import CacheInterface

    class CheckedFileCache(CacheInterface):
        """A directory of entries, one file each, checked on every read."""

        def __init__(self, path):
            self._path = Path(path)
            self._writable = True

        def _file(self, key: str) -> Path:
            return self._path / f"{key}{_SUFFIX}"

        def get(self, key: str) -> bytes | None:
            file = self._file(key)
            try:
                data = file.read_bytes()
            except OSError:  # no entry, or unreadable: a miss
                return None
            payload = unframe(key, data)
            if payload is None:
                # Truncated, overwritten or another key's: drop it, so that the
                # recompiled executable can take its place.
                with contextlib.suppress(OSError):
                    file.unlink()
            return payload

        def put(self, key: str, value: bytes) -> None:
            if not self._writable:
                return
            tmp = None
            try:
                fd, tmp = tempfile.mkstemp(dir=self._path, prefix=".", suffix=".tmp")
                with os.fdopen(fd, "wb") as f:
                    f.write(frame(key, value))
                os.replace(tmp, self._file(key))
            except OSError as e:
                if tmp is not None:
                    with contextlib.suppress(OSError):
                        os.unlink(tmp)
                self._writable = False
                _warn(
                    f"cannot write the compilation cache in {self._path} "
                    f"({e.strerror or e}); not caching compilations"
                )

    return CheckedFileCache


def enable_compilation_cache(environ=os.environ) -> Path | None:
    """Turns on the checked persistent compilation cache for this process; returns
    its directory, or None when it stays off (``FRISBEE_NO_CACHE``, a directory
    that cannot be used, a JAX without the interface, a cache already set up)."""
    root = cache_root(environ)
    if root is None:
        return None
    path = version_dir(root)
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):  # writable?
            pass
    except OSError as e:
        _warn(
            f"cannot use the compilation cache directory {path} ({e.strerror or e}); "
            "running without it"
        )
        return None
    try:
        import jax
        from jax._src import compilation_cache

        if compilation_cache._cache is not None or jax.config.jax_compilation_cache_dir:
            return None  # set up by someone else: leave it
        checked = _file_cache_class()
        if not callable(getattr(compilation_cache, "get_file_cache", None)):
            return None
        # JAX builds its cache, on the first compilation, with get_file_cache(path).
        compilation_cache.get_file_cache = lambda cache_path: (checked(cache_path), cache_path)
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
        jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
        jax.config.update("jax_persistent_cache_enable_xla_caches", "none")
        jax.config.update("jax_compilation_cache_dir", str(path))  # last: this turns it on
    except Exception:  # a JAX whose internals differ: run without the cache
        return None
    # The traced solves go into the same checked directory (frisbee_jax/_exported.py),
    # so that a warm run neither traces nor compiles them.
    from .. import _exported

    _exported.use_store(checked(path))
    return path
