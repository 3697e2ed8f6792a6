"""float32 is an option: the same outcomes as float64 away from the boundary."""

import numpy as np

import vhip_jax
from helpers import LANES, G, Z_FINAL, small_config
from vhip_jax.analysis.comparison import relative_boundary_distance

GRID = {"x0": (-0.5, 0.5, 11), "xd0": (-1.5, 1.5, 15)}


def test_float32_matches_float64_away_from_the_boundary():
    results = {}
    for precision in ("float64", "float32"):
        config = small_config(["clipped"], grid=GRID, solver={"precision": precision})
        states = config.grid.states(0, config.grid.size)
        results[precision] = vhip_jax.simulate_states(
            states,
            G,
            Z_FINAL,
            controller="clipped",
            settings=config.settings,
            lanes_per_device=LANES,
        )
    assert results["float32"]["min_u"].dtype == np.float32
    assert results["float64"]["min_u"].dtype == np.float64  # without jax_enable_x64 on
    differ = results["float64"]["outcome"] != results["float32"]["outcome"]
    x0, z0, xd0, zd0 = states[differ].T
    form = vhip_jax.CLOSED_FORMS[vhip_jax.get_controller("clipped").closed_form_for(False)]
    assert form.name == "necessary_7"
    distance = relative_boundary_distance(form, x0, z0, xd0, zd0, G, Z_FINAL)
    assert np.all(distance < 0.01), distance
    assert (results["float64"]["outcome"] == 0).sum() > 20
