"""Two result files compared with each other, and a result file as an xarray Dataset."""

import json

import numpy as np
import pytest

import vhip_jax
from helpers import config_text
from vhip_jax.cli import main

GRID = {"x0": (-0.5, 0.5, 9), "xd0": (-1.5, 1.5, 11)}


@pytest.fixture(scope="module")
def earth_and_moon(tmp_path_factory):
    folder = tmp_path_factory.mktemp("pair")
    paths = []
    for name, g in (("earth", 9.8), ("moon", 1.62)):
        config = vhip_jax.parse_config(config_text(grid=GRID, g=g))
        paths.append(vhip_jax.run_sweep(config, folder / f"{name}.h5", progress=False))
    return paths


def test_two_files_compared_state_by_state(earth_and_moon, capsys):
    a, b = earth_and_moon
    assert main(["compare", str(a), str(b), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    first, second = vhip_jax.read_result_file(a), vhip_jax.read_result_file(b)
    assert report["only_in_a"] == report["only_in_b"] == []
    for name, entry in report["controllers"].items():
        codes_a = first.controller(name)["outcome"].ravel()
        codes_b = second.controller(name)["outcome"].ravel()
        assert entry["changed"] == int(np.sum(codes_a != codes_b))
        for name_a, row in entry["transitions"].items():
            for name_b, count in row.items():
                expected = np.sum(
                    (codes_a == vhip_jax.Outcome[name_a]) & (codes_b == vhip_jax.Outcome[name_b])
                )
                assert count == expected, (name, name_a, name_b)
        assert sum(sum(row.values()) for row in entry["transitions"].values()) == codes_a.size
        assert entry["balanced_a"] == int(np.sum(codes_a == 0))
        assert entry["balanced_b"] == int(np.sum(codes_b == 0))
    assert report["controllers"]["clipped"]["changed"] > 0  # the Moon's region differs
    assert main(["compare", str(a), str(b)]) == 0
    assert "clipped: states by outcome in A (rows) and in B (columns)" in capsys.readouterr().out


def test_files_of_different_grids_are_refused_in_one_line(earth_and_moon, tmp_path, capsys):
    other = vhip_jax.parse_config(config_text(grid={**GRID, "x0": (-0.5, 0.5, 7)}))
    path = vhip_jax.run_sweep(other, tmp_path / "other.h5", progress=False)
    assert main(["compare", str(earth_and_moon[0]), str(path)]) == 2
    error = capsys.readouterr().err.strip()
    assert len(error.splitlines()) == 1 and "different x0 grids" in error


def test_outcomes_are_matched_by_name_from_each_files_table(earth_and_moon, tmp_path):
    import h5py

    # A file whose table numbers the outcomes otherwise (as another version might).
    copy = tmp_path / "renumbered.h5"
    copy.write_bytes(earth_and_moon[0].read_bytes())
    with h5py.File(copy, "r+") as f:
        outcome = f["clipped"]["outcome"]
        codes = outcome[()]
        outcome[()] = np.where(codes >= 0, 20 - codes, codes)
        outcome.attrs["flag_values"] = np.array([20 - int(o) for o in vhip_jax.Outcome], "i1")
    from vhip_jax.analysis.file_comparison import compare_files

    report = compare_files(
        vhip_jax.read_result_file(earth_and_moon[0]), vhip_jax.read_result_file(copy)
    )
    assert report["controllers"]["clipped"]["changed"] == 0


def test_open_result_gives_a_dataset_with_coordinates(earth_and_moon):
    pytest.importorskip("xarray")
    path = earth_and_moon[0]
    data = vhip_jax.open_result(path)
    result = vhip_jax.read_result_file(path)
    assert data["x0"].attrs["units"] == "m" and data["xd0"].attrs["units"] == "m/s"
    assert list(data["controller"].values) == list(result.controllers)
    z0, zd0 = result.grid.axes["z0"][0], result.grid.axes["zd0"][0]
    picked = data["min_u"].sel(controller="clipped", z0=z0, zd0=zd0)
    np.testing.assert_array_equal(picked.values, result.controller("clipped")["min_u"][:, 0, :, 0])
    np.testing.assert_array_equal(
        data["orbital_energy_25"].sel(x0=0.25, z0=z0, zd0=zd0).values,
        result.closed_form["orbital_energy_25"][6, 0, :, 0],
    )
    assert data.attrs["g"] == 9.8 and data["outcome"].attrs["units"] == "1"
