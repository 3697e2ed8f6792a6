"""Simulated maps against the closed forms on a grid with zd0 != 0 and z0 != zf."""

import numpy as np
import pytest

from vhip_jax.comparison import closed_form_name, relative_boundary_distance
from vhip_jax.config import parse_config
from vhip_jax.results_file import read_result_file
from vhip_jax.sweep import run_sweep

CONFIG = """
[model]
g = 9.8
z_final = 1.0
[controllers]
names = ["orbital_energy", "clipped"]
[grid]
x0  = { start = -0.5, stop = 0.5, num = 9 }
z0  = { start = 0.8, stop = 1.3, num = 2 }
xd0 = { start = -1.5, stop = 1.5, num = 31 }
zd0 = { start = -0.3, stop = 0.4, num = 2 }
[solver]
chunk_size = 256
"""


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    path = tmp_path_factory.mktemp("sweep") / "off_nominal.h5"
    run_sweep(parse_config(CONFIG), path, progress=False)
    return read_result_file(path)


@pytest.mark.parametrize("controller", ["orbital_energy", "clipped"])
def test_disagreements_lie_within_one_percent_of_the_boundary(result, controller):
    region = closed_form_name(controller, allow_pulling=False)
    balanced = result.controllers[controller]["balanced"].astype(bool)
    reference = result.closed_form[region].astype(bool)
    x0, z0, xd0, zd0 = np.meshgrid(*result.grid.axes.values(), indexing="ij")
    assert not (np.all(balanced) or not np.any(balanced))
    disagree = balanced != reference
    distance = relative_boundary_distance(
        region, x0[disagree], z0[disagree], xd0[disagree], zd0[disagree], 9.8, 1.0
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
    assert 0.0 in result.grid.axes["x0"]
    assert result.complete
