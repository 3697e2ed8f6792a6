"""Digital control (``[controllers] rate``, ``delay``) through the machinery built for
continuous sweeps: a boundary-adaptive sweep (``[refine]``) of a sampled law gets the full
sampled sweep's map from a share of its trajectories and records its control timing, and
``info`` and ``compare`` read that file (docs/digital.md: "Boundary-adaptive sweeps
(``[refine]``), Dask and every reader work as for continuous control"; the Dask half is in
tests/test_dask.py, beside its cluster)."""

import json

import h5py
import numpy as np
import pytest

import vhip_jax
from helpers import assert_integrated_states_hold_the_full_sweeps_numbers, config_text
from vhip_jax.cli import main

LAWS = ["orbital_energy", "clipped"]
#: 100 Hz, one sample (10 ms) late: orbital energy keeps about a third of (25) there
#: (docs/digital.md), so the sampled map's boundary is not the continuous one and the
#: refinement's closed-form check disagrees with many inferred states.
RATE, DELAY = 100.0, 1
#: The Fig 6 slice of tests/test_refined_sweep.py: 61 x 61 states, a lattice of every 8th
#: (coarse = 8) has boxes wide enough that refinement infers most of the plane.
SLICE = {"x0": (-0.5, 0.5, 61), "xd0": (-1.5, 1.5, 61)}
STATES = 61 * 61


def sampled(text: str, rate=RATE, delay=DELAY) -> str:
    return text.replace("[controllers]\n", f"[controllers]\nrate = {rate!r}\ndelay = {delay}\n", 1)


def full_text() -> str:
    return sampled(config_text(LAWS, grid=SLICE))


def refined_text(coarse=8, audit=0.01, rounds=3) -> str:
    refine = f"[refine]\ncoarse = {coarse}\naudit = {audit!r}\naudit_rounds = {rounds}\n"
    return full_text() + refine


def sweep(text: str, path):
    vhip_jax.run_sweep(vhip_jax.parse_config(text), path, progress=False)
    return path


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sampled_refined")
    return sweep(full_text(), folder / "full.h5"), sweep(refined_text(), folder / "refined.h5")


@pytest.mark.parametrize("law", LAWS)
def test_a_refined_sampled_sweep_gets_the_full_sampled_map_from_a_share(files, law):
    # The property of tests/test_refined_sweep.py's slice: every state's outcome, not only
    # the balanced set (that weaker one is for its 4D grid, whose short axes leave boxes
    # thin features can hide in).
    full, adaptive = files
    a, b = vhip_jax.read_result_file(adaptive), vhip_jax.read_result_file(full)
    data, reference = a.controller(law), b.controller(law)
    np.testing.assert_array_equal(data["outcome"], reference["outcome"])
    np.testing.assert_array_equal(data["balanced"], reference["balanced"])
    # Not a trivial map: both balanced and failing states, and a boundary to refine.
    assert 0 < reference["balanced"].sum() < STATES
    # About 52 % of the plane here, against under 50 % for the continuous laws in
    # tests/test_refined_sweep.py: the closed-form check integrates every inferred state that
    # disagrees with (25) or (7), the continuous laws' regions, and under sampling those
    # are all the states lost to sampling (about 10 % of this plane).
    simulated = data.simulated
    assert data.integrated == simulated.sum() < 0.6 * STATES
    assert_integrated_states_hold_the_full_sweeps_numbers(adaptive, full, law)


def test_the_refined_sampled_file_records_its_control_timing(files):
    full, adaptive = files
    for path in (full, adaptive):
        result = vhip_jax.read_result_file(path)
        assert result.complete
        assert result.control == (RATE, DELAY) and not result.control.continuous
        with h5py.File(path, "r") as f:
            assert (f.attrs["control_rate"], f.attrs["control_delay"]) == (RATE, DELAY)
    assert vhip_jax.read_result_file(adaptive).refined


CONTROL_LINE = "control: sampled at 100 Hz (10 ms), delay 1 sample (10 ms)"


def test_info_and_compare_read_the_refined_sampled_file(files, capsys):
    full, adaptive = files
    assert main(["info", str(adaptive)]) == 0
    text = capsys.readouterr().out
    assert text.count(CONTROL_LINE) == 1 and "boundary-adaptive ([refine]" in text
    assert main(["compare", str(adaptive), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert (report["control_rate"], report["control_delay"]) == (RATE, DELAY)
    assert report["refined"] and report["complete"]
    for entry in report["controllers"].values():
        assert entry["inferred"] > 0 and sum(entry["outcome_counts"].values()) == STATES
        # The closed forms are the continuous laws': the states of (25) and (7) the sampled
        # laws lose are explained by sampling (the inferred ones have no trajectory).
        assert entry["disagreements_explained"]["sampled"] > 0
    assert main(["compare", str(adaptive)]) == 0
    assert "lost to sampling" in capsys.readouterr().out
    # Refined against full: no state changed, the inferred states counted.
    assert main(["compare", str(adaptive), str(full), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    for entry in report["controllers"].values():
        assert entry["changed"] == 0 and entry["inferred_a"] > 0 and entry["inferred_b"] == 0
