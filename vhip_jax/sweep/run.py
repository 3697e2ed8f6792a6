"""Grid sweeps: every controller over every initial state, chunk by chunk, into HDF5.

A chunk (``chunk_size`` states) is the unit of work and of checkpointing. Each finished
chunk goes to the :class:`~vhip_jax.sweep.store.ResultStore` (journal, then HDF5 file), so
memory stays bounded whatever the grid size. An interrupted sweep (Ctrl-C, ``kill -9``,
power loss, a full disk) is continued with ``resume=True``: finished chunks are kept and
only the others are computed. Chunks run in this process (on every local JAX device) or
on a Dask cluster (``executor``).
"""

import contextlib
import os
from pathlib import Path
from typing import NamedTuple

import numpy as np

from vhip_jax.core.errors import ChunksKept, DamagedResultFile, ResultFileError, UsageError
from vhip_jax.core.output_paths import check_writable_file
from vhip_jax.sweep.config import EXECUTORS, SweepConfig
from vhip_jax.sweep.local_executor import LocalExecutor
from vhip_jax.sweep.output_lock import output_lock
from vhip_jax.sweep.progress import state_bar
from vhip_jax.sweep.refined_store import RefinedStore
from vhip_jax.sweep.refined_sweep import run_refined
from vhip_jax.sweep.result_reader import open_for_reading, read_result_file
from vhip_jax.sweep.store import ResultStore, is_complete, stored_fingerprint


def _run(store: ResultStore, executor, force, resume, progress) -> bool:
    """The sweep itself (with the output locked); returns whether the file is complete."""
    config = store.config
    if config.refine is not None:
        store.prepare(force=force, resume=resume)
        with _programs_prepared(executor, config, store.names):  # load during the closed forms
            return run_refined(store, executor, progress)
    grid, chunk_size = config.grid, config.chunk_size
    results = None
    if store.prepare(force=force, resume=resume):
        # Every chunk is to do: the executor may start the first one before the file is
        # created, which then costs nothing while the devices work.
        tasks = [(n, k) for n in store.names for k in range(store.num_chunks)]
        results = executor.run(config.text, tasks)
        store.create()
    with store.writing():
        store.write_closed_forms()
        tasks = store.pending_tasks()
        if results is None:
            results = executor.run(config.text, tasks)
        total = sum(np.subtract(*grid.chunk_bounds(k, chunk_size)[::-1]) for _, k in tasks)
        with state_bar(int(total), progress, "sweep") as bar:
            for name, chunk, arrays, seconds in results:
                store.record(name, chunk, arrays, seconds)
                bar.set_description(name)
                bar.update(len(arrays["outcome"]))
        return store.finish()


