"""The HDF5 result file of a sweep (a contract: other tools and users' scripts read it).

Layout:
- root datasets ``x0``, ``z0``, ``xd0``, ``zd0``: 1-D increasing dimension scales with
  ``units`` and ``long_name``;
- one group per controller (``/orbital_energy``, ...) holding ``outcome`` (int8 with
  ``flag_values``/``flag_meanings``), ``balanced`` (uint8), ``min_u``, ``max_leg_force``,
  ``max_z``, ``t_end`` and ``num_steps``, each of shape ``(len(x0), len(z0), len(xd0),
  len(zd0))`` with the four scales attached;
- ``/closed_form/necessary_7`` and ``/closed_form/orbital_energy_25`` (uint8) and
  ``/closed_form/capture_point_offset`` [m], same shape;
- ``/sweep_progress/<controller>``: one uint8 per chunk, 1 once that chunk is written, and
  ``/sweep_progress/seconds/<controller>``: the compute time of each chunk [s];
- root attributes: ``g``, ``z_final``, ``allow_pulling``, ``config`` (the TOML text),
  ``resolved_config`` (every setting with defaults filled in, JSON),
  ``vhip_jax_version``, the solver settings, ``chunk_size`` and ``complete``.
"""

import dataclasses
from pathlib import Path

import h5py
import numpy as np

import vhip_jax
from vhip_jax.closed_forms import REGION_DESCRIPTIONS
from vhip_jax.controllers import get_controller
from vhip_jax.errors import ResultFileError
from vhip_jax.grid import AXIS_LONG_NAMES, AXIS_NAMES, AXIS_UNITS, Grid, flat_range_slabs, slab_shape
from vhip_jax.outcomes import Outcome

#: Per-state variables of a controller group: (dtype, units, long name).
STATE_VARIABLES = {
    "outcome": ("i1", "1", "outcome code (see flag_values and flag_meanings)"),
    "balanced": ("u1", "1", "1 where the simulated state converged (outcome == 0)"),
    "min_u": ("f8", "1/s^2", "smallest input u commanded along the trajectory"),
    "max_leg_force": ("f8", "1", "largest normalized leg force u |q| / g"),
    "max_z": ("f8", "m", "largest CoM height along the trajectory"),
    "t_end": ("f8", "s", "time at which the outcome was decided"),
    "num_steps": ("i4", "1", "solver steps, accepted and rejected"),
}

CLOSED_FORM_VARIABLES = {
    "necessary_7": ("u1", "1", "1 where (5) and (7) hold: " + REGION_DESCRIPTIONS["necessary_7"]),
    "orbital_energy_25": (
        "u1", "1", "1 where (25) holds: " + REGION_DESCRIPTIONS["orbital_energy_25"]
    ),
    "capture_point_offset": ("f8", "m", "(15) x0 + sqrt(z0 / g) xd0, zero on the LIP line"),
}

PROGRESS_GROUP = "sweep_progress"
SECONDS_GROUP = "seconds"  # inside PROGRESS_GROUP: compute time of each chunk [s]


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


def _new_variable(group, name, spec, shape, scales):
    dtype, units, long_name = spec
    chunks = storage_chunks(shape)
    fill = -1 if dtype == "i1" else 0
    dataset = group.create_dataset(
        name, shape=shape, dtype=dtype, chunks=chunks, fillvalue=fill, compression="gzip",
        compression_opts=1,  # most of the size gain of gzip at a fraction of its time
        shuffle=True,  # byte shuffling: smaller and faster to compress on these arrays
    )
    dataset.attrs["units"] = units
    dataset.attrs["long_name"] = long_name
    _attach_scales(dataset, scales)
    return dataset


