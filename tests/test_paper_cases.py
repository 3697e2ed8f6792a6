"""Figs 3 and 4: x0 = -0.3 m, z0 = zf = 1 m, zd0 = 0, g = 9.8 m/s^2."""

import pytest

from conftest import G, Z_FINAL
from vhip_jax.outcomes import Outcome
from vhip_jax.simulation import simulate_trajectory


@pytest.mark.parametrize("xd0", [1.0, 0.9])
def test_fig3_fast_cases_balance_without_pulling(xd0):
    trajectory = simulate_trajectory(
        (-0.3, 1.0, xd0, 0.0), G, Z_FINAL, controller_name="orbital_energy"
    )
    assert trajectory.outcome == Outcome.BALANCED
    assert trajectory.u.min() >= 0
    assert abs(trajectory.state[-1, 1] - Z_FINAL) < 1e-3


def test_fig3_slow_case_pulls_under_unilateral_contact():
    trajectory = simulate_trajectory(
        (-0.3, 1.0, 0.8, 0.0), G, Z_FINAL, controller_name="orbital_energy"
    )
    assert trajectory.outcome == Outcome.PULLED


def test_fig3_slow_case_balances_when_pulling_is_allowed():
    trajectory = simulate_trajectory(
        (-0.3, 1.0, 0.8, 0.0), G, Z_FINAL, controller_name="orbital_energy", allow_pulling=True
    )
    assert trajectory.outcome == Outcome.BALANCED
    assert trajectory.u.min() < 0
    assert trajectory.leg_force.min() < 0


def test_fig4_clipped_controller_balances_from_the_slow_case():
    trajectory = simulate_trajectory((-0.3, 1.0, 0.8, 0.0), G, Z_FINAL, controller_name="clipped")
    assert trajectory.outcome == Outcome.BALANCED
    assert trajectory.u.min() == 0.0  # it has a ballistic phase
    assert trajectory.u.max() > 0.0
