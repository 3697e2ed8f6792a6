"""A sweep's result file and its journal, owned together.

The sweep asks the store what is done, hands it each finished chunk and tells it when it
is complete; the store keeps the crash-safe journal (:mod:`.journal`) and the HDF5 file
(:mod:`.result_file_writer`) in step and checks the fingerprint on resume. A chunk goes to the
journal first and then to the HDF5 file, so whatever fails (a full disk, a lost
permission, a vanished folder) the finished chunks survive and a resume continues.
Every such failure is one :class:`vhip_jax.core.errors.ChunksKept` line naming the file,
what failed and how to continue.
"""

import contextlib
import re
import shutil
import sys
import time
from pathlib import Path

import h5py
import numpy as np

from vhip_jax.closed_forms import CLOSED_FORMS
from vhip_jax.core.errors import (
    ChunksKept,
    OutputExists,
    ResultFileBroken,
    ResultFileError,
    ResumeRefused,
)
from vhip_jax.core.foot import Foot
from vhip_jax.core.grid import AXIS_NAMES
from vhip_jax.core.result_fields import RESULT_FIELDS
from vhip_jax.sweep.fingerprint_changes import fingerprint_changes
from vhip_jax.sweep.journal import Journal
from vhip_jax.sweep.result_file_writer import create_result_file, write_flat_range
from vhip_jax.sweep.result_layout import CLOSED_FORM_GROUP, PROGRESS_GROUP, SECONDS_GROUP
from vhip_jax.sweep.result_reader import open_for_reading, read_flat_range

_HDF5_REASON = re.compile(r"error message = '([^']+)'")
#: Free space [bytes] kept beyond what a write needs: HDF5 metadata, the journal's index.
#: A write to HDF5 that fails leaves the library unable to close the file cleanly, so the
#: store refuses to start one that the disk cannot hold.
SPACE_MARGIN = 1 << 20
#: A finished chunk is flushed to the result file (where readers of a running sweep see
#: it) at once when the last flush is at least this old [s], else with a later chunk or
#: when the file closes.
FLUSH_INTERVAL_S = 2.0


def failure_reason(error: BaseException) -> str:
    """The operating system's words for an I/O failure (also out of HDF5's messages)."""
    if isinstance(error, OSError) and error.strerror:
        return error.strerror
    text = str(error)
    found = _HDF5_REASON.search(text)
    if found:
        return found.group(1)
    return text.strip().splitlines()[0] if text.strip() else type(error).__name__


def _size(num_bytes: int) -> str:
    """``"640 KiB"``, ``"2.5 MiB"``."""
    if num_bytes < 1 << 20:
        return f"{num_bytes / 1024:.0f} KiB"
    return f"{num_bytes / 2**20:.1f} MiB"


def stored_closed_forms(foot: Foot) -> list:
    """The closed forms a sweep stores: every registered one, those of a finite foot only
    with one."""
    return [form for form in CLOSED_FORMS.values() if not form.needs_foot or not foot.is_point]


def closed_form_chunk(states: np.ndarray, g: float, z_final: float, foot: Foot = Foot()) -> dict:
    """Every stored closed form at the given initial states (for comparison only)."""
    return _closed_forms(tuple(states.T), (len(states),), g, z_final, foot)


def closed_form_block(grid, box: tuple, g: float, z_final: float, foot: Foot = Foot()) -> dict:
    """Every stored closed form on the box ``box`` of ``grid`` (a slice per axis), shaped
    as the box: the axes broadcast against each other instead of a list of states. The
    forms are elementwise arithmetic and square roots, so every value is the one
    :func:`closed_form_chunk` gives at that state, to the last bit."""
    columns = []
    for dim, (name, part) in enumerate(zip(AXIS_NAMES, box)):
        view = [1] * len(box)
        view[dim] = -1
        columns.append(grid.axes[name][part].reshape(view))
    shape = tuple(len(column.ravel()) for column in columns)
    return _closed_forms(tuple(columns), shape, g, z_final, foot)


