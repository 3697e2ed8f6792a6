"""The closed forms of a refined file, computed on boxes of the grid (its axes broadcast)
rather than on lists of states: the same numbers to the last bit."""

import numpy as np
import pytest

from vhip_jax.core.foot import Foot
from vhip_jax.core.grid import Grid
from vhip_jax.sweep.store import closed_form_block, closed_form_chunk

G, Z_FINAL = 9.8, 1.0


@pytest.mark.parametrize("foot", [Foot(), Foot(heel=0.03, toe=0.05)])
def test_a_box_of_the_grid_has_the_closed_forms_of_its_states(foot):
    axes = {
        "x0": np.linspace(-0.5, 0.5, 13),  # x0 = 0 on the grid: the ratio forms' limit
        "z0": np.linspace(0.8, 1.2, 3),
        "xd0": np.linspace(-1.5, 1.5, 11),
        "zd0": np.array([-0.3, 0.0, 0.3]),
    }
    grid = Grid(axes)
    box = (slice(2, 11), slice(0, 3), slice(1, 11), slice(1, 3))
    block = closed_form_block(grid, box, G, Z_FINAL, foot)
    shape = tuple(s.stop - s.start for s in box)
    indices = np.ravel_multi_index(
        np.indices(shape).reshape(4, -1) + np.array([[s.start] for s in box]), grid.shape
    )
    listed = closed_form_chunk(grid.states_at(indices), G, Z_FINAL, foot)
    assert set(block) == set(listed) and len(block) == (3 if foot.is_point else 7)
    for name, values in block.items():
        assert values.shape == shape and values.dtype == listed[name].dtype
        np.testing.assert_array_equal(values.ravel(), listed[name], err_msg=name)
    assert 0 < block["orbital_energy_25"].sum() < block["orbital_energy_25"].size  # both kinds
