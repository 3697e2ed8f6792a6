"""A finite foot: the CoP as a second input. Sweeps against their exact references, the
point foot unchanged, and the decision rules of a CoP held still and of a moving one."""

import numpy as np
import pytest

import vhip_jax
from helpers import LANES, config_text
from vhip_jax import Outcome
from vhip_jax.closed_forms import capture_point_offset
from vhip_jax.core.foot import Foot

LAWS = ["orbital_energy", "orbital_energy_cop", "lip_capture"]
REFERENCE = {
    "orbital_energy": "orbital_energy_25",
    "orbital_energy_cop": "orbital_energy_25_cop",
    "lip_capture": "capture_band",
}


def foot_text(heel, toe, *, g=9.8, z_final=1.0, grid=None, controllers=LAWS) -> str:
    text = config_text(controllers, grid=grid, g=g, z_final=z_final)
    return text.replace(
        f"z_final = {z_final!r}\n",
        f"z_final = {z_final!r}\nfoot = {{ heel = {heel!r}, toe = {toe!r} }}\n",
    )


def test_a_foot_of_zero_length_is_the_point_foot():
    point = vhip_jax.parse_config(config_text(LAWS[:1]))
    zero = vhip_jax.parse_config(foot_text(0.0, 0.0, controllers=LAWS[:1]))
    assert zero.settings.foot == Foot() and zero.fingerprint() == point.fingerprint()
    finite = vhip_jax.parse_config(foot_text(0.05, 0.1, controllers=LAWS[:1]))
    assert finite.settings.foot == Foot(0.05, 0.1) and finite.fingerprint() != point.fingerprint()
    with pytest.raises(vhip_jax.ConfigError, match=r"foot.heel = -0.05: must be >= 0"):
        vhip_jax.parse_config(foot_text(-0.05, 0.1))
    with pytest.raises(vhip_jax.ConfigError, match="model.foot"):
        vhip_jax.parse_config(foot_text(0.05, 0.1).replace("toe =", "tip ="))


def in_bands(result, reference: str, foot: Foot, g: float, z_final: float) -> np.ndarray:
    """States within 1 % of the reference's boundary along xd0, or whose capture point lies
    within 1 mm of a foot edge: where a grid state may fall either way."""
    form = result.closed_forms[reference]
    axes = np.meshgrid(*result.grid.axes.values(), indexing="ij")
    x0, z0, xd0, zd0 = axes

    def at(scale):
        return form.evaluate(
            x0, z0, xd0 * scale, zd0, g, z_final, *((foot,) if form.needs_foot else ())
        ).astype(bool)

    here = at(1.0)
    near_boundary = (at(0.99) != here) | (at(1.01) != here)
    xi0 = capture_point_offset(x0, z0, xd0, g)
    near_edge = (np.abs(xi0 + foot.heel) <= 1e-3) | (np.abs(xi0 - foot.toe) <= 1e-3)
    return near_boundary | near_edge


GRID = {"x0": (-0.4, 0.4, 21), "z0": (0.9, 1.0, 2), "xd0": (-1.5, 1.5, 31), "zd0": (-0.2, 0.0, 2)}


# An asymmetric and a symmetric foot, each under its own (g, z_final): the references hold
# for any foot and any g and z_final, and each pair of them is a sweep of its own.
@pytest.mark.parametrize("heel, toe, g, z_final", [(0.05, 0.1, 9.8, 1.0), (0.1, 0.1, 3.7, 0.9)])
def test_sweeps_agree_with_their_exact_references(tmp_path, heel, toe, g, z_final):
    grid = {**GRID, "z0": (0.9 * z_final, z_final, 2)}
    path = tmp_path / "foot.h5"
    vhip_jax.run_sweep(
        vhip_jax.parse_config(foot_text(heel, toe, g=g, z_final=z_final, grid=grid)),
        path,
        progress=False,
    )
    result = vhip_jax.read_result_file(path)
    assert result.attrs["foot_heel"] == heel and result.attrs["foot_toe"] == toe
    foot = Foot(heel, toe)
    for law in LAWS:
        data = result.controller(law)
        assert data.closed_form == REFERENCE[law]
        _, region = result.paired_closed_form(law)
        balanced = data["outcome"] == Outcome.BALANCED
        differ = (balanced != region.astype(bool)) & ~in_bands(
            result, REFERENCE[law], foot, g, z_final
        )
        assert not differ.any(), f"{law}: {differ.sum()} states differ from {REFERENCE[law]}"
        assert balanced.sum() >= 20  # both nappes hold balanced states
        x0 = result.grid.axes["x0"][np.nonzero(balanced)[0]]
        assert (x0 < 0).any() and (x0 > 0).any()
    # The union over constant CoPs bounds (20) about any CoP held still, the ankle and r*
    # among them, on every slice (z0 != zf and zd0 != 0 included).
    union = result.closed_form["best_constant_cop"].astype(bool)
    bands = in_bands(result, "best_constant_cop", foot, g, z_final)
    for law in ("orbital_energy", "orbital_energy_cop"):
        balanced = result.controller(law)["outcome"] == Outcome.BALANCED
        outside = balanced & ~union & ~bands
        assert not outside.any(), f"{law}: {outside.sum()} balanced states outside the union"
    assert (union & ~result.closed_form["orbital_energy_25_cop"].astype(bool)).any()


