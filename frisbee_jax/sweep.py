"""Batched what-if sweeps: many throws at once, in fixed-size chunks, sharded
across every device JAX sees.

:func:`sweep` flies a batch with the lane-refilling engine (``engine.py``) and
returns the exact outcomes of :func:`~frisbee_jax.outcomes` for every throw.  Any
of the release, the coefficients, the disc and the environment may be batched:
a leaf with a leading axis (one more dimension than the unbatched field: scalars
become vectors, a 12-state becomes (N, 12)) is swept, the others
are shared.  The batch is cut into blocks of ``chunk_size`` throws; the last is
padded, so every block has the same shape and nothing recompiles, but the padding is
never flown: the last block's throws are spread evenly over the devices, and only they
are loaded into lanes.  Each block is laid out over a 1-D device mesh (axis
``"batch"``) and flown with ``shard_map``: every device runs its own engine loop
over its slice, so the same code uses one CPU, all cores exposed as devices
(``XLA_FLAGS=--xla_force_host_platform_device_count=N``, which the command line
sets to the number of cores), several GPUs, or several hosts.

Several hosts: start the same script on every host with the same inputs and call
``jax.distributed.initialize()`` (coordinator address, number of processes,
process id; see JAX's multi-process docs) before anything else.  ``jax.devices()``
then lists the devices of all hosts; :func:`sweep` builds each chunk with
``jax.make_array_from_callback`` (each host supplies its own shards) and gathers
the results with ``multihost_utils.process_allgather``, so every host gets the
full result.

Chunk by chunk: ``on_chunk`` receives each finished chunk (a :class:`SweepChunk`)
as soon as it is done, and ``start`` skips the throws before it, so a caller can
keep every finished chunk (``frisbee sweep`` appends each to its CSV) and resume an
interrupted sweep from a chunk boundary with the same numbers.  Progress is off
unless asked for (``progress=True`` or a callable).

Each throw carries its own status: ``landed``, ``not_landed`` (still in the air at
``t_end``), ``invalid_input``, or the solver's failure reason.  Outcomes of a
throw that did not land are never mixed in silently: use :attr:`SweepResult.landed`.
"""

import dataclasses
import functools
import math
import time

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec
from jaxtyping import Bool, Int

from . import _exported
from ._arrays import as_dtype
from ._text import SUMMARY_WIDTH, UNITS, fill
from .engine import BlockResult, fly_block
from .outcomes import OUTCOME_NAMES, Outcomes, outcome_status_label
from .parameters import Disc, Environment
from .settings import THROUGHPUT, SolveSettings
from .simulation import LANDED, Status, resolve_settings
from .state import State

__all__ = ["sweep", "SweepResult", "SweepChunk", "fingerprint", "TABLE_OUTPUTS"]

TABLE_OUTPUTS = (*OUTCOME_NAMES, "status")
"""The last columns of a table of a sweep's throws (``frisbee sweep --csv``), after the
inputs: every outcome, then the status label."""

_UNBATCHED_NDIM = {State: 0, Disc: 0, Environment: 0}


