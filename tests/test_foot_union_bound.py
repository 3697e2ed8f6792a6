"""The union of (7) shifted over a finite foot (``constant_cop_bound``): the outer bound of
every law that holds its CoP still, exact against a dense scan over the CoP, compared as a
bound (no such law balances outside it) and drawn from its formula on a foot's Fig 6."""

import dataclasses

import numpy as np
import pytest

import vhip_jax
from helpers import config_text, keep_drawn
from vhip_jax.analysis.bound_violations import bound_violations, holds_cop_still
from vhip_jax.analysis.comparison import compare_result
from vhip_jax.closed_forms import (
    CLOSED_FORMS,
    best_constant_cop_condition,
    constant_cop_bound_condition,
    necessary_condition,
)
from vhip_jax.core.foot import Foot
from vhip_jax.plotting import fig6_foot, roa_figures
from vhip_jax.plotting.ratio_lines import GID_PREFIX, shifted_boundary

G, ZF = 9.8, 1.0
#: CoPs of the dense scan, per foot [-].
SCAN = 2001
#: Feet: symmetric, asymmetric, a heel only [m].
FEET = (Foot(0.1, 0.1), Foot(0.05, 0.12), Foot(0.08, 0.0))


def states():
    """A small 4D grid off the foot's edges (a start on an edge is on it to rounding, which
    the scan's CoPs do not round), with z0 < 0, = 0 and > 0, and zd0 of both signs."""
    x0 = np.linspace(-0.5, 0.5, 38)
    z0 = np.array([-0.2, 0.0, 0.3, 1.0, 1.4])
    xd0 = np.linspace(-1.5, 1.5, 31)
    zd0 = np.array([-1.0, -0.3, 0.0, 0.4, 2.5])
    return np.meshgrid(x0, z0, xd0, zd0, indexing="ij")


def scanned(x0, z0, xd0, zd0, foot):
    """(7) for some of ``SCAN`` CoPs held still in the foot: the reference."""
    held = np.zeros(x0.shape, bool)
    for r in np.linspace(-foot.heel, foot.toe, SCAN):
        held |= necessary_condition(x0 - r, z0, xd0, zd0, G)
    return held


@pytest.mark.parametrize("foot", FEET)
def test_the_bound_equals_a_dense_scan_over_the_cop(foot):
    x0, z0, xd0, zd0 = states()
    exact = constant_cop_bound_condition(x0, z0, xd0, zd0, G, ZF, foot)
    moving = xd0 != 0  # at rest in x: the vertical motion, which no shifted (7) holds
    reference = scanned(x0, z0, xd0, zd0, foot)
    assert np.array_equal(exact[moving], reference[moving])
    assert 0 < exact.sum() < exact.size
    above = (x0 >= -foot.heel) & (x0 <= foot.toe)
    assert np.array_equal(exact[~moving], (above & (z0 > 0))[~moving])


@pytest.mark.parametrize("foot", FEET)
def test_the_bound_holds_the_25_union(foot):
    """(7) is necessary for (25), so the (25) union lies inside the (7) union."""
    x0, z0, xd0, zd0 = states()
    bound = constant_cop_bound_condition(x0, z0, xd0, zd0, G, ZF, foot)
    union = best_constant_cop_condition(x0, z0, xd0, zd0, G, ZF, foot)
    assert union.sum() > 0
    assert not np.any(union & ~bound)


def test_the_bound_is_registered_as_a_bound_of_a_foot():
    form = CLOSED_FORMS["constant_cop_bound"]
    assert form.bound and form.needs_foot and form.kind == "region"
    assert form.ratio_threshold is None  # not a ratio through the ankle: no bisection on it
    assert form.shifted_ratio_threshold is not None
    assert not any(f.bound for n, f in CLOSED_FORMS.items() if n != "constant_cop_bound")


