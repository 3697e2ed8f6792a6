"""Grid sweeps: every controller over every initial state, chunk by chunk, into HDF5.

A chunk (``chunk_size`` states) is the unit of work and of checkpointing. Each finished
chunk is recorded in a crash-safe journal (see :mod:`vhip_jax.journal`), written to the
HDF5 file and flagged done before its slot is reused, so memory stays bounded whatever
the grid size. An interrupted sweep (Ctrl-C, ``kill -9``, power loss) is continued with
``resume=True``: finished chunks are kept and only the others are computed. Chunks run in
this process (on every local JAX device) or on a Dask cluster (``executor``).
"""

import time
from pathlib import Path

import h5py
import numpy as np
from tqdm import tqdm

from vhip_jax import closed_forms
from vhip_jax.chunk_task import CHUNK_VARIABLES, start_chunk
from vhip_jax.config import SweepConfig
from vhip_jax.errors import ResultFileError
from vhip_jax.journal import Journal
from vhip_jax.output_lock import output_lock
from vhip_jax.results_file import (
    PROGRESS_GROUP,
    SECONDS_GROUP,
    create_result_file,
    read_flat_range,
    write_flat_range,
)


def closed_form_chunk(states: np.ndarray, g: float, z_final: float) -> dict:
    """Closed-form conditions at the given initial states (for comparison only)."""
    x0, z0, xd0, zd0 = states.T
    return {
        "necessary_7": closed_forms.necessary_condition(x0, z0, xd0, zd0, g).astype("u1"),
        "orbital_energy_25": closed_forms.orbital_energy_condition(
            x0, z0, xd0, zd0, g, z_final
        ).astype("u1"),
        "capture_point_offset": closed_forms.capture_point_offset(x0, z0, xd0, g),
    }


class LocalExecutor:
    """Runs chunk tasks in this process, on all local JAX devices, one chunk ahead: the
    next chunk is already on the devices while the caller writes the last one's results."""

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
            pending = first if i == 0 else (
                None if task is None else start_chunk(config_text, *task, self.num_devices)
            )
            if previous is not None:
                # Shares of the wall time: from when the caller was done with the chunk
                # before, less the next chunk's dispatch (its compile included).
                arrays, seconds = previous[1].finish(
                    since=resumed, hidden=pending.dispatch_seconds if pending else 0.0
                )
                yield *previous[0], arrays, seconds
                resumed = time.perf_counter()
            previous = None if task is None else (task, pending)


def _write_chunk(f, config: SweepConfig, controller: str, chunk: int, arrays: dict, seconds):
    start, _ = config.grid.chunk_bounds(chunk, config.chunk_size)
    for name, values in arrays.items():
        write_flat_range(f[controller][name], start, values)
    f[PROGRESS_GROUP][SECONDS_GROUP][controller][chunk] = seconds
    f[PROGRESS_GROUP][controller][chunk] = 1
    # One flush per chunk: the journal, not the HDF5 file, is what a resume trusts.
    f.flush()


def _stored_config(path: Path):
    try:
        with h5py.File(path, "r") as f:
            return f.attrs.get("resolved_config", ""), bool(f.attrs.get("complete", False))
    except OSError:
        return None, False


def _journal_finished_chunks(path: Path, config: SweepConfig, journal: Journal) -> None:
    """Copy the chunks a readable result file already holds into a fresh journal, so that
    a later crash and resume cannot lose them."""
    with h5py.File(path, "r") as f:
        for controller in config.controllers:
            seconds = f[PROGRESS_GROUP][SECONDS_GROUP][controller][()]
            for chunk in np.flatnonzero(f[PROGRESS_GROUP][controller][()]):
                start, stop = config.grid.chunk_bounds(int(chunk), config.chunk_size)
                arrays = {
                    name: read_flat_range(f[controller][name], start, stop)
                    for name in CHUNK_VARIABLES
                }
                journal.record(controller, int(chunk), {**arrays, "_seconds": seconds[chunk]})


