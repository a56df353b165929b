"""Batched what-if sweeps: many throws at once, in fixed-size chunks, sharded
across every device JAX sees.

:func:`sweep` evaluates :func:`~frisbee_jax.outcomes.flight_outcomes` for a batch.
Any of the release, the coefficients, the disc and the environment may be
batched: a leaf with a leading axis (one more dimension than the unbatched
field: scalars become vectors, a 12-state becomes (N, 12)) is swept, the others
are shared.  The batch is cut into chunks of ``chunk_size`` throws; the last is
padded with copies of the first throw, so every chunk has the same shape and
nothing recompiles.  Each chunk is laid out over a 1-D device mesh with
``jax.sharding.NamedSharding`` (axis ``"batch"``), so the same code uses one CPU,
all cores exposed as devices, several GPUs, or several hosts.

Several hosts: start the same script on every host with the same inputs and call
``jax.distributed.initialize()`` (coordinator address, number of processes,
process id; see JAX's multi-process docs) before anything else.  ``jax.devices()``
then lists the devices of all hosts; :func:`sweep` builds each chunk with
``jax.make_array_from_callback`` (each host supplies its own shards) and gathers
the results with ``multihost_utils.process_allgather``, so every host gets the
full result.

Each throw carries its own status: ``landed``, ``not_landed`` (still in the air at
``t_end``), ``invalid_input``, or the solver's failure reason.  Outcomes of a
throw that did not land are never mixed in silently: use :attr:`SweepResult.landed`.
"""

import dataclasses
import functools
import math
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from .outcomes import OUTCOME_NAMES, Outcomes, flight_outcomes, outcome_status_label
from .parameters import Disc, Environment
from .simulation import LANDED, simulate
from .state import State

__all__ = ["sweep", "SweepResult"]

_UNBATCHED_NDIM = {State: 0, Disc: 0, Environment: 0}


@dataclasses.dataclass(frozen=True)
class SweepResult:
    """Per-throw outcomes of a sweep, as NumPy arrays of length N.

    Attributes:
        outcomes: ``{name: array}`` for every name in ``OUTCOME_NAMES``.
        status: solver status codes (index into ``STATUS_NAMES``).
        n_devices: devices the chunks were sharded over.
        chunk_size: throws per chunk (a multiple of ``n_devices``).
        n_chunks: number of chunks evaluated.
        seconds: wall time of the sweep [s].
    """

    outcomes: dict[str, np.ndarray]
    status: np.ndarray
    n_devices: int
    chunk_size: int
    n_chunks: int
    seconds: float

    @property
    def landed(self) -> np.ndarray:
        """Boolean mask of the throws that reached the ground."""
        return self.status == LANDED

    @property
    def labels(self) -> list[str]:
        """``"landed"``, ``"not_landed"`` or the failure reason, per throw."""
        return [outcome_status_label(s) for s in self.status]

    def __len__(self) -> int:
        return len(self.status)


def _as_state_vector(release):
    """A release (State, Throw or array) as a state vector array (batched or not)."""
    if isinstance(release, State):
        return release.to_array()
    if hasattr(release, "to_state"):  # Throw, possibly batched
        sizes = {int(jnp.shape(x)[0]) for x in jax.tree.leaves(release) if jnp.ndim(x) > 0}
        if len(sizes) > 1:
            raise ValueError(f"batched inputs disagree in length: {sorted(sizes)}")
        if sizes:
            # Unbatched fields of a batched Throw are shared by every throw.
            axes = jax.tree.map(lambda x: 0 if jnp.ndim(x) > 0 else None, release)
            return jax.vmap(lambda t: t.to_state().to_array(), in_axes=(axes,))(release)
        return release.to_state().to_array()
    return jnp.asarray(release)


def _batched_leaves(tree, unbatched_ndim):
    return [jnp.ndim(x) > unbatched_ndim for x in jax.tree.leaves(tree)]


@functools.lru_cache(maxsize=32)
def _chunk_function(treedef, axes, settings, devices):
    mesh = Mesh(np.array(devices), ("batch",))
    dt, t_end, rtol, atol, max_steps = settings

    def one(y0, coefficients, disc, environment):
        traj = simulate(
            y0, coefficients, disc, environment,
            t_end=t_end, dt=dt, ground=True, rtol=rtol, atol=atol, max_steps=max_steps,
        )  # fmt: skip
        return flight_outcomes(traj, y0)

    in_axes = jax.tree.unflatten(treedef, list(axes))
    batched = NamedSharding(mesh, PartitionSpec("batch"))
    run = jax.jit(jax.vmap(lambda args: one(*args), in_axes=(in_axes,)), out_shardings=batched)
    return run, mesh


