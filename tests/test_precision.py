"""float32 is an option: the same outcomes as float64 away from the boundary."""

import numpy as np

from vhip_jax.batch_runner import simulate_states
from vhip_jax.comparison import relative_boundary_distance
from vhip_jax.config import parse_config

CONFIG = """
[model]
g = 9.8
z_final = 1.0
[controllers]
names = ["clipped"]
[grid]
x0  = { start = -0.5, stop = 0.5, num = 11 }
z0  = { value = 1.0 }
xd0 = { start = -1.5, stop = 1.5, num = 15 }
zd0 = { value = 0.0 }
"""


def test_float32_matches_float64_away_from_the_boundary():
    results = {}
    for precision in ("float64", "float32"):
        config = parse_config(CONFIG + f'[solver]\nprecision = "{precision}"\n')
        states = config.grid.states(0, config.grid.size)
        results[precision] = simulate_states(
            states, 9.8, 1.0, controller_name="clipped", settings=config.settings, batch_size=64
        )
    assert results["float32"].min_u.dtype == np.float32
    differ = results["float64"].outcome != results["float32"].outcome
    x0, z0, xd0, zd0 = states[differ].T
    distance = relative_boundary_distance("necessary_7", x0, z0, xd0, zd0, 9.8, 1.0)
    assert np.all(distance < 0.01), distance
    assert (results["float64"].outcome == 0).sum() > 20
