"""Every disagreement between a map and its closed form gets a reason from its own
trajectory (:mod:`vhip_jax.analysis.disagreement_reasons`): near ``x0 = 0`` the horizon
explains them all, a closed form shifted by 5 % leaves real mismatches unexplained, the
limits explain what they remove."""

import h5py
import numpy as np
import pytest

import vhip_jax
from vhip_jax.analysis.disagreement_reasons import (
    HORIZON,
    LABELS,
    LIMITS,
    REASONS,
    SINGULAR,
    UNEXPLAINED,
    classify,
    disagreement_reasons,
)
from vhip_jax.closed_forms import CLOSED_FORMS
from vhip_jax.core.outcomes import LIMIT_OUTCOMES, Outcome

from helpers import G, Z_FINAL, config_text

LAWS = ("orbital_energy", "clipped")
#: A Fig 6 slice near x0 = 0, where the paths that (25) and (7) admit climb kilometres.
NEAR_FOOT = {"x0": (-0.004, 0.004, 9), "xd0": (-1.2, 1.2, 13)}
#: The default horizon (200 s), the programs other tests compile: a shorter one costs no
#: less (the compile is most of it), and at 200 s the paths near x0 = 0 both time out and
#: end SINGULAR kilometres up.
SOLVER = None
#: A plane away from the foot, fine enough for a 5 % shift of (25) to hold grid states.
PLANE = {"x0": (-0.5, 0.5, 21), "xd0": (-1.5, 1.5, 41)}


def sweep(folder, name, controllers=LAWS, refine="", **options):
    text = config_text(controllers, solver=SOLVER, **options) + refine
    return vhip_jax.run_sweep(vhip_jax.parse_config(text), folder / f"{name}.h5", progress=False)


@pytest.fixture(scope="module")
def near_foot(tmp_path_factory):
    """``(full, refined)``: the slice near the foot swept in full and boundary-adaptively."""
    folder = tmp_path_factory.mktemp("near_foot")
    full = sweep(folder, "full", grid=NEAR_FOOT)
    refined = sweep(folder, "refined", grid=NEAR_FOOT, refine="[refine]\ncoarse = 8\n")
    return full, refined


@pytest.fixture(scope="module")
def plane(tmp_path_factory):
    return sweep(tmp_path_factory.mktemp("plane"), "plane", ["orbital_energy"], grid=PLANE)


def entries(path) -> dict:
    return vhip_jax.compare_result(vhip_jax.read_result_file(path))["controllers"]


def test_near_the_foot_every_disagreement_is_beyond_the_horizon(near_foot):
    full, refined = near_foot
    for path in (full, refined):
        result = vhip_jax.read_result_file(path)
        for name in LAWS:
            entry = entries(path)[name]
            assert entry["disagreements"] > 0, name  # the effect is there at this horizon
            assert entry["disagreements_unexplained"] == 0, (path.stem, name, entry)
            assert entry["disagreements_inferred"] == 0  # a refined sweep integrates them
            explained = entry["disagreements_explained"]
            assert set(explained) == set(REASONS)
            assert explained[HORIZON] > 0 and explained[SINGULAR] > 0
            assert explained[LIMITS] == 0
            assert sum(explained.values()) == entry["disagreements"]
            # Each of them: the closed form admits it, the map does not, and it timed out
            # at t_max or climbed above 10 z_final (SINGULAR up there).
            data = result.controller(name)
            form = result.closed_form[data.closed_form].astype(bool)
            differ = form != data["balanced"].astype(bool)
            assert form[differ].all()
            outcome, max_z = data["outcome"][differ], data["max_z"][differ]
            assert np.all((outcome == Outcome.TIMEOUT) | (max_z > 10 * Z_FINAL))
            assert np.all(max_z > 100 * Z_FINAL)  # kilometres up
    # The refined sweep finds the full sweep's disagreements, with the same reasons.
    for name in LAWS:
        assert (
            entries(refined)[name]["disagreements_explained"]
            == (entries(full)[name]["disagreements_explained"])
        )


def test_an_inferred_disagreement_is_unexplained(near_foot, tmp_path):
    """A disagreeing state left inferred (here: the closed form of a copy flipped at inferred
    states) has no trajectory, so no reason."""
    _, refined = near_foot
    result = vhip_jax.read_result_file(refined)
    inferred = np.flatnonzero(~result.controller("orbital_energy").simulated)[:3]
    assert len(inferred) == 3
    copy = tmp_path / "flipped.h5"
    copy.write_bytes(refined.read_bytes())
    with h5py.File(copy, "r+") as f:
        values = f["closed_form/orbital_energy_25"]
        flat = values[()].reshape(-1)
        flat[inferred] = 1 - flat[inferred]
        values[...] = flat.reshape(values.shape)
    before, after = entries(refined)["orbital_energy"], entries(copy)["orbital_energy"]
    assert after["disagreements"] == before["disagreements"] + 3
    assert after["disagreements_inferred"] == after["disagreements_unexplained"] == 3
    assert after["disagreements_explained"] == before["disagreements_explained"]