def test_its_plane_boundary_is_the_ratio_of_7_through_the_edges():
    """On a plane of one z0 > 0 and zd0, the rays xd0 = a0* (x0 + heel), a0* (x0 - toe)
    split the plane as the mask does."""
    foot = Foot(0.05, 0.12)
    form = CLOSED_FORMS["constant_cop_bound"]
    for z0, zd0 in ((1.0, 0.0), (0.7, -0.4), (1.2, 0.5)):
        ratio = form.shifted_ratio_threshold(z0, zd0, G, ZF)
        x0 = np.array([-0.3, -0.3, 0.4, 0.4])
        # Behind the heel the ray is xd0 = -0.25 a0* > 0, ahead of the toe 0.28 a0* < 0.
        xd0 = -ratio * np.array([0.25 * 1.01, 0.25 * 0.99, -0.28 * 1.01, -0.28 * 0.99])
        held = constant_cop_bound_condition(x0, z0, xd0, zd0, G, ZF, foot)
        assert held.tolist() == [True, False, True, False]
    heel_side, toe_side = shifted_boundary(-1.0, 0.05, 0.12, (-0.5, 0.5), (-1.5, 1.5))
    assert heel_side[0].tolist() == [-0.5, -0.05, -0.05]
    assert np.allclose(heel_side[1], [0.45, 0.0, -1.5])
    assert toe_side[0].tolist() == [0.12, 0.12, 0.5]
    assert np.allclose(toe_side[1], [1.5, 0.0, -0.38])


@pytest.fixture(scope="module")
def foot_file(tmp_path_factory):
    """A Fig 6 plane on a 20 cm foot with the ankle's law, the constant-CoP law and the LIP's
    capture law (which moves its CoP)."""
    grid = {"x0": (-0.4, 0.4, 9), "z0": 1.0, "xd0": (-1.5, 1.5, 11)}
    text = config_text(["orbital_energy", "orbital_energy_cop", "lip_capture"], grid=grid)
    text = text.replace("[controllers]", "foot = { heel = 0.1, toe = 0.1 }\n[controllers]", 1)
    path = tmp_path_factory.mktemp("bound") / "foot.h5"
    return vhip_jax.run_sweep(vhip_jax.parse_config(text), path, progress=False)


def test_laws_holding_the_cop_still_balance_nothing_outside_the_bound(foot_file):
    result = vhip_jax.read_result_file(foot_file)
    assert "constant_cop_bound" in result.closed_forms
    assert holds_cop_still(result, "orbital_energy") and holds_cop_still(
        result, "orbital_energy_cop"
    )
    assert holds_cop_still(result, "lip_capture") is False
    entries = compare_result(result)["controllers"]
    for name in ("orbital_energy", "orbital_energy_cop"):
        assert entries[name]["bound_violations"] == {"constant_cop_bound": 0}
        balanced = result.controller(name)["balanced"].astype(bool)
        assert balanced.any()
    assert entries["lip_capture"]["bound_violations"] == {}


def test_a_law_balancing_outside_the_bound_counts_as_a_violation(foot_file):
    """The bound shrunk to nothing: every balanced state of a constant-CoP law violates it."""
    result = vhip_jax.read_result_file(foot_file)
    closed = {name: result.closed_form[name] for name in result.closed_form}
    closed["constant_cop_bound"] = np.zeros_like(closed["constant_cop_bound"])
    result = dataclasses.replace(result, closed_form=closed)
    balanced = int(result.controller("orbital_energy_cop")["balanced"].astype(bool).sum())
    assert bound_violations(result, "orbital_energy_cop") == {"constant_cop_bound": balanced}


def test_foot_fig6_draws_the_bound_as_lines_from_its_formula(foot_file, tmp_path, monkeypatch):
    drawn = keep_drawn(monkeypatch, fig6_foot)
    roa_figures.plot_result(vhip_jax.read_result_file(foot_file), "fig6", tmp_path / "f.png")
    (fig,) = drawn
    for ax in fig.axes:
        gids = [line.get_gid() for line in ax.get_lines()]
        assert gids.count(GID_PREFIX + "constant_cop_bound") == 2  # one polyline per edge
    labels = [t.get_text() for ax in fig.axes for t in ax.get_legend().get_texts()]
    assert any(label.startswith("(7) union: the outer bound") for label in labels)
