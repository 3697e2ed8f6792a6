"""One unit of sweep work: a controller on one chunk of the grid.

A task is described by plain values (the config text, a controller's name and a chunk:
a number, for the contiguous flat range of a full sweep, or a :class:`RoundChunk` of
scattered states, for a round of a boundary-adaptive sweep) so that it can run in this
process, on another local device, or on a Dask worker on another machine, and always give
the same numbers.
"""

import dataclasses
import functools
import time

import numpy as np

from vhip_jax.core.result_fields import stored_arrays
from vhip_jax.sweep.config import SweepConfig, parse_config


@dataclasses.dataclass(frozen=True, eq=False)
class RoundChunk:
    """Part ``part`` of round ``round`` of a boundary-adaptive sweep: the states at the
    sorted flat grid indices ``indices``."""

    round: int
    part: int
    indices: np.ndarray

    @property
    def key(self) -> str:
        """Its name in journals and task keys, ``r003-0000002``."""
        return f"r{self.round:03d}-{self.part:07d}"

    def __str__(self) -> str:
        return self.key


def chunk_states(config: SweepConfig, chunk) -> np.ndarray:
    """The initial states of a chunk (a number or a :class:`RoundChunk`), ``(N, 4)``."""
    if isinstance(chunk, RoundChunk):
        return config.grid.states_at(chunk.indices)
    return config.grid.states(*config.grid.chunk_bounds(chunk, config.chunk_size))


@functools.lru_cache(maxsize=8)
def _config(config_text: str) -> tuple[SweepConfig, dict]:
    config = parse_config(config_text)
    return config, {c.name: c for c in config.resolve_controllers()}


class PendingChunk:
    """A chunk handed to the devices; :meth:`finish` waits for its arrays.

    Attributes:
        dispatch_seconds: time the dispatch itself took (host preparation, any compile) [s].
    """

    def __init__(self, pending, dispatch_seconds: float):
        self._pending = pending
        self.dispatch_seconds = dispatch_seconds
        self._dispatched = time.perf_counter()

    def finish(self, since: float | None = None, hidden: float = 0.0) -> tuple[dict, float]:
        """The chunk's stored arrays (every result field) and its share of the wall time [s].

        The share is the dispatch time plus the wait for the results from the end of the
        dispatch, or from ``since`` if later (a ``time.perf_counter()``, e.g. when the chunk
        before it was written), less ``hidden`` seconds spent meanwhile on other work (the
        next chunk's dispatch). With chunks in flight side by side the shares of all chunks
        add up to the wall time less what was spent outside them.
        """
        arrays = stored_arrays(self._pending.result())
        waited = time.perf_counter() - max(self._dispatched, since or self._dispatched)
        return arrays, self.dispatch_seconds + max(waited - hidden, 0.0)


class _ChunkRows:
    """The rows of one chunk in the results of several dispatched together."""

    def __init__(self, batch, rows: slice):
        self._batch, self._rows = batch, rows

    def result(self) -> dict:
        return {name: values[self._rows] for name, values in self._batch.result().items()}


class _SharedResult:
    """One dispatch's results, waited for once, for the chunks that share it."""

    def __init__(self, pending):
        self._pending, self._result = pending, None

    def result(self) -> dict:
        if self._result is None:
            self._result = self._pending.result()
        return self._result


def start_chunks(
    config_text: str, controller_name: str, chunks, num_devices: int | None = None
) -> list[PendingChunk]:
    """Start simulating several chunks of one controller in one dispatch (so that the
    devices' queues are full; a queue half full costs its drain twice) and return at once,
    a :class:`PendingChunk` per chunk. The first one is charged the dispatch."""
    from vhip_jax.solve.dispatch import dispatch_states

    config, controllers = _config(config_text)
    started = time.perf_counter()
    states = [chunk_states(config, chunk) for chunk in chunks]
    pending = _SharedResult(
        dispatch_states(
            np.concatenate(states),
            config.g,
            config.z_final,
            controller=controllers[controller_name],
            allow_pulling=config.allow_pulling,
            settings=config.settings,
            lanes_per_device=config.lanes_per_device,
            num_devices=num_devices,
        )
    )
    dispatch_seconds = time.perf_counter() - started
    bounds = np.cumsum([0, *(len(s) for s in states)])
    return [
        PendingChunk(_ChunkRows(pending, slice(a, b)), dispatch_seconds if i == 0 else 0.0)
        for i, (a, b) in enumerate(zip(bounds[:-1], bounds[1:]))
    ]


def prepare_programs_of(
    config_text: str, names, num_devices: int | None = None, ahead: bool = False
):
    """Start compiling (or loading) the lane programs of the controllers ``names`` of this
    sweep side by side in background threads (:func:`vhip_jax.solve.dispatch.prepare_programs`,
    ``ahead`` as there); returns at once, with the threads' pool (None: nothing to
    prepare)."""
    from vhip_jax.solve.dispatch import prepare_programs

    return prepare_programs(program_specs(config_text, names, num_devices), ahead=ahead)


def program_specs(config_text: str, names, num_devices: int | None = None) -> list:
    """The lane programs the controllers ``names`` of this sweep run, as
    :func:`vhip_jax.solve.dispatch.prepare_programs` takes them."""
    config, controllers = _config(config_text)
    return [
        (
            controllers[name],
            config.allow_pulling,
            config.settings,
            config.lanes_per_device,
            num_devices,
        )
        for name in names
    ]


def chunks_per_dispatch(config_text: str, num_devices: int | None = None) -> int:
    """Chunks of this sweep that fill the devices' queues of one dispatch (at least 1)."""
    import jax

    from vhip_jax.solve.dispatch import QUEUE_DEPTH

    config, _ = _config(config_text)
    devices = num_devices or jax.local_device_count()
    return max(1, QUEUE_DEPTH * config.lanes_per_device * devices // config.chunk_size)


def start_chunk(
    config_text: str, controller_name: str, chunk, num_devices: int | None = None
) -> PendingChunk:
    """Start simulating one chunk (a number or a :class:`RoundChunk`) of controller
    ``controller_name`` and return at once."""
    return start_chunks(config_text, controller_name, [chunk], num_devices)[0]


def compute_chunk(
    config_text: str, controller_name: str, chunk, num_devices: int | None = None
) -> tuple[dict, float]:
    """Simulate one chunk; returns its stored arrays and the seconds it took."""
    return start_chunk(config_text, controller_name, chunk, num_devices).finish()