def create_result_file(path, config, num_chunks: int) -> None:
    """Create an empty, incomplete result file for ``config`` (a SweepConfig)."""
    grid, settings = config.grid, config.settings
    with h5py.File(path, "w") as f:
        scales = []
        for name in AXIS_NAMES:
            axis = f.create_dataset(name, data=grid.axes[name])
            axis.make_scale(name)
            axis.attrs["units"] = AXIS_UNITS[name]
            axis.attrs["long_name"] = AXIS_LONG_NAMES[name]
            scales.append(axis)
        shape = grid.shape
        for controller_name in config.controllers:
            group = f.create_group(controller_name)
            group.attrs["description"] = get_controller(controller_name).description
            for name, spec in STATE_VARIABLES.items():
                dataset = _new_variable(group, name, spec, shape, scales)
                if name == "outcome":
                    dataset.attrs["flag_values"] = np.array([int(o) for o in Outcome], "i1")
                    dataset.attrs["flag_meanings"] = " ".join(o.name for o in Outcome)
                    for outcome in Outcome:
                        dataset.attrs[f"meaning_{outcome.name}"] = outcome.meaning
        closed = f.create_group("closed_form")
        for name, spec in CLOSED_FORM_VARIABLES.items():
            _new_variable(closed, name, spec, shape, scales)
        progress = f.create_group(PROGRESS_GROUP)
        for controller_name in (*config.controllers, "closed_form"):
            progress.create_dataset(controller_name, shape=(num_chunks,), dtype="u1", fillvalue=0)
        seconds = progress.create_group(SECONDS_GROUP)
        for controller_name in config.controllers:
            dataset = seconds.create_dataset(controller_name, shape=(num_chunks,), dtype="f8")
            dataset.attrs["units"] = "s"
        attrs = f.attrs
        attrs["g"] = config.g
        attrs["z_final"] = config.z_final
        attrs["allow_pulling"] = config.allow_pulling
        attrs["controllers"] = list(config.controllers)
        attrs["config"] = config.text
        attrs["resolved_config"] = config.fingerprint()
        attrs["vhip_jax_version"] = vhip_jax.__version__
        attrs["solver"] = settings.solver
        attrs["rtol"] = settings.rtol
        attrs["atol"] = settings.atol
        attrs["t_max"] = settings.t_max
        attrs["max_steps"] = settings.max_steps
        for key, value in settings.tolerances._asdict().items():
            attrs[f"tolerance_{key}"] = value
        attrs["chunk_size"] = config.chunk_size
        attrs["batch_size"] = config.batch_size
        attrs["complete"] = False


def write_flat_range(dataset, start: int, values: np.ndarray) -> None:
    """Write ``values`` to the C-order flat index range starting at ``start``."""
    for selection, offset, length in flat_range_slabs(start, start + len(values), dataset.shape):
        dataset[selection] = values[offset : offset + length].reshape(slab_shape(selection))


def read_flat_range(dataset, start: int, stop: int) -> np.ndarray:
    """Values at the C-order flat index range ``[start, stop)`` of ``dataset``."""
    values = np.empty(stop - start, dataset.dtype)
    for selection, offset, length in flat_range_slabs(start, stop, dataset.shape):
        values[offset : offset + length] = dataset[selection].ravel()
    return values


@dataclasses.dataclass
class SweepResult:
    """A result file read into memory.

    Attributes:
        path: where it was read from.
        grid: the grid of initial states.
        attrs: the root attributes.
        controllers: per controller, a dict of the ``STATE_VARIABLES`` arrays (4D).
        closed_form: the ``CLOSED_FORM_VARIABLES`` arrays (4D).
        progress: per controller (and ``closed_form``), the chunk done flags.
    """

    path: Path
    grid: Grid
    attrs: dict
    controllers: dict
    closed_form: dict
    progress: dict

    @property
    def complete(self) -> bool:
        return bool(self.attrs.get("complete", False))


def read_result_file(path) -> SweepResult:
    """Read a result file written by :func:`vhip_jax.sweep.run_sweep`."""
    path = Path(path)
    if not path.exists():
        raise ResultFileError(f"result file {str(path)!r} does not exist: run 'vhip-roa sweep' first")
    try:
        f = h5py.File(path, "r")
    except OSError as error:
        raise ResultFileError(f"cannot open {str(path)!r} as HDF5: {error}") from None
    with f:
        missing = [n for n in AXIS_NAMES if n not in f]
        if missing or "controllers" not in f.attrs:
            raise ResultFileError(
                f"{str(path)!r} is not a vhip_jax result file (missing {', '.join(missing) or 'attributes'})"
            )
        grid = Grid({name: f[name][()] for name in AXIS_NAMES})
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
        names = [str(n) for n in f.attrs["controllers"]]
        controllers = {n: {v: f[n][v][()] for v in STATE_VARIABLES} for n in names}
        closed = {v: f["closed_form"][v][()] for v in CLOSED_FORM_VARIABLES}
        group = f[PROGRESS_GROUP]
        progress = {k: group[k][()] for k in group if isinstance(group[k], h5py.Dataset)}
        for n in names:
            controllers[n]["attrs"] = dict(f[n].attrs)
            seconds = group.get(f"{SECONDS_GROUP}/{n}")
            controllers[n]["seconds"] = float(seconds[()].sum()) if seconds is not None else None
    return SweepResult(path, grid, attrs, controllers, closed, progress)
