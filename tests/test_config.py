"""Config validation: every bad input is a one-line error naming the key and the value."""

import pytest

from vhip_jax.config import load_config, parse_config
from vhip_jax.errors import ConfigError

GOOD = """
[model]
g = 9.8
z_final = 1.0
[controllers]
names = ["orbital_energy", "clipped", "lip"]
allow_pulling = false
[grid]
x0  = { start = -0.5, stop = 0.5, num = 5 }
z0  = { value = 1.0 }
xd0 = { start = -1.5, stop = 1.5, num = 7 }
zd0 = { value = 0.0 }
"""


def test_good_config_parses():
    config = parse_config(GOOD)
    assert config.grid.shape == (5, 1, 7, 1)
    assert config.controllers == ("orbital_energy", "clipped", "lip")
    assert 0.0 in config.grid.axes["x0"] and config.text == GOOD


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
        ('"lip"]', '"pid"]', r"unknown controller 'pid'; allowed: orbital_energy, clipped, lip"),
        ("num = 5", "num = 0", r"\[grid.x0\] num = 0: must be >= 1"),
        ("num = 5", "num = 2.5", r"num = 2.5: must be an integer"),
        ("start = -0.5, stop = 0.5", "start = 0.5, stop = -0.5", r"start = 0.5 > stop = -0.5"),
        (
            "z0  = { value = 1.0 }",
            "z0  = { value = 1.0, step = 2 }",
            r"unknown key \[grid.z0\] step",
        ),
        ("zd0 = { value = 0.0 }", "", r"\[grid\] zd0 is missing"),
        ("allow_pulling = false", "allow_pulling = 1", r"allow_pulling = 1: must be true or false"),
    ],
)
def test_bad_configs_give_clear_errors(old, new, message):
    assert old in GOOD
    with pytest.raises(ConfigError, match=message):
        parse_config(GOOD.replace(old, new, 1))


def test_unknown_section_and_bad_toml():
    with pytest.raises(ConfigError, match="unknown key plot"):
        parse_config(GOOD + "\n[plot]\nx = 1\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        parse_config("[model\n")


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        load_config(tmp_path / "nope.toml")


def test_shipped_configs_are_valid():
    from pathlib import Path

    configs = sorted(Path(__file__).parent.parent.joinpath("configs").glob("*.toml"))
    assert len(configs) >= 3
    shapes = {p.stem: load_config(p).grid.shape for p in configs}
    assert shapes["fig6"] == (201, 1, 201, 1)
    assert any(s[1] > 1 and s[3] > 1 for s in shapes.values())  # a zd0 != 0, z0 != zf grid
