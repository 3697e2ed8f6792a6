"""Sweeps farmed out to a real Dask LocalCluster of two worker processes."""

import numpy as np
import pytest

import vhip_jax
from helpers import small_config

pytest.importorskip("distributed")

CONFIG = small_config(
    ["clipped"],
    grid={"x0": (-0.5, 0.5, 12), "xd0": (-1.5, 1.5, 20), "zd0": (0.0, 0.2, 2)},
    solver={"chunk_size": 120},
)


def test_dask_local_cluster_matches_local_run(tmp_path):
    local, farmed = tmp_path / "local.h5", tmp_path / "dask.h5"
    vhip_jax.run_sweep(CONFIG, local, progress=False)
    vhip_jax.run_sweep(CONFIG, farmed, progress=False, executor=vhip_jax.DaskExecutor(workers=2))
    a, b = vhip_jax.read_result_file(local), vhip_jax.read_result_file(farmed)
    assert b.complete
    for field in vhip_jax.RESULT_FIELDS:
        np.testing.assert_array_equal(
            a.controllers["clipped"][field.name],
            b.controllers["clipped"][field.name],
            err_msg=field.name,
        )
    # Where the chunks ran is part of the fingerprint (a resume elsewhere is refused).
    assert a.attrs["resolved_config"] == CONFIG.fingerprint(executor="local")
    assert b.attrs["resolved_config"] == CONFIG.fingerprint(executor="dask")


@pytest.fixture(scope="module")
def scheduler():
    """The address of a LocalCluster of two worker processes that outlives its sweeps:
    each of them compiles the lane program once, not once a round (an executor without a
    scheduler starts a cluster for every round, and its workers compile afresh)."""
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=40,
    ) as cluster:
        yield cluster.scheduler_address


def test_refined_rounds_run_on_dask(tmp_path, scheduler):
    # A boundary-adaptive sweep sends each round's scattered states to the workers, here
    # those of a running scheduler (the test above starts its own cluster).
    text = CONFIG.text + "[refine]\ncoarse = 4\naudit = 0.05\n"
    config = vhip_jax.parse_config(text)
    local, farmed = tmp_path / "local.h5", tmp_path / "dask.h5"
    vhip_jax.run_sweep(config, local, progress=False)
    executor = vhip_jax.DaskExecutor(scheduler=scheduler)
    vhip_jax.run_sweep(config, farmed, progress=False, executor=executor)
    a, b = vhip_jax.read_result_file(local), vhip_jax.read_result_file(farmed)
    assert b.complete and b.refined
    for name in ("outcome", "num_steps"):
        np.testing.assert_array_equal(
            a.controllers["clipped"][name], b.controllers["clipped"][name]
        )
    np.testing.assert_array_equal(
        a.controllers["clipped"].simulated, b.controllers["clipped"].simulated
    )
    assert 0 < b.controllers["clipped"].simulated.mean() < 1


#: The config above with the law sampled at 200 Hz and one sample (5 ms) late
#: (docs/digital.md): a chunk runs the sampled lane program, whose rate and delay reach the
#: workers in the config text.
SAMPLED = CONFIG.text.replace("[controllers]\n", "[controllers]\nrate = 200.0\ndelay = 1\n", 1)


@pytest.mark.parametrize(
    "refine", ["", "[refine]\ncoarse = 4\naudit = 0.05\n"], ids=["full", "refined"]
)
def test_sampled_sweep_on_dask_gives_the_local_file(tmp_path, scheduler, refine):
    # The continuous sweeps' property (the first test) for digital control, on the running
    # scheduler: every field bit for bit, full and boundary-adaptive.
    config = vhip_jax.parse_config(SAMPLED + refine)
    assert config.settings.control_rate == 200.0
    local, farmed = tmp_path / "local.h5", tmp_path / "dask.h5"
    vhip_jax.run_sweep(config, local, progress=False)
    executor = vhip_jax.DaskExecutor(scheduler=scheduler)
    vhip_jax.run_sweep(config, farmed, progress=False, executor=executor)
    a, b = vhip_jax.read_result_file(local), vhip_jax.read_result_file(farmed)
    assert b.complete and b.refined == bool(refine)
    assert a.control == b.control == (200.0, 1)
    assert b.attrs["resolved_config"] == config.fingerprint(executor="dask")
    first, second = a.controllers["clipped"], b.controllers["clipped"]
    for field in vhip_jax.RESULT_FIELDS:
        np.testing.assert_array_equal(first[field.name], second[field.name], err_msg=field.name)
    np.testing.assert_array_equal(first.simulated, second.simulated)
    assert 0 < first.simulated.mean() < 1 if refine else first.simulated.all()
    # Not a trivial map: the sampled law balances some states and loses others.
    assert 0 < first["balanced"].sum() < first["balanced"].size
