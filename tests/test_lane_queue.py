"""The refilled-lane integration loop takes the steps diffeqsolve takes, state by state."""

import dataclasses

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import vhip_jax
from helpers import LANES, G, Z_FINAL
from vhip_jax.core.result_fields import SOLVER_FIELDS
from vhip_jax.solve.lane_queue import integrate_queue
from vhip_jax.solve.problem import augmented_state, problem_functions, trajectory_args
from vhip_jax.solve.trajectory_program import solve_outcome, solve_trajectory

SETTINGS = vhip_jax.SolverSettings()
# LANES, the tests' lane count, is fewer than the states of every sample: lanes are refilled.
assert LANES < 12
#: The per-state results of the lane loop (``integrate_queue``, ``simulate_states``),
#: ``outcome`` first.
FIELDS = (*SOLVER_FIELDS, "final_state")


def sample_states(rng, count):
    """Initial states around the Fig 6 slice, off-nominal heights and vertical speeds."""
    return np.stack(
        [
            rng.uniform(-0.5, 0.5, count),
            rng.uniform(0.8, 1.2, count),
            rng.uniform(-1.5, 1.5, count),
            rng.uniform(-0.3, 0.3, count),
        ],
        axis=1,
    )


@jax.enable_x64(True)  # arrays of its own in float64
def diffeqsolve_reference(states, name, settings=SETTINGS):
    """Outcome, t_end, final state and steps of one vmapped ``diffeqsolve`` per state."""
    controller = vhip_jax.get_controller(name)
    decide = problem_functions(controller, False, settings).decide

    def one(state0):
        args = trajectory_args(controller, state0, G, Z_FINAL)
        saveat = diffrax.SaveAt(t1=True)
        sol = solve_trajectory(augmented_state(state0), args, controller, False, settings, saveat)
        final = sol.ys[-1][:4]
        return solve_outcome(sol, decide(final, args)), sol.ts[-1], final, sol.stats["num_steps"]

    return [np.asarray(a) for a in jax.jit(jax.vmap(one))(jnp.asarray(states))]


@pytest.mark.parametrize("controller", ["orbital_energy", "clipped", "lip"])
def test_lane_results_equal_a_diffeqsolve_of_each_state(rng, controller):
    states = sample_states(rng, 32)
    batch = vhip_jax.simulate_states(
        states, G, Z_FINAL, controller=controller, lanes_per_device=LANES
    )
    outcome, t_end, final_state, num_steps = diffeqsolve_reference(states, controller)
    np.testing.assert_array_equal(batch["outcome"], outcome)
    # Other compile shapes round differently; over hundreds of steps that moves an event
    # time by ~1e-5 relative, while a step taken differently would move it by ~1e-2.
    np.testing.assert_allclose(batch["t_end"], t_end, rtol=1e-4)
    np.testing.assert_allclose(batch["final_state"], final_state, rtol=1e-3, atol=1e-6)
    assert np.all(np.abs(batch["num_steps"] - num_steps) <= 1)
    assert np.mean(batch["num_steps"] == num_steps) >= 0.9
    assert np.sum(num_steps > 0) >= 8  # the sample is not all decided at t = 0


def test_extrema_are_those_of_the_accepted_steps(rng):
    """With in-step samples off, the extrema are those of the accepted step ends; with them
    on, they can only reach further (tests/test_limits.py checks them against the cubic)."""
    states = sample_states(rng, 12)
    ends_only = dataclasses.replace(SETTINGS, in_step_samples=0)
    # LANES lanes for 12 states (lanes are refilled), the compile shape of the tests above.
    batch = vhip_jax.simulate_states(
        states, G, Z_FINAL, controller="clipped", lanes_per_device=LANES, settings=ends_only
    )
    inside = vhip_jax.simulate_states(
        states, G, Z_FINAL, controller="clipped", lanes_per_device=LANES
    )
    same = inside["outcome"] == batch["outcome"]
    assert same.mean() > 0.9
    assert np.all(inside["min_u"][same] <= batch["min_u"][same])
    assert np.all(inside["max_z"][same] >= batch["max_z"][same])
    for i, state in enumerate(states):
        trajectory = vhip_jax.simulate_trajectory(
            state,
            G,
            Z_FINAL,
            controller="clipped",
            settings=SETTINGS,
            max_points=SETTINGS.max_steps,
        )
        close = dict(rtol=1e-4, atol=1e-9, err_msg=f"state {state}")
        np.testing.assert_allclose(batch["min_u"][i], trajectory.u.min(), **close)
        np.testing.assert_allclose(batch["max_leg_force"][i], trajectory.leg_force.max(), **close)
        np.testing.assert_allclose(batch["max_z"][i], trajectory.state[:, 1].max(), **close)


