"""The HDF5 layout contract, chunk bookkeeping and the flat-range writer."""

import h5py
import numpy as np
import pytest

from vhip_jax.config import parse_config
from vhip_jax.grid import AXIS_NAMES, flat_range_slabs, slab_shape
from vhip_jax.outcomes import Outcome
from vhip_jax.results_file import STATE_VARIABLES, read_result_file
from vhip_jax.sweep import run_sweep

CONFIG = """
[model]
g = 9.8
z_final = 1.0
[controllers]
names = ["orbital_energy", "lip"]
[grid]
x0  = { start = -0.4, stop = 0.4, num = 5 }
z0  = { value = 1.0 }
xd0 = { start = -1.0, stop = 1.0, num = 9 }
zd0 = { start = -0.1, stop = 0.1, num = 3 }
[solver]
chunk_size = 32
"""


@pytest.fixture(scope="module")
def result_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("layout") / "layout.h5"
    run_sweep(parse_config(CONFIG), path, progress=False)
    return path


def test_flat_range_slabs_cover_every_index_once():
    shape = (4, 3, 5, 2)
    for start, stop in [(0, 120), (7, 8), (3, 97), (30, 60), (59, 61), (0, 1)]:
        target = np.zeros(shape, int)
        for selection, offset, length in flat_range_slabs(start, stop, shape):
            assert np.prod(slab_shape(selection)) == length
            target[selection] += 1
        expected = np.zeros(120, int)
        expected[start:stop] = 1
        np.testing.assert_array_equal(target.ravel(), expected)


def test_layout(result_path):
    with h5py.File(result_path, "r") as f:
        for name in AXIS_NAMES:
            assert f[name].attrs["units"] and np.all(np.diff(f[name][()]) > 0) or len(f[name]) == 1
        outcome = f["orbital_energy/outcome"]
        assert outcome.dtype == np.int8 and outcome.shape == (5, 1, 9, 3)
        assert list(outcome.attrs["flag_values"]) == [int(o) for o in Outcome]
        assert outcome.attrs["flag_meanings"].split() == [o.name for o in Outcome]
        for variable in STATE_VARIABLES:
            assert f["lip"][variable].dims[2].label == "xd0"
        balanced = f["orbital_energy/balanced"][()]
        np.testing.assert_array_equal(balanced, (outcome[()] == 0).astype(np.uint8))
        assert f["closed_form/necessary_7"].dtype == np.uint8
        assert f["closed_form/orbital_energy_25"].shape == (5, 1, 9, 3)
        for key in (
            "g",
            "z_final",
            "allow_pulling",
            "config",
            "vhip_jax_version",
            "solver",
            "rtol",
            "atol",
            "t_max",
            "max_steps",
        ):
            assert key in f.attrs
        assert f.attrs["complete"]


def test_xarray_reads_named_dimensions(result_path):
    xarray = pytest.importorskip("xarray")
    with xarray.open_dataset(result_path, engine="h5netcdf", group="orbital_energy") as ds:
        assert ds["outcome"].dims == AXIS_NAMES
        assert int((ds["outcome"] == 0).sum()) == int(ds["balanced"].sum())


def test_chunk_values_land_where_the_states_are(result_path):
    result = read_result_file(result_path)
    # States moving away from the foot are decided at t = 0 as DIVERGED (x0 xd0 > 0).
    x0, _, xd0, _ = np.meshgrid(*result.grid.axes.values(), indexing="ij")
    away = x0 * xd0 > 0
    assert np.all(result.controllers["lip"]["outcome"][away] == Outcome.DIVERGED)
    assert np.all(result.controllers["lip"]["t_end"][away] == 0.0)
    solved = result.controllers["orbital_energy"]["num_steps"] > 0
    assert solved.any()
    assert np.all(result.controllers["orbital_energy"]["t_end"][solved] > 0.0)


def test_refuses_to_overwrite(result_path):
    from vhip_jax.errors import ResultFileError

    with pytest.raises(ResultFileError, match="--force"):
        run_sweep(parse_config(CONFIG), result_path, progress=False)
    with pytest.raises(ResultFileError, match="different config"):
        run_sweep(
            parse_config(CONFIG.replace("num = 9", "num = 11")),
            result_path,
            resume=True,
            progress=False,
        )