@contextlib.contextmanager
def _programs_prepared(executor, config, names):
    """Let an executor that can (:meth:`LocalExecutor.prepare`) start loading its programs
    for the block, and drop what no run took over when it ends."""
    prepare = getattr(executor, "prepare", None)
    if prepare is not None:
        prepare(config.text, names)
    try:
        yield
    finally:
        release = getattr(executor, "release", None)
        if release is not None:
            release()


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
        executor: where chunks run: :class:`LocalExecutor` (default),
            :class:`vhip_jax.sweep.dask_executor.DaskExecutor`, or any object with their
            ``run(config_text, tasks)`` and ``kind`` (``"local"`` or ``"dask"``: whose
            roundings its results share, recorded in the fingerprint).

    Raises:
        ConfigError: a controller cannot be loaded.
        ResultFileError: the output is refused, or reading or writing it failed (then the
            finished chunks are kept and ``resume=True`` continues; a sweep that fails
            before its first chunk leaves no file, journal or lock behind).
        OutputPathError: ``path`` cannot be written (a folder, a read-only folder).
    """
    path = Path(path)
    if force and resume:
        raise ResultFileError("force and resume exclude each other: pick one")
    check_writable_file(path)
    executor = executor or LocalExecutor()
    kind = getattr(executor, "kind", None)
    if kind not in EXECUTORS:
        raise UsageError(
            f"executor {type(executor).__name__}: its kind must be one of {', '.join(EXECUTORS)} "
            f"(got {kind!r}): it says whose roundings its results share"
        )
    controllers = config.resolve_controllers()  # before any file is touched
    kind_of_store = ResultStore if config.refine is None else RefinedStore
    store = kind_of_store(path, config, controllers, config.fingerprint(kind))
    with output_lock(path) as remove_lock:
        # A sweep computed from the start, which nothing stored can be lost to.
        if resume:
            fresh = not (store.journal.exists() or path.exists())
        else:
            fresh = force or not path.exists()
        before = _signature(path)
        try:
            if _run(store, executor, force, resume, progress):
                store.remove_journal()
        except Exception as error:
            if fresh and _nothing_recorded(store):
                _undo_start(store, before)
                if isinstance(error, ChunksKept):  # its journal is gone: say so
                    raise type(error)(error.path, error.problem, error.fix, None) from None
            raise
        finally:
            # The lock file stays only beside an unfinished sweep (where it says who ran it).
            if not store.journal.exists():
                remove_lock()
    return path


def _signature(path: Path):
    """What tells whether ``path`` was replaced: ``(inode, size, mtime [ns])``, or None."""
    try:
        stat = os.stat(path)
    except OSError:
        return None
    return stat.st_ino, stat.st_size, stat.st_mtime_ns


def _nothing_recorded(store: ResultStore) -> bool:
    """Whether the journal holds no finished chunk (or round chunk) of any controller."""
    return not any(store.journal.path.glob("*.npz"))


def _undo_start(store: ResultStore, before) -> None:
    """Remove what a fresh sweep that failed before its first chunk made: its journal (so
    that the lock goes too), and the result file if the sweep created or replaced it."""
    store.remove_journal()
    if _signature(store.path) != before:
        with contextlib.suppress(OSError):
            store.path.unlink()


class SweepRun(NamedTuple):
    """What :func:`run_or_reuse` did.

    Attributes:
        path: the result file.
        how: ``"reused"`` (it held this very sweep, complete: nothing computed),
            ``"resumed"`` (it held this sweep unfinished) or ``"computed"``.
        damage: what was wrong with the file found at ``path``
            (:attr:`vhip_jax.core.errors.DamagedResultFile.problem`), which was then
            resumed from its journal or computed anew; None where it was whole or absent.
        stale_closed_forms: the file found held this sweep, complete, but with closed forms
            another code computed (or that it does not say): computed anew, so that its
            closed forms are this code's.
    """

    path: Path
    how: str
    damage: str | None = None
    stale_closed_forms: bool = False

    def describe(self) -> str:
        """What was done, in words, e.g. ``"computed (the file found there was damaged:
        truncated at 3,000 of 2,893,535 bytes (HDF5 end of file))"``."""
        words = {"reused": "reused (complete)", "resumed": "resumed", "computed": "computed"}
        if self.damage is not None:
            return f"{words[self.how]} (the file found there was damaged: {self.damage})"
        if self.stale_closed_forms:
            return (
                f"{words[self.how]} (the file found there held its closed forms as another "
                "version of the code computed them)"
            )
        return words[self.how]


def run_or_reuse(config: SweepConfig, path, *, progress: bool = True) -> SweepRun:
    """Reuse ``path`` if it holds this very sweep (resuming it if unfinished), otherwise
    compute it anew: for commands that keep their sweeps as a cache (paper, report)."""
    path = Path(path)
    same, whole = _same_and_whole(config, path)
    if same and whole:
        if _closed_forms_current(path):
            return SweepRun(path, "reused")  # the file is not even opened for writing
        run_sweep(config, path, force=True, progress=progress)
        return SweepRun(path, "computed", stale_closed_forms=True)
    damage = _damage(path)
    run_sweep(config, path, resume=same, force=not same, progress=progress)
    return SweepRun(path, "resumed" if same else "computed", damage)


def reusable(config: SweepConfig, path) -> bool:
    """Whether :func:`run_or_reuse` would reuse ``path`` as it is for ``config``."""
    same, whole = _same_and_whole(config, Path(path))
    return same and whole and _closed_forms_current(Path(path))


def _same_and_whole(config: SweepConfig, path: Path) -> tuple[bool, bool]:
    """Whether ``path`` holds this sweep (its fingerprint), and whether it is undamaged
    and complete."""
    same = stored_fingerprint(path) == config.fingerprint()
    return same, same and _damage(path) is None and is_complete(path)


def _closed_forms_current(path: Path) -> bool:
    """Whether the closed forms of the complete file at ``path`` are this code's
    (:attr:`SweepResult.closed_forms_current`); False where the file does not record it."""
    try:
        return read_result_file(path).closed_forms_current is True
    except ResultFileError:
        return False


def _damage(path: Path) -> str | None:
    """What is wrong with the result file at ``path``, or None where it is whole, absent,
    or held by a running sweep (which the sweep then refuses in its own words)."""
    if not path.exists():
        return None
    try:
        open_for_reading(path).close()
    except DamagedResultFile as error:
        return error.problem
    except ResultFileError:
        return None
    return None
