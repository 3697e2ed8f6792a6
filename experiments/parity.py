"""Per-trajectory parity: the full sweep against the numba peer, in one run.

The peer is ``experiments/numba_peer.py`` (a numba per-state Tsit5 loop with PI step
control, ``prange`` over the cores): what a performance-minded user would write instead.
``--peer PATH`` times another file with the same ``solve_all``, e.g. the team's shared
``tools/numba_peer.py``.

For a 4D grid (default 40 x 10 x 50 x 50 = 1e6 states, ``x0`` in [-0.5, 0.5] m, ``z0`` in
[0.8, 1.2] m, ``xd0`` in [-1.5, 1.5] m/s, ``zd0`` in [-0.3, 0.3] m/s) and both laws:

1. ``sweep``: :func:`vhip_jax.run_sweep` of both laws without ``[refine]`` (the file
   written, in-step checks at their default), warm, less the wall time of a tiny sweep
   (its fixed costs: file, journal, dispatch);
2. ``peer``: the peer's ``solve_all`` on every state of the grid, both laws, its compile
   paid beforehand.

It prints both times, the ratio ``peer / sweep`` (above 1: the sweep is faster) and the
balance agreement. ``--repeats N`` times each side N times, alternating, and reports the
best of each as well as the medians (the machine is shared and noisy). One XLA device per
core, as ``vhip-roa sweep``::

    python -m experiments parity --shape 40 10 50 50 --repeats 2
"""

import argparse
import os
import statistics
import tempfile
import tomllib
from pathlib import Path

import h5py
import numpy as np

from experiments import builders
from vhip_jax import Outcome, parse_config, run_sweep


def solver_keys(items) -> dict:
    """``["in_step_samples=0", ...]`` -> ``{"in_step_samples": 0}`` (values are TOML)."""
    keys = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep:
            raise SystemExit(f"--solver {item!r}: give KEY=VALUE, e.g. in_step_samples=0")
        keys[key.strip()] = tomllib.loads(f"value = {value}")["value"]
    return keys


def main(argv=None, prog=None) -> int:
    parser = argparse.ArgumentParser(
        prog=prog,
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument("--shape", nargs=4, type=int, default=[40, 10, 50, 50])
    builders.add_peer_option(parser)
    parser.add_argument("--repeats", type=int, default=1, help="timed runs of each side")
    parser.add_argument("--seed", type=int, default=None, help="jitter the grid (hidden grid)")
    parser.add_argument(
        "--solver",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="[solver] keys of the sweep, e.g. in_step_samples=0 (TOML values)",
    )
    args = parser.parse_args(argv)
    peer = builders.load_peer(args.peer)
    laws = builders.LAWS
    axes = builders.grid4d_axes(args.shape)
    if args.seed is not None:
        # Shifted ranges, so that no tuning to one grid counts.
        rng = np.random.default_rng(args.seed)
        axes = {
            n: (lo + rng.uniform(-0.05, 0.05) * (hi - lo), hi, k) for n, (lo, hi, k) in axes.items()
        }
    solver = solver_keys(args.solver)

    def sweep_config(grid_axes):
        return parse_config(builders.sweep_text(grid_axes, laws, solver=solver))

    def timed_run(grid_axes, workdir, tag):
        """Wall time [s] of one sweep, the file written, and its outcomes per law."""
        path = workdir / f"{tag}.h5"
        seconds, _ = builders.timed(
            run_sweep, sweep_config(grid_axes), path, force=True, progress=False
        )
        with h5py.File(path, "r") as f:
            outcome = {law: f[law]["outcome"][()].reshape(-1) for law in laws}
        path.unlink()
        return seconds, outcome

    config = sweep_config(axes)
    settings = config.settings
    states = np.ascontiguousarray(config.grid.states(0, config.grid.size))
    print(
        f"grid {' x '.join(map(str, args.shape))} = {len(states):,} states, laws {laws}, "
        f"in_step_samples {settings.in_step_samples}, rtol {settings.rtol}, "
        f"devices from XLA_FLAGS {os.environ.get('XLA_FLAGS', '')!r}, "
        f"peer {args.peer or 'experiments/numba_peer.py'}",
        flush=True,
    )

    def run_peer():
        return builders.timed(
            lambda: {law: builders.run_peer(peer, states, law, settings)[0] for law in laws}
        )

    builders.compile_peer(peer)
    with tempfile.TemporaryDirectory() as tmp:
        workdir = Path(tmp)
        timed_run(builders.TINY_AXES, workdir, "warmup")  # compile (or load) the programs
        sweep_s, peer_s, fixed_s = [], [], []
        for _ in range(args.repeats):
            fixed_s.append(timed_run(builders.TINY_AXES, workdir, "tiny")[0])
            seconds, sweep = timed_run(axes, workdir, "full")
            sweep_s.append(seconds - fixed_s[-1])
            seconds, codes = run_peer()
            peer_s.append(seconds)
            ratio = peer_s[-1] / sweep_s[-1]
            print(
                f"  sweep {sweep_s[-1]:.2f} s net (fixed {fixed_s[-1]:.2f} s), "
                f"peer {peer_s[-1]:.2f} s: {ratio:.2f}x",
                flush=True,
            )
    for law in laws:
        mine = sweep[law] == Outcome.BALANCED
        theirs = codes[law] == Outcome.BALANCED
        print(
            f"  {law}: balanced {mine.sum():,} (sweep) / {theirs.sum():,} (peer), "
            f"agreement {np.mean(mine == theirs):.6%}"
        )
    print(
        f"best: sweep {min(sweep_s):.2f} s, peer {min(peer_s):.2f} s, "
        f"{min(peer_s) / min(sweep_s):.2f}x; median ratio "
        f"{statistics.median(p / s for p, s in zip(peer_s, sweep_s)):.2f}x"
    )
    return 0