def trajectory(state, controller, foot=Foot(0.05, 0.1)):
    settings = vhip_jax.SolverSettings(foot=foot)
    return vhip_jax.simulate_trajectory(state, 9.8, 1.0, controller=controller, settings=settings)


def test_a_state_moving_away_from_the_ankle_balances_when_its_capture_point_is_on_the_foot():
    # x0 xd0 > 0 (DIVERGED on a point foot) with the capture point at 0.052 m, in the foot.
    state = [0.02, 1.0, 0.1, 0.0]
    assert capture_point_offset(0.02, 1.0, 0.1, 9.8) == pytest.approx(0.052, abs=1e-3)
    assert trajectory(state, "lip_capture").outcome == Outcome.BALANCED
    assert trajectory(state, "lip_capture", Foot(0.05, 0.04)).outcome == Outcome.DIVERGED


def test_a_state_at_rest_above_the_cop_is_balanced_at_once():
    states = np.array([[0.03, 1.0, 0.0, 0.0], [-0.05, 1.0, 0.0, 0.0]])
    settings = vhip_jax.SolverSettings(foot=Foot(0.05, 0.1))
    out = vhip_jax.simulate_states(
        states, 9.8, 1.0, controller="orbital_energy_cop", settings=settings, lanes_per_device=LANES
    )
    assert (out["outcome"] == Outcome.BALANCED).all() and (out["num_steps"] == 0).all()
    # Without a foot the same states are off the ankle: they fall.
    point = vhip_jax.simulate_states(
        states, 9.8, 1.0, controller="orbital_energy_cop", lanes_per_device=LANES
    )
    assert (point["outcome"] != Outcome.BALANCED).all()


def test_the_cop_is_held_inside_the_foot_and_its_saturation_recorded():
    states = np.array([[0.0, 1.0, 0.03, 0.0], [-0.3, 1.0, 0.5, 0.0]])
    settings = vhip_jax.SolverSettings(foot=Foot(0.05, 0.1))
    out = vhip_jax.simulate_states(
        states, 9.8, 1.0, controller="lip_capture", settings=settings, lanes_per_device=LANES
    )
    # Inside the band the law's own CoP (2 xi) stays in the foot; far outside it saturates.
    assert out["outcome"][0] == Outcome.BALANCED
    assert out["max_cop_saturation"][0] == pytest.approx(2 * (0.03 / np.sqrt(9.8)) - 0.1, abs=0.1)
    assert out["max_cop_saturation"][1] > 0.1
    plain = vhip_jax.simulate_states(
        states, 9.8, 1.0, controller="orbital_energy", lanes_per_device=LANES
    )
    assert (plain["max_cop_saturation"] == 0).all()


@pytest.mark.parametrize("law", ["lip_capture", "orbital_energy_cop"])
def test_a_symmetric_foot_keeps_the_mirror_symmetry(law, rng):
    x0 = np.sort(rng.uniform(0.01, 0.4, 5))
    xd0 = np.sort(rng.uniform(0.05, 1.5, 5))
    axes = np.meshgrid(np.r_[-x0[::-1], x0], [1.0], np.r_[-xd0[::-1], xd0], [0.0], indexing="ij")
    grid = np.stack(axes, axis=-1)
    # A symmetric foot, so that the mirrored starts meet the same foot.
    settings = vhip_jax.SolverSettings(foot=Foot(0.1, 0.1))
    out = vhip_jax.simulate_states(
        grid.reshape(-1, 4), 9.8, 1.0, controller=law, settings=settings, lanes_per_device=LANES
    )
    outcome = out["outcome"].reshape(grid.shape[:-1])
    np.testing.assert_array_equal(outcome, outcome[::-1, :, ::-1, :])
    assert (outcome == Outcome.BALANCED).any()
