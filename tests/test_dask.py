"""Sweeps farmed out to a real Dask LocalCluster of two worker processes."""

import numpy as np
import pytest

from vhip_jax.config import parse_config
from vhip_jax.results_file import STATE_VARIABLES, read_result_file
from vhip_jax.sweep import run_sweep

pytest.importorskip("distributed")

CONFIG = """
[model]
g = 9.8
z_final = 1.0
[controllers]
names = ["clipped"]
[grid]
x0  = { start = -0.5, stop = 0.5, num = 12 }
z0  = { value = 1.0 }
xd0 = { start = -1.5, stop = 1.5, num = 20 }
zd0 = { start = 0.0, stop = 0.2, num = 2 }
[solver]
chunk_size = 120
batch_size = 64
"""


def test_dask_local_cluster_matches_local_run(tmp_path):
    from vhip_jax.dask_executor import DaskExecutor

    config = parse_config(CONFIG)
    local, farmed = tmp_path / "local.h5", tmp_path / "dask.h5"
    run_sweep(config, local, progress=False)
    run_sweep(config, farmed, progress=False, executor=DaskExecutor(workers=2))
    a, b = read_result_file(local), read_result_file(farmed)
    assert b.complete
    for variable in STATE_VARIABLES:
        np.testing.assert_array_equal(
            a.controllers["clipped"][variable], b.controllers["clipped"][variable]
        )
