"""Running chunk tasks in this process, on every local JAX device."""

import contextlib
import itertools
import time

from vhip_jax.sweep.chunk_task import (
    chunks_per_dispatch,
    prepare_programs_of,
    program_specs,
    start_chunks,
)


def _batches(tasks: list, size: int) -> list:
    """Consecutive tasks of one controller, ``size`` at most per batch."""
    batches = []
    for _, group in itertools.groupby(tasks, key=lambda task: task[0]):
        group = list(group)
        batches += [group[i : i + size] for i in range(0, len(group), size)]
    return batches


def prepare_sweeps(configs, num_devices: int | None = None):
    """Start loading (or compiling) the lane programs of every controller of the sweeps
    ``configs`` (:class:`~vhip_jax.sweep.config.SweepConfig`), in their order, in the
    background threads of :func:`vhip_jax.solve.dispatch.prepare_programs`, and return
    at once (the pool, or None): for a workflow that runs them one after the other
    (``vhip-roa paper``), the next sweeps' programs compile while the first ones run and
    their figures are drawn, on cores the sweeps leave idle."""
    from vhip_jax.solve.dispatch import prepare_programs

    specs = []
    for config in configs:
        names = [c.name for c in config.resolve_controllers()]
        specs += program_specs(config.text, names, num_devices)
    return prepare_programs(specs, ahead=True)


@contextlib.contextmanager
def sweeps_prepared(configs, num_devices: int | None = None):
    """:func:`prepare_sweeps` for the ``with`` block that runs the sweeps: what has not
    started compiling when the block ends (interrupted, failed) is dropped."""
    pool = prepare_sweeps(configs, num_devices)
    try:
        yield
    finally:
        drop_unstarted(pool)


def drop_unstarted(pool) -> None:
    """Drop what a pool of :func:`vhip_jax.solve.dispatch.prepare_programs` (or None) has not
    started: Python would wait for it at exit (a compile under way finishes: XLA's cannot
    be stopped)."""
    if pool is not None:
        pool.shutdown(wait=False, cancel_futures=True)


class LocalExecutor:
    """Runs chunk tasks in this process, on all local JAX devices, one dispatch ahead:
    the next chunks are already on the devices while the caller writes the last ones.

    Chunks of one controller go to the devices together, as many as fill one dispatch's
    queues (``chunks_per_dispatch``): a queue half full pays the drain at its end (the
    lanes idling while the last trajectories finish) for half the states.

    Args:
        num_devices: local devices to use (default: all).
    """

    #: Recorded in the fingerprint (float results may differ in their last bits from Dask's).
    kind = "local"

    def __init__(self, num_devices: int | None = None):
        self.num_devices = num_devices
        self._ahead = []  # the pools of :meth:`prepare`, until a run ends

    def prepare(self, config_text: str, names) -> None:
        """Start loading (or compiling) the lane programs of the controllers ``names`` in
        background threads and return at once: they load while the caller does other work
        (a refined sweep's closed forms), as XLA does not hold Python's lock."""
        pool = prepare_programs_of(config_text, names, self.num_devices, ahead=True)
        if pool is not None:
            self._ahead.append(pool)

    def release(self) -> None:
        """Drop the programs :meth:`prepare` started that no run has taken over and that
        have not started compiling (at exit Python waits for queued work)."""
        for pool in self._ahead:
            drop_unstarted(pool)
        self._ahead = []

    def run(self, config_text: str, tasks):
        """An iterator of ``(controller, chunk, arrays, seconds)`` for each
        ``(controller, chunk)``; the first chunks are started before this returns."""
        tasks = list(tasks)
        batches = (
            _batches(tasks, chunks_per_dispatch(config_text, self.num_devices)) if tasks else []
        )
        # The controllers' programs compile two at a time while the first chunks wait.
        names = list(dict.fromkeys(name for name, _ in tasks))
        preparing = [*self._ahead, prepare_programs_of(config_text, names, self.num_devices)]
        self._ahead = []
        first = self._start(config_text, batches[0]) if batches else None
        return self._results(config_text, batches, first, preparing)

    def _start(self, config_text, batch):
        chunks = [chunk for _, chunk in batch]
        return start_chunks(config_text, batch[0][0], chunks, self.num_devices)

    def _results(self, config_text, batches, first, preparing):
        previous, resumed = None, None
        try:
            for i, batch in enumerate([*batches, None]):
                if i == 0:
                    pending = first
                elif batch is None:
                    pending = None
                else:
                    pending = self._start(config_text, batch)
                if previous is not None:
                    yield from self._finished(*previous, resumed, pending)
                    resumed = time.perf_counter()
                previous = None if batch is None else (batch, pending)
        finally:
            for pool in preparing:  # interrupted: the programs not started are not compiled
                drop_unstarted(pool)

    @staticmethod
    def _finished(batch, pendings, resumed, pending_next):
        """The batch's results, each chunk charged its share of the batch's wall time by
        its number of states: from when the caller was done with the batch before, less
        the next dispatch (its compile included)."""
        hidden = sum(p.dispatch_seconds for p in pending_next) if pending_next else 0.0
        finished = []
        for k, pending in enumerate(pendings):
            since = resumed if k == 0 else time.perf_counter()
            finished.append(pending.finish(since=since, hidden=hidden if k == 0 else 0.0))
        total = sum(seconds for _, seconds in finished)
        sizes = [len(arrays["outcome"]) for arrays, _ in finished]
        for (controller, chunk), (arrays, _), size in zip(batch, finished, sizes):
            yield controller, chunk, arrays, total * size / max(sum(sizes), 1)
