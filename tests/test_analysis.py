"""compare and threshold: numbers checked against independent computations."""

import json

import numpy as np
import pytest

from vhip_jax import closed_forms
from vhip_jax.cli import main
from vhip_jax.comparison import compare_result
from vhip_jax.config import parse_config
from vhip_jax.results_file import read_result_file
from vhip_jax.sweep import run_sweep
from vhip_jax.thresholds import empirical_ratio_threshold

CONFIG = """
[model]
g = 9.8
z_final = 1.0
[controllers]
names = ["orbital_energy", "clipped", "lip"]
[grid]
x0  = { start = -0.5, stop = 0.5, num = 7 }
z0  = { value = 1.0 }
xd0 = { start = -1.5, stop = 1.5, num = 25 }
zd0 = { value = 0.0 }
[solver]
chunk_size = 64
"""


@pytest.fixture(scope="module")
def result_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("analysis") / "small.h5"
    config = parse_config(CONFIG)
    run_sweep(config, path, progress=False)
    return path


def test_compare_matches_an_independent_count(result_path):
    result = read_result_file(result_path)
    report = compare_result(result)
    x0, z0, xd0, zd0 = np.meshgrid(*result.grid.axes.values(), indexing="ij")
    for name, region in [("orbital_energy", "orbital_energy_25"), ("clipped", "necessary_7")]:
        entry = report["controllers"][name]
        sim = result.controllers[name]["outcome"] == 0
        if region == "necessary_7":
            with np.errstate(divide="ignore", invalid="ignore"):
                zc = z0 - zd0 * x0 / xd0 - 9.8 * x0**2 / (2 * xd0**2)
            ref = (x0 * xd0 < 0) & (zc > 0)
        else:
            ref = closed_forms.orbital_energy_condition(x0, z0, xd0, zd0, 9.8, 1.0)
        assert entry["confusion"]["both"] == int(np.sum(sim & ref))
        assert entry["confusion"]["simulated_only"] == int(np.sum(sim & ~ref))
        assert entry["confusion"]["closed_form_only"] == int(np.sum(~sim & ref))
        assert entry["confusion"]["neither"] == int(np.sum(~sim & ~ref))
        assert entry["agreement"] == pytest.approx(np.mean(sim == ref))
        assert entry["iou"] == pytest.approx(np.sum(sim & ref) / np.sum(sim | ref))
        assert entry["outcome_counts"]["BALANCED"] == int(sim.sum())
        assert sum(entry["outcome_counts"].values()) == sim.size
    assert report["controllers"]["lip"]["closed_form"] is None


def test_compare_cli_json_and_markdown(result_path, capsys):
    assert main(["compare", str(result_path), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report["controllers"]["clipped"]) >= {
        "closed_form",
        "confusion",
        "agreement",
        "iou",
        "outcome_counts",
        "boundary_distance",
    }
    assert main(["compare", str(result_path), "--markdown"]) == 0
    assert "| clipped | necessary_7 |" in capsys.readouterr().out
    assert main(["compare", str(result_path.parent / "missing.h5")]) == 2


def test_bisected_thresholds_match_26_and_27():
    g, z = 9.8, 1.0
    oe = empirical_ratio_threshold("orbital_energy", [-0.4, 0.25], z, 0.0, g, z)
    clipped = empirical_ratio_threshold("clipped", [-0.4, 0.25], z, 0.0, g, z)
    assert oe.bracket_ok.all() and clipped.bracket_ok.all()
    slope_oe = oe.ratio / np.sqrt(g / z)
    slope_clipped = clipped.ratio / np.sqrt(g / z)
    np.testing.assert_allclose(slope_oe, closed_forms.SLOPE_ORBITAL_ENERGY_26, rtol=1e-3)
    np.testing.assert_allclose(slope_clipped, closed_forms.SLOPE_NECESSARY_27, rtol=1e-3)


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
    assert ray["relative_error"] < 1e-3
    assert main(["threshold", "--x0", "a,b"]) == 2
    assert main(["threshold", "--x0", "0.0"]) == 2
    assert main(["threshold", "-c", "nope"]) == 2
