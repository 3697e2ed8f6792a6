"""The refinement's bookkeeping on known outcome arrays (no integration): what it asks
for, what it infers, and what its audit finds."""

import numpy as np
import pytest

from vhip_jax.sweep import refinement as refinement_module
from vhip_jax.sweep.refinement import (
    UNKNOWN,
    RefineChecks,
    Refinement,
    RefineSettings,
    lattice_axis,
    zero_lines,
)


def run(truth: np.ndarray, settings: RefineSettings, seed: int = 7, checks=None):
    """Refine ``truth`` (outcome codes of a grid): the refinement and every round asked."""
    refinement = Refinement(truth.shape, settings, seed, checks)
    rounds = [refinement.first_round()]
    while rounds[-1].size:
        rounds.append(refinement.next_round(truth.flat[rounds[-1]]))
    return refinement, rounds[:-1]


def disc(shape) -> np.ndarray:
    """0 inside a ball of radius 0.7 over the axes with several points, 2 outside."""
    axes = np.meshgrid(*[np.linspace(-1, 1, n) for n in shape], indexing="ij")
    return np.where(sum(a**2 for a in axes) < 0.49, 0, 2).astype(np.int8)


def test_lattice_takes_every_coarse_point_and_the_last():
    np.testing.assert_array_equal(lattice_axis(201, 16), [*range(0, 193, 16), 200])
    np.testing.assert_array_equal(lattice_axis(5, 16), [0, 4])  # min(coarse, n - 1)
    np.testing.assert_array_equal(lattice_axis(1, 16), [0])
    np.testing.assert_array_equal(lattice_axis(33, 16), [0, 16, 32])


def test_a_smooth_region_is_mapped_exactly_from_few_states():
    truth = disc((401, 1, 401, 1))
    refinement, rounds = run(truth, RefineSettings(coarse=16, audit=0.002))
    final = refinement.final_outcome()
    np.testing.assert_array_equal(final, truth)
    integrated = refinement.outcome != UNKNOWN
    assert integrated.sum() == sum(r.size for r in rounds)  # no state asked twice
    assert integrated.mean() < 0.05
    assert refinement.audit_clean and refinement.phase == "done"
    # Every state is integrated or inferred, never both.
    inferred = refinement.inferred() != UNKNOWN
    assert not (inferred & integrated).any() and (inferred | integrated).all()


def test_a_face_two_uniform_boxes_disagree_on_is_integrated():
    # The box [0, 16]^2 has four corners of outcome 0, but its neighbour [16, 32] x [0, 16]
    # (mixed: its corner (32, 0) is 5) splits into boxes of outcome 5 that hold part of
    # the face x = 16 from the right.
    truth = np.zeros((33, 1, 33, 1), np.int8)
    truth[16:33, 0, 5:13, 0] = 5
    truth[28:33, 0, 0:3, 0] = 5
    settings = RefineSettings(coarse=16, audit=0)
    refinement, _ = run(truth, settings)
    face = refinement.outcome[16, 0, 5:13, 0]
    assert (face == 5).all(), "the shared face was inferred instead of integrated"
    assert "faces" in phases_of(truth, settings)
    np.testing.assert_array_equal(refinement.final_outcome()[16], truth[16])


def phases_of(truth, settings):
    refinement = Refinement(truth.shape, settings, 0)
    asked, phases = refinement.first_round(), []
    while asked.size:
        phases.append(refinement.phase)
        asked = refinement.next_round(truth.flat[asked])
    return phases


def island(shape=(41, 1, 41, 1)) -> np.ndarray:
    """Outcome 1 everywhere but a 5 x 5 island of 0 between lattice points."""
    truth = np.ones(shape, np.int8)
    truth[18:23, 0, 18:23, 0] = 0
    return truth


