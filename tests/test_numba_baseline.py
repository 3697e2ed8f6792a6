"""The numba baseline of the benchmark solves the sweep's problem: same outcomes, same steps."""

import numpy as np
import pytest

import vhip_jax
from helpers import load_experiment


@pytest.fixture(scope="module")
def baseline():
    return load_experiment("numba_baseline")


@pytest.mark.parametrize("controller", ["orbital_energy", "clipped"])
def test_it_takes_the_sweeps_steps_to_the_sweeps_outcomes(baseline, controller):
    rng = np.random.default_rng(7)
    n = 300
    states = np.stack(
        [
            rng.uniform(-0.5, 0.5, n),
            rng.uniform(0.8, 1.2, n),
            rng.uniform(-1.5, 1.5, n),
            rng.uniform(-0.3, 0.3, n),
        ],
        axis=1,
    )
    settings = vhip_jax.SolverSettings(in_step_samples=0)  # the baseline tests step ends
    swept = vhip_jax.simulate_states(states, 9.8, 1.0, controller=controller, settings=settings)
    codes, steps = baseline.run_baseline(
        states,
        controller,
        9.8,
        1.0,
        rtol=settings.rtol,
        atol=settings.atol,
        t_max=settings.t_max,
        max_steps=settings.max_steps,
    )
    assert np.count_nonzero(codes == 0) > 30  # the sample holds balancing states
    np.testing.assert_array_equal(codes, swept["outcome"])
    np.testing.assert_array_equal(steps, swept["num_steps"])


def test_it_refuses_a_law_it_does_not_have(baseline):
    with pytest.raises(ValueError, match="orbital_energy and clipped"):
        baseline.run_baseline(
            np.zeros((1, 4)), "lip", 9.8, 1.0, rtol=1e-6, atol=1e-8, t_max=1.0, max_steps=1
        )
