"""The refinement's bookkeeping on known outcome arrays (no integration): what it asks
for, what it infers, and what its audit finds."""

import numpy as np
import pytest

from vhip_jax.sweep.refinement import UNKNOWN, Refinement, RefineSettings, lattice_axis


def run(truth: np.ndarray, settings: RefineSettings, seed: int = 7):
    """Refine ``truth`` (outcome codes of a grid): the refinement and every round asked."""
    refinement = Refinement(truth.shape, settings, seed)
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