class SweepResult(eqx.Module):
    """Per-throw outcomes of a sweep: a pytree of NumPy arrays of length N (the throws
    ``start … N − 1`` of the batch), the metadata as static fields.

    Attributes:
        outcomes: the :class:`~frisbee_jax.Outcomes` of every throw, each field an
            array of shape (N,): ``t_land``, ``x_land``, ``y_land``, ``range``,
            ``max_height``, ``lateral``, ``heading_change``, ``time_aloft`` [s, m, m, m,
            m, m, rad, s], NaN where the throw did not land; ``status`` the solver
            status codes (index into ``STATUS_NAMES``).
        n_steps: attempted solver steps per throw, shape (N,); 0 for a throw with
            invalid input, which is reported and not flown.
        settings: the solver settings used (static).
        lane_efficiency: useful lane-steps ÷ lane-steps executed [-] (static).
        n_devices: devices the chunks were sharded over (static).
        chunk_size: throws per chunk, a multiple of ``n_devices`` (static).
        n_chunks: number of chunks evaluated (static).
        seconds: wall time of the sweep [s] (static).
        start: index in the batch of the first throw evaluated (``start=``) (static).
    """

    outcomes: Outcomes
    n_steps: Int[np.ndarray, " N"]
    settings: SolveSettings = eqx.field(static=True)
    lane_efficiency: float = eqx.field(static=True)
    n_devices: int = eqx.field(static=True)
    chunk_size: int = eqx.field(static=True)
    n_chunks: int = eqx.field(static=True)
    seconds: float = eqx.field(static=True)
    start: int = eqx.field(default=0, static=True)

    @property
    def status(self) -> Int[np.ndarray, " N"]:
        """Solver status codes (index into ``STATUS_NAMES``): ``outcomes.status``."""
        return self.outcomes.status

    @property
    def landed(self) -> Bool[np.ndarray, " N"]:
        """Boolean mask of the throws that reached the ground."""
        return self.status == LANDED

    @property
    def labels(self) -> list[str]:
        """``"landed"``, ``"not_landed"`` or the failure reason, per throw."""
        return [outcome_status_label(s) for s in self.status]

    def __len__(self) -> int:
        return len(self.status)

    def failures(self) -> dict[str, int]:
        """``{reason: throws}`` of the throws that failed (neither landed nor still in
        the air at ``t_end``), by reason in alphabetical order."""
        labels = [x for x in self.labels if x not in ("landed", "not_landed")]
        return {x: labels.count(x) for x in sorted(set(labels))}

    def best(self, of: str) -> int | None:
        """The index of the throw with the largest outcome ``of`` among those that
        landed (the first of equals), or None when none did."""
        if not self.landed.any():
            return None
        return int(np.argmax(np.where(self.landed, getattr(self.outcomes, of), -np.inf)))

    def summary_lines(self, of: str, inputs: dict, width: int = SUMMARY_WIDTH) -> list[str]:
        """The sweep's status counts and its best throw by the outcome ``of`` (the
        values of ``inputs``, ``{name: values per throw}``, there), as ``frisbee
        sweep`` prints them."""
        failures = self.failures()
        n_landed = int(self.landed.sum())
        status = (
            f"status       {n_landed} landed, {self.labels.count('not_landed')} not_landed, "
            f"{sum(failures.values())} failed"
        )
        if failures:
            status += " (" + ", ".join(f"{k} {v}" for k, v in failures.items()) + ")"
        best = self.best(of)
        if best is None:
            return [status, f"best {of:<8}- (no throw landed)"]
        at = ", ".join(f"{k} {v[best]:.6g}" for k, v in inputs.items())
        text = f"{getattr(self.outcomes, of)[best]:.6g} {UNITS.get(of, '')} at row {best + 1}: {at}"
        return [status, fill(f"best {of:<8}", text, indent=13, width=width)]

    def after_rows(self, rows) -> "SweepResult":
        """This result with the throws of ``rows`` before it: the cells (strings) of
        the rows that an interrupted run left in its table, whose last columns are
        :data:`TABLE_OUTPUTS` (a resumed sweep's summary and figure cover every
        throw); their ``n_steps`` are 0."""
        n_out = len(OUTCOME_NAMES)
        labels = [row[-1] for row in rows] + self.labels
        outcomes = {
            name: np.concatenate([
                np.array([float(row[j - n_out - 1]) for row in rows]), getattr(self.outcomes, name)
            ])
            for j, name in enumerate(OUTCOME_NAMES)
        }  # fmt: skip
        status = np.array([Status.from_label(label) for label in labels], dtype=np.int32)
        return dataclasses.replace(
            self,
            outcomes=Outcomes(**outcomes, status=status),
            n_steps=np.concatenate([np.zeros(len(rows), np.int32), self.n_steps]),
        )

    def as_json(self) -> dict:
        """A JSON-ready summary: ``{"outcomes": {name: [value, ...]}, "status": [label,
        ...], "n_steps": [...]}`` and the metadata (NaN outcomes stay NaN: pass it
        through :func:`~frisbee_jax.io.json_safe` for strict JSON)."""
        return {
            "outcomes": {n: [float(v) for v in getattr(self.outcomes, n)] for n in OUTCOME_NAMES},
            "status": self.labels,
            "n_steps": [int(k) for k in self.n_steps],
            "start": self.start,
            "settings": self.settings.as_dict(),
            "lane_efficiency": self.lane_efficiency,
            "n_devices": self.n_devices,
            "chunk_size": self.chunk_size,
            "n_chunks": self.n_chunks,
            "seconds": self.seconds,
        }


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
def _block_function(treedef, axes, settings, devices, lanes):
    """The jitted engine for one block, sharded over ``devices`` with shard_map:
    each device flies its own slice of the block with ``lanes`` lanes."""
    mesh = Mesh(np.array(devices), ("batch",))
    in_axes = jax.tree.unflatten(treedef, list(axes))
    model_axes = in_axes[1:]
    specs = jax.tree.map(lambda a: PartitionSpec("batch") if a == 0 else PartitionSpec(), in_axes)

    def local(args, live):
        y0s, coefficients, disc, environment = args
        return fly_block(y0s, coefficients, disc, environment, model_axes, settings, lanes, live)

    run = jax.jit(
        jax.shard_map(
            local,
            mesh=mesh,
            in_specs=(specs, PartitionSpec("batch")),
            out_specs=PartitionSpec("batch"),
            # diffrax's inner loops build carries from constants, which the
            # varying-axis check rejects; nothing here communicates across devices.
            check_vma=False,
        )
    )
    return run, mesh


