"""The config writer: what it writes reads back as written, and parses as the config meant."""

import math
import tomllib

import numpy as np
import pytest

import vhip_jax
from vhip_jax.sweep.config_writer import config_text, grid_axis, toml_value


def test_every_value_type_reads_back_as_written():
    tables = {
        "model": {"g": 9.81, "z_final": 1.0, "foot": {"heel": 0.05, "toe": 0.1}},
        "controllers": {
            "names": ["orbital_energy", "user_laws:pd_height"],
            "allow_pulling": False,
            "options": {"user_laws:pd_height": {"stiffness": 60.0, "damping": 15}},
        },
        "solver": {"rtol": 1e-8, "max_steps": 20000, "t_max": math.inf, "method": 'say "hi"'},
        "odd": {"quoted key": "ünïcode\ttab\nline", "nested": [[1, 2], [], [True]]},
    }
    assert tomllib.loads(config_text(tables)) == tables


def test_none_leaves_a_key_or_a_section_out():
    text = config_text({"model": {"g": 9.8, "z_final": None}, "refine": None})
    assert tomllib.loads(text) == {"model": {"g": 9.8}}


def test_numpy_scalars_are_written_as_numbers():
    assert toml_value(np.float64(0.25)) == "0.25"
    assert toml_value(np.int32(7)) == "7"
    assert toml_value(np.bool_(True)) == "true"
    assert tomllib.loads(f"x = {toml_value(float('nan'))}")["x"] != 0  # nan reads as nan


def test_a_sweep_config_round_trips_through_parse_config():
    axes = {"x0": (-0.5, 0.5, 5), "z0": 1.0, "xd0": (-1.5, 1.5, 7), "zd0": (0.0,)}
    text = config_text(
        {
            "model": {"g": 9.8, "z_final": 1.0},
            "controllers": {"names": ["orbital_energy", "clipped"], "allow_pulling": False},
            "grid": {name: grid_axis(spec) for name, spec in axes.items()},
            "solver": {"rtol": 1e-7, "chunk_size": 64, "in_step_samples": 0},
            "limits": {"leg_force": {"max": 2.0}},
        }
    )
    config = vhip_jax.parse_config(text)
    assert config.text == text
    assert config.grid.shape == (5, 1, 7, 1)
    assert [reference.path for reference in config.controllers] == ["orbital_energy", "clipped"]
    assert (config.settings.rtol, config.settings.in_step_samples) == (1e-7, 0)
    assert config.chunk_size == 64


def test_what_it_cannot_write_is_a_clear_error():
    with pytest.raises(TypeError, match="give a number, a boolean, a string"):
        toml_value(object())
    with pytest.raises(TypeError, match=r"section \[model\] = 9.8: give each section as a dict"):
        config_text({"model": 9.8})
    with pytest.raises(ValueError, match=r"give a number, \(value,\) or \(start, stop, num\)"):
        grid_axis((0.0, 1.0))
