"""Every disagreement between a map and its closed form gets a reason from its own
trajectory (:mod:`vhip_jax.analysis.disagreement_reasons`): near ``x0 = 0`` the horizon
explains them all, a closed form shifted by 5 % leaves real mismatches unexplained, the
limits explain what they remove, and the figures draw the explained ones as their own thin
class, keeping crosses for the rest."""

import h5py
import numpy as np
import pytest
from matplotlib.colors import same_color, to_rgb
from matplotlib.lines import Line2D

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
from vhip_jax.controllers import display_name
from vhip_jax.core.outcomes import LIMIT_OUTCOMES, Outcome
from vhip_jax.plotting import fig5_figure, fig6_figure, limits_panels, roa_figures
from vhip_jax.plotting.style import EXPLAINED_COLOR

from helpers import G, Z_FINAL, config_text, keep_drawn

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


def marks(fig, marker, color=None) -> int:
    """Points drawn with ``marker`` (in ``color``) on the figure's axes."""
    return sum(
        len(line.get_xdata())
        for ax in fig.axes
        for line in ax.get_lines()
        if line.get_marker() == marker and (color is None or same_color(line.get_color(), color))
    )


@pytest.fixture
def drawn(monkeypatch):
    """The figures Fig 6 draws (and its limits panels), kept as they are saved."""
    return keep_drawn(monkeypatch, fig6_figure, limits_panels)


def legend(fig) -> list:
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    return [text.get_text() for item in legends for text in item.get_texts()]


def test_the_figure_draws_the_explained_apart_and_crosses_the_rest(near_foot, tmp_path, drawn):
    full, refined = near_foot
    flipped = tmp_path / "flipped.h5"  # a real mismatch at two states: crossed
    flipped.write_bytes(full.read_bytes())
    with h5py.File(flipped, "r+") as f:
        values = f["closed_form/orbital_energy_25"]
        values[0, 0, :2, 0] = 1 - values[0, 0, :2, 0]
    for path in (full, refined, flipped):
        result = vhip_jax.read_result_file(path)
        roa_figures.plot_result(result, "fig6", tmp_path / f"{path.stem}.png")
        fig = drawn[-1]
        labels = " | ".join(legend(fig))
        explained = unexplained = 0
        for name in LAWS:
            entry = entries(path)[name]
            reasons = entry["disagreements_explained"]
            form = CLOSED_FORMS[result.controller(name).closed_form]
            head = f"{display_name(name)} vs {form.equation} disagree"
            words = f"beyond the horizon {reasons[HORIZON]:,}"
            assert f"{head}, explained (" in labels and words in labels
            count = entry["disagreements_unexplained"]
            assert f"{head}, unexplained: {count} state" in labels
            explained += sum(reasons.values())
            unexplained += count
        assert marks(fig, "o", EXPLAINED_COLOR) == explained
        assert marks(fig, "x") == unexplained
        handles = [h for h in fig.legends[0].legend_handles if isinstance(h, Line2D)]
        assert any(h.get_color() == EXPLAINED_COLOR for h in handles)


def test_the_figure_crosses_a_real_mismatch(plane, tmp_path, drawn):
    copy = tmp_path / "shifted.h5"
    copy.write_bytes(plane.read_bytes())
    with h5py.File(copy, "r+") as f:
        values = f["closed_form/orbital_energy_25"]
        values[...] = np.roll(values[()], 1, axis=2)  # one xd0 step up: the boundary moves
    entry = entries(copy)["orbital_energy"]
    assert entry["disagreements_unexplained"] > 0
    roa_figures.plot_result(vhip_jax.read_result_file(copy), "fig6", tmp_path / "s.png")
    fig = drawn[-1]
    assert marks(fig, "x") == entry["disagreements_unexplained"]
    assert marks(fig, "o", EXPLAINED_COLOR) == sum(entry["disagreements_explained"].values())


def test_fig5_dots_the_explained_in_3d_and_on_its_z0_slices(tmp_path, drawn, monkeypatch):
    """Fig 5 near the foot, at three z0: the explained disagreements are dots in 3D and on
    each z0 slice, none crossed."""
    keep_drawn(monkeypatch, fig5_figure, figures=drawn)
    path = sweep(tmp_path, "fig5", ["orbital_energy"], grid={**NEAR_FOOT, "z0": (0.9, 1.1, 3)})
    entry = entries(path)["orbital_energy"]
    explained = sum(entry["disagreements_explained"].values())
    assert explained > 0 and entry["disagreements_unexplained"] == 0
    roa_figures.plot_result(vhip_jax.read_result_file(path), "fig5", tmp_path / "fig5.png")
    fig = drawn[-1]
    three_d, plane_ax = fig.axes
    dots = [c for c in three_d.collections if c.get_offsets().shape[0] and is_explained(c)]
    assert sum(len(c.get_offsets()) for c in dots) == explained
    assert marks(fig, "o", EXPLAINED_COLOR) == explained  # every z0 value is a slice here
    assert marks(fig, "x") == 0
    labels = " | ".join(legend(fig))
    assert "disagreement, explained (" in labels and "of them explained)" in labels


def is_explained(collection) -> bool:
    colors = collection.get_facecolor()
    return len(colors) > 0 and np.allclose(colors[0][:3], to_rgb(EXPLAINED_COLOR))
