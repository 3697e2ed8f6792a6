"""Writing a sweep's result file: its empty layout (:mod:`.result_layout`), made up front,
and ranges of states written into it as chunks finish."""

import h5py
import numpy as np

from vhip_jax.closed_forms import CLOSED_FORMS, REGION
from vhip_jax.controllers import Controller
from vhip_jax.core.code_digest import closed_forms_digest
from vhip_jax.core.grid import AXIS_LONG_NAMES, AXIS_NAMES, AXIS_UNITS, flat_range_slabs, slab_shape
from vhip_jax.core.outcomes import Outcome
from vhip_jax.core.result_fields import RESULT_FIELDS
from vhip_jax.core.version import package_version
from vhip_jax.sweep.result_layout import (
    CLOSED_FORM_GROUP,
    FORMAT_VERSION,
    INTEGRATED_GROUP,
    LARGE_CHUNK,
    PROGRESS_GROUP,
    REFINE_GROUP,
    REFINE_PHASES,
    REQUIRED_FIELDS,
    SECONDS_GROUP,
    SIMULATED,
)
from vhip_jax.sweep.settings_table import file_attributes


def _attach_scales(dataset, scales):
    # h5py's low-level calls: the ``dataset.dims`` proxies cost most of a file's creation.
    for dim, (name, scale) in enumerate(zip(AXIS_NAMES, scales)):
        h5py.h5ds.attach_scale(dataset.id, scale.id, dim)
        h5py.h5ds.set_label(dataset.id, dim, name.encode())