def test_the_audit_finds_an_island_the_lattice_missed_and_refines_its_box():
    truth = island()
    blind, _ = run(truth, RefineSettings(coarse=16, audit=0))
    assert (blind.final_outcome() != truth).sum() == 25  # missed without an audit
    refinement, _ = run(truth, RefineSettings(coarse=16, audit=0.2, audit_rounds=3))
    np.testing.assert_array_equal(refinement.final_outcome(), truth)
    first = refinement.audits[0]
    assert first["sample"] == int(np.ceil(0.2 * (truth.size - 16)))  # all but the lattice
    assert set(first["mismatches"]) == {(1, 0)} and first["mismatches"][(1, 0)] >= 1
    # The smallest box holding the island, [16, 32]^2, was integrated in full.
    assert (refinement.outcome[16:33, 0, 16:33, 0] != UNKNOWN).all()
    assert refinement.audit_clean


def test_an_audit_count_and_exhausted_rounds():
    settings = RefineSettings(coarse=16, audit=3, audit_rounds=1)
    assert settings.sample_size(1000) == 3 and settings.sample_size(2) == 2
    assert RefineSettings(audit=0.002).sample_size(1001) == 3  # ceil
    refinement, _ = run(island(), RefineSettings(coarse=16, audit=1500, audit_rounds=1))
    assert len(refinement.audits) == 1 and not refinement.audit_clean


@pytest.mark.parametrize("shape", [(60, 5, 70, 4), (17, 1, 1, 33)])
def test_rounds_depend_on_the_seed_only_through_the_audit(shape):
    truth = disc(shape)
    a, rounds_a = run(truth, RefineSettings(coarse=8, audit=0.05), seed=1)
    b, rounds_b = run(truth, RefineSettings(coarse=8, audit=0.05), seed=1)
    c, rounds_c = run(truth, RefineSettings(coarse=8, audit=0.05), seed=2)
    assert all(np.array_equal(x, y) for x, y in zip(rounds_a, rounds_b))
    assert len(rounds_a) == len(rounds_b)
    # The splitting rounds are the same; the audit samples differ.
    first_audit = phases_of(truth, RefineSettings(coarse=8, audit=0.05)).index("audit")
    assert all(np.array_equal(x, y) for x, y in zip(rounds_a[:first_audit], rounds_c))
    assert not np.array_equal(rounds_a[first_audit], rounds_c[first_audit])
    assert (a.final_outcome() != UNKNOWN).all()


def twin_islands(shape=(41, 1, 41, 1)) -> np.ndarray:
    """Outcome 1 everywhere but two mirrored 5 x 5 islands of 0 between lattice points:
    rows 3-7 and their mirrors 33-37 (n - 1 - i), at xd0 columns 18-22 (their own mirror)."""
    truth = np.ones(shape, np.int8)
    truth[3:8, 0, 18:23, 0] = 0
    truth[33:38, 0, 18:23, 0] = 0
    np.testing.assert_array_equal(truth, truth[::-1, :, ::-1, :])
    return truth


def test_the_closed_form_check_integrates_every_inferred_disagreement():
    truth = twin_islands()
    blind, _ = run(truth, RefineSettings(coarse=16, audit=0))
    assert (blind.final_outcome() != truth).sum() == 50  # both islands inferred away
    # The closed form holds the left island (outcome 0 is balance): its inferred states
    # disagree with it, are integrated, and their box follows.
    region = np.zeros(truth.shape, bool)
    region[3:8, 0, 18:23, 0] = True
    checks = RefineChecks(closed_form=region, balanced=0)
    refinement, _ = run(truth, RefineSettings(coarse=16, audit=0), checks=checks)
    final = refinement.final_outcome()
    np.testing.assert_array_equal(final[:20], truth[:20])
    assert refinement.checked["closed form"] == 25
    assert (refinement.outcome[0:17, 0, 16:33, 0] != UNKNOWN).all()  # the island's box
    # The closed form only chose what to integrate: the right island, which it does not
    # hold, is still inferred away.
    assert (final[33:38, 0, 18:23, 0] == 1).all()


def test_outside_only_checks_the_balanced_states_the_region_leaves_out():
    truth = twin_islands()
    region = np.ones(truth.shape, bool)  # everything admitted: no balanced state outside
    checks = RefineChecks(closed_form=region, balanced=0, outside_only=True)
    refinement, _ = run(truth, RefineSettings(coarse=16, audit=0), checks=checks)
    assert refinement.checked["closed form"] == 0
    checks = RefineChecks(closed_form=region, balanced=0)  # all the inferred 1s disagree
    refinement, _ = run(truth, RefineSettings(coarse=16, audit=0), checks=checks)
    assert refinement.checked["closed form"] > 1000


