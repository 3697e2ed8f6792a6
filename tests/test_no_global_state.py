"""Using the package leaves the process's JAX configuration alone: simulating and sweeping
run in float64 without turning on ``jax_enable_x64`` for anyone else."""

import json
import os
import subprocess
import sys
from pathlib import Path

from helpers import config_text

ROOT = Path(__file__).resolve().parents[1]

#: Run in a fresh process: nothing else has touched JAX's configuration there.
SCRIPT = """
import json, sys
import jax
import numpy as np
import vhip_jax

report = {"x64_at_start": bool(jax.config.jax_enable_x64)}
one = vhip_jax.simulate_states(
    [[-0.2, 1.0, 0.6, 0.0]], 9.8, 1.0, controller="lip", lanes_per_device=8
)
report["x64_after_simulate"] = bool(jax.config.jax_enable_x64)
report["simulated_dtypes"] = sorted({str(a.dtype) for a in one.values() if a.dtype.kind == "f"})

config = vhip_jax.parse_config(open(sys.argv[1]).read())
vhip_jax.run_sweep(config, sys.argv[2], progress=False)
report["x64_after_sweep"] = bool(jax.config.jax_enable_x64)
swept = vhip_jax.read_result_file(sys.argv[2]).controllers["lip"]["min_u"].ravel()
states = config.grid.states(0, config.grid.size)
again = vhip_jax.simulate_states(states, 9.8, 1.0, controller="lip", lanes_per_device=8)
report["x64_after_reading"] = bool(jax.config.jax_enable_x64)
report["swept_equals_simulated"] = bool(np.array_equal(swept, again["min_u"], equal_nan=True))
finite = swept[np.isfinite(swept)]
report["swept_beyond_float32"] = bool(np.any(finite != finite.astype(np.float32)))
print(json.dumps(report))
"""


def test_simulating_and_sweeping_leave_jax_enable_x64_off_and_compute_in_float64(tmp_path):
    config = tmp_path / "tiny.toml"
    grid = {"x0": (-0.3, 0.3, 3), "xd0": (-0.9, 0.9, 3)}
    config.write_text(
        config_text(["lip"], grid=grid, solver={"lanes_per_device": 8, "chunk_size": 9})
    )
    environment = {
        **os.environ,
        "JAX_ENABLE_X64": "0",
        "JAX_PLATFORMS": "cpu",
        "PYTHONPATH": str(ROOT),
    }
    run = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(config), str(tmp_path / "tiny.h5")],
        capture_output=True,
        text=True,
        env=environment,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr
    report = json.loads(run.stdout.strip().splitlines()[-1])
    assert report == {
        "x64_at_start": False,
        "x64_after_simulate": False,
        "simulated_dtypes": ["float64"],
        "x64_after_sweep": False,
        "x64_after_reading": False,
        "swept_equals_simulated": True,
        "swept_beyond_float32": True,
    }
