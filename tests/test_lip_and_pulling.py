"""The LIP's exact split by the capture point, and sweeps with pulling allowed."""

import numpy as np

import vhip_jax
from helpers import G, small_config
from vhip_jax import closed_forms

GRID = {"x0": (-0.5, 0.5, 10), "z0": (0.8, 1.2, 2), "xd0": (-1.5, 1.5, 26)}


def sweep(tmp_path, names, pulling):
    path = tmp_path / "sweep.h5"
    config = small_config(names, grid=GRID, allow_pulling=pulling, solver={"chunk_size": 256})
    vhip_jax.run_sweep(config, path, progress=False)
    return vhip_jax.read_result_file(path)


def test_lip_passes_the_foot_exactly_when_ahead_of_the_capture_point(tmp_path):
    result = sweep(tmp_path, ["lip"], False)
    x0, z0, xd0, zd0 = np.meshgrid(*result.grid.axes.values(), indexing="ij")
    outcome = result.controllers["lip"]["outcome"]
    offset = closed_forms.capture_point_offset(x0, z0, xd0, G)
    toward = (x0 * xd0 < 0) & (np.abs(offset) > 1e-3)
    assert toward.sum() > 100
    passes = offset * x0 < 0  # ahead of the capture point: it overshoots
    assert np.all(outcome[toward & passes] == vhip_jax.Outcome.PASSED_FOOT)
    assert np.all(outcome[toward & ~passes] == vhip_jax.Outcome.DIVERGED)
    # The file pairs the LIP with its line (15), stored as the signed offset itself.
    form, values = result.paired_closed_form("lip")
    assert form is vhip_jax.CLOSED_FORMS["capture_point_offset"] and form.kind == "line"
    np.testing.assert_allclose(values, offset, rtol=1e-12)


def test_pulling_allowed_balances_a_superset_of_25(tmp_path):
    result = sweep(tmp_path, ["orbital_energy"], True)
    data = result.controllers["orbital_energy"]
    balanced = data["outcome"] == vhip_jax.Outcome.BALANCED
    region = result.closed_form["orbital_energy_25"].astype(bool)
    assert np.all(balanced[region])
    assert (balanced & ~region).any()  # states that need to pull ...
    assert np.all(data["min_u"][balanced & ~region] < 0)  # ... and did
    assert not (data["outcome"] == vhip_jax.Outcome.PULLED).any()
    # (25) assumes unilateral contact: with pulling allowed nothing is compared with it.
    assert data.closed_form is None and result.paired_closed_form("orbital_energy") is None
    assert vhip_jax.compare_result(result)["controllers"]["orbital_energy"]["closed_form"] is None
