"""Dense datasets written whole HDF5 chunk by whole chunk, compressed on every core.

h5py compresses each chunk it writes in the calling thread, holding its lock: a 16 M-state
grid's float64 closed form took a second of gzip on one core. Here each chunk's values are
computed, byte-shuffled and deflated in worker threads (NumPy and zlib release Python's
lock) and handed to HDF5 already filtered (``write_direct_chunk``): the same bytes the
library would have stored, readable by any HDF5 reader. A dataset with any other filter
pipeline is written through h5py as usual.
"""

import collections
import concurrent.futures
import zlib

import h5py
import numpy as np

from vhip_jax.solve.devices import cpu_cores

#: Chunks submitted per worker before the oldest is written: a worker computes one chunk
#: at a time, and the finished ones wait compressed (this bounds the memory held).
IN_FLIGHT_PER_WORKER = 2
#: The most worker threads (each holds the intermediates of one ~1 M-state chunk).
MAX_WORKERS = 8


def _deflated_shuffle(dataset) -> int | None:
    """The gzip level of a dataset whose only filters are shuffle then gzip, else None."""
    plist = dataset.id.get_create_plist()
    filters = [plist.get_filter(i)[0] for i in range(plist.get_nfilters())]
    if filters != [h5py.h5z.FILTER_SHUFFLE, h5py.h5z.FILTER_DEFLATE]:
        return None
    return int(dataset.compression_opts)


def _stored_chunk(values: np.ndarray, dataset_chunk: tuple, dtype, fill, level: int) -> bytes:
    """A chunk as HDF5 stores it: the full chunk shape (an edge chunk padded with the
    dataset's fill value, as HDF5 pads it), its bytes shuffled by significance, deflated at
    ``level``."""
    full = np.full(dataset_chunk, fill, dtype)
    full[tuple(slice(0, n) for n in values.shape)] = values
    raw = full.view(np.uint8).reshape(-1, full.itemsize).T if full.itemsize > 1 else full
    return zlib.compress(np.ascontiguousarray(raw).tobytes(), level)


def write_whole_chunks(datasets: dict, values_of, workers: int | None = None) -> None:
    """Fill the ``datasets`` (name -> dataset, all of one shape and chunk shape) one chunk
    at a time, the chunks of all of them side by side.

    Args:
        datasets: the h5py datasets by name.
        values_of: ``values_of(box) -> {name: array}``, ``box`` a slice per axis (a chunk
            of the datasets, clipped to their shape), each array of the box's shape.
        workers: threads (default: one per core this process may use, at most
            ``MAX_WORKERS``).
    """
    first = next(iter(datasets.values()))
    levels = {name: _deflated_shuffle(dataset) for name, dataset in datasets.items()}
    fills = {name: dataset.fillvalue for name, dataset in datasets.items()}
    workers = workers or min(cpu_cores(), MAX_WORKERS)

    def stored(box):
        values = values_of(box)
        chunks = {}
        for name, dataset in datasets.items():
            array = np.asarray(values[name], dataset.dtype)
            if levels[name] is None:
                chunks[name] = array
            else:
                chunks[name] = _stored_chunk(
                    array, dataset.chunks, dataset.dtype, fills[name], levels[name]
                )
        return box, chunks

    def write(box, chunks):
        for name, chunk in chunks.items():
            if levels[name] is None:
                datasets[name][box] = chunk
            else:
                datasets[name].id.write_direct_chunk(tuple(s.start for s in box), chunk)

    pending = collections.deque()
    with concurrent.futures.ThreadPoolExecutor(workers, "vhip-jax-chunks") as pool:
        for box in first.iter_chunks():
            pending.append(pool.submit(stored, box))
            if len(pending) >= IN_FLIGHT_PER_WORKER * workers:
                write(*pending.popleft().result())
        while pending:
            write(*pending.popleft().result())