def storage_chunks(shape, target: int = 1 << 13) -> tuple[int, ...]:
    """HDF5 chunk shape of about ``target`` elements along the C-order flat index, so that
    writing a contiguous range of states touches few HDF5 chunks."""
    chunks = [1] * len(shape)
    size = 1
    for dim in reversed(range(len(shape))):
        if size * shape[dim] <= target:
            chunks[dim] = shape[dim]
            size *= shape[dim]
        else:
            chunks[dim] = max(1, target // size)
            break
    return tuple(chunks)


def _new_variable(group, name, dtype, units, long_name, fill, shape, scales, chunk=1 << 13):
    dataset = group.create_dataset(
        name,
        shape=shape,
        dtype=dtype,
        chunks=storage_chunks(shape, chunk),
        fillvalue=fill,
        compression="gzip",
        compression_opts=1,  # most of the size gain of gzip at a fraction of its time
        shuffle=True,  # byte shuffling: smaller and faster to compress on these arrays
    )
    dataset.attrs["units"] = units
    dataset.attrs["long_name"] = long_name
    _attach_scales(dataset, scales)
    return dataset


def _controller_group(f, controller: Controller, reference, config, scales):
    group = f.create_group(controller.name)
    group.attrs["description"] = controller.description
    group.attrs["reference"] = reference.path
    group.attrs["options"] = reference.options_json
    paired = controller.closed_form_for(config.allow_pulling)
    if paired is not None and CLOSED_FORMS[paired].needs_foot and config.settings.foot.is_point:
        paired = None  # a reference of a finite foot: not stored for a point foot
    group.attrs["closed_form"] = paired or ""
    group.attrs["may_pull"] = controller.may_pull
    # Read by ``compare --mirror``, so that a reader never imports the law to know it.
    group.attrs["mirror_symmetric"] = controller.mirror_symmetric
    refined = config.refine is not None
    dense = [f for f in RESULT_FIELDS if not refined or f.name in REQUIRED_FIELDS]
    chunk = LARGE_CHUNK if refined else 1 << 13
    for field in dense:
        dataset = _new_variable(
            group,
            field.name,
            field.dtype,
            field.units,
            field.long_name,
            field.fill,
            config.grid.shape,
            scales,
            chunk,
        )
        if field.name == "outcome":
            dataset.attrs["flag_values"] = np.array([int(o) for o in Outcome], "i1")
            dataset.attrs["flag_meanings"] = " ".join(o.name for o in Outcome)
            for outcome in Outcome:
                dataset.attrs[f"meaning_{outcome.name}"] = outcome.meaning


def _integrated_fields(group, config, scales) -> None:
    """The layout of a boundary-adaptive sweep's controller: the dense ``simulated`` mask
    and the fields of the integrated states, stored sparsely as resizable 1-D datasets
    (created up front: SWMR allows no new objects while the sweep writes)."""
    dataset = _new_variable(
        group,
        SIMULATED,
        "u1",
        "1",
        "1 where the state was integrated (lattice, refinement or audit), 0 where its "
        "outcome was inferred from the uniform box holding it",
        0,
        config.grid.shape,
        scales,
        LARGE_CHUNK,
    )
    dataset.attrs["flag_values"] = np.array([0, 1], "u1")
    dataset.attrs["flag_meanings"] = "inferred integrated"
    sparse = group.create_group(INTEGRATED_GROUP)
    sparse.attrs["description"] = (
        "fields of the integrated states: index is the C-order flat index into the grid "
        "(x0, z0, xd0, zd0); every other dataset holds one value per index. At inferred "
        "states the float fields read as NaN. outcome and balanced repeat the dense arrays "
        "at the integrated states, so that a reader of a running sweep has them."
    )
    for name, dtype, units, long_name in [
        ("index", "i8", "1", "C-order flat index of the integrated state"),
        *[(f.name, f.dtype, f.units, f.long_name) for f in RESULT_FIELDS],
    ]:
        column = sparse.create_dataset(
            name,
            shape=(0,),
            maxshape=(None,),
            dtype=dtype,
            chunks=(1 << 16,),
            compression="gzip",
            compression_opts=1,
            shuffle=True,
        )
        column.attrs["units"] = units
        column.attrs["long_name"] = long_name


def _refine_bookkeeping(progress, names) -> None:
    """Per controller, resizable tables of the rounds and the audit, filled as it runs."""
    group = progress.create_group(REFINE_GROUP)
    group.attrs["phases"] = list(REFINE_PHASES)
    for name in names:
        mine = group.create_group(name)
        rounds = mine.create_dataset("rounds", shape=(0, 4), maxshape=(None, 4), dtype="f8")
        rounds.attrs["columns"] = ["round", "phase code (see phases)", "states", "seconds"]
        audit = mine.create_dataset("audit", shape=(0, 2), maxshape=(None, 2), dtype="i8")
        audit.attrs["columns"] = ["audit round", "sample size"]
        mismatches = mine.create_dataset(
            "audit_mismatches", shape=(0, 4), maxshape=(None, 4), dtype="i8"
        )
        mismatches.attrs["columns"] = [
            "audit round",
            "inferred outcome code",
            "integrated outcome code",
            "states",
        ]


def create_result_file(path, config, controllers, fingerprint: str, num_chunks: int) -> None:
    """Create an empty, incomplete result file.

    Args:
        config: the :class:`vhip_jax.sweep.config.SweepConfig`.
        controllers: its resolved controllers (``config.resolve_controllers()``).
        fingerprint: what a resume must match (``config.fingerprint(executor)``).
        num_chunks: chunks per controller.
    """
    grid, settings = config.grid, config.settings
    # The newest format, so that the sweep can write in SWMR mode while others read.
    with h5py.File(path, "w", libver="latest") as f:
        scales = []
        for name in AXIS_NAMES:
            axis = f.create_dataset(name, data=grid.axes[name])
            axis.make_scale(name)
            axis.attrs["units"] = AXIS_UNITS[name]
            axis.attrs["long_name"] = AXIS_LONG_NAMES[name]
            scales.append(axis)
        for controller, reference in zip(controllers, config.controllers):
            _controller_group(f, controller, reference, config, scales)
            if config.refine is not None:
                _integrated_fields(f[controller.name], config, scales)
        closed = f.create_group(CLOSED_FORM_GROUP)
        for form in CLOSED_FORMS.values():
            if form.needs_foot and settings.foot.is_point:
                continue  # a point-foot file keeps the layout it always had
            fill = 0 if form.kind == REGION else np.nan
            dataset = _new_variable(
                closed,
                form.name,
                form.dtype,
                form.units,
                f"{form.equation}: {form.description}",
                fill,
                grid.shape,
                scales,
                1 << 13 if config.refine is None else LARGE_CHUNK,
            )
            dataset.attrs["kind"] = form.kind
            dataset.attrs["equation"] = form.equation
            dataset.attrs["description"] = form.description
        progress = f.create_group(PROGRESS_GROUP)
        names = [c.name for c in controllers]
        for name in (*names, CLOSED_FORM_GROUP):
            progress.create_dataset(name, shape=(num_chunks,), dtype="u1", fillvalue=0)
        seconds = progress.create_group(SECONDS_GROUP)
        for name in names:
            dataset = seconds.create_dataset(name, shape=(num_chunks,), dtype="f8")
            dataset.attrs["units"] = "s"
        if config.refine is not None:
            _refine_bookkeeping(progress, names)
        attrs = f.attrs
        attrs["controllers"] = names
        attrs["config"] = config.text
        attrs["resolved_config"] = fingerprint
        attrs["vhip_jax_version"] = package_version()
        attrs["format_version"] = FORMAT_VERSION
        # The closed forms are stored as this code computes them: which code, by digest.
        attrs["closed_forms_digest"] = closed_forms_digest()
        for name, value in file_attributes(config).items():
            attrs[name] = value
        attrs["complete"] = False


def write_flat_range(dataset, start: int, values: np.ndarray) -> None:
    """Write ``values`` to the C-order flat index range starting at ``start``."""
    for selection, offset, length in flat_range_slabs(start, start + len(values), dataset.shape):
        dataset[selection] = values[offset : offset + length].reshape(slab_shape(selection))
