"""Two result files, or two controllers of one file, compared with each other; a result
file as an xarray Dataset, its outcome names and its outcome plot."""

import json

import numpy as np
import pytest

import vhip_jax
from helpers import config_text
from vhip_jax.cli import main

GRID = {"x0": (-0.5, 0.5, 9), "xd0": (-1.5, 1.5, 11)}
#: States of the first x0 values whose lip outcome ``partial`` marks not computed.
MISSING_X0 = 3


@pytest.fixture(scope="module")
def earth_and_moon(tmp_path_factory):
    folder = tmp_path_factory.mktemp("pair")
    paths = []
    for name, g in (("earth", 9.8), ("moon", 1.62)):
        config = vhip_jax.parse_config(config_text(grid=GRID, g=g))
        paths.append(vhip_jax.run_sweep(config, folder / f"{name}.h5", progress=False))
    return paths


@pytest.fixture(scope="module")
def partial(earth_and_moon, tmp_path_factory):
    """The Earth file with the lip's first ``MISSING_X0`` x0 rows not computed."""
    import h5py

    copy = tmp_path_factory.mktemp("partial") / "partial.h5"
    copy.write_bytes(earth_and_moon[0].read_bytes())
    with h5py.File(copy, "r+") as f:
        codes = f["lip"]["outcome"][()]
        codes[:MISSING_X0] = -1
        f["lip"]["outcome"][()] = codes
    return copy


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


