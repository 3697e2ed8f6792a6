"""Saving one simulated trajectory (``vhip-roa simulate``) as HDF5 or CSV."""

from pathlib import Path

import h5py
import numpy as np

from vhip_jax.core.errors import UsageError

#: ``r``: the centre of pressure (0 for a point foot or a law without a CoP).
COLUMNS = ("t", "x", "z", "xd", "zd", "u", "leg_force", "r")
UNITS = ("s", "m", "m", "m/s", "m/s", "1/s^2", "1", "m")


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


def write_trajectory(path, trajectory, metadata: dict) -> Path:
    """Write to ``.h5``/``.hdf5`` (one dataset per column) or ``.csv`` (header + rows)."""
    path = Path(path)
    table = trajectory_table(trajectory)
    suffix = path.suffix.lower()
    if suffix == ".csv":
        lines = [f"{k} = {v}" for k, v in metadata.items()]
        lines.append(",".join(f"{c} [{u}]" for c, u in zip(COLUMNS, UNITS)))
        np.savetxt(path, table, delimiter=",", header="\n".join(lines), comments="# ")
    elif suffix in (".h5", ".hdf5"):
        with h5py.File(path, "w") as f:
            for column, unit, values in zip(COLUMNS, UNITS, table.T):
                dataset = f.create_dataset(column, data=values)
                dataset.attrs["units"] = unit
            for key, value in metadata.items():
                f.attrs[key] = value
    else:
        raise UsageError(f"output {str(path)!r}: use a .h5, .hdf5 or .csv file name")
    return path