def _progress_printer(enabled, n_chunks, n_throws, chunk):
    if not enabled:
        return lambda i, elapsed: None
    if callable(enabled):
        return enabled
    tty = sys.stderr.isatty()

    def show(i, elapsed):
        done = min(i * chunk, n_throws)
        eta = elapsed / i * (n_chunks - i) if i else float("nan")
        bar = "#" * int(20 * i / n_chunks)
        line = (
            f"sweep [{bar:<20}] chunk {i}/{n_chunks}, {done}/{n_throws} throws, "
            f"{elapsed:.1f} s, ~{eta:.0f} s left"
        )
        if tty:
            print("\r" + line, end="\n" if i == n_chunks else "", file=sys.stderr, flush=True)
        elif i == n_chunks or i == 1 or i % max(1, n_chunks // 10) == 0:
            print(line, file=sys.stderr, flush=True)

    return show


def sweep(
    releases,
    coefficients,
    disc: Disc | None = None,
    environment: Environment | None = None,
    *,
    chunk_size: int = 1024,
    dt: float = 0.02,
    t_end: float = 30.0,
    rtol: float = 1e-6,
    atol: float = 1e-6,
    max_steps: int = 10_000,
    devices=None,
    progress=True,
) -> SweepResult:
    """Evaluates the outcomes of a batch of throws.

    Args:
        releases: a :class:`State` or :class:`~frisbee_jax.Throw` whose fields are
            arrays of shape (N,), or an (N, 12) array of states; or one unbatched
            release when something else is batched.
        coefficients, disc, environment: shared, or batched along a leading axis
            (every leaf of length N).
        chunk_size: throws per compiled call; rounded up to a multiple of the
            number of devices, and down to the batch when the batch is smaller.
        dt, t_end, rtol, atol, max_steps: as for :func:`~frisbee_jax.outcomes.outcomes`
            (note the looser default tolerances, 1e-6, for throughput).
        devices: the devices to shard over; default ``jax.devices()``.
        progress: print a progress line to stderr per chunk (True), nothing
            (False), or a callable ``progress(chunks_done, seconds)``.

    Returns:
        A :class:`SweepResult` with one entry per throw, in input order.

    Raises:
        ValueError: when nothing is batched, batched leaves disagree in length,
            or ``chunk_size`` is not positive.
    """
    start = time.perf_counter()
    disc = Disc() if disc is None else disc
    environment = Environment() if environment is None else environment
    y0 = _as_state_vector(releases)
    args = (y0, coefficients, disc, environment)
    dtype = y0.dtype if jnp.issubdtype(y0.dtype, jnp.floating) else jnp.result_type(float)
    args = jax.tree.map(lambda x: jnp.asarray(x, dtype), args)
    leaves, treedef = jax.tree.flatten(args)
    batched = (
        [jnp.ndim(args[0]) == 2]
        + _batched_leaves(args[1], 0)
        + _batched_leaves(args[2], 0)
        + _batched_leaves(args[3], 0)
    )
    sizes = {int(x.shape[0]) for x, b in zip(leaves, batched, strict=True) if b}
    if not sizes:
        raise ValueError("nothing to sweep: no input has a leading batch axis")
    if len(sizes) > 1:
        raise ValueError(f"batched inputs disagree in length: {sorted(sizes)}")
    if not (isinstance(chunk_size, int) and chunk_size > 0):
        raise ValueError(f"chunk_size must be a positive integer, got {chunk_size!r}")
    (n,) = sizes
    devices = tuple(jax.devices() if devices is None else devices)
    n_dev = len(devices)
    chunk = min(chunk_size, n)
    chunk = n_dev * math.ceil(chunk / n_dev)
    n_chunks = math.ceil(n / chunk)

    settings = (float(dt), float(t_end), float(rtol), float(atol), int(max_steps))
    axes = tuple(0 if b else None for b in batched)
    run, mesh = _chunk_function(treedef, axes, settings, devices)
    sharded = NamedSharding(mesh, PartitionSpec("batch"))
    replicated = NamedSharding(mesh, PartitionSpec())

    # Pad the batch to n_chunks * chunk with copies of the first throw.
    padded = []
    for x, b in zip(leaves, batched, strict=True):
        if b:
            x = np.asarray(x)
            pad = np.repeat(x[:1], n_chunks * chunk - n, axis=0)
            padded.append(np.concatenate([x, pad]))
        else:
            padded.append(jax.device_put(x, replicated))

    show = _progress_printer(progress, n_chunks, n, chunk)
    parts = []
    for i in range(n_chunks):
        chunk_leaves = []
        for x, b in zip(padded, batched, strict=True):
            if b:
                block = x[i * chunk : (i + 1) * chunk]
                chunk_leaves.append(
                    jax.make_array_from_callback(
                        block.shape, sharded, lambda idx, blk=block: blk[idx]
                    )
                )
            else:
                chunk_leaves.append(x)
        out = run(jax.tree.unflatten(treedef, chunk_leaves))
        if jax.process_count() > 1:
            from jax.experimental import multihost_utils

            out = multihost_utils.process_allgather(out, tiled=True)
        parts.append(jax.tree.map(np.asarray, out))
        show(i + 1, time.perf_counter() - start)

    joined: Outcomes = jax.tree.map(lambda *xs: np.concatenate(xs)[:n], *parts)
    return SweepResult(
        outcomes={name: getattr(joined, name) for name in OUTCOME_NAMES},
        status=np.asarray(joined.status),
        n_devices=n_dev,
        chunk_size=chunk,
        n_chunks=n_chunks,
        seconds=time.perf_counter() - start,
    )