def test_two_controllers_of_one_file_compared_state_by_state(earth_and_moon, capsys):
    path = earth_and_moon[0]
    assert main(["compare", str(path), "--controllers", "clipped", "orbital_energy", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    result = vhip_jax.read_result_file(path)
    first, second = result.controller("clipped"), result.controller("orbital_energy")
    codes_a, codes_b = first["outcome"].ravel(), second["outcome"].ravel()
    assert report["file"] == str(path) and report["grid_shape"] == list(result.grid.shape)
    assert (report["controller_a"], report["controller_b"]) == ("clipped", "orbital_energy")
    assert report["states"] == report["computed_in_both"] == codes_a.size
    assert report["changed"] == int(np.sum(codes_a != codes_b)) > 0
    assert sum(sum(row.values()) for row in report["transitions"].values()) == codes_a.size
    for name_a, row in report["transitions"].items():
        for name_b, count in row.items():
            expected = np.sum(
                (codes_a == vhip_jax.Outcome[name_a]) & (codes_b == vhip_jax.Outcome[name_b])
            )
            assert count == expected, (name_a, name_b)
    assert "PULLED" in report["transitions"]["BALANCED"]  # clipped balances where OE pulls
    balanced_a = first["balanced"].astype(bool).ravel()
    balanced_b = second["balanced"].astype(bool).ravel()
    assert report["balanced_a"] == int(balanced_a.sum()) == int(np.sum(codes_a == 0))
    assert report["balanced_b"] == int(balanced_b.sum())
    iou = np.sum(balanced_a & balanced_b) / np.sum(balanced_a | balanced_b)
    assert 0 <= report["iou"] <= 1 and report["iou"] == pytest.approx(iou, rel=1e-12)

    assert main(["compare", str(path), "--controllers", "clipped", "orbital_energy"]) == 0
    text = capsys.readouterr().out
    assert f"| clipped vs orbital_energy | {report['changed']} | {report['balanced_a']} |" in text
    assert "clipped vs orbital_energy: states by outcome under A (rows) and under B" in text


def test_controller_comparison_counts_states_not_computed(partial, capsys):
    assert main(["compare", str(partial), "--controllers", "clipped", "lip", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    result = vhip_jax.read_result_file(partial)
    lip = result.controller("lip")
    missing = MISSING_X0 * int(np.prod(result.grid.shape[1:]))
    assert report["computed_in_both"] == report["states"] - missing
    assert sum(row.get("NOT_COMPUTED", 0) for row in report["transitions"].values()) == missing
    assert "NOT_COMPUTED" not in report["transitions"]  # clipped is complete
    assert report["balanced_b"] == int(np.sum(lip["balanced"].astype(bool) & lip.computed))


def test_controller_comparison_errors_are_one_line(earth_and_moon, capsys):
    a, b = (str(path) for path in earth_and_moon)
    cases = [
        ([a, "--controllers", "clipped", "mine"], "controller 'mine' is not in"),
        ([a, "--controllers", "clipped"], "--controllers takes two controller names, got 1"),
        ([a, "--controllers", "clipped", "lip", "orbital_energy"], "names, got 3"),
        ([a, "--controllers"], "two controller names, got 0"),
        ([a, b, "--controllers", "clipped", "lip"], "give one file, not 2"),
        ([a, "--controllers", "lip", "lip"], "'lip' compared with itself"),
    ]
    for argv, message in cases:
        assert main(["compare", *argv]) == 2, argv
        error = capsys.readouterr().err.strip()
        assert len(error.splitlines()) == 1 and message in error, (argv, error)
    assert main(["compare", a, "--controllers", "clipped", "mine"]) == 2
    assert "it holds: orbital_energy, clipped, lip" in capsys.readouterr().err


def test_open_result_keeps_the_flag_table_and_names_the_outcomes(earth_and_moon, tmp_path):
    pytest.importorskip("xarray")
    import h5py

    path = earth_and_moon[0]
    data = vhip_jax.open_result(path)
    attrs = data["outcome"].attrs
    assert list(attrs["flag_values"]) == [int(o) for o in vhip_jax.Outcome]
    assert attrs["flag_meanings"].split() == [o.name for o in vhip_jax.Outcome]
    names = vhip_jax.outcome_names(data["outcome"])
    assert names.dims == data["outcome"].dims and names.name == "outcome_name"
    # The dataset saves as netCDF with its flag table (booleans stored as 0 or 1).
    data.to_netcdf(tmp_path / "saved.nc", engine="h5netcdf")
    import xarray

    with xarray.open_dataset(tmp_path / "saved.nc", engine="h5netcdf") as saved:
        assert saved["outcome"].attrs["flag_meanings"] == attrs["flag_meanings"]
    codes = vhip_jax.read_result_file(path).controller("clipped")["outcome"]
    expected = np.vectorize(lambda code: vhip_jax.Outcome(code).name)(codes)
    np.testing.assert_array_equal(names.sel(controller="clipped").values, expected)
    picked = vhip_jax.outcome_names(data["outcome"].sel(controller="lip", z0=1.0, zd0=0.0))
    assert picked.shape == (9, 11) and set(picked.values.ravel()) <= {
        o.name for o in vhip_jax.Outcome
    }

    # Another version's numbering (clipped only) and a file with no flag table (as the
    # oldest files are) open with the same outcomes, decoded by each group's own table.
    renumbered, untabled = tmp_path / "renumbered.h5", tmp_path / "untabled.h5"
    for copy in (renumbered, untabled):
        copy.write_bytes(path.read_bytes())
    with h5py.File(renumbered, "r+") as f:
        outcome = f["clipped"]["outcome"]
        outcome[()] = np.where(outcome[()] >= 0, 20 - outcome[()], outcome[()])
        outcome.attrs["flag_values"] = np.array([20 - int(o) for o in vhip_jax.Outcome], "i1")
    with h5py.File(untabled, "r+") as f:
        for name in ("orbital_energy", "clipped", "lip"):
            del f[name]["outcome"].attrs["flag_values"], f[name]["outcome"].attrs["flag_meanings"]
    for copy in (renumbered, untabled):
        other = vhip_jax.open_result(copy)
        assert other["outcome"].attrs["flag_meanings"] == attrs["flag_meanings"]
        np.testing.assert_array_equal(other["outcome"].values, data["outcome"].values)
        np.testing.assert_array_equal(vhip_jax.outcome_names(other["outcome"]).values, names.values)
    with pytest.raises(vhip_jax.UsageError, match="no flag_values"):
        vhip_jax.outcome_names(data["min_u"])


def test_outcome_names_of_states_not_computed(partial):
    pytest.importorskip("xarray")
    names = vhip_jax.outcome_names(vhip_jax.open_result(partial)["outcome"])
    assert np.all(names.sel(controller="lip").values[:MISSING_X0] == "NOT_COMPUTED")
    assert not np.any(names.sel(controller="lip").values[MISSING_X0:] == "NOT_COMPUTED")


def test_plot_outcomes_names_the_outcomes_on_the_colour_bar(partial):
    pytest.importorskip("xarray")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import to_rgba

    from vhip_jax.plotting.outcome_colors import OUTCOME_COLORS_BY_NAME

    data = vhip_jax.open_result(partial)
    plane = data["outcome"].sel(controller="clipped", z0=1.0, zd0=0.0)
    present = set(vhip_jax.outcome_names(plane).values.ravel())
    order = [o.name for o in vhip_jax.Outcome if o.name in present]
    mesh = vhip_jax.plot_outcomes(plane)
    mesh.figure.canvas.draw()
    assert [t.get_text() for t in mesh.colorbar.ax.get_yticklabels()] == order
    xlabel = mesh.axes.get_xlabel().replace("\n", " ")  # xarray wraps long labels
    assert xlabel.startswith(data["x0"].attrs["long_name"])  # x0 horizontal
    colors = [mesh.cmap(mesh.norm(index)) for index in range(len(order))]
    assert colors == [to_rgba(OUTCOME_COLORS_BY_NAME[name]) for name in order]
    plt.close(mesh.figure)

    # One colour bar for a facet grid of controllers, NOT_COMPUTED (the lip's) included.
    grid = vhip_jax.plot_outcomes(data["outcome"].sel(z0=1.0, zd0=0.0), col="controller")
    grid.fig.canvas.draw()
    labels = [t.get_text() for t in grid.cbar.ax.get_yticklabels()]
    present = set(vhip_jax.outcome_names(data["outcome"]).values.ravel())
    assert labels[0] == "NOT_COMPUTED" and set(labels) == present
    plt.close(grid.fig)

    # A line: the names on the y axis.
    lines = vhip_jax.plot_outcomes(plane.sel(x0=0.25))
    labels = [t.get_text() for t in lines[0].axes.get_yticklabels()]
    assert set(labels) == set(vhip_jax.outcome_names(plane.sel(x0=0.25)).values)
    plt.close(lines[0].figure)
    # The grid's single z0 and zd0 need no selection; three dimensions of several values do.
    squeezed = vhip_jax.plot_outcomes(data["outcome"].sel(controller="clipped"))
    assert squeezed.axes.get_title() == mesh.axes.get_title()
    plt.close(squeezed.figure)
    with pytest.raises(vhip_jax.UsageError, match="1D or 2D selections"):
        vhip_jax.plot_outcomes(data["outcome"].sel(z0=1.0, zd0=0.0))