def _closed_forms(columns: tuple, shape: tuple, g: float, z_final: float, foot: Foot) -> dict:
    x0, z0, xd0, zd0 = columns
    values = {}
    for form in stored_closed_forms(foot):
        extra = (foot,) if form.needs_foot else ()
        value = np.asarray(form.evaluate(x0, z0, xd0, zd0, g, z_final, *extra))
        values[form.name] = np.broadcast_to(value, shape).astype(CLOSED_FORMS[form.name].dtype)
    return values


def _quiet_hdf5_teardown(unraisable):
    # After a failed HDF5 write, every h5py object freed retries the write and reports
    # it: the one-line error already said what happened.
    if "h5py" not in repr(getattr(unraisable, "object", "")):
        sys.__unraisablehook__(unraisable)


class ResultStore:
    """The result file ``path`` and its journal for one sweep.

    Args:
        path: the HDF5 result file.
        config: the :class:`vhip_jax.sweep.config.SweepConfig`.
        controllers: its resolved controllers.
        fingerprint: the sweep's fingerprint (``config.fingerprint(executor)``).
    """

    def __init__(self, path, config, controllers, fingerprint: str):
        self.path = Path(path)
        self.config = config
        self.controllers = tuple(controllers)
        self.names = tuple(c.name for c in self.controllers)
        self.fingerprint = fingerprint
        self.journal = Journal(self.path)
        self.num_chunks = config.grid.num_chunks(config.chunk_size)
        self._file = None
        self._datasets = {}  # open dataset handles by path, while the file is open
        self._last_flush = -float("inf")  # the first chunk is flushed at once

    # ----------------------------------------------------------------------------------
    # Errors

    def failed(self, what: str, error: BaseException, target=None) -> ChunksKept:
        """The one-line error of an I/O failure while doing ``what``."""
        target = self.path if target is None else target
        return ChunksKept(
            self.path,
            f"{what} {str(target)!r} failed: {failure_reason(error)}",
            "fix the cause (free space, permissions)",
            self.journal.path,
        )

    @contextlib.contextmanager
    def _io(self, what: str, target=None):
        try:
            yield
        except ResultFileError:
            raise
        except (OSError, RuntimeError, ValueError) as error:  # h5py raises all three
            broken = self._abandon_file()
            failure = self.failed(what, error, target)
            if broken:
                raise ResultFileBroken(
                    failure.path, failure.problem, failure.fix, failure.journal
                ) from None
            raise failure from None

    def _abandon_file(self) -> bool:
        """Close the HDF5 file after a failure without letting its close fail again;
        returns whether a file was open (then the HDF5 library may be left broken)."""
        handle, self._file = self._file, None
        self._datasets = {}
        if handle is None:
            return False
        sys.unraisablehook = _quiet_hdf5_teardown
        with contextlib.suppress(Exception):
            handle.close()
        return True

    def _ensure_space(self, what: str, num_bytes: int) -> None:
        """Refuse a write the disk cannot hold, before it starts."""
        try:
            free = shutil.disk_usage(self.path.parent).free
        except OSError as error:
            raise self.failed(what, error) from None
        if free < num_bytes + SPACE_MARGIN:
            raise ChunksKept(
                self.path,
                f"{what} {str(self.path)!r}: not enough free space ({_size(free)} left, "
                f"{_size(num_bytes + SPACE_MARGIN)} needed with a margin)",
                "free space",
                self.journal.path,
            )

    # ----------------------------------------------------------------------------------
    # Starting

    def prepare(self, *, force: bool, resume: bool) -> bool:
        """Refuse, or rebuild the result file, and start or keep the journal. Returns True
        for a fresh sweep, whose file :meth:`create` makes (once the first chunk is on its
        way)."""
        path, journal = self.path, self.journal
        if resume and journal.exists():
            if journal.fingerprint() != self.fingerprint:
                raise self._refusal(journal.fingerprint())
            # The HDF5 file may have been left half-written: rebuild it from the journal.
            self.create()
            with self.writing():
                for name in self.names:
                    for chunk in journal.chunks(name):
                        arrays = journal.load(name, chunk)
                        seconds = float(arrays.pop("_seconds"))
                        self._write_chunk(name, chunk, arrays, seconds)
            return False
        if resume and path.exists():
            stored, complete = self._stored_fingerprint()
            if stored is None:
                raise ResumeRefused(path, "it is unreadable and has no journal")
            if stored != self.fingerprint:
                raise self._refusal(stored)
            with self._io("starting the journal of", journal.path):
                journal.start(self.fingerprint)
                if not complete:
                    self._journal_finished_chunks()
            return False
        if path.exists() and not force and not resume:
            raise self._exists()
        # Before the first chunk starts: a grid whose closed forms cannot fit costs nothing.
        self._ensure_space("writing the closed forms to", 16 * self.config.grid.size)
        self._start_journal()
        return True

    def _exists(self) -> OutputExists:
        return OutputExists(self.path, resumable=stored_fingerprint(self.path) == self.fingerprint)

    def _start_journal(self) -> None:
        """A fresh journal for a sweep computed from the start."""
        with self._io("starting the journal of", self.journal.path):
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.journal.start(self.fingerprint)

    def _refusal(self, stored: str) -> ResumeRefused:
        """Why a resume is refused: each setting that differs, old and new value."""
        changes = fingerprint_changes(stored, self.fingerprint)
        return ResumeRefused(self.path, "it was made from a different config", changes)

    def create(self) -> None:
        """Create the empty result file.

        It is built under a hidden name beside ``path`` and renamed into place once HDF5
        has closed it, so that a reader of a running sweep never meets a half-created file
        (HDF5 reports those as corrupt)."""
        self._ensure_space("creating", 0)
        building = self.path.with_name(f".{self.path.name}.creating")
        with self._io("creating"):
            try:
                create_result_file(
                    building, self.config, self.controllers, self.fingerprint, self.num_chunks
                )
                building.replace(self.path)
            finally:
                building.unlink(missing_ok=True)

    def _stored_fingerprint(self):
        try:
            with open_for_reading(self.path) as f:
                return f.attrs.get("resolved_config", ""), bool(f.attrs.get("complete", False))
        except (OSError, ResultFileError):  # damaged: as good as unreadable
            return None, False

    def _journal_finished_chunks(self) -> None:
        """Copy the chunks a readable result file already holds into the fresh journal, so
        that a later crash and resume cannot lose them."""
        grid, chunk_size = self.config.grid, self.config.chunk_size
        with open_for_reading(self.path) as f:
            for name in self.names:
                seconds = f[PROGRESS_GROUP][SECONDS_GROUP][name][()]
                for chunk in np.flatnonzero(f[PROGRESS_GROUP][name][()]):
                    start, stop = grid.chunk_bounds(int(chunk), chunk_size)
                    arrays = {
                        field.name: read_flat_range(f[name][field.name], start, stop)
                        for field in RESULT_FIELDS
                    }
                    self.journal.record(name, int(chunk), {**arrays, "_seconds": seconds[chunk]})

    # ----------------------------------------------------------------------------------
    # Writing

    @contextlib.contextmanager
    def writing(self):
        """Keep the result file open for writing inside the block, in SWMR mode (single
        writer, multiple readers) so that ``info``, ``compare`` and ``plot`` can read it
        meanwhile; SWMR allows no new attributes, which :meth:`finish` writes after."""
        with self._io("opening"):
            self._file = h5py.File(self.path, "r+", libver="latest")
            try:
                self._file.swmr_mode = True
            except (OSError, ValueError):
                pass  # a file of an older format (resumed without journal): no readers
        try:
            yield self
        finally:
            if self._file is not None:
                with self._io("closing"):
                    self._datasets = {}
                    self._file.close()
                self._file = None

    def done_flags(self, name: str) -> np.ndarray:
        """Per chunk of controller ``name`` (or ``"closed_form"``), 1 once written."""
        with self._io("reading"):
            return self._file[PROGRESS_GROUP][name][()]

    def pending_tasks(self) -> list:
        """``(controller name, chunk)`` of every chunk not written yet."""
        return [(n, int(k)) for n in self.names for k in np.flatnonzero(self.done_flags(n) == 0)]

    def write_closed_forms(self) -> None:
        """Compute and write the closed forms of every chunk that lacks them."""
        grid, chunk_size = self.config.grid, self.config.chunk_size
        self._ensure_space("writing the closed forms to", 16 * grid.size)
        with self._io("writing the closed forms to"):
            f = self._file
            for chunk in np.flatnonzero(f[PROGRESS_GROUP][CLOSED_FORM_GROUP][()] == 0):
                start, stop = grid.chunk_bounds(int(chunk), chunk_size)
                values = closed_form_chunk(
                    grid.states(start, stop),
                    self.config.g,
                    self.config.z_final,
                    self.config.settings.foot,
                )
                for name, array in values.items():
                    write_flat_range(f[CLOSED_FORM_GROUP][name], start, array)
                f[PROGRESS_GROUP][CLOSED_FORM_GROUP][chunk] = 1
            f.flush()

    def record(self, name: str, chunk: int, arrays: dict, seconds: float) -> None:
        """Keep one finished chunk: in the journal first, then in the result file."""
        num_bytes = sum(np.asarray(values).nbytes for values in arrays.values())
        self._ensure_space("writing", 2 * num_bytes)
        with self._io("writing the journal of", self.journal.path):
            self.journal.record(name, chunk, {**arrays, "_seconds": np.float64(seconds)})
        with self._io("writing"):
            self._write_chunk(name, chunk, arrays, seconds)

    def _dataset(self, path: str):
        """The open dataset at ``path``. Kept open while the file is: closing a dataset
        compresses and writes its partly filled HDF5 chunks, which the next write to them
        read and decompressed again (44 ms per 16,384-state chunk, two fifths of a
        250,000-state sweep: ``results/bench/parity_2026-12-15.txt``)."""
        dataset = self._datasets.get(path)
        if dataset is None:
            dataset = self._datasets[path] = self._file[path]
        return dataset

    def _write_chunk(self, name, chunk, arrays, seconds):
        start, _ = self.config.grid.chunk_bounds(chunk, self.config.chunk_size)
        for field, values in arrays.items():
            write_flat_range(self._dataset(f"{name}/{field}"), start, values)
        self._dataset(f"{PROGRESS_GROUP}/{SECONDS_GROUP}/{name}")[chunk] = seconds
        self._dataset(f"{PROGRESS_GROUP}/{name}")[chunk] = 1
        self._flush_now_and_then()

    def _flush_now_and_then(self) -> None:
        """Flush the file if the last flush is at least ``FLUSH_INTERVAL_S`` old.

        Readers see what is flushed. A flush in SWMR mode costs about 25 ms, and compresses
        the partly filled HDF5 chunks again each time, so it comes at most every
        ``FLUSH_INTERVAL_S`` (once per chunk it took a fifth of a 1e6-state sweep, once
        per refined round and controller a tenth of fig6_fine); the journal, not the HDF5
        file, is what a resume trusts."""
        now = time.monotonic()
        if now - self._last_flush >= FLUSH_INTERVAL_S:
            self._file.flush()
            self._last_flush = now

    def finish(self) -> bool:
        """Mark the file complete if every chunk is written; returns whether it is."""
        with self._io("finishing"):
            f = self._file
            self._datasets = {}
            names = (*self.names, CLOSED_FORM_GROUP)
            complete = all(f[PROGRESS_GROUP][n][()].all() for n in names)
            # Out of SWMR mode for the attribute: the file is closed and opened again.
            self._file = None
            f.close()
            with h5py.File(self.path, "r+") as g:
                g.attrs["complete"] = bool(complete)
        return complete

    def remove_journal(self) -> None:
        self.journal.remove()


def stored_fingerprint(path) -> str | None:
    """The fingerprint a result file or its journal holds, or None."""
    journal = Journal(path)
    if journal.exists():
        return journal.fingerprint()
    try:
        with open_for_reading(path) as f:
            return f.attrs.get("resolved_config", None)
    except (OSError, ResultFileError):  # damaged (not whole): holds no sweep to reuse
        return None


def is_complete(path) -> bool:
    """Whether ``path`` is a finished result file (marked complete, no journal beside it)."""
    if Journal(path).exists():
        return False
    try:
        with open_for_reading(path) as f:
            return bool(f.attrs.get("complete", False))
    except (OSError, ResultFileError):  # damaged (not whole): to be swept again
        return False