def test_the_mirror_check_integrates_the_box_of_a_pair_off_until_none_is_left():
    truth = twin_islands()
    region = np.zeros(truth.shape, bool)
    region[3:8, 0, 18:23, 0] = True  # finds the left island only, as above
    checks = RefineChecks(closed_form=region, balanced=0, mirror=True)
    refinement, _ = run(truth, RefineSettings(coarse=16, audit=0), checks=checks)
    final = refinement.final_outcome()
    np.testing.assert_array_equal(final, truth)  # the right island through its mirror
    assert refinement.checked["mirror"] >= 25
    np.testing.assert_array_equal(final, final[::-1, :, ::-1, :])
    assert refinement.phase == "done"


def test_the_mirror_check_never_copies_a_side():
    # An asymmetric truth (an island on the left only): the mirror check integrates the
    # right side's box and finds its own outcomes there, so the pair stays off.
    truth = np.ones((41, 1, 41, 1), np.int8)
    truth[3:8, 0, 18:23, 0] = 0
    region = np.zeros(truth.shape, bool)
    region[3:8, 0, 18:23, 0] = True
    checks = RefineChecks(closed_form=region, balanced=0, mirror=True)
    refinement, _ = run(truth, RefineSettings(coarse=16, audit=0), checks=checks)
    np.testing.assert_array_equal(refinement.final_outcome(), truth)
    assert (refinement.outcome[32:41, 0, 16:33, 0] != UNKNOWN).all()  # the mirror box


def test_checks_off_in_the_settings_ask_nothing_more():
    truth = twin_islands()
    region = np.zeros(truth.shape, bool)
    region[3:8, 0, 18:23, 0] = True
    checks = RefineChecks(closed_form=region, balanced=0, mirror=True)
    off = dict(closed_form_check=False, follow_errors=False, mirror_check=False)
    refinement, _ = run(truth, RefineSettings(coarse=16, audit=0, **off), checks=checks)
    assert refinement.checked == {"closed form": 0, "errors": 0, "mirror": 0}
    assert (refinement.final_outcome() != truth).sum() == 50


def test_lines_near_x0_zero_halve_their_distance_to_it():
    x0 = np.linspace(-0.5, 0.5, 4001)
    np.testing.assert_array_equal(
        zero_lines(x0, 16), [1992, 1996, 1998, 1999, 2000, 2001, 2002, 2004, 2008]
    )
    np.testing.assert_array_equal(zero_lines(np.linspace(0, 1, 11), 4), [0, 1, 2])
    assert zero_lines(np.linspace(0.1, 1, 11), 16).size == 0
    assert zero_lines(np.linspace(-0.5, 0.5, 11), 1).tolist() == [5]  # a lattice of all


def test_lines_near_x0_zero_find_a_sliver_along_it():
    # A sliver of outcome 2 at x0 = +-1, +-2 steps from 0 (a law singular at x = 0), which
    # a lattice 16 steps wide infers away; the lines beside 0 give it boxes of its width.
    truth = np.ones((65, 1, 65, 1), np.int8)
    truth[29:32, 0, 8:60, 0] = 2
    truth[33:36, 0, 8:60, 0] = 2
    blind, _ = run(truth, RefineSettings(coarse=16, audit=0))
    assert (blind.final_outcome() != truth).any()
    lines = RefineChecks(lattice_lines=(zero_lines(np.linspace(-1, 1, 65), 16),))
    refinement, _ = run(truth, RefineSettings(coarse=16, audit=0), checks=lines)
    np.testing.assert_array_equal(refinement.final_outcome(), truth)
    assert (refinement.outcome != UNKNOWN).mean() < 0.5


