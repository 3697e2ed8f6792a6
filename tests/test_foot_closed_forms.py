"""The best constant CoP ("(25) union"): exact against a dense scan over the CoP, containing
(25) about r* and about every fixed CoP, equal to it in the Fig 6 plane, (25) on a point foot."""

import numpy as np
import pytest

import vhip_jax
from vhip_jax.closed_forms import (
    FOOT_ROUNDING,
    orbital_energy_condition,
    orbital_energy_cop_condition,
)
from vhip_jax.core.foot import Foot
from vhip_jax.closed_forms.finite_foot import best_constant_cop_condition

FEET = [Foot(0.05, 0.1), Foot(0.1, 0.1)]
MODELS = [(9.8, 1.0), (3.7, 0.8)]  # (g [m/s^2], zf [m])


def random_states(rng, n, z_final, *, zd0=None, z0=(0.3, 1.5)):
    """``n`` states (x0, z0, xd0, zd0) around a foot; ``z0`` in units of ``z_final``."""
    x0 = rng.uniform(-0.5, 0.5, n)
    height = rng.uniform(*z0, n) * z_final
    xd0 = rng.uniform(-2.0, 2.0, n)
    vertical = rng.uniform(-1.0, 1.0, n) if zd0 is None else np.full(n, zd0)
    return x0, height, xd0, vertical


def scanned(x0, z0, xd0, zd0, g, z_final, foot, num=2001):
    """(25) at (x0 - r, ...) for some r of a dense scan: ``num`` CoPs across the foot, its
    ends, and 1e-9 m either side of the CoM where that lies in the foot (r -> x0)."""
    cops = [np.full_like(x0, r) for r in np.linspace(-foot.heel, foot.toe, num)]
    for side in (-1e-9, 1e-9):
        r = x0 + side
        cops.append(np.where((-foot.heel <= r) & (r <= foot.toe), r, -foot.heel))
    found = np.zeros(x0.shape, bool)
    for r in cops:
        found |= orbital_energy_condition(x0 - r, z0, xd0, zd0, g, z_final)
    return found


@pytest.mark.parametrize("foot", FEET)
@pytest.mark.parametrize("g, z_final", MODELS)
def test_the_union_contains_every_cop_held_still_and_is_larger_off_the_plane(rng, foot, g, z_final):
    states = random_states(rng, 200_000, z_final)
    union = best_constant_cop_condition(*states, g, z_final, foot)
    shifted = orbital_energy_cop_condition(*states, g, z_final, foot)
    assert not (shifted & ~union).any()
    x0, z0, xd0, zd0 = states
    for r in (-foot.heel, 0.0, foot.toe):  # the foot's ends and the ankle (the point foot)
        assert not (orbital_energy_condition(x0 - r, z0, xd0, zd0, g, z_final) & ~union).any()
    gained = union & ~shifted
    assert gained.sum() > 0.02 * len(x0)
    # Off the zd0 = 0 plane at z0 = zf too: falling (zd0 < 0), r* is not the best CoP.
    states = random_states(rng, 50_000, z_final, zd0=-0.3, z0=(1.0, 1.0))
    union = best_constant_cop_condition(*states, g, z_final, foot)
    shifted = orbital_energy_cop_condition(*states, g, z_final, foot)
    assert not (shifted & ~union).any() and (union & ~shifted).sum() > 0.05 * union.sum()


@pytest.mark.parametrize("foot", FEET)
@pytest.mark.parametrize("g, z_final", MODELS)
def test_the_union_is_the_shifted_25_in_the_plane_zd0_0_from_three_quarters_of_zf(
    rng, foot, g, z_final
):
    # In the plane, (25) is a bound a <= a*(z0) with a* >= -sqrt(g / z0) from z0 = 0.75 zf:
    # r* (a = -sqrt(g / z0) or steeper) is then as good as the best CoP.
    states = random_states(rng, 200_000, z_final, zd0=0.0, z0=(0.75, 1.5))
    union = best_constant_cop_condition(*states, g, z_final, foot)
    np.testing.assert_array_equal(union, orbital_energy_cop_condition(*states, g, z_final, foot))
    # The Fig 6 plane (z0 = zf) on a grid with x0 = 0, the foot's ends and xd0 = 0 (at rest).
    x0, xd0 = np.meshgrid(np.linspace(-0.5, 0.5, 201), np.linspace(-2.0, 2.0, 201))
    grid = (x0, np.full_like(x0, z_final), xd0, np.zeros_like(x0))
    union = best_constant_cop_condition(*grid, g, z_final, foot)
    np.testing.assert_array_equal(union, orbital_energy_cop_condition(*grid, g, z_final, foot))
    at_rest = (xd0 == 0) & (-foot.heel <= x0) & (x0 <= foot.toe)
    assert at_rest.any() and union[at_rest].all()
    # Lower down the band lies outside the shifted (25), not outside the union.
    states = random_states(rng, 50_000, z_final, zd0=0.0, z0=(0.4, 0.7))
    union = best_constant_cop_condition(*states, g, z_final, foot)
    shifted = orbital_energy_cop_condition(*states, g, z_final, foot)
    assert not (shifted & ~union).any() and (union & ~shifted).any()


