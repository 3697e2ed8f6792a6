"""Simulated maps against the closed forms on a grid with zd0 != 0 and z0 != zf."""

import numpy as np
import pytest

import vhip_jax
from helpers import G, Z_FINAL, small_config
from vhip_jax.analysis.comparison import relative_boundary_distance

CONFIG = small_config(
    ["orbital_energy", "clipped"],
    grid={
        "x0": (-0.5, 0.5, 9),
        "z0": (0.8, 1.3, 2),
        "xd0": (-1.5, 1.5, 31),
        "zd0": (-0.3, 0.4, 2),
    },
    solver={"chunk_size": 256},
)


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    path = tmp_path_factory.mktemp("sweep") / "off_nominal.h5"
    vhip_jax.run_sweep(CONFIG, path, progress=False)
    return vhip_jax.read_result_file(path)


@pytest.mark.parametrize("controller", ["orbital_energy", "clipped"])
def test_disagreements_lie_within_one_percent_of_the_boundary(result, controller):
    region = vhip_jax.get_controller(controller).closed_form_for(allow_pulling=False)
    form, values = result.paired_closed_form(controller)
    assert form.name == region and form.kind == "region"
    balanced = result.controllers[controller]["balanced"].astype(bool)
    reference = values.astype(bool)
    np.testing.assert_array_equal(reference, result.closed_form[region].astype(bool))
    x0, z0, xd0, zd0 = np.meshgrid(*result.grid.axes.values(), indexing="ij")
    assert not (np.all(balanced) or not np.any(balanced))
    disagree = balanced != reference
    distance = relative_boundary_distance(
        form, x0[disagree], z0[disagree], xd0[disagree], zd0[disagree], G, Z_FINAL
    )
    print(
        f"{controller}: {int(disagree.sum())} of {disagree.size} states disagree with "
        f"{region}; largest relative xd0 distance to its boundary "
        f"{distance.max() if distance.size else 0.0:.3g}"
    )
    assert np.all(distance <= 0.01)


def test_every_state_got_an_outcome_including_x0_zero(result):
    for data in result.controllers.values():
        assert data["outcome"].min() >= 0
        assert data.computed.all()
    assert 0.0 in result.grid.axes["x0"]
    assert result.complete
