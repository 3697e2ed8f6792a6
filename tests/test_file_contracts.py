"""What a result file promises: fingerprints that refuse mixed roundings, clear errors for
damaged or foreign files, and registries that fail with the package's error class."""

import h5py
import numpy as np
import pytest

import vhip_jax
from helpers import config_text, small_config
from vhip_jax.cli import main

CONTROLLERS = ("orbital_energy", "lip")
GRID = {"x0": (-0.4, 0.4, 9), "xd0": (-1.2, 1.2, 9)}


def config(**solver):
    """The contracts' sweep; ``solver`` keys replace its ``[solver]`` ones."""
    return small_config(
        CONTROLLERS, grid=GRID, solver={"chunk_size": 32, "lanes_per_device": 8, **solver}
    )


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    path = tmp_path_factory.mktemp("contracts") / "small.h5"
    vhip_jax.run_sweep(config(), path, progress=False)
    return path


def test_fingerprint_holds_lane_count_and_executor():
    eight, sixteen = config(), config(lanes_per_device=16)
    assert eight.fingerprint() != sixteen.fingerprint()
    assert eight.fingerprint() == eight.fingerprint("local") != eight.fingerprint("dask")
    with pytest.raises(ValueError, match="executor"):
        eight.fingerprint("threads")


def test_resume_with_another_lane_count_is_refused(tmp_path):
    path = tmp_path / "out.h5"
    vhip_jax.run_sweep(config(), path, progress=False)
    other = config(lanes_per_device=16)
    with pytest.raises(vhip_jax.ResultFileError, match=r"\[solver\] lanes_per_device: 8 -> 16"):
        vhip_jax.run_sweep(other, path, resume=True, progress=False)


def test_batch_size_is_refused_with_its_new_name():
    with pytest.raises(vhip_jax.ConfigError, match="renamed lanes_per_device"):
        vhip_jax.parse_config(config_text(CONTROLLERS, grid=GRID, solver={"batch_size": 8}))


def test_registries_raise_the_packages_error():
    with pytest.raises(vhip_jax.UnknownNameError, match="built-in controllers: orbital_energy"):
        vhip_jax.get_controller("orbital_energie")
    with pytest.raises(vhip_jax.UnknownNameError, match="known closed forms"):
        vhip_jax.get_closed_form("orbital_energy_26")
    with pytest.raises(vhip_jax.UnknownNameError):
        vhip_jax.Controller(name="x", command=abs, closed_form="no_such_form")
    assert issubclass(vhip_jax.UnknownNameError, vhip_jax.VhipError)


def test_the_file_records_each_controllers_pairing_and_every_closed_form(swept):
    with h5py.File(swept, "r") as f:
        assert f["orbital_energy"].attrs["closed_form"] == "orbital_energy_25"
        assert f["lip"].attrs["closed_form"] == "capture_point_offset"
        for form in vhip_jax.CLOSED_FORMS.values():
            if form.needs_foot:  # a finite foot's reference: not in a point-foot file
                assert form.name not in f["closed_form"]
                continue
            assert f["closed_form"][form.name].attrs["kind"] == form.kind
            assert f["closed_form"][form.name].attrs["units"] == form.units
        outcome = f["orbital_energy"]["outcome"]
        assert outcome.fillvalue == -1
        assert np.isnan(f["orbital_energy"]["min_u"].fillvalue)


def edited_copy(swept, tmp_path, edit):
    path = tmp_path / "edited.h5"
    path.write_bytes(swept.read_bytes())
    with h5py.File(path, "r+") as f:
        edit(f)
    return path


def test_a_file_lacking_a_paired_closed_form_gets_a_clear_error(swept, tmp_path, capsys):
    path = edited_copy(swept, tmp_path, lambda f: f["closed_form"].pop("orbital_energy_25"))
    assert main(["compare", str(path)]) == 2
    error = capsys.readouterr().err
    assert len(error.strip().splitlines()) == 1
    assert "compared with closed form 'orbital_energy_25', which the file lacks" in error


def test_a_file_lacking_outcomes_gets_a_clear_error(swept, tmp_path):
    path = edited_copy(swept, tmp_path, lambda f: f["lip"].pop("outcome"))
    with pytest.raises(vhip_jax.ResultFileError, match="'lip' lacks outcome"):
        vhip_jax.read_result_file(path)


def test_an_unknown_closed_form_in_a_file_is_read_from_its_attributes(swept, tmp_path):
    def add(f):
        dataset = f["closed_form"].create_dataset("mine_99", data=f["closed_form"]["necessary_7"])
        dataset.attrs["kind"] = "region"
        dataset.attrs["equation"] = "(99)"
        dataset.attrs["description"] = "a condition of my own"
        f["orbital_energy"].attrs["closed_form"] = "mine_99"

    result = vhip_jax.read_result_file(edited_copy(swept, tmp_path, add))
    form = result.closed_forms["mine_99"]
    assert form.equation == "(99)" and form.kind == "region" and form.ratio_threshold is None
    entry = vhip_jax.compare_result(result)["controllers"]["orbital_energy"]
    assert entry["closed_form"] == "mine_99" and "agreement" in entry
    # (7) is larger than (25): the states between the two disagree, with no distance to
    # a boundary the file's closed form has no ratio threshold for.
    assert entry["disagreements"] > 0 and entry["agreement"] < 1
    assert entry["boundary_distance"] == {"max": None, "median": None}


def test_a_controller_the_registry_does_not_know_is_read(swept, tmp_path):
    def rename(f):
        f.move("lip", "their_lip")
        f.attrs["controllers"] = ["orbital_energy", "their_lip"]

    result = vhip_jax.read_result_file(edited_copy(swept, tmp_path, rename))
    assert result.controller("their_lip").closed_form == "capture_point_offset"
    with pytest.raises(vhip_jax.ResultFileError, match="holds: orbital_energy, their_lip"):
        result.controller("lip")
