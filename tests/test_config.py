"""Config validation: every bad input is a one-line error naming the key and the value."""

from pathlib import Path

import pytest

import vhip_jax
from helpers import ALL_CONTROLLERS, config_text
from vhip_jax.core.defaults import CHUNK_SIZE, LANES_PER_DEVICE

GOOD = config_text(ALL_CONTROLLERS, allow_pulling=False, lanes=None)  # the defaults


def test_good_config_parses():
    config = vhip_jax.parse_config(GOOD)
    assert config.grid.shape == (5, 1, 7, 1)
    assert tuple(reference.path for reference in config.controllers) == ALL_CONTROLLERS
    assert config.resolve_controllers() == tuple(vhip_jax.CONTROLLERS[n] for n in ALL_CONTROLLERS)
    assert 0.0 in config.grid.axes["x0"] and config.text == GOOD
    assert (config.chunk_size, config.lanes_per_device) == (CHUNK_SIZE, LANES_PER_DEVICE)


@pytest.mark.parametrize(
    "old, new, message",
    [
        ("g = 9.8", "g = -9.8", r"\[model\] g = -9.8: must be > 0"),
        ("g = 9.8", "g = 0", r"\[model\] g = 0: must be > 0"),
        ("z_final = 1.0", "z_final = 0.0", r"\[model\] z_final = 0.0: must be > 0"),
        ("g = 9.8", 'g = "9.8"', r"\[model\] g = '9.8': must be a number"),
        ("g = 9.8", "g = nan", r"g = nan: must be finite"),
        ("g = 9.8", "g = inf", r"g = inf: must be finite"),
        ("g = 9.8", "gravity = 9.8", r"unknown key \[model\] gravity; allowed keys: g, z_final"),
        ('"lip"]', '"pid"]', r"unknown controller 'pid'; built-in: orbital_energy, clipped, lip"),
        ("num = 5", "num = 0", r"\[grid.x0\] num = 0: must be >= 1"),
        ("num = 5", "num = 2.5", r"num = 2.5: must be an integer"),
        ("start = -0.5, stop = 0.5", "start = 0.5, stop = -0.5", r"start = 0.5 > stop = -0.5"),
        (
            "z0 = { value = 1.0 }",
            "z0 = { value = 1.0, step = 2 }",
            r"unknown key \[grid.z0\] step",
        ),
        ("zd0 = { value = 0.0 }", "", r"\[grid\] zd0 is missing"),
        ("allow_pulling = false", "allow_pulling = 1", r"allow_pulling = 1: must be true or false"),
    ],
)
def test_bad_configs_give_clear_errors(old, new, message):
    assert old in GOOD
    with pytest.raises(vhip_jax.ConfigError, match=message):
        vhip_jax.parse_config(GOOD.replace(old, new, 1))


def test_unknown_section_and_bad_toml():
    with pytest.raises(vhip_jax.ConfigError, match="unknown key plot"):
        vhip_jax.parse_config(GOOD + "\n[plot]\nx = 1\n")
    with pytest.raises(vhip_jax.ConfigError, match="not valid TOML"):
        vhip_jax.parse_config("[model\n")


def test_lanes_per_device_is_read_and_capped_at_the_chunk_size():
    # (batch_size, its old name, and the fingerprint: tests/test_file_contracts.py)
    config = vhip_jax.parse_config(config_text(solver={"chunk_size": 128, "lanes_per_device": 64}))
    assert (config.chunk_size, config.lanes_per_device) == (128, 64)
    capped = vhip_jax.parse_config(config_text(solver={"chunk_size": 16, "lanes_per_device": 64}))
    assert capped.lanes_per_device == 16


def test_missing_file(tmp_path):
    with pytest.raises(vhip_jax.ConfigError, match="does not exist"):
        vhip_jax.load_config(tmp_path / "nope.toml")


def test_shipped_configs_are_valid(monkeypatch):
    root = Path(__file__).parent.parent
    # configs/pd_height.toml names the example plug-ins, found on the Python path.
    monkeypatch.syspath_prepend(str(root / "examples"))
    configs = sorted(root.joinpath("configs").glob("*.toml"))
    assert len(configs) >= 3
    shapes = {p.stem: vhip_jax.load_config(p).grid.shape for p in configs}
    assert shapes["fig6"] == (201, 1, 201, 1)
    assert any(s[1] > 1 and s[3] > 1 for s in shapes.values())  # a zd0 != 0, z0 != zf grid