@pytest.mark.parametrize("foot", FEET)
@pytest.mark.parametrize("g, z_final", MODELS)
def test_the_union_equals_a_dense_scan_over_the_cop(rng, foot, g, z_final):
    states = random_states(rng, 20_000, z_final)
    union = best_constant_cop_condition(*states, g, z_final, foot)
    np.testing.assert_array_equal(union, scanned(*states, g, z_final, foot))
    assert 0.1 < union.mean() < 0.9


@pytest.mark.parametrize("foot", FEET)
def test_below_the_ground_the_best_cop_lies_inside_the_foot(rng, foot):
    # z0 < 0 (no physical state; for completeness): (25) may hold at an inner CoP only, the
    # least of the convex h (fast upward motion makes the sets large).
    g, z_final, n = 9.8, 1.0, 20_000
    x0, _, xd0, _ = random_states(rng, n, z_final)
    z0, zd0 = rng.uniform(-1.0, -0.01, n), rng.uniform(0.0, 20.0, n)
    union = best_constant_cop_condition(x0, z0, xd0, zd0, g, z_final, foot)
    np.testing.assert_array_equal(union, scanned(x0, z0, xd0, zd0, g, z_final, foot))
    ends = scanned(x0, z0, xd0, zd0, g, z_final, foot, num=2)  # the ends and r -> x0 only
    assert not (ends & ~union).any() and (union & ~ends).sum() > 20


def test_a_point_foot_gives_25(rng):
    point = Foot()
    for g, z_final in MODELS:
        states = random_states(rng, 100_000, z_final)
        np.testing.assert_array_equal(
            best_constant_cop_condition(*states, g, z_final, point),
            orbital_energy_condition(*states, g, z_final),
        )
    # At x0 = 0 the CoM is above the point foot: only the state at rest balances.
    x0, xd0 = np.meshgrid(np.linspace(-0.5, 0.5, 101), np.linspace(-1.5, 1.5, 101))
    grid = (x0, np.ones_like(x0), xd0, np.zeros_like(x0))
    union = best_constant_cop_condition(*grid, 9.8, 1.0, point)
    np.testing.assert_array_equal(union, orbital_energy_cop_condition(*grid, 9.8, 1.0, point))
    assert union[(x0 == 0) & (xd0 == 0)].all() and not union[(x0 == 0) & (xd0 != 0)].any()


def test_above_the_foot_a_cop_just_ahead_of_the_com_balances_it():
    foot, g, z_final = Foot(0.05, 0.1), 9.8, 1.0
    # r -> x0: a -> -inf, and (25) holds in the limit for z0 > 0 however slow the CoM is.
    for x0 in (-0.05, -0.02, 0.0, 0.07):
        assert best_constant_cop_condition(x0, 1.0, 1e-6, 0.0, g, z_final, foot)
        assert best_constant_cop_condition(x0 + 0.03, 0.2, -1e-6, 5.0, g, z_final, foot)
    # Not at the edge it moves away from, nor within FOOT_ROUNDING of it (as r*'s form).
    for x0 in (foot.toe, foot.toe - FOOT_ROUNDING / 2, foot.toe + FOOT_ROUNDING / 2):
        assert not best_constant_cop_condition(x0, 1.0, 0.5, 0.0, g, z_final, foot)
        assert best_constant_cop_condition(x0, 1.0, -0.5, 0.0, g, z_final, foot)
        assert not orbital_energy_cop_condition(x0, 1.0, 0.5, 0.0, g, z_final, foot)
    assert not best_constant_cop_condition(-foot.heel, 1.0, -0.5, 0.0, g, z_final, foot)
    # At z0 = 0 the limit of (25)'s left side over t is sqrt(120 g zf) - 20 zd0: it must be < 0.
    edge = np.sqrt(120 * g * z_final) / 20
    assert best_constant_cop_condition(0.0, 0.0, 0.1, edge * 1.01, g, z_final, foot)
    assert not best_constant_cop_condition(0.0, 0.0, 0.1, edge, g, z_final, foot)
    assert not best_constant_cop_condition(0.0, 0.0, 0.1, edge * 0.99, g, z_final, foot)
    # At rest above a CoP in the foot, at zf; not below zf, nor at rest beyond the foot.
    assert best_constant_cop_condition(0.08, z_final, 0.0, 0.0, g, z_final, foot)
    assert not best_constant_cop_condition(0.08, 0.9, 0.0, 0.0, g, z_final, foot)
    assert not best_constant_cop_condition(0.2, z_final, 0.0, 0.0, g, z_final, foot)


def test_it_is_registered_for_finite_feet_only():
    form = vhip_jax.CLOSED_FORMS["best_constant_cop"]
    assert form.needs_foot and form.equation == "(25) union" and form.kind == "region"
    assert form.evaluate is best_constant_cop_condition
    values = form.evaluate(np.zeros((3, 4)), 1.0, 0.5, 0.0, 9.8, 1.0, Foot(0.05, 0.1))
    assert values.shape == (3, 4) and values.dtype == bool and values.all()
