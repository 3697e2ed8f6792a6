"""The LIP's exact split by the capture point, and sweeps with pulling allowed."""

import numpy as np

from vhip_jax import closed_forms
from vhip_jax.comparison import compare_result
from vhip_jax.config import parse_config
from vhip_jax.outcomes import Outcome
from vhip_jax.results_file import read_result_file
from vhip_jax.sweep import run_sweep

CONFIG = """
[model]
g = 9.8
z_final = 1.0
[controllers]
names = [{names}]
allow_pulling = {pulling}
[grid]
x0  = {{ start = -0.5, stop = 0.5, num = 10 }}
z0  = {{ start = 0.8, stop = 1.2, num = 2 }}
xd0 = {{ start = -1.5, stop = 1.5, num = 26 }}
zd0 = {{ value = 0.0 }}
[solver]
chunk_size = 256
"""


def sweep(tmp_path, names, pulling):
    path = tmp_path / "sweep.h5"
    run_sweep(parse_config(CONFIG.format(names=names, pulling=pulling)), path, progress=False)
    return read_result_file(path)


def test_lip_passes_the_foot_exactly_when_ahead_of_the_capture_point(tmp_path):
    result = sweep(tmp_path, '"lip"', "false")
    x0, z0, xd0, zd0 = np.meshgrid(*result.grid.axes.values(), indexing="ij")
    outcome = result.controllers["lip"]["outcome"]
    offset = closed_forms.capture_point_offset(x0, z0, xd0, 9.8)
    toward = (x0 * xd0 < 0) & (np.abs(offset) > 1e-3)
    assert toward.sum() > 100
    passes = offset * x0 < 0  # ahead of the capture point: it overshoots
    assert np.all(outcome[toward & passes] == Outcome.PASSED_FOOT)
    assert np.all(outcome[toward & ~passes] == Outcome.DIVERGED)


def test_pulling_allowed_balances_a_superset_of_25(tmp_path):
    result = sweep(tmp_path, '"orbital_energy"', "true")
    data = result.controllers["orbital_energy"]
    balanced = data["outcome"] == Outcome.BALANCED
    region = result.closed_form["orbital_energy_25"].astype(bool)
    assert np.all(balanced[region])
    assert (balanced & ~region).any()  # states that need to pull ...
    assert np.all(data["min_u"][balanced & ~region] < 0)  # ... and did
    assert not (data["outcome"] == Outcome.PULLED).any()
    assert compare_result(result)["controllers"]["orbital_energy"]["closed_form"] is None
