"""The HDF5 layout contract, chunk bookkeeping and the flat-range writer."""

import json

import h5py
import numpy as np
import pytest

import vhip_jax
from helpers import FIG6_GRID, LANES, G, Z_FINAL, small_config
from vhip_jax.core.grid import AXIS_LONG_NAMES, AXIS_NAMES, flat_range_slabs, slab_shape

#: What a point-foot sweep stores: the closed forms of a finite foot are left out.
POINT_FOOT_FORMS = [f for f in vhip_jax.CLOSED_FORMS.values() if not f.needs_foot]

CONTROLLERS = ("orbital_energy", "lip")
SOLVER = {"chunk_size": 32}
GRID = {"x0": (-0.4, 0.4, 5), "xd0": (-1.0, 1.0, 9), "zd0": (-0.1, 0.1, 3)}
CONFIG = small_config(CONTROLLERS, grid=GRID, solver=SOLVER)
#: The units of the axes, part of the file's contract.
AXIS_UNITS = {"x0": "m", "z0": "m", "xd0": "m/s", "zd0": "m/s"}


@pytest.fixture(scope="module")
def result_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("layout") / "layout.h5"
    vhip_jax.run_sweep(CONFIG, path, progress=False)
    return path


@pytest.fixture(scope="module")
def fig6_path(tmp_path_factory):
    """A Fig 6 style slice: z0 and zd0 hold a single value each (the LIP's compiled program
    of ``result_path`` again)."""
    path = tmp_path_factory.mktemp("layout") / "fig6.h5"
    vhip_jax.run_sweep(small_config(["lip"], solver=SOLVER), path, progress=False)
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


def assert_axes_described(f, single=()):
    """Every axis is an increasing dimension scale with its units and long name; those in
    ``single`` hold one value."""
    for name in AXIS_NAMES:
        axis = f[name]
        assert axis.attrs["units"] == AXIS_UNITS[name], name
        assert axis.attrs["long_name"] == AXIS_LONG_NAMES[name] and axis.attrs["long_name"], name
        if name in single:
            assert axis.shape == (1,), name
        else:
            assert len(axis) > 1 and np.all(np.diff(axis[()]) > 0), name


def test_layout(result_path):
    with h5py.File(result_path, "r") as f:
        assert_axes_described(f, single=("z0",))
        outcome = f["orbital_energy/outcome"]
        assert outcome.dtype == np.int8 and outcome.shape == (5, 1, 9, 3)
        assert list(outcome.attrs["flag_values"]) == [int(o) for o in vhip_jax.Outcome]
        assert outcome.attrs["flag_meanings"].split() == [o.name for o in vhip_jax.Outcome]
        for name in CONTROLLERS:
            group = f[name]
            assert set(group) == {field.name for field in vhip_jax.RESULT_FIELDS}
            for field in vhip_jax.RESULT_FIELDS:
                dataset = group[field.name]
                where = f"{name}/{field.name}"
                assert dataset.attrs["units"] == field.units, where
                assert dataset.attrs["long_name"] == field.long_name, where
                assert dataset.dtype == np.dtype(field.dtype), where
                np.testing.assert_equal(dataset.fillvalue, field.fill, err_msg=where)
                assert [dim.label for dim in dataset.dims] == list(AXIS_NAMES), where
            controller = vhip_jax.CONTROLLERS[name]
            assert group.attrs["description"] == controller.description
            assert group.attrs["reference"] == name
            assert json.loads(group.attrs["options"]) == {}
            assert group.attrs["closed_form"] == (controller.closed_form_for(False) or "")
            assert bool(group.attrs["may_pull"]) == controller.may_pull
        balanced = f["orbital_energy/balanced"][()]
        np.testing.assert_array_equal(balanced, (outcome[()] == 0).astype(np.uint8))
        for form in POINT_FOOT_FORMS:
            dataset = f["closed_form"][form.name]
            assert dataset.shape == (5, 1, 9, 3) and dataset.dtype == np.dtype(form.dtype)
            assert dataset.attrs["kind"] == form.kind and dataset.attrs["units"] == form.units
        assert f["closed_form/necessary_7"].dtype == np.uint8
        assert f["closed_form/capture_point_offset"].dtype == np.float64  # a line's offset [m]
        for key in (
            "g",
            "z_final",
            "allow_pulling",
            "controllers",
            "config",
            "resolved_config",
            "vhip_jax_version",
            "format_version",
            "solver",
            "rtol",
            "atol",
            "t_max",
            "max_steps",
            "precision",
            "chunk_size",
            "lanes_per_device",
        ):
            assert key in f.attrs, key
        assert "batch_size" not in f.attrs  # renamed lanes_per_device
        assert (f.attrs["g"], f.attrs["z_final"]) == (G, Z_FINAL)
        assert (f.attrs["chunk_size"], f.attrs["lanes_per_device"]) == (32, LANES)
        assert f.attrs["resolved_config"] == CONFIG.fingerprint(executor="local")
        assert f.attrs["complete"]


