"""The command line end to end, in-process and as a real subprocess."""

import subprocess
import sys

import h5py
import numpy as np
import pytest

from helpers import config_text
from vhip_jax.cli import main

CONTROLLERS = ("clipped", "lip")
CONFIG = config_text(CONTROLLERS, solver={"chunk_size": 32})


def test_sweep_then_info(tmp_path, capsys):
    config = tmp_path / "small.toml"
    config.write_text(CONFIG)
    out = tmp_path / "small.h5"
    assert main(["sweep", str(config), "-o", str(out), "-q"]) == 0
    assert main(["info", str(out)]) == 0
    text = capsys.readouterr().out
    assert "complete" in text and "clipped" in text and "vs closed form necessary_7" in text
    assert "closed form: capture_point_offset (a line" in text  # the LIP's (15)
    assert main(["sweep", str(config), "-o", str(out), "-q"]) == 2
    assert "--force" in capsys.readouterr().err
    assert main(["sweep", str(config), "-o", str(out), "-q", "--force"]) == 0


def test_bad_config_exits_nonzero_with_one_line(tmp_path):
    config = tmp_path / "bad.toml"
    config.write_text(config_text(CONTROLLERS, g=-1, solver={"chunk_size": 32}))
    run = subprocess.run(
        [sys.executable, "-m", "vhip_jax", "sweep", str(config), "-o", str(tmp_path / "x.h5")],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 2
    assert run.stderr.strip() == "vhip-roa sweep: error: [model] g = -1: must be > 0"


def test_info_on_missing_file(tmp_path, capsys):
    assert main(["info", str(tmp_path / "missing.h5")]) == 2
    assert "does not exist" in capsys.readouterr().err


@pytest.mark.parametrize("suffix", [".csv", ".h5"])
def test_simulate_writes_the_time_series(tmp_path, capsys, suffix):
    out = tmp_path / f"traj{suffix}"
    argv = [
        "simulate",
        "--x0",
        "-0.3",
        "--z0",
        "1",
        "--xd0",
        "0.8",
        "-c",
        "clipped",
        "-o",
        str(out),
    ]
    assert main(argv) == 0
    assert "BALANCED" in capsys.readouterr().out
    if suffix == ".csv":
        table = np.loadtxt(out, delimiter=",")
        x = table[:, 1]
    else:
        with h5py.File(out) as f:
            x = f["x"][()]
            assert f.attrs["outcome"] == "BALANCED"
    assert x[0] == -0.3 and abs(x[-1]) < 1e-3


def test_simulate_unknown_controller(capsys):
    assert main(["simulate", "--x0", "-0.3", "--z0", "1", "--xd0", "0.8", "-c", "pid"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("vhip-roa simulate: error: ")
    assert "unknown controller 'pid'" in err and "orbital_energy, clipped, lip" in err