def _prepare(config: SweepConfig, path: Path, journal: Journal, force: bool, resume: bool):
    """Refuse, or rebuild the output file, and start or keep its journal. Returns True for a
    fresh sweep, whose file the caller creates (once the first chunk is on its way)."""
    num_chunks = config.grid.num_chunks(config.chunk_size)
    different = (
        f"cannot resume {str(path)!r}: it was made from a different config (or with other "
        "defaults); use the same config, or --force to start again"
    )
    if resume and journal.exists():
        if journal.fingerprint() != config.fingerprint():
            raise ResultFileError(different)
        # The HDF5 file may have been left half-written: rebuild it from the journal.
        create_result_file(path, config, num_chunks)
        with h5py.File(path, "r+") as f:
            for controller in config.controllers:
                for chunk in journal.chunks(controller):
                    arrays = journal.load(controller, chunk)
                    seconds = float(arrays.pop("_seconds"))
                    _write_chunk(f, config, controller, chunk, arrays, seconds)
        return
    if resume and path.exists():
        stored, complete = _stored_config(path)
        if stored is None:
            raise ResultFileError(
                f"cannot resume {str(path)!r}: it is unreadable and has no journal; use "
                "--force to start again"
            )
        if stored != config.fingerprint():
            raise ResultFileError(different)
        journal.start(config.fingerprint())
        if not complete:
            _journal_finished_chunks(path, config, journal)
        return
    if path.exists() and not force and not resume:
        raise ResultFileError(
            f"{str(path)!r} exists: use --force to overwrite it, or --resume to continue it"
        )
    path.parent.mkdir(parents=True, exist_ok=True)
    journal.start(config.fingerprint())
    return True


def _tasks(config: SweepConfig, done_flags) -> list:
    """``(controller, chunk)`` of every chunk not done (``done_flags(controller)``: its
    per-chunk done flags)."""
    return [
        (c, int(k)) for c in config.controllers for k in np.flatnonzero(done_flags(c) == 0)
    ]


def _run(config, path: Path, journal: Journal, executor, force, resume, progress) -> bool:
    """The sweep itself (with the output locked); returns whether the file is complete."""
    grid, chunk_size = config.grid, config.chunk_size
    results = None
    if _prepare(config, path, journal, force, resume):
        # Every chunk is to do: the executor may start the first one before the file is
        # created, which then costs nothing while the devices work.
        num_chunks = grid.num_chunks(chunk_size)
        results = executor.run(config.text, _tasks(config, lambda _: np.zeros(num_chunks)))
        create_result_file(path, config, num_chunks)

    with h5py.File(path, "r+") as f:
        done = {name: f[PROGRESS_GROUP][name][()] for name in (*config.controllers, "closed_form")}
        for chunk in np.flatnonzero(done["closed_form"] == 0):
            start, stop = grid.chunk_bounds(int(chunk), chunk_size)
            values = closed_form_chunk(grid.states(start, stop), config.g, config.z_final)
            for name, array in values.items():
                write_flat_range(f["closed_form"][name], start, array)
            f[PROGRESS_GROUP]["closed_form"][chunk] = 1
        f.flush()
        tasks = _tasks(config, done.get)
        if results is None:
            results = executor.run(config.text, tasks)
        total = sum(np.subtract(*grid.chunk_bounds(k, chunk_size)[::-1]) for _, k in tasks)
        with tqdm(
            total=int(total), unit="state", unit_scale=True, disable=not progress,
            desc="sweep", dynamic_ncols=True, smoothing=0.1,
        ) as bar:
            for controller, chunk, arrays, seconds in results:
                journal.record(controller, chunk, {**arrays, "_seconds": np.float64(seconds)})
                _write_chunk(f, config, controller, chunk, arrays, seconds)
                bar.set_description(controller)
                bar.update(len(arrays["outcome"]))
        complete = all(f[PROGRESS_GROUP][n][()].all() for n in done)
        f.attrs["complete"] = bool(complete)
    return complete


def run_sweep(
    config: SweepConfig,
    path,
    *,
    force: bool = False,
    resume: bool = False,
    progress: bool = True,
    executor=None,
) -> Path:
    """Run a sweep into the HDF5 file ``path``; returns the path.

    Args:
        config: the validated sweep configuration.
        path: output file; an existing one is refused unless ``force`` or ``resume``.
        force: overwrite an existing file.
        resume: continue an interrupted sweep of the same config (finished chunks kept).
        progress: show a progress bar (states done, states per second, ETA).
        executor: where chunks run: :class:`LocalExecutor` (default) or
            :class:`vhip_jax.dask_executor.DaskExecutor`.
    """
    path = Path(path)
    with output_lock(path) as remove_lock:
        journal = Journal(path)
        try:
            if _run(config, path, journal, executor or LocalExecutor(), force, resume, progress):
                journal.remove()
        finally:
            # The lock file stays only beside an unfinished sweep (where it says who ran it).
            if not journal.exists():
                remove_lock()
    return path


def run_or_reuse(config: SweepConfig, path, *, progress: bool = True) -> Path:
    """Reuse ``path`` if it holds this very sweep (resuming it if unfinished), otherwise
    compute it anew: for commands that keep their sweeps as a cache (paper, report)."""
    path = Path(path)
    journal = Journal(path)
    stored, _ = _stored_config(path) if path.exists() else (None, False)
    same = (journal.exists() and journal.fingerprint() == config.fingerprint()) or (
        stored == config.fingerprint()
    )
    return run_sweep(config, path, resume=same, force=not same, progress=progress)