def band(shape=(129, 1, 129, 1)) -> np.ndarray:
    """Outcome 1 everywhere but a band of 0 two states wide along the diagonal
    ``k = i / 2 + 20`` (as the balanced band of a capture-point law along ``xd0 = -w x0``),
    narrower than a lattice 16 steps wide, so that most of it is inferred away."""
    truth = np.ones(shape, np.int8)
    for i in range(shape[0]):
        truth[i, 0, i // 2 + 20 : i // 2 + 22, 0] = 0
    return truth


def test_an_error_found_is_followed_along_its_feature_to_its_ends():
    truth = band()
    blind, _ = run(truth, RefineSettings(coarse=16, audit=0))
    missed = (blind.final_outcome() != truth).sum()
    assert missed > 100
    # The closed form holds a short piece of the band: the check finds it wrongly inferred,
    # and the errors are followed from there along the band.
    region = np.zeros(truth.shape, bool)
    region[60:64] = truth[60:64] == 0
    checks = RefineChecks(closed_form=region, balanced=0)
    refinement, _ = run(truth, RefineSettings(coarse=16, audit=0), checks=checks)
    np.testing.assert_array_equal(refinement.final_outcome(), truth)
    assert refinement.checked["errors"] > 0
    assert (refinement.outcome != UNKNOWN).mean() < 0.6  # the boxes along it, not the grid
    unfollowed, _ = run(
        truth, RefineSettings(coarse=16, audit=0, follow_errors=False), checks=checks
    )
    assert (unfollowed.final_outcome() != truth).sum() > missed // 2


def test_each_outcome_s_boxes_cover_the_states_they_hold():
    """The packed difference arrays of _fill give, per outcome, the states its closed boxes
    hold (boxes sharing faces and corners, more outcomes than one packed word holds)."""
    rng = np.random.default_rng(5)
    for shape in [(40, 1, 33, 1), (9, 7, 11, 5), (1, 1, 12, 1)]:
        lows = rng.integers(0, np.array(shape), (300, 4))
        highs = np.minimum(lows + rng.integers(0, 4, (300, 4)), np.array(shape) - 1)
        boxes = np.stack([lows, highs], axis=1)
        outcomes = rng.integers(0, 9, 300).astype(np.int8)
        values = np.unique(outcomes)
        coverage = refinement_module._covered_by_value(shape, boxes, outcomes, values)
        for value in values:
            holders = np.zeros(shape, int)
            for lo, hi in boxes[outcomes == value]:
                holders[tuple(slice(a, b + 1) for a, b in zip(lo, hi))] += 1
            assert holders.max() <= 16  # as for a refinement's boxes: at most 2^d per state
            np.testing.assert_array_equal(coverage[value], holders > 0)


def _painted_one_by_one(refinement) -> np.ndarray:
    """The smallest box of each state as its definition reads: every uniform box painted
    over the grid, the largest first (stable), the last painter of a state winning."""
    boxes = refinement._boxes()
    volume = np.prod(boxes[:, 1] - boxes[:, 0] + 1, axis=1)
    box_of = np.full(refinement.shape, -1, np.int32)
    for number in np.argsort(-volume, kind="stable"):
        lo, hi = boxes[number]
        box_of[tuple(slice(a, b + 1) for a, b in zip(lo, hi))] = number
    return box_of


@pytest.mark.parametrize(
    ("shape", "coarse"), [((33, 1, 47, 1), 8), ((17, 5, 21, 3), 4), ((9, 9, 9, 9), (4, 2, 4, 2))]
)
@pytest.mark.parametrize("boundaries", ["outcome", "balance"])
def test_the_smallest_box_of_each_state_is_the_one_by_one_painting(
    shape, coarse, boundaries, monkeypatch
):
    """Boxes of equal volume share faces: there the box of the highest index wins, and a
    smaller box wins over a larger one, as painting them one by one gives."""
    rng = np.random.default_rng(1)
    x = np.indices(shape) / np.array(shape).reshape(-1, 1, 1, 1, 1)
    truth = (((x[0] - 0.5) ** 2 + (x[2] - 0.4) ** 2) < 0.1).astype(np.int8) * 3
    truth[rng.random(shape) < 0.01] = 5
    refinement = Refinement(shape, RefineSettings(coarse=coarse, boundaries=boundaries), 7)
    indices = refinement.first_round()
    while indices.size and refinement.phase in ("lattice", "refine", "faces"):
        indices = refinement.next_round(truth.flat[indices])
    assert len(refinement._boxes()) > 100
    painted = _painted_one_by_one(refinement)
    np.testing.assert_array_equal(refinement._paint_smallest_boxes(), painted)
    # Few states are searched for, many looked up on the painted grid: the same boxes.
    states = rng.choice(truth.size, 200, replace=False)
    for paint_ns in (0, 10**9):
        monkeypatch.setattr(refinement_module, "_PAINT_NS_PER_STATE", paint_ns)
        np.testing.assert_array_equal(refinement._box_of_states(states), painted.flat[states])


def _dilated(mask: np.ndarray) -> np.ndarray:
    """``mask`` grown by one state along every axis of several points, diagonals
    included: one shifted OR per axis and side."""
    grown = mask.copy()
    for axis in range(mask.ndim):
        if mask.shape[axis] < 2:
            continue
        step = grown.copy()
        ahead = [slice(None)] * mask.ndim
        behind = [slice(None)] * mask.ndim
        ahead[axis], behind[axis] = slice(1, None), slice(None, -1)
        step[tuple(ahead)] |= grown[tuple(behind)]
        step[tuple(behind)] |= grown[tuple(ahead)]
        grown = step
    return grown


@pytest.mark.parametrize("shape", [(12, 1, 12, 1), (7, 3, 9, 4), (1, 1, 5, 1)])
def test_the_neighbourhood_of_states_is_their_dilation(shape):
    rng = np.random.default_rng(3)
    mask = rng.random(shape) < 0.05
    mask.flat[0] = mask.flat[-1] = True  # corners: the neighbourhood stops at the grid
    found = refinement_module._neighbourhood(np.flatnonzero(mask), shape)
    np.testing.assert_array_equal(found, np.flatnonzero(_dilated(mask)))


@pytest.mark.parametrize("boundaries", ["outcome", "balance"])
def test_the_checks_found_from_integrated_states_are_their_grid_definitions(boundaries):
    """The errors and mirror checks look at the integrated states and the pairs first
    painted off, not at the whole grid each round: after every round they ask for what
    the definitions over the whole grid give."""
    truth = disc((61, 1, 61, 1))
    truth[30:33, 0, 5:50, 0] = 5  # a thin band the lattice misses in part
    rng = np.random.default_rng(1)
    flipped = rng.choice(truth.size, 40, replace=False)  # balance flipped: no mirror symmetry
    truth.flat[flipped] = np.where(truth.flat[flipped] == 0, 3, 0)
    settings = RefineSettings(coarse=8, boundaries=boundaries)
    refinement = Refinement(truth.shape, settings, 7, RefineChecks(balanced=0, mirror=True))
    asked, compared = refinement.first_round(), 0
    while asked.size:
        asked = refinement.next_round(truth.flat[asked])
        if refinement._first is None:
            continue
        inferred = refinement.inferred()
        key, outcome = refinement._key, refinement.outcome
        integrated = outcome != UNKNOWN
        wrong = (refinement._first != UNKNOWN) & (key(outcome) != key(refinement._first))
        wrong = (wrong | refinement._conflict) & integrated
        beside = np.flatnonzero(_dilated(wrong) & (inferred != UNKNOWN))
        expected = refinement._unknown_in_boxes_of(beside) if wrong.any() else beside[:0]
        np.testing.assert_array_equal(refinement._errors_wanted(inferred), expected)
        final = key(np.where(integrated, outcome, inferred))
        twin = final[::-1, :, ::-1, :]
        off = (final != twin) & (final != UNKNOWN) & (twin != UNKNOWN) & (inferred != UNKNOWN)
        expected = refinement._unknown_in_boxes_of(np.flatnonzero(off))
        np.testing.assert_array_equal(refinement._mirror_wanted(inferred), expected)
        compared += 1
    assert compared >= 3 and refinement.checked["errors"] and refinement.checked["mirror"]
