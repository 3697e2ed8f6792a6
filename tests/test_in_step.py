"""The in-step parabolas: their vertex, where it counts, and the laws it is kept from."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import vhip_jax
from helpers import LANES, states_toward_the_foot
from vhip_jax.closed_forms.cubic_height import extrema_along_cubic
from vhip_jax.core.result_fields import FIELDS_BY_NAME
from vhip_jax.solve.in_step import parabola_vertex

G, Z_FINAL = 9.81, 0.95  # [m/s^2, m], as in tests/test_limits.py
MIN_U, MAX_LEG_FORCE = FIELDS_BY_NAME["min_u"], FIELDS_BY_NAME["max_leg_force"]


@pytest.mark.parametrize("centre", [-0.9, -0.3, 0.0, 0.4, 0.95])
@jax.enable_x64(True)  # arrays of its own in float64
def test_the_vertex_of_a_sampled_parabola_is_its_extremum(centre):
    def values(sign):
        # sign * (2 (s - centre)^2 + 1) at s = -1, 0, 1 (spacing 1)
        return [jnp.float64(sign * (2 * (s - centre) ** 2 + 1)) for s in (-1.0, 0.0, 1.0)]

    vertex, counts = parabola_vertex(MIN_U, *values(1.0))
    assert bool(counts) and float(vertex) == pytest.approx(1.0, abs=1e-12)
    vertex, counts = parabola_vertex(MAX_LEG_FORCE, *values(-1.0))
    assert bool(counts) and float(vertex) == pytest.approx(-1.0, abs=1e-12)


@pytest.mark.parametrize(
    "field, values",
    [
        (MIN_U, (0.0, 1.0, 3.0)),  # the minimum lies outside the three points
        (MIN_U, (1.0, 2.0, 1.0)),  # a maximum: nothing to refine for a minimum
        (MAX_LEG_FORCE, (1.0, 0.0, 1.0)),  # a minimum: nothing for a maximum
        (MIN_U, (1.0, 1.0, 1.0)),  # flat
    ],
)
@jax.enable_x64(True)  # arrays of its own in float64
def test_a_vertex_outside_the_points_or_of_the_wrong_sense_does_not_count(field, values):
    _, counts = parabola_vertex(field, *(jnp.float64(v) for v in values))
    assert not bool(counts)


def test_the_vertices_take_the_default_samples_within_1e3_of_the_exact_cubic(rng):
    """With pulling allowed every balanced path is the exact cubic (18). At the default
    sample count, the samples alone miss the smallest u by more than 1e-3; the vertices
    bring it within (tests/test_limits.py checks every field)."""
    states = states_toward_the_foot(rng, 300)
    errors = {}
    for vertex in (False, True):
        settings = dataclasses.replace(vhip_jax.SolverSettings(), in_step_vertex=vertex)
        result = vhip_jax.simulate_states(
            states,
            G,
            Z_FINAL,
            controller="orbital_energy",
            settings=settings,
            allow_pulling=True,
            lanes_per_device=LANES,
        )
        balanced = result["outcome"] == vhip_jax.Outcome.BALANCED
        exact = extrema_along_cubic(states[balanced], G, Z_FINAL, samples=20001)
        scale = np.abs(exact["min_u"]) + G / Z_FINAL
        errors[vertex] = np.max(np.abs(result["min_u"][balanced] - exact["min_u"]) / scale)
    assert errors[False] > 1e-3 > errors[True], errors


def test_a_law_with_a_kink_keeps_the_samples_alone(rng):
    """The clipped law's u = max(U, 0) has a kink where the parabola's vertex would reach
    below 0 (min_u came out at -4e4): it is not marked smooth, and its min_u stays >= 0
    with the vertices on."""
    assert not vhip_jax.get_controller("clipped").smooth_input
    assert vhip_jax.get_controller("orbital_energy").smooth_input
    states = states_toward_the_foot(rng, 200)
    result = vhip_jax.simulate_states(
        states, G, Z_FINAL, controller="clipped", lanes_per_device=LANES
    )
    assert np.all(result["min_u"] >= 0)
    assert np.sum(result["min_u"] == 0) >= 10  # the clip acts on these paths
