"""Saving one simulated trajectory (``vhip-roa simulate``) as HDF5 or CSV."""

from pathlib import Path

import h5py
import numpy as np

from vhip_jax.core.errors import UsageError
from vhip_jax.core.output_paths import check_writable_file, writing_to

#: ``r``: the centre of pressure (0 for a point foot or a law without a CoP).
COLUMNS = ("t", "x", "z", "xd", "zd", "u", "leg_force", "r")
UNITS = ("s", "m", "m", "m/s", "m/s", "1/s^2", "1", "m")
#: The file names a trajectory is written to: CSV, or HDF5.
SUFFIXES = (".csv", ".h5", ".hdf5")


def trajectory_table(trajectory) -> np.ndarray:
    """``(K, 8)`` table with the columns of ``COLUMNS``."""
    t = np.asarray(trajectory.t)
    return np.column_stack(
        [
            t,
            np.asarray(trajectory.state),
            np.asarray(trajectory.u),
            np.asarray(trajectory.leg_force),
            np.asarray(trajectory.r),
        ]
    )


def control_metadata(settings) -> dict:
    """The metadata of a sampled law (``settings.sampled``): ``control_rate`` [Hz] and
    ``control_delay`` [samples], as a sweep's result file names them; none when the law
    acts continuously (its file keeps the keys it always had)."""
    if not settings.sampled:
        return {}
    return {"control_rate": float(settings.control_rate), "control_delay": settings.control_delay}


def write_trajectory(path, trajectory, metadata: dict) -> Path:
    """Write to ``.h5``/``.hdf5`` (one dataset per column) or ``.csv`` (header + rows).

    Raises:
        UsageError: another suffix.
        OutputPathError: ``path`` cannot be written (:func:`check_trajectory_output`).
    """
    path = check_trajectory_output(path)
    table = trajectory_table(trajectory)
    with writing_to(path):
        _write(path, table, metadata)
    return path


def check_trajectory_output(path) -> Path:
    """``path``, refused unless it is a ``.h5``, ``.hdf5`` or ``.csv`` file that can be
    written (asked before simulating, so that a bad output costs no integration).

    Raises:
        UsageError: another suffix.
        OutputPathError: ``path`` is a folder, or its folder cannot be written.
    """
    path = Path(path)
    if path.suffix.lower() not in SUFFIXES:
        raise UsageError(f"output {str(path)!r}: use a .h5, .hdf5 or .csv file name")
    return check_writable_file(path)


def _write(path: Path, table: np.ndarray, metadata: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    suffix = path.suffix.lower()
    if suffix == ".csv":
        lines = [f"{k} = {v}" for k, v in metadata.items()]
        lines.append(",".join(f"{c} [{u}]" for c, u in zip(COLUMNS, UNITS)))
        np.savetxt(path, table, delimiter=",", header="\n".join(lines), comments="# ")
    else:
        with h5py.File(path, "w") as f:
            for column, unit, values in zip(COLUMNS, UNITS, table.T):
                dataset = f.create_dataset(column, data=values)
                dataset.attrs["units"] = unit
            for key, value in metadata.items():
                f.attrs[key] = value
