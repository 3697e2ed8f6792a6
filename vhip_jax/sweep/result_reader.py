"""Reading a sweep's result file (:mod:`.result_layout`), also while a sweep writes it:
:func:`read_result_file` gives a :class:`SweepResult`, whose arrays are read when first
asked for. What it needs of a controller (description, closed-form pairing, whether it may
pull) comes from the file's attributes, so that a reader never imports a controller.

Every failure to read is a :class:`vhip_jax.core.errors.ResultFileError` naming the file and
what it lacks.
"""

import dataclasses
import json
from collections.abc import Mapping
from pathlib import Path

import h5py
import numpy as np

from vhip_jax.closed_forms import CLOSED_FORMS, KINDS, REGION, ClosedForm
from vhip_jax.core.errors import DamagedResultFile, ResultFileBusy, ResultFileError
from vhip_jax.core.control_timing import ControlTiming
from vhip_jax.core.foot import Foot
from vhip_jax.core.code_digest import closed_forms_digest
from vhip_jax.core.grid import (
    AXIS_NAMES,
    Grid,
    box_shape,
    flat_index_in_box,
    flat_range_slabs,
)
from vhip_jax.core.limits import Limits
from vhip_jax.core.outcomes import Outcome
from vhip_jax.core.result_fields import FIELDS_BY_NAME
from vhip_jax.sweep.hdf5_superblock import NotHDF5, read_superblock
from vhip_jax.sweep.journal import journal_dir
from vhip_jax.sweep.output_lock import running_sweep
from vhip_jax.sweep.result_layout import (
    CLOSED_FORM_GROUP,
    FORMAT_VERSION,
    INTEGRATED_GROUP,
    PROGRESS_GROUP,
    REFINE_GROUP,
    REFINE_PHASES,
    REQUIRED_FIELDS,
    SECONDS_GROUP,
    SIMULATED,
)


def open_for_reading(path) -> h5py.File:
    """``path`` opened read-only once it is known to be whole (a
    :class:`vhip_jax.core.errors.DamagedResultFile` at once where it is not).

    Its superblock's end of file is compared with its size first
    (:mod:`.hdf5_superblock`). A file that no sweep is writing (its output lock is free) is
    then opened plainly, where HDF5 fails at once on any damage; in SWMR mode (single writer,
    multiple readers) only a file that a running sweep holds, or one whose sweep was killed
    while writing it (HDF5 opens no other way). In SWMR mode HDF5 retries a metadata read
    that fails, for minutes when the file is cut off: the end-of-file check is what keeps
    such a read from starting."""
    path = Path(path)
    try:
        superblock = read_superblock(path)
    except NotHDF5 as error:
        raise DamagedResultFile(path, f"not an HDF5 file ({error})", _journal(path)) from None
    except OSError as error:
        raise ResultFileError(f"cannot read {str(path)!r}: {error.strerror}") from None
    if superblock.truncated:
        raise unreadable(
            path,
            f"truncated at {superblock.size:,} of {superblock.end_of_file:,} bytes (HDF5 end "
            "of file)",
        )
    swmr = superblock.open_for_writing or running_sweep(path) is not None
    try:
        return h5py.File(path, "r", swmr=swmr)
    except (OSError, ValueError) as error:
        if swmr:  # an older format, which no sweep writes in SWMR mode
            try:
                return h5py.File(path, "r")
            except (OSError, ValueError):
                pass
        raise unreadable(path, f"HDF5 cannot open it ({_hdf5_reason(error)})") from None


def unreadable(path: Path, problem: str) -> ResultFileError:
    """The error for a file that HDF5 could not read: :class:`ResultFileBusy` while a
    running sweep holds it (it may be reopening the file), else :class:`DamagedResultFile`."""
    pid = running_sweep(path)
    if pid is not None:
        return ResultFileBusy(path, pid, problem)
    return DamagedResultFile(path, problem, _journal(path))


def _journal(path: Path) -> Path | None:
    """The journal beside ``path``, or None."""
    journal = journal_dir(path)
    return journal if journal.is_dir() else None


def _hdf5_reason(error: BaseException) -> str:
    """The first line of HDF5's words for a failure."""
    text = str(error).strip()
    return text.splitlines()[0] if text else type(error).__name__


