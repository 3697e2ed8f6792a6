"""Running sweep chunks on a Dask distributed cluster.

Each chunk is one task (``compute_chunk`` on plain values), so workers on other machines
need only ``vhip_jax`` installed, and the modules of any plug-in controller the config
names (workers import them like any module). The driver keeps a bounded number of tasks
in flight and writes each result to the HDF5 file and journal as it arrives, so resume
works as for a local sweep. Start a cluster with::

    dask scheduler                       # on the head node, prints tcp://HOST:8786
    dask worker tcp://HOST:8786 --nworkers 1 --nthreads 1   # on each machine

then ``vhip-roa sweep CONFIG -o OUT.h5 --scheduler tcp://HOST:8786``.
"""

import hashlib
import uuid

from vhip_jax.sweep.chunk_task import compute_chunk
from vhip_jax.core.errors import UsageError


class DaskExecutor:
    """Farms chunk tasks out to a Dask cluster.

    Args:
        scheduler: address ``tcp://HOST:PORT`` of a running scheduler, or None to start a
            local cluster of ``workers`` processes (one thread each).
        workers: local worker processes when no scheduler is given.
        in_flight_per_worker: tasks queued per worker (bounds driver memory).
    """

    #: Recorded in the fingerprint (float results may differ in their last bits from a
    #: local run's).
    kind = "dask"

    def __init__(
        self, scheduler: str | None = None, workers: int = 2, in_flight_per_worker: int = 2
    ):
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise UsageError(
                "Dask distributed is not installed: pip install 'vhip_jax[dask]'"
            ) from None
        self.scheduler = scheduler
        self.workers = workers
        self.in_flight_per_worker = in_flight_per_worker

    def _client(self):
        from distributed import Client, LocalCluster

        if self.scheduler:
            try:
                return Client(self.scheduler, timeout="30s"), None
            except OSError as error:
                raise UsageError(
                    f"cannot reach the Dask scheduler {self.scheduler}: {error}"
                ) from None
        cluster = LocalCluster(
            n_workers=self.workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=40,
        )
        return Client(cluster), cluster

    def run(self, config_text: str, tasks):
        """Yield ``(controller, chunk, arrays, seconds)`` as tasks finish (any order)."""
        from distributed import as_completed

        client, cluster = self._client()
        try:
            workers = max(1, len(client.scheduler_info()["workers"]))
            limit = workers * self.in_flight_per_worker
            pending = iter(tasks)
            # Keys are global on a scheduler: make them unique to this config and run.
            digest = hashlib.sha1(config_text.encode()).hexdigest()[:12]

            def submit(task):
                controller, chunk = task
                future = client.submit(
                    compute_chunk,
                    config_text,
                    controller,
                    chunk,
                    pure=False,
                    key=f"vhip-{digest}-{controller}-{chunk}-{uuid.uuid4().hex[:8]}",
                )
                return future, task

            meta = {}
            running = as_completed()
            for task in pending:
                future, task = submit(task)
                meta[future.key] = task
                running.add(future)
                if len(meta) >= limit:
                    break
            for future in running:
                controller, chunk = meta.pop(future.key)
                arrays, seconds = future.result()
                future.release()
                for task in pending:
                    new, task = submit(task)
                    meta[new.key] = task
                    running.add(new)
                    break
                yield controller, chunk, arrays, seconds
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
