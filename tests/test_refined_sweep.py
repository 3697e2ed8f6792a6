"""Boundary-adaptive sweeps end to end: the same map as the full sweep from a share of the
trajectories, the same file after ``kill -9`` and ``--resume`` and whatever the chunks or
devices, and an audit that finds what the lattice missed."""

import json
from pathlib import Path

import h5py
import jax
import numpy as np
import pytest

import vhip_jax
from helpers import (
    assert_integrated_states_hold_the_full_sweeps_numbers,
    config_text,
    kill_sweep_when,
    sweep_on_two_devices,
)
from vhip_jax.sweep.journal import journal_dir

ROOT = Path(__file__).resolve().parents[1]
SLICE = {"x0": (-0.5, 0.5, 61), "xd0": (-1.5, 1.5, 61)}
GRID4D = {"x0": (-0.5, 0.5, 25), "z0": (0.8, 1.2, 3), "xd0": (-1.5, 1.5, 25), "zd0": (-0.3, 0.3, 3)}
LAWS = ["orbital_energy", "clipped"]


def refined(grid, coarse=8, audit=0.01, solver=None, controllers=LAWS, rounds=3) -> str:
    text = config_text(controllers, grid=grid, solver=solver)
    return text + f"[refine]\ncoarse = {coarse}\naudit = {audit!r}\naudit_rounds = {rounds}\n"


def sweep(text: str, path, **options):
    vhip_jax.run_sweep(vhip_jax.parse_config(text), path, progress=False, **options)
    return path


def stored(path) -> dict:
    """Every dataset of the controllers and of the refinement's tables (the round table
    without its seconds), by path."""
    values = {}
    with h5py.File(path, "r") as f:
        names = [n.decode() if isinstance(n, bytes) else n for n in f.attrs["controllers"]]
        groups = [f[n] for n in names] + [f["sweep_progress/refine"]]

        def keep(name, item):
            if isinstance(item, h5py.Dataset):
                data = item[()]
                values[item.name] = data[:, :3] if item.name.endswith("/rounds") else data

        for group in groups:
            group.visititems(keep)
        for n in names:
            values[f"{n}@audit"] = np.array(f[n].attrs["refine_audit"])
    return values


def assert_same_file(a, b, *, bitwise=True):
    """Every dataset equal; with ``bitwise=False`` the floats to 1e-6 relative only. On
    these CPUs XLA contracts multiply-adds into FMAs in some lanes of a 256-lane program
    and not in others, so a trajectory's last digits depend on the lane it ran in (not so
    with ``XLA_FLAGS=--xla_cpu_max_isa=AVX``); the integers, outcomes among them, do not."""
    va, vb = stored(a), stored(b)
    assert va.keys() == vb.keys()
    for key in va:
        if bitwise or va[key].dtype.kind != "f":
            np.testing.assert_array_equal(va[key], vb[key], err_msg=key)
        else:
            np.testing.assert_allclose(va[key], vb[key], rtol=1e-6, err_msg=key)


@pytest.fixture(scope="module")
def slice_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("refined")
    full = sweep(config_text(LAWS, grid=SLICE), folder / "full.h5")
    adaptive = sweep(refined(SLICE), folder / "adaptive.h5")
    return full, adaptive


def outcomes(path, name) -> np.ndarray:
    with h5py.File(path, "r") as f:
        return f[name]["outcome"][()]


@pytest.mark.parametrize("law", LAWS)
def test_a_slice_gets_the_full_sweeps_map_from_a_share_of_it(slice_files, law):
    full, adaptive = slice_files
    np.testing.assert_array_equal(outcomes(adaptive, law), outcomes(full, law))
    with h5py.File(adaptive, "r") as f:
        simulated = f[law]["simulated"][()].astype(bool)
        assert simulated.mean() < 0.5 and f[law].attrs["refine_integrated"] == simulated.sum()
        assert f.attrs["complete"] and not journal_dir(adaptive).exists()
    assert_integrated_states_hold_the_full_sweeps_numbers(adaptive, full, law)


def test_a_4d_grid_keeps_the_balanced_set(tmp_path):
    full = sweep(config_text(LAWS, grid=GRID4D), tmp_path / "full.h5")
    adaptive = sweep(refined(GRID4D, coarse=4), tmp_path / "adaptive.h5")
    for law in LAWS:
        a, b = outcomes(adaptive, law), outcomes(full, law)
        np.testing.assert_array_equal(a == 0, b == 0, err_msg=law)
        assert (a == 0).sum() > 20
        assert (a != b).mean() <= 0.002, f"{law}: {(a != b).sum()} outcomes differ"


def test_chunk_size_and_device_count_do_not_change_the_file(slice_files, tmp_path):
    _, adaptive = slice_files  # one chunk of the whole grid
    # More states a chunk than lanes (helpers.LANES): the chunk size leaves the lane count.
    small = sweep(refined(SLICE, solver={"chunk_size": 37}), tmp_path / "small.h5")
    assert_same_file(adaptive, small, bitwise=False)
    # The test process has one device: the other count runs in a process with two.
    config_path = tmp_path / "two_devices.toml"
    config_path.write_text(refined(SLICE))
    two_devices = tmp_path / "two.h5"
    sweep_on_two_devices(config_path, two_devices)
    assert jax.local_device_count() == 1
    assert_same_file(adaptive, two_devices, bitwise=False)


