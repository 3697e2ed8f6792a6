"""compare and threshold: numbers checked against independent computations."""

import json

import numpy as np
import pytest

import vhip_jax
from helpers import G, Z_FINAL, small_config
from vhip_jax import closed_forms
from vhip_jax.analysis.thresholds import empirical_ratio_threshold
from vhip_jax.cli import main


@pytest.fixture(scope="module")
def result_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("analysis") / "small.h5"
    # The default settings, those of a user's first sweep.
    config = small_config(grid={"x0": (-0.5, 0.5, 7), "xd0": (-1.5, 1.5, 25)})
    vhip_jax.run_sweep(config, path, progress=False)
    return path


def test_compare_matches_an_independent_count(result_path):
    result = vhip_jax.read_result_file(result_path)
    report = vhip_jax.compare_result(result)
    x0, z0, xd0, zd0 = np.meshgrid(*result.grid.axes.values(), indexing="ij")
    for name, region in [("orbital_energy", "orbital_energy_25"), ("clipped", "necessary_7")]:
        entry = report["controllers"][name]
        assert (entry["closed_form"], entry["closed_form_kind"]) == (region, "region")
        sim = result.controllers[name]["outcome"] == 0
        if region == "necessary_7":
            with np.errstate(divide="ignore", invalid="ignore"):
                zc = z0 - zd0 * x0 / xd0 - G * x0**2 / (2 * xd0**2)
            ref = (x0 * xd0 < 0) & (zc > 0)
        else:
            ref = closed_forms.orbital_energy_condition(x0, z0, xd0, zd0, G, Z_FINAL)
        assert entry["confusion"]["both"] == int(np.sum(sim & ref))
        assert entry["confusion"]["simulated_only"] == int(np.sum(sim & ~ref))
        assert entry["confusion"]["closed_form_only"] == int(np.sum(~sim & ref))
        assert entry["confusion"]["neither"] == int(np.sum(~sim & ~ref))
        assert entry["agreement"] == pytest.approx(np.mean(sim == ref))
        assert entry["iou"] == pytest.approx(np.sum(sim & ref) / np.sum(sim | ref))
        assert entry["outcome_counts"]["BALANCED"] == int(sim.sum())
        assert sum(entry["outcome_counts"].values()) == sim.size
    # The LIP pairs with its capture-point line (15): a line has no area, nothing is compared.
    lip = report["controllers"]["lip"]
    assert (lip["closed_form"], lip["closed_form_kind"]) == ("capture_point_offset", "line")
    assert not {"confusion", "agreement", "iou", "boundary_distance"} & set(lip)
    assert sum(lip["outcome_counts"].values()) == result.grid.size


def test_compare_cli_json_and_markdown(result_path, capsys):
    assert main(["compare", str(result_path), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report["controllers"]["clipped"]) >= {
        "closed_form",
        "closed_form_kind",
        "confusion",
        "agreement",
        "iou",
        "outcome_counts",
        "boundary_distance",
    }
    assert report["controllers"]["lip"]["closed_form_kind"] == "line"
    assert main(["compare", str(result_path), "--markdown"]) == 0
    markdown = capsys.readouterr().out
    assert "| clipped | necessary_7 |" in markdown
    assert "| lip | capture_point_offset (a line) |" in markdown
    assert main(["compare", str(result_path.parent / "missing.h5")]) == 2


def test_bisected_thresholds_match_26_and_27():
    oe = empirical_ratio_threshold("orbital_energy", [-0.4, 0.25], Z_FINAL, 0.0, G, Z_FINAL)
    clipped = empirical_ratio_threshold("clipped", [-0.4, 0.25], Z_FINAL, 0.0, G, Z_FINAL)
    assert oe.bracket_ok.all() and clipped.bracket_ok.all()
    slope_oe = oe.ratio / np.sqrt(G / Z_FINAL)
    slope_clipped = clipped.ratio / np.sqrt(G / Z_FINAL)
    np.testing.assert_allclose(slope_oe, closed_forms.SLOPE_ORBITAL_ENERGY_26, rtol=1e-3)
    np.testing.assert_allclose(slope_clipped, closed_forms.SLOPE_NECESSARY_27, rtol=1e-3)
    # The registry's ratio thresholds are the closed-form slopes (26) and (27).
    for name, slope in (
        ("orbital_energy_25", closed_forms.SLOPE_ORBITAL_ENERGY_26),
        ("necessary_7", closed_forms.SLOPE_NECESSARY_27),
    ):
        ratio = vhip_jax.CLOSED_FORMS[name].ratio_threshold(Z_FINAL, 0.0, G, Z_FINAL)
        assert ratio / np.sqrt(G / Z_FINAL) == pytest.approx(slope, rel=1e-9)


def test_threshold_cli(capsys):
    assert (
        main(
            [
                "threshold",
                "-c",
                "clipped",
                "--x0=-0.4",
                "--z0",
                "1.0",
                "--json",
                "--iterations",
                "20",
            ]
        )
        == 0
    )
    ray = json.loads(capsys.readouterr().out)["rays"][0]
    assert ray["closed_form"] == "necessary_7"
    assert ray["relative_error"] < 1e-3
    assert main(["threshold", "--x0", "a,b"]) == 2
    assert main(["threshold", "--x0", "0.0"]) == 2
    assert main(["threshold", "-c", "nope"]) == 2
