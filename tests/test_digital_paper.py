"""The paper's "Beyond the paper: digital control" section on a tiny Fig 6 slice."""

import matplotlib.image
import numpy as np

import vhip_jax
from helpers import config_text
from vhip_jax.analysis.digital_control import digital_markdown, sampled_rows
from vhip_jax.plotting.plane_drawing import model_text
from vhip_jax.plotting.roa_figures import plot_result
from vhip_jax.sweep.config import load_config
from vhip_jax.workflows.paper import sampled_config

GRID = {"x0": (-0.5, 0.5, 9), "xd0": (-1.5, 1.5, 11)}
RATE = 20.0  # [Hz] low enough that (20) loses part of (25) on this slice


def test_the_shipped_100_hz_config_is_fig6_sampled():
    """The paper's digital sweep of the shipped Fig 6 is configs/digital/fig6_100hz.toml."""
    shipped = load_config("configs/digital/fig6_100hz.toml")
    assert sampled_config("configs/fig6.toml", 100.0).fingerprint() == shipped.fingerprint()


def test_digital_section_counts_what_sampling_keeps(tmp_path):
    path = tmp_path / "fig6.toml"
    path.write_text(config_text(["orbital_energy", "lip"], grid=GRID))
    continuous = vhip_jax.read_result_file(
        vhip_jax.run_sweep(load_config(path), tmp_path / "c.h5", progress=False)
    )
    config = sampled_config(path, RATE)
    sampled = vhip_jax.read_result_file(
        vhip_jax.run_sweep(config, tmp_path / "s.h5", progress=False)
    )
    assert sampled.control.rate == RATE and sampled.control.delay == 0
    rows = {r["controller"]: r for r in sampled_rows(sampled, continuous)}

    energy = rows["orbital_energy"]
    region = sampled.closed_form["orbital_energy_25"].astype(bool)
    balanced = sampled.controller("orbital_energy")["balanced"].astype(bool)
    assert (energy["region"], energy["kept"]) == (region.sum(), (region & balanced).sum())
    assert 0 < energy["share"] < 1  # 20 Hz loses the fast states of (25), not all of them
    assert sum(b["region"] for b in energy["bands"]) == energy["region"]
    assert sum(b["kept"] for b in energy["bands"]) == energy["kept"]
    x0, _, xd0, _ = np.meshgrid(*sampled.grid.axes.values(), indexing="ij")
    slow = np.abs(xd0) < energy["kept_below"] * np.abs(x0)
    assert (balanced | ~region)[slow].all() and not (balanced | ~region).all()

    lip = rows["lip"]  # u = g / z0 held: sampling changes nothing off its line (15)
    assert lip["closed_form"] is None and lip["balanced"] == lip["balanced_continuous"]
    assert lip["differ_from_continuous"] == 0

    text = digital_markdown(list(rows.values()), sampled.control.describe(), "d.png")
    assert "## Beyond the paper: digital control" in text
    assert "sampled at 20 Hz (50 ms)" in text and "](d.png)" in text
    assert f"| orbital_energy | (25) | {energy['region']:,} | {energy['kept']:,} |" in text
    assert "lip (no closed-form region)" in text

    assert "sampled at 20 Hz (50 ms)" in model_text(sampled)  # the figure's title
    assert "sampled" not in model_text(continuous)
    figure = plot_result(sampled, "fig6", tmp_path / "d.png")
    assert np.var(matplotlib.image.imread(figure)) > 1e-3