@pytest.mark.parametrize("factor", [1.05, 1 / 1.05])
def test_a_closed_form_shifted_by_five_percent_is_not_explained_away(plane, tmp_path, factor):
    """(25) with its boundary moved by 5 % along each xd0 ray (the region widened, then
    narrowed): the states between the two boundaries balance, or fail, within a second and
    low; no reason holds for them."""
    assert entries(plane)["orbital_energy"]["disagreements_unexplained"] == 0
    result = vhip_jax.read_result_file(plane)
    x0, z0, xd0, zd0 = np.meshgrid(*result.grid.axes.values(), indexing="ij")
    form = CLOSED_FORMS["orbital_energy_25"]
    shifted = form.evaluate(x0, z0, xd0 * factor, zd0, G, Z_FINAL).astype("u1")
    copy = tmp_path / "shifted.h5"
    copy.write_bytes(plane.read_bytes())
    with h5py.File(copy, "r+") as f:
        f["closed_form/orbital_energy_25"][...] = shifted
    entry = entries(copy)["orbital_energy"]
    assert entry["disagreements"] > 0
    assert entry["disagreements_unexplained"] == entry["disagreements"]
    # The same through the module, given the shifted values instead of the stored ones.
    reasons = disagreement_reasons(result, "orbital_energy", shifted)
    assert reasons.unexplained == entry["disagreements"] and reasons.explained == 0


def test_the_limits_explain_what_they_remove(tmp_path):
    path = sweep(
        tmp_path, "limited", ["orbital_energy"], grid=PLANE, limits="leg_length = { max = 1.1 }"
    )
    result = vhip_jax.read_result_file(path)
    entry = entries(path)["orbital_energy"]
    assert entry["disagreements_explained"][LIMITS] > 0
    assert entry["confusion"]["simulated_only"] == 0  # a limit only removes states
    reasons = disagreement_reasons(result, "orbital_energy")
    codes = reasons.grid().reshape(-1)
    outcome = result.controller("orbital_energy")["outcome"].reshape(-1)
    limited = codes == LABELS.index(LIMITS)
    assert np.isin(outcome[limited], [int(o) for o in LIMIT_OUTCOMES]).all()
    # Every limit outcome in the region is the limits' doing; the rest have other reasons.
    region = result.closed_form["orbital_energy_25"].reshape(-1).astype(bool)
    assert limited.sum() == np.sum(region & np.isin(outcome, [int(o) for o in LIMIT_OUTCOMES]))


def test_the_order_of_precedence():
    """limits, then singular, then horizon; an inferred state, a state the map balances
    outside the closed form and a failure low and early have no reason."""
    T = Outcome.TIMEOUT
    cases = [  # outcome, admitted, max_z, t_end, integrated, limits active, label
        (Outcome.LEG_LENGTH_LIMIT, True, 50.0, 200.0, True, True, LIMITS),
        (Outcome.LEG_LENGTH_LIMIT, True, 1.0, 3.0, True, False, UNEXPLAINED),
        (Outcome.SINGULAR, True, 50.0, 80.0, True, False, SINGULAR),
        (Outcome.SINGULAR, True, 5.0, 80.0, True, False, UNEXPLAINED),
        (T, True, 1.5, 200.0, True, False, HORIZON),
        (T, True, 1.5, 150.0, True, False, UNEXPLAINED),  # not at t_max
        (Outcome.PULLED, True, 11.0, 9.0, True, False, HORIZON),  # climbed: any outcome
        (Outcome.PULLED, True, 1.2, 0.4, True, False, UNEXPLAINED),
        (T, True, np.nan, np.nan, False, False, UNEXPLAINED),  # inferred
        (Outcome.BALANCED, False, 5e4, 140.0, True, False, UNEXPLAINED),
    ]
    outcome, admitted, max_z, t_end, integrated, limits, labels = zip(*cases)
    for active in (False, True):
        chosen = [i for i, case in enumerate(limits) if case == active]
        codes = classify(
            np.array([int(outcome[i]) for i in chosen]),
            np.array([admitted[i] for i in chosen]),
            max_z=np.array([max_z[i] for i in chosen]),
            t_end=np.array([t_end[i] for i in chosen]),
            integrated=np.array([integrated[i] for i in chosen]),
            z_final=Z_FINAL,
            t_max=200.0,
            limits_active=active,
        )
        assert [LABELS[c] for c in codes] == [labels[i] for i in chosen]


def test_read_at_reads_the_fields_at_some_states(near_foot, rng):
    """``LazyArrays.read_at`` gives what a whole read gives, dense and sparse."""
    for path in near_foot:
        data = vhip_jax.read_result_file(path).controller("orbital_energy")
        flat = np.sort(rng.choice(data["outcome"].size, 40, replace=False))
        for field in ("outcome", "max_z", "t_end", "num_steps"):
            fresh = vhip_jax.read_result_file(path).controller("orbital_energy").fields
            np.testing.assert_array_equal(fresh.read_at(field, flat), data[field].ravel()[flat])
