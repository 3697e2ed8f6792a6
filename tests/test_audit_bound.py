"""The audit of a refined sweep in words, with its 95 % upper bound on the share of the
inferred states that are wrong (one-sided Clopper-Pearson, no scipy)."""

import math

import pytest

from vhip_jax.analysis.audit_bound import (
    clopper_pearson_upper,
    drawn_from,
    inferred_error_bound,
    percent_at_most,
)
from vhip_jax.analysis.summary import audit_text


@pytest.mark.parametrize(
    "k, n, expected",
    # Beta(k + 1, n - k) quantiles at 0.95 (scipy.stats.beta.ppf, computed once).
    [(1, 10, 0.39416330243650466), (3, 1000, 0.007735244718479458)],
)
def test_the_bound_is_the_beta_quantile(k, n, expected):
    assert clopper_pearson_upper(k, n) == pytest.approx(expected, rel=1e-9)


def test_with_no_mismatch_the_bound_is_about_three_over_n():
    bound = clopper_pearson_upper(0, 1000)
    assert bound == pytest.approx(1 - 0.05 ** (1 / 1000), rel=1e-12)
    assert 2.9e-3 < bound < 3.0e-3  # the rule of three


def test_the_bound_grows_with_mismatches_and_falls_with_the_sample():
    assert clopper_pearson_upper(2, 500) < clopper_pearson_upper(3, 500)
    assert clopper_pearson_upper(2, 5000) < clopper_pearson_upper(2, 500)
    assert clopper_pearson_upper(0, 0) == 1.0 and clopper_pearson_upper(4, 4) == 1.0


@pytest.mark.parametrize("k, n, confidence", [(3, 2, 0.95), (-1, 5, 0.95), (0, 5, 1.0)])
def test_a_bound_of_nothing_is_refused(k, n, confidence):
    with pytest.raises(ValueError):
        clopper_pearson_upper(k, n, confidence)


@pytest.mark.parametrize(
    "share, text", [(9.45e-5, "0.0095"), (0.95, "95"), (0.0123, "1.3"), (0.0, "0")]
)
def test_percentages_round_up_so_they_stay_bounds(share, text):
    assert percent_at_most(share) == text
    assert float(text) >= 100 * share


ROUNDS = [
    {"phase": "coarse", "states": 400},
    {"phase": "boundary", "states": 900},
    {"phase": "audit", "states": 50},
    {"phase": "boundary", "states": 30},
]


def test_the_last_round_drew_from_what_is_inferred_and_integrated_after_it():
    assert drawn_from(ROUNDS, 8000) == 8000 + 50 + 30
    assert drawn_from([{"phase": "coarse", "states": 4}], 10) is None
    assert drawn_from(None, 10) is None


def test_the_bound_scales_from_the_drawn_states_to_those_left():
    audit = {"verdict": "clean", "rounds": [{"sample": 50, "mismatches": {}}]}
    bound = inferred_error_bound(audit, 8000, 8080)
    assert bound["round"] == 0 and bound["wrong"] == 0
    assert bound["share_of_drawn"] == pytest.approx(clopper_pearson_upper(0, 50))
    assert bound["states"] == math.floor(bound["share_of_drawn"] * 8080)
    assert bound["share"] == pytest.approx(bound["share_of_drawn"] * 8080 / 8000)
    assert inferred_error_bound({"verdict": "none", "rounds": []}, 8000, 8080) is None


def test_a_clean_audit_in_words_carries_its_bound():
    audit = {"verdict": "clean", "rounds": [{"sample": 50, "mismatches": {}}]}
    text = audit_text(audit, 8000, ROUNDS)
    assert text.startswith("audit clean: 0 of 50 sampled inferred states wrong once integrated")
    share = percent_at_most(inferred_error_bound(audit, 8000, 8080)["share"])
    assert f"at most {share} % (" in text and "of the 8,000 inferred states are wrong" in text
    assert "95 % confidence, from that sample" in text


def test_mismatches_read_from_inferred_to_integrated():
    audit = {
        "verdict": "rounds exhausted",
        "rounds": [
            {"sample": 50, "mismatches": {"BALANCED->FELL": 2}},
            {"sample": 40, "mismatches": {"SINGULAR->TIMEOUT": 1}},
        ],
    }
    rounds = [*ROUNDS, {"phase": "audit", "states": 40}]
    text = audit_text(audit, 7000, rounds)
    assert "all 2 audit rounds, as many as [refine] audit_rounds allows" in text
    assert "round 0: 2 of 50 sampled inferred states wrong once integrated" in text
    assert "(inferred BALANCED, integrated FELL 2)" in text
    assert "round 1: 1 of 40 (inferred SINGULAR, integrated TIMEOUT 1)" in text
    assert "from round 1's sample" in text


def test_no_audit_says_that_nothing_bounds_the_inferred_states():
    assert audit_text(None) == "audit: not finished"
    text = audit_text({"verdict": "none", "rounds": []}, 100, ROUNDS)
    assert "nothing bounds how many inferred states are wrong" in text
    assert audit_text({"verdict": "clean", "rounds": []}, 0, ROUNDS).endswith(
        "no state inferred, every state integrated"
    )
