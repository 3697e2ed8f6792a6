"""One unit of sweep work: a controller on one chunk of the grid.

A task is described by plain values (the config text, a controller name and a chunk
number) so that it can run in this process, on another local device, or on a Dask
worker on another machine, and always give the same numbers.
"""

import functools
import time

from vhip_jax.batch_runner import dispatch_states
from vhip_jax.config import SweepConfig, parse_config
from vhip_jax.outcomes import Outcome

#: Per-state arrays a chunk produces (the controller group's variables in the HDF5 file).
CHUNK_VARIABLES = ("outcome", "balanced", "min_u", "max_leg_force", "max_z", "t_end", "num_steps")


@functools.lru_cache(maxsize=8)
def _config(config_text: str) -> SweepConfig:
    return parse_config(config_text)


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
        """The chunk's per-state arrays and its share of the wall time [s].

        The share is the dispatch time plus the wait for the results from the end of the
        dispatch, or from ``since`` if later (a ``time.perf_counter()``, e.g. when the chunk
        before it was written), less ``hidden`` seconds spent meanwhile on other work (the
        next chunk's dispatch). With chunks in flight side by side the shares of all chunks
        add up to the wall time less what was spent outside them.
        """
        result = self._pending.result()
        arrays = {
            "outcome": result.outcome.astype("i1"),
            "balanced": (result.outcome == Outcome.BALANCED).astype("u1"),
            "min_u": result.min_u,
            "max_leg_force": result.max_leg_force,
            "max_z": result.max_z,
            "t_end": result.t_end,
            "num_steps": result.num_steps.astype("i4"),
        }
        waited = time.perf_counter() - max(self._dispatched, since or self._dispatched)
        return arrays, self.dispatch_seconds + max(waited - hidden, 0.0)


def start_chunk(
    config_text: str, controller_name: str, chunk: int, num_devices: int | None = None
) -> PendingChunk:
    """Start simulating one chunk and return at once."""
    config = _config(config_text)
    started = time.perf_counter()
    start, stop = config.grid.chunk_bounds(chunk, config.chunk_size)
    pending = dispatch_states(
        config.grid.states(start, stop),
        config.g,
        config.z_final,
        controller_name=controller_name,
        allow_pulling=config.allow_pulling,
        settings=config.settings,
        batch_size=config.batch_size,
        num_devices=num_devices,
    )
    return PendingChunk(pending, time.perf_counter() - started)


def compute_chunk(
    config_text: str, controller_name: str, chunk: int, num_devices: int | None = None
) -> tuple[dict, float]:
    """Simulate one chunk; returns its per-state arrays and the seconds it took."""
    return start_chunk(config_text, controller_name, chunk, num_devices).finish()
