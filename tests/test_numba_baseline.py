"""The numba peer of the benchmarks solves the sweep's problem with the shared peer's
algorithm: the shared peer's outcomes and steps, and the sweep's outcomes."""

import numpy as np
import pytest

import vhip_jax
from experiments import builders
from helpers import LANES

SETTINGS = vhip_jax.SolverSettings(in_step_samples=0)  # the peer tests step ends only


@pytest.fixture(scope="module")
def peer():
    return builders.load_peer()


@pytest.fixture(scope="module")
def shared_peer():
    """The shared peer, loaded (and so compiled by numba) once for both laws."""
    return builders.load_peer(builders.SHARED_PEER)


@pytest.fixture(scope="module")
def states():
    """Random states of the benchmarks' 4D region [m, m, m/s, m/s]."""
    rng = np.random.default_rng(7)
    n = 300
    ranges = [builders.RANGES[name] for name in builders.AXES]
    return np.stack([rng.uniform(lo, hi, n) for lo, hi in ranges], axis=1)


@pytest.mark.skipif(not builders.SHARED_PEER.is_file(), reason="no shared peer beside the checkout")
@pytest.mark.parametrize("law", builders.LAWS)
def test_it_takes_the_shared_peers_steps_to_its_outcomes(peer, shared_peer, states, law):
    codes, steps = builders.run_peer(peer, states, law, SETTINGS)
    shared_codes, shared_steps = builders.run_peer(shared_peer, states, law, SETTINGS)
    np.testing.assert_array_equal(codes, shared_codes)
    np.testing.assert_array_equal(steps, shared_steps)


@pytest.mark.parametrize("law", builders.LAWS)
def test_it_reaches_the_sweeps_outcomes(peer, states, law):
    swept = vhip_jax.simulate_states(
        states,
        builders.G,
        builders.Z_FINAL,
        controller=law,
        settings=SETTINGS,
        lanes_per_device=LANES,
    )
    codes, steps = builders.run_peer(peer, states, law, SETTINGS)
    assert np.count_nonzero(codes == vhip_jax.Outcome.BALANCED) > 30  # balancing states
    balanced = swept["outcome"] == vhip_jax.Outcome.BALANCED
    np.testing.assert_array_equal(codes == vhip_jax.Outcome.BALANCED, balanced)
    # PI step control takes other steps than the sweep's, so a state on an outcome's edge
    # may end on the other side of it; none did in this sample.
    np.testing.assert_array_equal(codes, swept["outcome"])
    decided_later = swept["num_steps"] > 0
    assert np.all(steps[decided_later] > 0) and np.all(steps[~decided_later] == 0)


def test_it_refuses_a_law_it_does_not_have(peer):
    with pytest.raises(ValueError, match="orbital_energy and clipped, not 'lip'"):
        builders.run_peer(peer, np.zeros((1, 4)), "lip", SETTINGS)


def test_a_missing_peer_file_says_which_path(tmp_path):
    with pytest.raises(SystemExit, match="no peer at .*nope.py"):
        builders.load_peer(tmp_path / "nope.py")