def read_flat_range(dataset, start: int, stop: int) -> np.ndarray:
    """Values at the C-order flat index range ``[start, stop)`` of ``dataset``."""
    values = np.empty(stop - start, dataset.dtype)
    for selection, offset, length in flat_range_slabs(start, stop, dataset.shape):
        values[offset : offset + length] = dataset[selection].ravel()
    return values


#: Most values [-] one read of :meth:`LazyArrays.read_at` takes from a dense array (32 MB
#: of float64): its memory stays bounded whatever the grid.
READ_AT_BOX = 1 << 22


def last_positions(index: np.ndarray, flat: np.ndarray) -> np.ndarray:
    """Where each of ``flat`` was stored last in ``index`` (flat indices, unsorted, maybe
    repeated), -1 where it is not there."""
    if not len(index):
        return np.full(len(flat), -1, np.int64)
    order = np.argsort(index, kind="stable")  # repeats keep their stored order
    ordered = index[order]
    at = np.maximum(np.searchsorted(ordered, flat, side="right") - 1, 0)
    return np.where(ordered[at] == flat, order[at], -1)


def _read_dense_at(dataset, flat: np.ndarray, shape: tuple) -> np.ndarray:
    """``dataset`` (of grid ``shape``) at the flat indices ``flat``, read in boxes of
    consecutive first-axis values spanning the other axes' range of ``flat``."""
    values = np.empty(len(flat), dataset.dtype)
    if not len(flat):
        return values
    coordinates = np.unravel_index(flat, shape)
    low = [int(c.min()) for c in coordinates[1:]]
    high = [int(c.max()) + 1 for c in coordinates[1:]]
    plane = int(np.prod([b - a for a, b in zip(low, high)]))
    rows_per_box = max(1, READ_AT_BOX // max(plane, 1))
    first = coordinates[0]
    rows = np.unique(first)
    start = 0
    while start < len(rows):
        # A box of consecutive rows, as many as READ_AT_BOX allows from this one.
        stop = int(np.searchsorted(rows, rows[start] + rows_per_box))
        top, bottom = int(rows[start]), int(rows[stop - 1]) + 1
        box = (slice(top, bottom), *(slice(a, b) for a, b in zip(low, high)))
        inside = (first >= top) & (first < bottom)
        block = dataset[box]
        local = (first[inside] - top, *(c[inside] - a for c, a in zip(coordinates[1:], low)))
        values[inside] = block[local]
        start = stop
    return values


class LazyArrays(Mapping):
    """Arrays of a result file by name, each read from the file (reopened by path with
    :func:`open_for_reading`) on first access and kept, so that a reader holds only what it
    asked for (a float field of a 4001 x 4001 grid is 128 MB).

    ``name in arrays``, ``len`` and iteration do not read anything. :meth:`read` gives an
    array without keeping it. The fields of a boundary-adaptive sweep's integrated states
    (``/<controller>/integrated``) read as dense arrays: their values at the integrated
    states, the field's fill value (NaN for floats) at the inferred ones. Every sparse field
    is expanded with the same ``index`` (read once), so that the fields of a file a sweep is
    still writing stay consistent with each other.
    """

    def __init__(self, path, shape, dense: dict, sparse: dict | None = None, sparse_group=None):
        self.path = Path(path)
        self.shape = tuple(shape)
        self._dense = dict(dense)  # name -> dataset path in the file
        self._sparse = dict(sparse or {})  # name -> (fill, dtype) under sparse_group
        self._sparse_group = sparse_group
        self._index = None
        self._integrated_count = None
        self._kept: dict = {}

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self._kept:
            self._kept[name] = self.read(name)
        return self._kept[name]

    def __contains__(self, name) -> bool:
        return name in self._dense or name in self._sparse

    def __iter__(self):
        return iter([*self._dense, *self._sparse])

    def __len__(self) -> int:
        return len(self._dense) + len(self._sparse)

    @property
    def loaded(self) -> tuple[str, ...]:
        """The names read and kept so far."""
        return tuple(self._kept)

    @property
    def refined(self) -> bool:
        """Whether these are the fields of a boundary-adaptive sweep's controller."""
        return self._sparse_group is not None

    @property
    def sparse(self) -> tuple[str, ...]:
        """The names stored at the integrated states only (a boundary-adaptive sweep)."""
        return tuple(self._sparse)

    def read(self, name: str) -> np.ndarray:
        """The array ``name``, the kept one if it was read before, else read from the file
        and not kept (KeyError for a name the file does not hold)."""
        if name in self._kept:
            return self._kept[name]

        def sparse(fill, dtype, index, stored):
            values = np.full(int(np.prod(self.shape)), fill, dtype)
            values[index] = stored
            return values.reshape(self.shape)

        return self._from_file(name, lambda dataset: dataset[()], sparse)

    def _from_file(self, name: str, dense, sparse):
        """``dense(dataset)`` of a dense array ``name``, or ``sparse(fill, dtype, index,
        stored)`` of a sparse one (its fill value and dtype, the flat indices of the
        integrated states and their stored values, as far as both are written: a round may
        be being appended); a read that fails is the file's one-line fault (KeyError for a
        name the file does not hold)."""
        if name not in self:
            raise KeyError(name)
        with self._open(name) as f:
            try:
                if name in self._dense:
                    return dense(f[self._dense[name]])
                fill, dtype = self._sparse[name]
                index = self._integrated_index(f)
                column = f[self._sparse_group][name]
                count = min(len(index), column.shape[0])
                return sparse(fill, dtype, index[:count], column[:count])
            except (KeyError, OSError, RuntimeError, ValueError) as error:
                where = self._dense.get(name) or f"{self._sparse_group}/{name}"
                raise unreadable(
                    self.path,
                    f"cannot read {where!r} ({_hdf5_reason(error)}): it changed since it was "
                    "opened, or is damaged inside",
                ) from None

    def dtype(self, name: str) -> np.dtype:
        """The dtype of the array ``name``, read from the file's metadata only."""
        if name in self._sparse:
            return np.dtype(self._sparse[name][1])
        if name in self._kept:
            return self._kept[name].dtype
        with self._open(name) as f:
            return f[self._dense[name]].dtype

    def read_box(self, name: str, box: tuple) -> np.ndarray:
        """``self[name][box]`` reading only the part in ``box`` (one ``int`` or ``slice``
        with a positive step per axis): an HDF5 hyperslab of a dense array; of a sparse
        one, the integrated states inside the box, on its fill value."""
        if name in self._kept:
            return self._kept[name][box]

        def sparse(fill, dtype, index, stored):
            inside, positions = flat_index_in_box(index, self.shape, box)
            values = np.full(box_shape(box, self.shape), fill, dtype)
            values[positions] = stored[inside]
            return values

        return self._from_file(name, lambda dataset: dataset[box], sparse)

    def read_at(self, name: str, flat) -> np.ndarray:
        """The values of ``name`` at the C-order flat indices ``flat`` (1-D), reading only
        what holds them: the kept array if it was read before; of a dense array, the boxes of
        consecutive first-axis values that hold them (:data:`READ_AT_BOX` values each at
        most, a whole plane of the other axes' span where one is larger); of a sparse one, its
        stored column (the last value stored for a state, as :meth:`read` takes it; the
        fill value at the states not integrated)."""
        flat = np.asarray(flat, np.int64)
        if name in self._kept:
            return self._kept[name].reshape(-1)[flat]

        def sparse(fill, dtype, index, stored):
            positions = last_positions(index, flat)
            values = np.full(len(flat), fill, dtype)
            found = positions >= 0
            values[found] = stored[positions[found]]
            return values

        return self._from_file(
            name, lambda dataset: _read_dense_at(dataset, flat, self.shape), sparse
        )

    def stored(self, name: str) -> np.ndarray:
        """The values a boundary-adaptive sweep stored for the sparse field ``name``: one
        per integrated state (1-D, in the order of :meth:`integrated_index`), without
        expanding them over the grid."""
        if name not in self._sparse:
            raise KeyError(f"{name!r} is not a sparse field")
        with self._open(name) as f:
            try:
                index = self._integrated_index(f)
                return f[self._sparse_group][name][: len(index)]
            except (KeyError, OSError, RuntimeError, ValueError) as error:
                raise unreadable(
                    self.path,
                    f"cannot read {self._sparse_group + '/' + name!r} ({_hdf5_reason(error)})",
                ) from None

    def integrated_count(self) -> int | None:
        """How many distinct states were integrated (a state the audit integrated again is
        stored twice), counted once; None for a full sweep."""
        if self._sparse_group is None:
            return None
        if self._integrated_count is None:  # a mask, not a sort: ~20x faster than unique
            mask = np.zeros(int(np.prod(self.shape)), bool)
            mask[self.integrated_index()] = True
            self._integrated_count = int(np.count_nonzero(mask))
        return self._integrated_count

    def simulated_box(self, box: tuple) -> np.ndarray:
        """The integrated states' mask (see :attr:`ControllerResult.simulated`) in ``box``."""
        shape = box_shape(box, self.shape)
        index = self.integrated_index()
        if index is None:
            return np.ones(shape, bool)
        inside, positions = flat_index_in_box(index, self.shape, box)
        mask = np.zeros(shape, bool)
        mask[positions] = True
        return mask

    def integrated_index(self) -> np.ndarray:
        """The C-order flat indices of the integrated states (a boundary-adaptive sweep's
        ``integrated/index``), read once; None for a full sweep."""
        if self._sparse_group is None:
            return None
        if self._index is None:
            with self._open("index") as f:
                self._integrated_index(f)
        return self._index

    def _integrated_index(self, f) -> np.ndarray:
        if self._index is None:
            self._index = f[self._sparse_group]["index"][()]
        return self._index

    def _open(self, name):
        try:
            return open_for_reading(self.path)
        except OSError as error:
            raise ResultFileError(
                f"cannot reopen {str(self.path)!r} to read {name!r}: {error}"
            ) from None


@dataclasses.dataclass
class ControllerResult:
    """One controller's group of a result file.

    ``result["outcome"]`` gives a field's 4D array (``(x0, z0, xd0, zd0)`` axes), read from
    the file on first access (:class:`LazyArrays`). In a boundary-adaptive sweep
    (``refined``) the outcome is dense (integrated or inferred) and the other fields are
    known at the integrated states only: the float fields read NaN at the inferred states,
    the integer ones (``num_steps``) their fill value; ``simulated`` tells the two apart.

    Attributes:
        name: group name (the controller's name).
        description: the controller's one-line description.
        reference: built-in name or plug-in import path it was simulated from.
        options: a plug-in's options.
        closed_form: name of the closed form its map is compared with, or None.
        may_pull: whether its law may command ``u < 0`` (applied only with
            ``allow_pulling``); True where the file does not say.
        mirror_symmetric: whether its law is symmetric under ``x -> -x``
            (``Controller.mirror_symmetric``); None where the file does not say (written
            before it was recorded): not known to be.
        fields: the result fields the file holds, by name (a :class:`LazyArrays`).
        chunks_done: per chunk, 1 once written.
        seconds: compute time of its chunks [s] (of its rounds for a refined sweep), or
            None if the file does not record it.
        outcome_names: outcome name of each stored code, from the file's own
            ``flag_values`` and ``flag_meanings`` (files of other versions may have other
            codes).
        refined: whether the file holds a boundary-adaptive sweep of it (``[refine]``).
        refine: the audit's summary of a complete refined sweep (``{"verdict": "clean" |
            "rounds exhausted" | "none", "rounds": [{"sample": n, "mismatches": {"A->B":
            k}}]}``), else None.
        rounds: the rounds a refined sweep has written so far, each ``{"round", "phase",
            "states", "seconds"}``; None for a full sweep.
    """

    name: str
    description: str
    reference: str
    options: dict
    closed_form: str | None
    fields: Mapping
    chunks_done: np.ndarray | None
    seconds: float | None
    path: Path
    may_pull: bool = True
    mirror_symmetric: bool | None = None
    outcome_names: dict = dataclasses.field(default_factory=dict)
    refined: bool = False
    refine: dict | None = None
    rounds: list | None = None

    def __getitem__(self, field: str) -> np.ndarray:
        try:
            return self.fields[field]
        except KeyError:
            known = ", ".join(self.fields)
            raise ResultFileError(
                f"{str(self.path)!r}: controller {self.name!r} has no field {field!r} (it "
                f"holds {known}); the file may come from another vhip_jax version"
            ) from None

    @property
    def computed(self) -> np.ndarray:
        """Mask of the states computed so far (integrated or inferred)."""
        return self.fields["outcome"] >= 0

    @property
    def simulated(self) -> np.ndarray:
        """Mask of the states that were integrated: every state of a full sweep, the
        lattice, refined and audited states of a boundary-adaptive one (False where the
        outcome was inferred, or, while it runs, is not known yet)."""
        index = getattr(self.fields, "integrated_index", lambda: None)()
        shape = getattr(self.fields, "shape", None) or self.fields["outcome"].shape
        if index is None:
            return np.ones(shape, bool)
        mask = np.zeros(int(np.prod(shape)), bool)
        mask[index] = True
        return mask.reshape(shape)

    @property
    def integrated(self) -> int:
        """States integrated so far (a full sweep: the computed ones)."""
        count = getattr(self.fields, "integrated_count", lambda: None)()
        return int(self.computed.sum()) if count is None else count


@dataclasses.dataclass
class SweepResult:
    """A result file (its arrays read when first asked for).

    Attributes:
        path: where it was read from.
        grid: the grid of initial states.
        attrs: the root attributes.
        controllers: per controller, its :class:`ControllerResult`.
        closed_form: the closed-form arrays (4D) by name (a :class:`LazyArrays`).
        closed_forms: the :class:`vhip_jax.closed_forms.ClosedForm` of each of them (the
            registered one, or one rebuilt from the file's attributes).
        progress: per controller (and ``closed_form``), the chunk done flags.
    """

    path: Path
    grid: Grid
    attrs: dict
    controllers: dict
    closed_form: Mapping
    closed_forms: dict
    progress: dict

    @property
    def complete(self) -> bool:
        return bool(self.attrs.get("complete", False))

    @property
    def closed_forms_current(self) -> bool | None:
        """Whether the closed forms stored in the file are those this code computes (the
        digest of ``vhip_jax/closed_forms`` at sweep time, root attribute
        ``closed_forms_digest``, equals this code's); None for a file that does not record
        it (written before it was kept)."""
        stored = self.attrs.get("closed_forms_digest")
        if stored is None:
            return None
        return _text(stored) == closed_forms_digest()

    @property
    def foot(self) -> Foot:
        """The sweep's foot (root attributes ``foot_heel``, ``foot_toe`` [m]); a point foot
        where the file has neither, as a point-foot sweep writes it."""
        return Foot(
            heel=float(self.attrs.get("foot_heel", 0.0)), toe=float(self.attrs.get("foot_toe", 0.0))
        )

    @property
    def control(self) -> ControlTiming:
        """When the swept laws acted (root attributes ``control_rate`` [Hz] and
        ``control_delay`` [samples]): continuous where the file has neither, as a
        continuous sweep writes it."""
        rate = self.attrs.get("control_rate")
        return ControlTiming(
            rate=None if rate is None else float(rate),
            delay=int(self.attrs.get("control_delay", 0)),
        )

    @property
    def limits(self) -> Limits:
        """The sweep's ``[limits]`` (root attribute ``limits``, JSON by key); no limits
        where the file has none, as sweeps before limits wrote it."""
        text = self.attrs.get("limits")
        if text is None:
            return Limits()
        try:
            values = json.loads(_text(text))
            return Limits(**{key: values.get(key) for key in Limits._fields})
        except (TypeError, ValueError, AttributeError):
            raise ResultFileError(
                f"{str(self.path)!r}: its attribute limits = {text!r} is not the JSON of the "
                "[limits] by key; the file is damaged or not a vhip_jax result file"
            ) from None

    @property
    def g(self) -> float:
        return float(self.attrs["g"])

    @property
    def refine(self) -> dict | None:
        """The ``[refine]`` settings of a boundary-adaptive sweep (``coarse``, ``audit``,
        ``audit_rounds``), None for a full sweep."""
        try:
            return json.loads(self.attrs["refine"])
        except (KeyError, TypeError, json.JSONDecodeError):
            return None

    @property
    def refined(self) -> bool:
        """Whether any controller of the file was refined (``[refine]``): some outcomes
        inferred, the other fields known at the integrated states only."""
        return self.refine is not None or any(c.refined for c in self.controllers.values())

    @property
    def z_final(self) -> float:
        return float(self.attrs["z_final"])

    def controller(self, name: str) -> ControllerResult:
        """The controller called ``name``; a clear error listing those the file holds."""
        try:
            return self.controllers[name]
        except KeyError:
            raise ResultFileError(
                f"controller {name!r} is not in {str(self.path)!r}; it holds: "
                f"{', '.join(self.controllers) or 'none'}"
            ) from None

    def paired_form(self, name: str) -> ClosedForm | None:
        """The closed form controller ``name`` is compared with (nothing read), or None."""
        region = self.controller(name).closed_form
        if region is None:
            return None
        if region not in self.closed_form:
            raise ResultFileError(
                f"{str(self.path)!r}: controller {name!r} is compared with closed form "
                f"{region!r}, which the file lacks (it holds: "
                f"{', '.join(self.closed_form) or 'none'})"
            )
        return self.closed_forms[region]

    def paired_closed_form(self, name: str) -> tuple[ClosedForm, np.ndarray] | None:
        """The closed form controller ``name`` is compared with and its values, or None."""
        form = self.paired_form(name)
        return None if form is None else (form, self.closed_form[form.name])


def _text(value) -> str:
    return value.decode() if isinstance(value, bytes) else str(value)


def _closed_form_record(name: str, dataset) -> ClosedForm:
    if name in CLOSED_FORMS:
        return CLOSED_FORMS[name]
    # A closed form this version does not know: described by the file itself.
    kind = _text(dataset.attrs.get("kind", REGION))
    return ClosedForm(
        name=name,
        equation=_text(dataset.attrs.get("equation", "")),
        description=_text(dataset.attrs.get("description", dataset.attrs.get("long_name", name))),
        kind=kind if kind in KINDS else REGION,
        units=_text(dataset.attrs.get("units", "1")),
    )


def _flag(group, name: str) -> bool | None:
    """A boolean attribute of a group; None where the file does not have it."""
    value = group.attrs.get(name)
    return None if value is None else bool(value)


def _pairing(group) -> str | None:
    """The closed form the group's map is compared with (its attribute ``closed_form``);
    None where it is ``""`` or absent (files of versions that did not record it)."""
    return _text(group.attrs.get("closed_form", "")) or None


def _group_arrays(group, path, shape, done: bool = True) -> LazyArrays:
    """The fields of a controller's group, read when asked for: one dense dataset per
    field (the known fields first, then any other), and for a boundary-adaptive sweep the
    columns of ``integrated`` (the mask ``simulated`` is :attr:`ControllerResult.simulated`,
    not a field). While a boundary-adaptive sweep runs (``done`` False), its dense
    ``outcome`` and ``balanced`` are not written yet: they read from their columns, at the
    states integrated so far (files of versions that did not keep the columns: the dense
    arrays, not computed anywhere)."""
    sparse_group = group.get(INTEGRATED_GROUP)
    refined = isinstance(sparse_group, h5py.Group) and "index" in sparse_group
    skip = {SIMULATED} if refined else set()
    if refined and not done and all(f in sparse_group for f in REQUIRED_FIELDS):
        skip |= set(REQUIRED_FIELDS)
    dense = {
        key: group[key].name
        for key in dict.fromkeys([*FIELDS_BY_NAME, *group])
        if key in group and key not in skip and isinstance(group[key], h5py.Dataset)
    }
    if not refined:
        return LazyArrays(path, shape, dense)
    sparse = {}
    for key in dict.fromkeys([*FIELDS_BY_NAME, *sparse_group]):
        column = sparse_group.get(key)
        if key == "index" or key in dense or not isinstance(column, h5py.Dataset):
            continue
        record = FIELDS_BY_NAME.get(key)
        if record is not None:
            fill = record.fill
        elif column.dtype.kind == "f":
            fill = np.nan
        else:
            fill = -1 if column.dtype.kind == "i" else 0
        sparse[key] = (fill, column.dtype)
    return LazyArrays(path, shape, dense, sparse, sparse_group.name)


def _refine_record(f, group, name) -> tuple[dict | None, list | None]:
    """The audit summary (None until complete) and the rounds written so far of a
    boundary-adaptive sweep's controller."""
    try:
        audit = json.loads(_text(group.attrs["refine_audit"]))
    except (KeyError, json.JSONDecodeError):
        audit = None
    refine = f.get(f"{PROGRESS_GROUP}/{REFINE_GROUP}")
    table = refine.get(f"{name}/rounds") if refine is not None else None
    if table is None:
        return audit, []
    phases = [_text(p) for p in refine.attrs.get("phases", REFINE_PHASES)]
    rounds = [
        {
            "round": int(row[0]),
            "phase": phases[int(row[1])] if 0 <= int(row[1]) < len(phases) else str(row[1]),
            "states": int(row[2]),
            "seconds": float(row[3]),
        }
        for row in table[()]
    ]
    return audit, rounds


def _read_controller(f, path, name, progress, shape) -> ControllerResult:
    if name not in f or not isinstance(f[name], h5py.Group):
        raise ResultFileError(f"{str(path)!r} lists controller {name!r} but has no group for it")
    group = f[name]
    missing = [field for field in REQUIRED_FIELDS if field not in group]
    if missing:
        raise ResultFileError(
            f"{str(path)!r}: controller {name!r} lacks {', '.join(missing)}; the file is "
            "damaged or not a vhip_jax result file"
        )
    done = progress.get(name)
    fields = _group_arrays(group, path, shape, done is None or bool(np.all(done)))
    refined = fields.refined
    audit, rounds = _refine_record(f, group, name) if refined else (None, None)
    seconds = f.get(f"{PROGRESS_GROUP}/{SECONDS_GROUP}/{name}")
    seconds = float(seconds[()].sum()) if seconds is not None else None
    if rounds:
        seconds = sum(r["seconds"] for r in rounds)
    flags = group["outcome"].attrs
    if "flag_values" in flags and "flag_meanings" in flags:
        meanings = _text(flags["flag_meanings"]).split()
        outcome_names = {int(v): m for v, m in zip(flags["flag_values"], meanings)}
    else:
        outcome_names = {int(o): o.name for o in Outcome}
    try:
        options = json.loads(_text(group.attrs.get("options", "{}")))
    except json.JSONDecodeError:
        options = {}
    return ControllerResult(
        name=name,
        description=_text(group.attrs.get("description", "")),
        reference=_text(group.attrs.get("reference", name)),
        options=options,
        closed_form=_pairing(group),
        may_pull=bool(group.attrs.get("may_pull", True)),
        mirror_symmetric=_flag(group, "mirror_symmetric"),
        fields=fields,
        chunks_done=progress.get(name),
        seconds=seconds,
        path=path,
        outcome_names=outcome_names,
        refined=refined,
        refine=audit,
        rounds=rounds,
    )


def read_result_file(path) -> SweepResult:
    """Read a result file written by :func:`vhip_jax.run_sweep`: its grid, attributes and
    progress now, its arrays (result fields, closed forms) when first asked for (see
    :class:`LazyArrays`), from the file at ``path`` as it is then."""
    path = Path(path)
    if not path.exists():
        raise ResultFileError(
            f"result file {str(path)!r} does not exist: run 'vhip-roa sweep' first"
        )
    with open_for_reading(path) as f:
        try:
            return _read_result(f, path)
        # h5py raises all three for damage inside (KeyError where an object's header is bad).
        except (OSError, RuntimeError, KeyError) as error:
            raise unreadable(path, f"unreadable inside ({_hdf5_reason(error)})") from None


def _read_result(f, path: Path) -> SweepResult:
    """The :class:`SweepResult` of the open file ``f`` (read from ``path``)."""
    missing = [n for n in AXIS_NAMES if n not in f]
    lacking = [k for k in ("controllers", "g", "z_final") if k not in f.attrs]
    if missing or lacking:
        raise ResultFileError(
            f"{str(path)!r} is not a vhip_jax result file (missing "
            f"{', '.join(missing + [f'attribute {k}' for k in lacking])})"
        )
    version = int(f.attrs.get("format_version", 1))
    if version > FORMAT_VERSION:
        raise ResultFileError(
            f"{str(path)!r} was written by a newer file format (version {version}, by "
            f"vhip_jax {_text(f.attrs.get('vhip_jax_version', '?'))}; this vhip_jax reads up "
            f"to version {FORMAT_VERSION}): upgrade vhip_jax to read it"
        )
    grid = Grid({name: f[name][()] for name in AXIS_NAMES})
    attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
    group = f.get(PROGRESS_GROUP)
    progress = (
        {k: group[k][()] for k in group if isinstance(group[k], h5py.Dataset)}
        if group is not None
        else {}
    )
    names = [_text(n) for n in f.attrs["controllers"]]
    controllers = {n: _read_controller(f, path, n, progress, grid.shape) for n in names}
    closed = f.get(CLOSED_FORM_GROUP)
    datasets = (
        {k: closed[k] for k in closed if isinstance(closed[k], h5py.Dataset)}
        if closed is not None
        else {}
    )
    closed_form = LazyArrays(path, grid.shape, {k: d.name for k, d in datasets.items()})
    closed_forms = {k: _closed_form_record(k, d) for k, d in datasets.items()}
    return SweepResult(path, grid, attrs, controllers, closed_form, closed_forms, progress)