def test_kill_mid_refinement_then_resume_gives_the_same_file(slice_files, tmp_path):
    _, reference = slice_files
    config_path = tmp_path / "sweep.toml"
    config_path.write_text(refined(SLICE, solver={"chunk_size": 40}))
    # The chunk size changes the last bits: the reference is swept alike first.
    expected = sweep(config_path.read_text(), tmp_path / "expected.h5")
    out = tmp_path / "killed.h5"
    journal = journal_dir(out)
    kill_sweep_when(config_path, out, lambda: any(journal.glob("*-r002-*.npz")))
    assert any(journal.glob("*-r001-*.npz"))
    with pytest.raises(vhip_jax.ResultFileError, match="force=True"):
        sweep(config_path.read_text(), out)
    sweep(config_path.read_text(), out, resume=True)
    assert_same_file(expected, out)
    assert reference != expected


ISLAND_MODULE = """
import vhip_jax


def law(state, params):
    # Always u < 0: PULLED at once, except where the state is already balanced at t = 0
    # (BALANCED comes first at one instant): a box around the fixed point.
    return -1.0 + 0.0 * state[0]


island = vhip_jax.Controller(name="island", command=law, may_pull=False, foot_guard=False)
"""
#: 41 x 41 states above the foot, around the fixed point in (z0, zd0): the balanced box
#: |z0 - zf| <= 1e-4 m, |zd0| <= 1e-3 m/s is 5 x 5 states at indices 18-22, strictly inside
#: the lattice box [16, 32]^2 (coarse 16).
ISLAND_GRID = {"x0": 0.0, "z0": (1 - 9e-4, 1 + 9e-4, 41), "xd0": 0.0, "zd0": (-9e-3, 9e-3, 41)}
ISLAND_BOX = (0, slice(18, 23), 0, slice(18, 23))
LATTICE_BOX = (0, slice(16, 33), 0, slice(16, 33))


def test_the_audit_finds_a_planted_island_and_the_file_reports_it(tmp_path, monkeypatch):
    (tmp_path / "island_law.py").write_text(ISLAND_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    names = ["island_law:island"]
    blind = sweep(refined(ISLAND_GRID, 16, 0, controllers=names), tmp_path / "blind.h5")
    assert (outcomes(blind, "island") == vhip_jax.Outcome.BALANCED).sum() == 0
    found = sweep(refined(ISLAND_GRID, 16, 0.2, controllers=names), tmp_path / "found.h5")
    outcome = outcomes(found, "island")
    balanced = outcome == vhip_jax.Outcome.BALANCED
    assert balanced.sum() == 25 and balanced[ISLAND_BOX].all()
    with h5py.File(found, "r") as f:
        audit = json.loads(f["island"].attrs["refine_audit"])
        simulated = f["island"]["simulated"][()]
        table = f["sweep_progress/refine/island/audit_mismatches"][()]
    assert audit["verdict"] == "clean" and audit["rounds"][0]["mismatches"]["PULLED->BALANCED"] > 0
    assert table[0].tolist()[:3] == [0, int(vhip_jax.Outcome.PULLED), 0] and table[0, 3] > 0
    assert simulated[LATTICE_BOX].all()  # the smallest box of the island, in full


#: Near x0 = 0, where a law reading a = xd / x is singular and the capture-point law's
#: balanced set is a band a few states wide along xd0 = -w x0, narrower than the lattice.
NEAR_ZERO = {"x0": (-0.05, 0.05, 151), "xd0": (-1.5, 1.5, 151)}
CHECKS_OFF = "closed_form_check = false\nfollow_errors = false\nmirror_check = false\n"
CHECKS_OFF += "zero_lines = false\n"


def test_near_x0_zero_the_checks_give_the_full_sweeps_map(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT / "examples"))
    laws = ["orbital_energy", "user_controllers:capture_point"]
    full = sweep(config_text(laws, grid=NEAR_ZERO), tmp_path / "full.h5")
    checked = sweep(refined(NEAR_ZERO, 16, 0.002, controllers=laws), tmp_path / "checked.h5")
    bare = refined(NEAR_ZERO, 16, 0.002, controllers=laws) + CHECKS_OFF
    bare = sweep(bare, tmp_path / "bare.h5")
    result = vhip_jax.read_result_file(checked)
    for law in ("orbital_energy", "capture_point"):
        reference = outcomes(full, law)
        np.testing.assert_array_equal(outcomes(checked, law), reference, err_msg=law)
        assert result.controller(law).integrated < 0.3 * reference.size
    # Without the checks the band is partly inferred away (and its mirror pairs differ).
    missed = outcomes(bare, "capture_point") != outcomes(full, "capture_point")
    assert missed.sum() > 0
    phases = {r["phase"] for r in result.controller("capture_point").rounds}
    assert phases & {"errors", "mirror"}
    assert "closed form" in {r["phase"] for r in result.controller("orbital_energy").rounds}
