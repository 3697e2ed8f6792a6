"""The VHIP is symmetric under ``(x, xd) -> (-x, -xd)``: a symmetric law gives mirrored
starts the same outcome, in the same steps. Starts at the foot (``x0 = 0``) get outcomes
whose meaning holds there."""

from pathlib import Path

import numpy as np
import pytest

import vhip_jax
from vhip_jax import Outcome

from helpers import LANES, G, Z_FINAL

PLUGINS = Path(__file__).resolve().parents[1] / "examples"
#: A capture-point feedback reading ``a = xd / x`` and clipped at 0 (a user's plug-in).
CAPTURE_POINT = "user_controllers:capture_point"
SYMMETRIC_LAWS = ("orbital_energy", "clipped", "lip", "saturated", CAPTURE_POINT)


@pytest.fixture
def plugins_on_path(monkeypatch):
    monkeypatch.syspath_prepend(str(PLUGINS))


def mirrored_axis(positive) -> np.ndarray:
    """``-v[::-1], 0, v``: an axis whose point ``i`` mirrors to ``n - 1 - i``."""
    positive = np.sort(positive)
    return np.concatenate([-positive[::-1], [0.0], positive])


def symmetric_grid(rng):
    """A random 4D grid symmetric in ``x0`` and ``xd0`` [m, m, m/s, m/s], with ``x0 = 0``,
    ``xd0 = 0``, near-foot starts and the pair a new user found."""
    x0 = mirrored_axis(np.concatenate([10 ** rng.uniform(-3, np.log10(0.5), 4), [1 / 60]]))
    xd0 = mirrored_axis(np.concatenate([rng.uniform(0.05, 2.0, 4), [1.5]]))
    z0 = np.concatenate([[Z_FINAL], rng.uniform(0.8, 1.2, 1)])
    zd0 = np.concatenate([[0.0], rng.uniform(-0.3, 0.3, 1)])
    axes = np.meshgrid(x0, z0, xd0, zd0, indexing="ij")
    return np.stack(axes, axis=-1)


def mirror(values) -> np.ndarray:
    """Per-state values of the grid at the mirrored starts ``(-x0, z0, -xd0, zd0)``."""
    return values[::-1, :, ::-1, :]


@pytest.mark.parametrize("controller", SYMMETRIC_LAWS)
def test_mirrored_starts_get_equal_outcomes(controller, plugins_on_path, rng):
    grid = symmetric_grid(rng)
    np.testing.assert_array_equal(mirror(grid[..., 0]), -grid[..., 0])
    result = vhip_jax.simulate_states(
        grid.reshape(-1, 4), G, Z_FINAL, controller=controller, lanes_per_device=LANES
    )
    outcome = result["outcome"].reshape(grid.shape[:-1])
    steps = result["num_steps"].reshape(grid.shape[:-1])
    differ = outcome != mirror(outcome)
    assert not differ.any(), (
        f"{differ.sum()} mirrored pairs differ, e.g. {grid[differ][:3].tolist()}: "
        f"{[Outcome(c).name for c in outcome[differ][:3]]}"
    )
    np.testing.assert_array_equal(steps, mirror(steps))
    # Not a vacuous check: the grid mixes fates.
    assert len(np.unique(outcome)) >= 3


def test_the_pair_a_user_found_gets_one_outcome(plugins_on_path):
    state = np.array([-0.016666666666666607, 1.0, 1.5, 0.0])
    twin = state * np.array([-1, 1, -1, 1])
    outcomes = [
        vhip_jax.simulate_trajectory(s, G, Z_FINAL, controller=CAPTURE_POINT).outcome
        for s in (state, twin)
    ]
    # It reaches x = 0 unconverged, where this law is not finite (a = xd / x is infinite).
    assert outcomes == [Outcome.SINGULAR, Outcome.SINGULAR]


def starts_at_the_foot():
    """``x0 = 0`` [m] at ``z0 = z_final``, with ``xd0`` [m/s] and ``zd0`` [m/s]."""
    xd0 = np.array([-0.5, 0.5, 0.0, 0.0, 0.0])
    zd0 = np.array([0.0, 0.0, 0.0, 0.1, -0.1])
    return np.stack([np.zeros(5), np.full(5, Z_FINAL), xd0, zd0], axis=1)


@pytest.mark.parametrize(
    "controller, expected",
    [
        # Moving off the foot, which a law defined there cannot undo with u >= 0.
        ("lip", [Outcome.DIVERGED] * 2 + [Outcome.BALANCED, Outcome.TIMEOUT, Outcome.FELL]),
        # (20) reads a = xd / x: undefined at x = 0, whatever the velocity.
        ("orbital_energy", [Outcome.SINGULAR] * 5),
        ("clipped", [Outcome.SINGULAR] * 5),
        # Defined at x = 0: it moves off the foot, or stays above it and sets the height.
        ("user_controllers:pd_height", [Outcome.DIVERGED] * 2 + [Outcome.BALANCED] * 3),
    ],
)
def test_starts_at_the_foot_get_outcomes_whose_meaning_holds(controller, expected, plugins_on_path):
    states = starts_at_the_foot()
    sweep = vhip_jax.simulate_states(
        states, G, Z_FINAL, controller=controller, lanes_per_device=LANES
    )
    assert [Outcome(c) for c in sweep["outcome"]] == expected
    # A single trajectory decides as the sweep does.
    single = [
        vhip_jax.simulate_trajectory(s, G, Z_FINAL, controller=controller).outcome for s in states
    ]
    assert single == expected
    # Never "passed the foot": that needs a crossing from one side to the other.
    assert Outcome.PASSED_FOOT not in expected
