"""Figs 3 and 4: x0 = -0.3 m, z0 = zf = 1 m, zd0 = 0, g = 9.8 m/s^2."""

import pytest

import vhip_jax
from helpers import G, Z_FINAL


@pytest.mark.parametrize("xd0", [1.0, 0.9])
def test_fig3_fast_cases_balance_without_pulling(xd0):
    trajectory = vhip_jax.simulate_trajectory(
        (-0.3, 1.0, xd0, 0.0), G, Z_FINAL, controller="orbital_energy"
    )
    assert trajectory.outcome == vhip_jax.Outcome.BALANCED
    assert trajectory.u.min() >= 0
    assert abs(trajectory.state[-1, 1] - Z_FINAL) < 1e-3


def test_fig3_slow_case_pulls_under_unilateral_contact():
    trajectory = vhip_jax.simulate_trajectory(
        (-0.3, 1.0, 0.8, 0.0), G, Z_FINAL, controller="orbital_energy"
    )
    assert trajectory.outcome == vhip_jax.Outcome.PULLED


def test_fig3_slow_case_balances_when_pulling_is_allowed():
    trajectory = vhip_jax.simulate_trajectory(
        (-0.3, 1.0, 0.8, 0.0), G, Z_FINAL, controller="orbital_energy", allow_pulling=True
    )
    assert trajectory.outcome == vhip_jax.Outcome.BALANCED
    assert trajectory.u.min() < 0
    assert trajectory.leg_force.min() < 0


def test_fig4_clipped_controller_balances_from_the_slow_case():
    trajectory = vhip_jax.simulate_trajectory(
        (-0.3, 1.0, 0.8, 0.0), G, Z_FINAL, controller="clipped"
    )
    assert trajectory.outcome == vhip_jax.Outcome.BALANCED
    assert trajectory.u.min() == 0.0  # it has a ballistic phase
    assert trajectory.u.max() > 0.0