def test_results_do_not_depend_on_the_order_of_the_states(rng):
    states = sample_states(rng, 300)
    order = rng.permutation(len(states))
    kwargs = dict(controller="clipped", lanes_per_device=LANES)
    straight = vhip_jax.simulate_states(states, G, Z_FINAL, **kwargs)
    shuffled = vhip_jax.simulate_states(states[order], G, Z_FINAL, **kwargs)
    assert set(straight) == set(FIELDS)
    for name, values in straight.items():
        np.testing.assert_array_equal(values[order], shuffled[name], err_msg=name)


@jax.enable_x64(True)  # arrays of its own in float64
def test_every_queued_state_is_simulated_once_whatever_the_refill_pace(rng):
    states = sample_states(rng, 90)
    capacity = 128
    queue = np.repeat(states[:1], capacity, axis=0)
    queue[: len(states)] = states
    results = []
    # Every step and every 16th step, 2 lanes at a time; then 8 lanes every 4th step.
    for refill_every, refill_lanes in ((1, 2), (16, 2), (4, 8)):
        out = integrate_queue(
            jnp.asarray(queue),
            jnp.int32(len(states)),
            G,
            Z_FINAL,
            controller=vhip_jax.get_controller("orbital_energy"),
            allow_pulling=False,
            settings=SETTINGS,
            lanes=LANES,
            refill_every=refill_every,
            refill_lanes=refill_lanes,
        )
        results.append(out)
        assert set(out) == set(FIELDS)
        assert np.all(np.asarray(out["outcome"][: len(states)]) >= 0)  # each one decided

    def rows(result):
        return [np.asarray(result[name])[: len(states)] for name in FIELDS]

    # When a lane is refilled does not change the trajectory it integrates ...
    for other in results[1:2]:
        for a, b in zip(rows(results[0]), rows(other)):
            np.testing.assert_array_equal(a, b)
    # ... and another refill width (a compile shape) changes it by rounding only.
    for other in results[2:]:
        np.testing.assert_array_equal(rows(other)[0], rows(results[0])[0])
        for a, b in zip(rows(results[0])[1:], rows(other)[1:]):
            np.testing.assert_allclose(a, b, rtol=1e-4, atol=1e-9)


def test_step_budget_and_horizon_end_a_trajectory_as_in_diffeqsolve():
    # Fig 3 of the paper: a state that balances after about a second.
    state = np.array([-0.3, 1.0, 1.1, 0.0])
    for settings, expected in (
        (dataclasses.replace(SETTINGS, max_steps=5), vhip_jax.Outcome.SOLVER_FAILED),
        (dataclasses.replace(SETTINGS, t_max=0.2), vhip_jax.Outcome.TIMEOUT),
    ):
        batch = vhip_jax.simulate_states(
            state[None],
            G,
            Z_FINAL,
            controller="orbital_energy",
            settings=settings,
            lanes_per_device=LANES,
        )
        trajectory = vhip_jax.simulate_trajectory(
            state,
            G,
            Z_FINAL,
            controller="orbital_energy",
            settings=settings,
            max_points=settings.max_steps,
        )
        assert batch["outcome"][0] == expected == trajectory.outcome
        np.testing.assert_allclose(batch["t_end"][0], trajectory.t[-1], rtol=1e-8)
    assert batch["t_end"][0] == pytest.approx(0.2)


def test_a_first_step_past_the_horizon_is_clipped_to_it(rng):
    # The initial step-size guess is of order 1e-2 s here: longer than this horizon.
    settings = dataclasses.replace(SETTINGS, t_max=1e-3)
    states = sample_states(rng, 16)
    batch = vhip_jax.simulate_states(
        states, G, Z_FINAL, controller="orbital_energy", settings=settings, lanes_per_device=LANES
    )
    outcome, t_end, final_state, _ = diffeqsolve_reference(states, "orbital_energy", settings)
    np.testing.assert_array_equal(batch["outcome"], outcome)
    assert np.all(batch["t_end"] <= settings.t_max)
    np.testing.assert_allclose(batch["t_end"], t_end, rtol=1e-12)
    np.testing.assert_allclose(batch["final_state"], final_state, rtol=1e-9, atol=1e-12)