def test_single_value_axes_keep_their_units_and_long_names(fig6_path):
    assert (FIG6_GRID["z0"], FIG6_GRID["zd0"]) == (Z_FINAL, 0.0)
    with h5py.File(fig6_path, "r") as f:
        assert_axes_described(f, single=("z0", "zd0"))
        assert (f["z0"][0], f["zd0"][0]) == (Z_FINAL, 0.0)
        assert (f["z0"].attrs["units"], f["zd0"].attrs["units"]) == ("m", "m/s")
        for field in vhip_jax.RESULT_FIELDS:
            assert f["lip"][field.name].attrs["units"] == field.units, field.name


def test_the_reader_gives_the_group_attributes(result_path):
    result = vhip_jax.read_result_file(result_path)
    assert isinstance(result, vhip_jax.SweepResult)
    assert (result.g, result.z_final) == (G, Z_FINAL)
    for name in CONTROLLERS:
        data = result.controllers[name]
        controller = vhip_jax.CONTROLLERS[name]
        assert (data.name, data.reference, data.options) == (name, name, {})
        assert data.description == controller.description
        assert data.closed_form == controller.closed_form_for(False)
        assert data.chunks_done.all() and data.seconds > 0
        assert set(data.fields) == {field.name for field in vhip_jax.RESULT_FIELDS}
        assert data["outcome"] is data.fields["outcome"]
    with pytest.raises(vhip_jax.ResultFileError, match="has no field 'nope'"):
        result.controllers["lip"]["nope"]
    with pytest.raises(vhip_jax.ResultFileError, match="'clipped' is not in"):
        result.controller("clipped")
    stored = {form.name for form in POINT_FOOT_FORMS}
    assert set(result.closed_forms) == stored == set(result.closed_form)
    assert "capture_band" not in result.closed_form  # a finite foot's reference only


def test_xarray_reads_named_dimensions(result_path):
    xarray = pytest.importorskip("xarray")
    with xarray.open_dataset(result_path, engine="h5netcdf", group="orbital_energy") as ds:
        assert ds["outcome"].dims == AXIS_NAMES
        assert int((ds["outcome"] == 0).sum()) == int(ds["balanced"].sum())


def test_chunk_values_land_where_the_states_are(result_path):
    result = vhip_jax.read_result_file(result_path)
    # States moving away from the foot are decided at t = 0 as DIVERGED (x0 xd0 > 0).
    x0, _, xd0, _ = np.meshgrid(*result.grid.axes.values(), indexing="ij")
    away = x0 * xd0 > 0
    assert np.all(result.controllers["lip"]["outcome"][away] == vhip_jax.Outcome.DIVERGED)
    assert np.all(result.controllers["lip"]["t_end"][away] == 0.0)
    solved = result.controllers["orbital_energy"]["num_steps"] > 0
    assert solved.any()
    assert np.all(result.controllers["orbital_energy"]["t_end"][solved] > 0.0)


def test_refuses_to_overwrite(result_path):
    with pytest.raises(vhip_jax.ResultFileError, match="force=True"):
        vhip_jax.run_sweep(CONFIG, result_path, progress=False)
    other = small_config(CONTROLLERS, grid={**GRID, "xd0": (-1.0, 1.0, 11)}, solver=SOLVER)
    with pytest.raises(vhip_jax.ResultFileError, match="different config"):
        vhip_jax.run_sweep(other, result_path, resume=True, progress=False)
