"""What digital control costs: a sweep of the Fig 6 slice sampled at a control rate against
the same sweep continuous, in one run.

Both sweeps go through :func:`vhip_jax.run_sweep` (the file written, as a user gets it) on
``configs/fig6.toml``'s grid and laws (``--size`` sets the slice), warm: each after a tiny
sweep of the same settings that pays the compile, whose wall time (the fixed costs of any
sweep) is subtracted. Printed per rate: net wall times, the ratio to the continuous sweep,
the samples and steps taken, and the balanced states::

    python -m experiments sampled-cost [--size 201] [--rates 1000] [--delay 0]
"""

import argparse
import tempfile
from pathlib import Path

import h5py
import numpy as np

from experiments import builders
from vhip_jax import parse_config, run_sweep
from vhip_jax.sweep.config_writer import config_text, grid_axis

LAWS = ("orbital_energy", "clipped", "lip")


def _sweep(axes: dict, controllers: dict, path: Path) -> tuple[float, dict]:
    text = config_text(
        {
            "model": {"g": builders.G, "z_final": builders.Z_FINAL},
            "controllers": {"names": list(LAWS), **controllers},
            "grid": {name: grid_axis(axes[name]) for name in builders.AXES},
        }
    )
    seconds, _ = builders.timed(run_sweep, parse_config(text), path, force=True, progress=False)
    counts = {}
    with h5py.File(path, "r") as f:
        for law in LAWS:
            counts[law] = (
                int(np.sum(f[law]["num_steps"][()], dtype=np.int64)),
                int(np.sum(f[law]["outcome"][()] == 0)),
            )
    path.unlink()
    return seconds, counts


def net_sweep(size: int, controllers: dict, workdir: Path) -> tuple[float, float, dict]:
    """``(net [s], tiny [s], counts)``: a ``size`` x ``size`` sweep less a tiny one's time."""
    tiny, _ = _sweep(builders.TINY_AXES, controllers, workdir / "tiny.h5")
    tiny, _ = _sweep(builders.TINY_AXES, controllers, workdir / "tiny.h5")  # warm
    seconds, counts = _sweep(builders.fig6_axes(size), controllers, workdir / "sweep.h5")
    return seconds - tiny, tiny, counts


def main(argv=None, prog=None) -> int:
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n")[0])
    parser.add_argument("--size", type=int, default=201, help="slice of size^2 states")
    parser.add_argument("--rates", type=float, nargs="+", default=[1000.0], help="[Hz]")
    parser.add_argument("--delay", type=int, default=0, help="[samples]")
    args = parser.parse_args(argv)
    print(builders.machine_header())
    with tempfile.TemporaryDirectory() as folder:
        workdir = Path(folder)
        base, base_tiny, base_counts = net_sweep(args.size, {}, workdir)
        print(
            f"continuous: {base:.2f} s net (tiny sweep {base_tiny:.2f} s); steps and "
            f"balanced by law: {base_counts}"
        )
        for rate in args.rates:
            controllers = {"rate": rate, "delay": args.delay or None}
            net, tiny, counts = net_sweep(args.size, controllers, workdir)
            print(
                f"{rate:g} Hz, delay {args.delay}: {net:.2f} s net (tiny sweep {tiny:.2f} s), "
                f"{net / base:.1f}x the continuous sweep; samples and balanced by law: {counts}"
            )
    return 0