def _progress_reporter(progress, n_throws: int, start: int):
    """``(report(done), close())`` for ``progress`` (False, True or a callable)."""
    if not progress:
        return (lambda done: None), (lambda: None)
    if callable(progress):
        return (lambda done: progress(done, n_throws)), (lambda: None)
    from ._progress import ProgressBar

    bar = ProgressBar(n_throws, "sweep", "throw")
    bar.set(start, "the first chunk compiles")
    return (lambda done: bar.set(done, "")), bar.close


class SweepChunk(eqx.Module):
    """The outcomes of one finished chunk of a sweep: throws ``start`` to ``stop - 1``
    of the batch, a pytree of NumPy arrays (what :func:`sweep` passes to ``on_chunk``).

    Attributes:
        outcomes: the :class:`~frisbee_jax.Outcomes` of the chunk's throws, each field
            an array of one entry per throw (units as in :class:`SweepResult`); NaN in
            every outcome of a throw that did not land; ``status`` the solver status
            codes (index into ``STATUS_NAMES``).
        n_steps: attempted solver steps per throw.
        start: index in the batch of the chunk's first throw (static).
        lane_steps: lane-iterations the chunk's engine loops executed (static).
        padded_steps: attempted steps of the chunk's throws (the padding is not
            flown: the useful lane-steps of the lane efficiency) (static).
    """

    outcomes: Outcomes
    n_steps: Int[np.ndarray, " n"]
    start: int = eqx.field(static=True)
    lane_steps: int = eqx.field(static=True)
    padded_steps: int = eqx.field(static=True)

    @property
    def status(self) -> Int[np.ndarray, " n"]:
        """Solver status codes (index into ``STATUS_NAMES``): ``outcomes.status``."""
        return self.outcomes.status

    @property
    def stop(self) -> int:
        """One past the index of the chunk's last throw."""
        return self.start + len(self.status)

    @property
    def labels(self) -> list[str]:
        """``"landed"``, ``"not_landed"`` or the failure reason, per throw."""
        return [outcome_status_label(s) for s in self.status]

    def rows(self, inputs) -> list[tuple]:
        """The chunk's rows of a table of the batch's throws: each throw's row of
        ``inputs`` (the batch's input columns, one row per throw), then its
        :data:`TABLE_OUTPUTS`."""
        outputs = np.column_stack([getattr(self.outcomes, name) for name in OUTCOME_NAMES])
        return [
            (*inputs[self.start + i].tolist(), *outputs[i].tolist(), label)
            for i, label in enumerate(self.labels)
        ]


def fingerprint(header, inputs, coefficients, disc, environment, settings, chunk_size: int,
                n_devices: int, lanes: int) -> dict[str, str]:  # fmt: skip
    """What must be equal for a resumed sweep to write the table of an uninterrupted
    one, as ``{what: digest}`` (:class:`~frisbee_jax._resumable.ChunkedTable`): the
    table's ``header`` and ``inputs`` (its input columns), the model, the solver
    ``settings`` (a tuple of numbers), the chunking and the versions."""
    from . import __version__
    from ._resumable import digest

    def tree(x):
        leaves, treedef = jax.tree.flatten(x)
        return (str(treedef), *(np.asarray(v, dtype=float) for v in leaves))

    return {
        "inputs (throws)": digest(tuple(header), np.asarray(inputs, dtype=float)),
        "model (disc, coefficients, environment)": digest(*tree((coefficients, disc, environment))),
        "solver settings": digest(*settings),
        "chunk size or device count": digest(chunk_size, n_devices, lanes),
        "version": digest(__version__, jax.__version__),
    }


