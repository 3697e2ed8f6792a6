"""info, compare and plot read a result file while its sweep is still writing it."""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import matplotlib.image
import numpy as np

import vhip_jax
from helpers import config_text
from vhip_jax.cli import main

ROOT = Path(__file__).resolve().parents[1]
GRID = {"x0": (-0.5, 0.5, 145), "xd0": (-1.5, 1.5, 145)}
# Tiny chunks: the sweep takes several seconds of host work, a window to read in (on
# 101 x 101 a faster start left too little: the sweep once ended while being read).
SLOW = {"chunk_size": 48, "lanes_per_device": 8}


def test_info_compare_and_plot_read_a_running_sweep(tmp_path, capsys):
    config = tmp_path / "slow.toml"
    config.write_text(config_text(["orbital_energy", "clipped"], grid=GRID, solver=SLOW))
    output = tmp_path / "running.h5"
    environment = {**os.environ, "VHIP_JAX_COMPILE_CACHE": "off", "PYTHONPATH": str(ROOT)}
    sweep = subprocess.Popen(
        [sys.executable, "-m", "vhip_jax", "sweep", str(config), "-o", str(output), "-q"],
        env=environment,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 120
        done = 0
        while done < 3:
            assert time.monotonic() < deadline, "the sweep wrote no chunk in 120 s"
            assert sweep.poll() is None, "the sweep ended before it could be read while running"
            time.sleep(0.2)
            if output.exists():
                try:
                    result = vhip_jax.read_result_file(output)
                except vhip_jax.ResultFileError:
                    continue  # created but not yet filled
                done = int(result.controller("orbital_energy").chunks_done.sum())
        capsys.readouterr()
        assert main(["info", str(output)]) == 0
        text = capsys.readouterr().out
        assert "RUNNING (sweep process" in text and "chunks done so far" in text
        assert main(["compare", str(output), "--json"]) == 0
        report = json.loads(capsys.readouterr().out)
        entry = report["controllers"]["orbital_energy"]  # chunks go controller by controller
        assert report["complete"] is False
        assert 0 < entry["computed"] < entry["states"]
        assert entry["outcome_counts"]["NOT_COMPUTED"] == entry["states"] - entry["computed"]
        for figure in ("fig6", "slice"):
            image = tmp_path / f"{figure}.png"
            assert main(["plot", str(output), "--figure", figure, "-o", str(image)]) == 0
            assert matplotlib.image.imread(image).shape[0] > 100
        assert sweep.poll() is None, "the sweep ended while being read: read earlier"
        # The reads did not disturb the sweep: it completes, and equals one run alone.
        _, errors = sweep.communicate(timeout=300)
        assert sweep.returncode == 0, errors
    finally:
        if sweep.poll() is None:
            sweep.kill()
    reference = tmp_path / "reference.h5"
    fast = config_text(
        ["orbital_energy", "clipped"], grid=GRID, solver={**SLOW, "chunk_size": 4096}
    )
    vhip_jax.run_sweep(vhip_jax.parse_config(fast), reference, progress=False)
    got, want = vhip_jax.read_result_file(output), vhip_jax.read_result_file(reference)
    assert got.complete
    for name in ("orbital_energy", "clipped"):
        for field in vhip_jax.RESULT_FIELDS:
            np.testing.assert_array_equal(
                got.controller(name)[field.name], want.controller(name)[field.name], field.name
            )
