"""Running chunk tasks in this process, on every local JAX device."""

import time

from vhip_jax.sweep.chunk_task import start_chunk


class LocalExecutor:
    """Runs chunk tasks in this process, on all local JAX devices, one chunk ahead: the
    next chunk is already on the devices while the caller writes the last one's results.

    Args:
        num_devices: local devices to use (default: all).
    """

    #: Recorded in the fingerprint (float results may differ in their last bits from Dask's).
    kind = "local"

    def __init__(self, num_devices: int | None = None):
        self.num_devices = num_devices

    def run(self, config_text: str, tasks):
        """An iterator of ``(controller, chunk, arrays, seconds)`` for each
        ``(controller, chunk)``; the first chunk is started before this returns."""
        tasks = list(tasks)
        first = start_chunk(config_text, *tasks[0], self.num_devices) if tasks else None
        return self._results(config_text, tasks, first)

    def _results(self, config_text, tasks, first):
        previous, resumed = None, None
        for i, task in enumerate([*tasks, None]):
            if i == 0:
                pending = first
            elif task is None:
                pending = None
            else:
                pending = start_chunk(config_text, *task, self.num_devices)
            if previous is not None:
                # Shares of the wall time: from when the caller was done with the chunk
                # before, less the next chunk's dispatch (its compile included).
                arrays, seconds = previous[1].finish(
                    since=resumed, hidden=pending.dispatch_seconds if pending else 0.0
                )
                yield *previous[0], arrays, seconds
                resumed = time.perf_counter()
            previous = None if task is None else (task, pending)
