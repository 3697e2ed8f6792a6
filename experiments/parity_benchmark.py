"""Per-trajectory parity: the full sweep against the shared compiled peer, in one run.

The peer is ``tools/numba_peer.py`` of the team's shared folder (a numba per-state Tsit5
loop with PI step control, ``prange`` over the cores): what a performance-minded user would
write instead. It is loaded from its path (``--peer``), not copied.

For a 4D grid (default 40 x 10 x 50 x 50 = 1e6 states, ``x0`` in [-0.5, 0.5] m, ``z0`` in
[0.8, 1.2] m, ``xd0`` in [-1.5, 1.5] m/s, ``zd0`` in [-0.3, 0.3] m/s) and both laws:

1. ``sweep``: :func:`vhip_jax.run_sweep` of both laws without ``[refine]`` (the file
   written, in-step checks at their default), warm, less the wall time of a tiny sweep
   (its fixed costs: file, journal, dispatch);
2. ``peer``: the peer's ``solve_all`` on every state of the grid, both laws, its compile
   paid beforehand.

It prints both times, the ratio ``peer / sweep`` (above 1: the sweep is faster) and the
balance agreement. ``--repeats N`` times each side N times, alternating, and reports the
best of each as well as the medians (the machine is shared and noisy).

Run with one XLA device per core, as ``vhip-roa sweep`` does::

    python experiments/parity_benchmark.py --shape 40 10 50 50 --repeats 2
"""

import argparse
import importlib.util
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

SHARED_PEER = Path(__file__).resolve().parents[2] / "shared" / "tools" / "numba_peer.py"


def one_device_per_core() -> None:
    """One XLA device per core, as ``vhip-roa sweep`` does; before JAX is imported, and
    unless ``XLA_FLAGS`` sets the count already."""
    if "xla_force_host_platform_device_count" not in os.environ.get("XLA_FLAGS", ""):
        flag = f"--xla_force_host_platform_device_count={len(os.sched_getaffinity(0))}"
        os.environ["XLA_FLAGS"] = (os.environ.get("XLA_FLAGS", "") + " " + flag).strip()


def _load_peer(path: Path):
    spec = importlib.util.spec_from_file_location("numba_peer", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument("--shape", nargs=4, type=int, default=[40, 10, 50, 50])
    parser.add_argument("--peer", type=Path, default=SHARED_PEER, help="the peer's .py file")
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
    if not args.peer.is_file():
        parser.error(f"no peer at {args.peer}: give its path with --peer")

    import h5py
    from refine_benchmark import LAWS, G, Z_FINAL, TINY_AXES, config_text, grid4d_axes

    from vhip_jax import Outcome, parse_config, run_sweep

    peer = _load_peer(args.peer)
    axes = grid4d_axes(args.shape)
    if args.seed is not None:
        # Shifted ranges, so that no tuning to one grid counts.
        rng = np.random.default_rng(args.seed)
        axes = {
            n: (lo + rng.uniform(-0.05, 0.05) * (hi - lo), hi, k) for n, (lo, hi, k) in axes.items()
        }
    solver = "".join(f"{item}\n" for item in args.solver)

    def sweep_config(grid_axes):
        text = config_text(grid_axes, None) + (f"\n[solver]\n{solver}" if solver else "")
        return parse_config(text)

    def timed_run(grid_axes, workdir, tag):
        """Wall time [s] of one sweep, the file written, and its outcomes per law."""
        path = workdir / f"{tag}.h5"
        started = time.perf_counter()
        run_sweep(sweep_config(grid_axes), path, force=True, progress=False)
        seconds = time.perf_counter() - started
        with h5py.File(path, "r") as f:
            outcome = {law: f[law]["outcome"][()].reshape(-1) for law in LAWS}
        path.unlink()
        return seconds, outcome

    config = sweep_config(axes)
    settings = config.settings
    states = np.ascontiguousarray(config.grid.states(0, config.grid.size))
    print(
        f"grid {' x '.join(map(str, args.shape))} = {len(states):,} states, laws {LAWS}, "
        f"in_step_samples {settings.in_step_samples}, rtol {settings.rtol}, "
        f"devices from XLA_FLAGS {os.environ.get('XLA_FLAGS', '')!r}",
        flush=True,
    )

    def run_peer():
        started = time.perf_counter()
        codes = {
            law: peer.solve_all(
                states,
                G,
                Z_FINAL,
                law == "clipped",
                settings.rtol,
                settings.atol,
                settings.t_max,
                settings.max_steps,
            )[0]
            for law in LAWS
        }
        return time.perf_counter() - started, codes

    peer.solve_all(states[:64], G, Z_FINAL, False, 1e-6, 1e-8, 200.0, 20000)  # compile
    with tempfile.TemporaryDirectory() as tmp:
        workdir = Path(tmp)
        timed_run(TINY_AXES, workdir, "warmup")  # compile (or load) the programs
        sweep_s, peer_s, fixed_s = [], [], []
        for _ in range(args.repeats):
            fixed_s.append(timed_run(TINY_AXES, workdir, "tiny")[0])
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
    for law in LAWS:
        mine = sweep[law] == Outcome.BALANCED
        theirs = codes[law] == 0
        print(
            f"  {law}: balanced {mine.sum():,} (sweep) / {theirs.sum():,} (peer), "
            f"agreement {np.mean(mine == theirs):.6%}"
        )
    print(
        f"best: sweep {min(sweep_s):.2f} s, peer {min(peer_s):.2f} s, "
        f"{min(peer_s) / min(sweep_s):.2f}x; median ratio "
        f"{statistics.median(p / s for p, s in zip(peer_s, sweep_s)):.2f}x"
    )


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).parent))
    one_device_per_core()
    main()
