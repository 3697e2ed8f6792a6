"""``[refine] boundaries = "balance"``: only the balanced / not balanced boundary is refined;
the failure kinds inside a failing region follow the documented rule."""

import numpy as np
import pytest
from test_refinement import run

from vhip_jax import parse_config
from vhip_jax.core.errors import ConfigError
from vhip_jax.sweep.refinement import UNKNOWN, RefineChecks, Refinement, RefineSettings


def two_failures(shape=(65, 1, 65, 1)) -> np.ndarray:
    """Balanced (0) inside a disc; outside it DIVERGED (2) and SINGULAR (5) in stripes
    across the failing region: failure-kind boundaries longer than the balanced one."""
    x, _, y, _ = np.meshgrid(*[np.linspace(-1, 1, n) for n in shape], indexing="ij")
    outcome = np.where(np.sin(5 * (x + 0.3 * y)) > 0, 2, 5)
    return np.where(x**2 + y**2 < 0.36, 0, outcome).astype(np.int8)


def test_balance_mode_integrates_less_and_keeps_every_balanced_state():
    truth = two_failures()
    by_outcome, _ = run(truth, RefineSettings(coarse=8, audit_rounds=0))
    by_balance, _ = run(truth, RefineSettings(coarse=8, audit_rounds=0, boundaries="balance"))
    integrated = {
        "outcome": int(np.sum(by_outcome.outcome != UNKNOWN)),
        "balance": int(np.sum(by_balance.outcome != UNKNOWN)),
    }
    assert integrated["balance"] < 0.8 * integrated["outcome"]
    np.testing.assert_array_equal(by_outcome.final_outcome(), truth)
    final = by_balance.final_outcome()
    np.testing.assert_array_equal(final == 0, truth == 0)
    # Failing states keep a failure; the kinds are right wherever they were integrated.
    assert np.all(np.isin(final[truth != 0], [2, 5]))
    known = by_balance.outcome != UNKNOWN
    np.testing.assert_array_equal(final[known], truth[known])


def test_a_failing_box_takes_its_most_frequent_failure():
    """A box whose corners fail as DIVERGED three times and SINGULAR once is painted
    DIVERGED; on a tie, the smaller code."""
    settings = RefineSettings(coarse=4, audit_rounds=0, boundaries="balance")
    truth = np.full((5, 1, 5, 1), 2, np.int8)
    truth[4, 0, 4, 0] = 5
    refinement, _ = run(truth, settings)
    assert refinement.final_outcome()[2, 0, 2, 0] == 2
    truth[4, 0, 0, 0] = 5  # two of each
    refinement, _ = run(truth, settings)
    assert refinement.final_outcome()[2, 0, 2, 0] == 2


def test_balance_mode_audits_and_mirrors_on_balance_only():
    """The mirror check and the audit see failure kinds as one: a mirror pair whose sides
    fail differently is not off, and no audit mismatch is a change of failure kind."""
    truth = two_failures()
    settings = RefineSettings(coarse=8, audit=0.2, audit_rounds=2, boundaries="balance")
    refinement, _ = run(truth, settings, checks=RefineChecks(mirror=True))
    for audit in refinement.audits:
        for guess, found in audit["mismatches"]:
            assert (guess == 0) != (found == 0)
    final = refinement.final_outcome()
    np.testing.assert_array_equal(final == 0, truth == 0)


def test_a_config_without_the_key_keeps_its_fingerprint():
    assert "boundaries" not in RefineSettings().as_fingerprint()
    assert RefineSettings(boundaries="balance").as_fingerprint()["boundaries"] == "balance"


CONFIG = """
[model]
g = 9.8
z_final = 1.0
[controllers]
names = ["orbital_energy"]
[grid]
x0 = { start = -0.5, stop = 0.5, num = 5 }
z0 = { value = 1.0 }
xd0 = { start = -1.5, stop = 1.5, num = 5 }
zd0 = { value = 0.0 }
[refine]
"""


def test_boundaries_in_a_config():
    assert parse_config(CONFIG + 'boundaries = "balance"').refine.boundaries == "balance"
    plain = parse_config(CONFIG + "coarse = 4")
    assert plain.refine.boundaries == "outcome"
    assert "boundaries" not in plain.fingerprint()
    with pytest.raises(ConfigError, match="boundaries = 'kinds': allowed: 'outcome', 'balance'"):
        parse_config(CONFIG + 'boundaries = "kinds"')


def test_coarse_per_axis():
    """``coarse = { x0 = 8, z0 = 2, xd0 = 8, zd0 = 2 }``: each axis its own lattice, so a
    short axis is not a lattice of its two ends."""
    config = parse_config(CONFIG + "coarse = { x0 = 8, z0 = 2, xd0 = 8, zd0 = 2 }")
    assert config.refine.coarse == (8, 2, 8, 2)
    truth = two_failures((33, 5, 33, 5))
    settings = RefineSettings(coarse=(8, 2, 8, 2), audit_rounds=0)
    asked = np.unravel_index(Refinement(truth.shape, settings, 0).first_round(), truth.shape)
    refinement = run(truth, settings)[0]
    assert sorted(set(asked[1])) == [0, 2, 4] and sorted(set(asked[0])) == [0, 8, 16, 24, 32]
    np.testing.assert_array_equal(refinement.final_outcome(), truth)
    # One integer is the old setting, fingerprint included.
    assert parse_config(CONFIG + "coarse = 8").refine.as_fingerprint()["coarse"] == 8
    with pytest.raises(ConfigError, match="missing zd0"):
        parse_config(CONFIG + "coarse = { x0 = 8, z0 = 2, xd0 = 8 }")
    with pytest.raises(ConfigError, match=r"coarse.z0 = 0: must be > 0"):
        parse_config(CONFIG + "coarse = { x0 = 8, z0 = 0, xd0 = 8, zd0 = 2 }")