def sweep(
    releases,
    coefficients,
    disc: Disc | None = None,
    environment: Environment | None = None,
    *,
    settings: SolveSettings | None = None,
    lanes: int = 256,
    chunk_size: int | None = None,
    devices=None,
    progress=False,
    start: int = 0,
    on_chunk=None,
    **overrides,
) -> SweepResult:
    """Evaluates the outcomes of a batch of throws with the batched engine.

    Args:
        releases: a :class:`State` or :class:`~frisbee_jax.Throw` whose fields are
            arrays of shape (N,), or an (N, 12) array of states; or one unbatched
            release when something else is batched.
        coefficients, disc, environment: shared, or batched along a leading axis
            (every leaf of length N).
        settings: a :class:`~frisbee_jax.SolveSettings`; default
            :data:`~frisbee_jax.settings.THROUGHPUT` (rtol = atol = 1e-6); its
            ``dt`` is not used (the outcomes are exact, see ``engine.py``).
        lanes: throws in flight at once on each device.
        chunk_size: throws per compiled call (a chunk: the progress moves and
            ``on_chunk`` is called once per chunk); default ``16 × lanes`` per
            device.  Rounded up to a multiple of the number of devices, and down to
            the batch when the batch is smaller.
        devices: the devices to shard over; default ``jax.devices()``.
        progress: ``False`` (the default) for silence, ``True`` for a progress bar
            on stderr (a count of the throws done and an estimate of the time
            left), or a callable ``progress(throws_done, n_throws)`` called after
            each chunk.
        start: the index of the first throw to fly; the throws before it are
            skipped (to resume an interrupted sweep: with the same ``chunk_size``
            and devices, ``start`` at a chunk boundary gives the chunks of the
            whole sweep, so the same numbers).
        on_chunk: a callable ``on_chunk(chunk)`` that receives each finished
            :class:`SweepChunk` as soon as it is done, in order (e.g. to append it
            to a file, so that an interrupt keeps every finished chunk).
        **overrides: fields of the settings to replace (``t_end``, ``rtol``, …).

    Returns:
        A :class:`SweepResult` with one entry per throw from ``start`` on, in input
        order; every outcome of a throw that did not land is NaN, its status says
        why.

    Raises:
        ValueError: when nothing is batched, batched leaves disagree in length,
            ``chunk_size`` or ``lanes`` is not positive, or ``start`` is not in
            ``0 … N``.
    """
    begin = time.perf_counter()
    overrides.pop("dt", None)
    settings, t_end = resolve_settings(settings, THROUGHPUT, **overrides)
    if isinstance(t_end, jax.core.Tracer):
        raise ValueError("sweep needs a concrete t_end")
    disc = Disc() if disc is None else disc
    environment = Environment() if environment is None else environment
    y0 = _as_state_vector(releases)
    args = (y0, coefficients, disc, environment)
    dtype = y0.dtype if jnp.issubdtype(y0.dtype, jnp.floating) else jnp.result_type(float)
    args = jax.tree.map(lambda x: as_dtype(x, dtype), args)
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
    if not (isinstance(lanes, int) and lanes > 0):
        raise ValueError(f"lanes must be a positive integer, got {lanes!r}")
    if chunk_size is not None and not (isinstance(chunk_size, int) and chunk_size > 0):
        raise ValueError(f"chunk_size must be a positive integer, got {chunk_size!r}")
    (n,) = sizes
    if not (isinstance(start, int | np.integer) and 0 <= start <= n):
        raise ValueError(f"start must be an integer from 0 to {n}, got {start!r}")
    start = int(start)
    if not batched[0]:  # the engine flies a batch of releases: share the one given
        leaves[0], batched[0] = jnp.broadcast_to(leaves[0], (n, 12)), True
    devices = tuple(jax.devices() if devices is None else devices)
    n_dev = len(devices)
    chunk = 16 * lanes * n_dev if chunk_size is None else chunk_size
    chunk = min(chunk, n)
    chunk = n_dev * math.ceil(chunk / n_dev)
    lanes = min(lanes, chunk // n_dev)
    n_chunks = math.ceil((n - start) / chunk)

    axes = tuple(0 if b else None for b in batched)
    static = (axes, settings, devices, lanes)  # with treedef, what the engine's program is
    run, mesh = _block_function(treedef, *static)
    sharded = NamedSharding(mesh, PartitionSpec("batch"))
    replicated = NamedSharding(mesh, PartitionSpec())

    # Pad the batch to start + n_chunks * chunk with copies of the first throw.
    padded = []
    for x, b in zip(leaves, batched, strict=True):
        if b:
            x = np.asarray(x)
            pad = np.repeat(x[:1], start + n_chunks * chunk - n, axis=0)
            padded.append(np.concatenate([x, pad]))
        else:
            padded.append(jax.device_put(x, replicated))

    report, close = _progress_reporter(progress, n, start)
    parts = []
    try:
        for i in range(n_chunks):
            first = start + i * chunk
            stop = min(first + chunk, n)
            out = _fly_chunk(run, treedef, padded, batched, sharded, first, chunk, stop, static)
            parts.append(out)
            if on_chunk is not None:
                kept = slice(0, stop - first)
                on_chunk(
                    SweepChunk(
                        start=first,
                        outcomes=jax.tree.map(lambda x, kept=kept: x[kept], out.outcomes),
                        n_steps=out.n_steps[kept],
                        lane_steps=int(np.sum(out.lane_steps)),
                        padded_steps=int(np.sum(out.n_steps)),
                    )
                )
            report(stop)
    finally:
        close()

    n_out = n - start
    if not parts:  # start == n: nothing left to fly
        empty = np.zeros(0)
        nothing = Outcomes(**{name: empty for name in OUTCOME_NAMES}, status=np.zeros(0, np.int32))
        return SweepResult(
            outcomes=nothing, n_steps=np.zeros(0, np.int32), lane_efficiency=1.0, settings=settings,
            n_devices=n_dev, chunk_size=chunk, n_chunks=0, start=start,
            seconds=time.perf_counter() - begin,
        )  # fmt: skip
    outcomes = jax.tree.map(lambda *xs: np.concatenate(xs)[:n_out], *(p.outcomes for p in parts))
    n_steps = np.concatenate([p.n_steps for p in parts])[:n_out]
    lane_steps = sum(int(np.sum(p.lane_steps)) for p in parts)
    padded_steps = sum(int(np.sum(p.n_steps)) for p in parts)
    return SweepResult(
        outcomes=outcomes,
        n_steps=n_steps,
        lane_efficiency=padded_steps / max(lane_steps, 1),
        settings=settings,
        n_devices=n_dev,
        chunk_size=chunk,
        n_chunks=n_chunks,
        start=start,
        seconds=time.perf_counter() - begin,
    )


def _block_tree():
    """The tree structure of a :class:`~frisbee_jax.engine.BlockResult` (every
    field an array)."""
    z = np.zeros(())
    outcomes = Outcomes(**{name: z for name in OUTCOME_NAMES}, status=z)
    return jax.tree.structure(BlockResult(outcomes, z, z))


_BLOCK_TREE = _block_tree()


def _chunk_layout(live: int, chunk: int, n_dev: int):
    """Where the ``live`` throws of a chunk go among its ``chunk`` slots: the
    ``(rows, alive, slots)`` of a chunk that is only partly real (the last one, padded):
    the throws spread evenly over the devices' equal slices, each slice's live slots
    first (a device does not fly the rest), so that no device flies the padding while
    another flies the throws.  ``rows``: the chunk row each slot holds; ``alive``: the
    slots that are flown; ``slots``: the slot of each live throw, in order."""
    local = chunk // n_dev
    counts = np.full(n_dev, live // n_dev) + (np.arange(n_dev) < live % n_dev)
    offsets = np.concatenate([[0], np.cumsum(counts)[:-1]])
    k = np.arange(local)
    alive = (k[None, :] < counts[:, None]).reshape(-1)
    rows = np.where(alive, (offsets[:, None] + k[None, :]).reshape(-1), 0)
    return rows, alive, np.flatnonzero(alive)


def _fly_chunk(run, treedef, padded, batched, sharded, first: int, chunk: int, stop: int,
               static):  # fmt: skip
    """The engine's result for throws ``first … stop − 1`` (a block of ``chunk`` slots of
    the padded batch: ``stop − first`` of them real throws), as NumPy arrays in throw
    order (gathered from every host).  In one process, through the store of traced
    programs when the command line set one up (``_exported.py``): a later ``frisbee
    sweep`` flies its chunks without tracing the engine."""
    n_dev = len(sharded.mesh.devices.flat)
    if stop - first == chunk:
        rows, alive, slots = slice(first, first + chunk), np.ones(chunk, bool), None
    else:
        rows, alive, slots = _chunk_layout(stop - first, chunk, n_dev)
        rows = first + rows

    def on_devices(block):
        return jax.make_array_from_callback(block.shape, sharded, lambda idx: block[idx])

    chunk_leaves = [on_devices(x[rows]) if b else x for x, b in zip(padded, batched, strict=True)]
    args, live = jax.tree.unflatten(treedef, chunk_leaves), on_devices(alive)
    if jax.process_count() > 1:
        from jax.experimental import multihost_utils

        out = multihost_utils.process_allgather(run(args, live), tiled=True)
    else:
        out = _exported.call("sweep.block", run, (args, live), static, _BLOCK_TREE)
    out = jax.tree.map(np.asarray, out)
    if slots is None:
        return out
    # Back to throw order, the padding slots dropped (each device's lane count stays).
    return BlockResult(jax.tree.map(lambda x: x[slots], out.outcomes), out.n_steps[slots],
                       out.lane_steps)  # fmt: skip
