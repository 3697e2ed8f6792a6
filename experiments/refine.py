"""The boundary-adaptive sweep against the full sweep and the numba peer on the full grid.

For each grid, both laws (``orbital_energy`` and ``clipped``) in one sweep, with one XLA
device per core:

1. ``adaptive``: :func:`vhip_jax.run_sweep` with ``[refine]`` (the file written, as a user
   gets it), warm: after a tiny refined sweep that pays the compile, whose wall time (the
   fixed costs of any sweep) is subtracted;
2. ``full``: the same sweep without ``[refine]`` (skipped where ``--skip-full`` names the
   grid), its tiny sweep's time subtracted alike;
3. ``numba``: the numba peer (``experiments/numba_peer.py``, or ``--peer PATH``) on every
   state of the grid, both laws, its compile paid beforehand.

It prints the wall times, the integrated share, the ratios, and the outcome differences of
the adaptive map from the full sweep (or, where skipped, from the peer) by outcome pair,
with the balanced differences. With ``--whole-process`` it also times the adaptive sweep as
a user runs it, a new ``vhip-roa sweep`` process with a warm compile cache (import, JAX's
start and the executables' loading included, nothing subtracted), against the same peer::

    python -m experiments refine [--sizes 1001 2001 4001] [--grid4d 100 10 100 10] \
        [--boundaries outcome|balance] [--whole-process]
"""

import argparse
import collections
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

from experiments import builders
from vhip_jax import Outcome, SolverSettings, parse_config, run_sweep

LAWS = builders.LAWS


def timed_run(axes: dict, refine, workdir: Path, tag: str) -> tuple[float, dict]:
    """Wall time [s] of one sweep (file written) and, per law, its outcome codes and (for
    an adaptive sweep) the integrated mask, flattened in grid order."""
    config = parse_config(builders.sweep_text(axes, LAWS, refine=refine))
    path = workdir / f"{tag}.h5"
    seconds, _ = builders.timed(run_sweep, config, path, force=True, progress=False)
    arrays = {}
    with h5py.File(path, "r") as f:
        for law in LAWS:
            simulated = f[law]["simulated"][()] if "simulated" in f[law] else None
            arrays[law] = {
                "outcome": f[law]["outcome"][()].reshape(-1),
                "simulated": None if simulated is None else simulated.reshape(-1).astype(bool),
            }
    size_mib = path.stat().st_size / 2**20
    path.unlink()
    arrays["file_mib"] = size_mib
    return seconds, arrays


def whole_process(axes: dict, refine, workdir: Path) -> float:
    """Wall time [s] of ``vhip-roa sweep`` on the adaptive config in a new process, with a
    compile cache of its own that a first, untimed run fills (a user's warm cache)."""
    config = workdir / "whole_process.toml"
    config.write_text(builders.sweep_text(axes, LAWS, refine=refine))
    environment = {**os.environ, "VHIP_JAX_COMPILE_CACHE": str(workdir / "whole_process_cache")}
    command = [sys.executable, "-m", "vhip_jax", "sweep", str(config), "-q", "--force"]
    command += ["-o", str(workdir / "whole_process.h5")]
    subprocess.run(command, env=environment, check=True, capture_output=True)  # warms the cache
    start = time.perf_counter()
    subprocess.run(command, env=environment, check=True, capture_output=True)
    seconds = time.perf_counter() - start
    (workdir / "whole_process.h5").unlink()
    return seconds


def differences(mine: np.ndarray, reference: np.ndarray) -> dict:
    """Outcome pairs ``reference -> mine`` where they differ, and the balanced difference."""
    changed = mine != reference
    pairs = collections.Counter(
        f"{Outcome(int(a)).name}->{Outcome(int(b)).name}"
        for a, b in zip(reference[changed], mine[changed])
    )
    balanced = (mine == Outcome.BALANCED) != (reference == Outcome.BALANCED)
    return {
        "differ": int(changed.sum()),
        "pairs": dict(sorted(pairs.items())),
        "balanced_differ": int(balanced.sum()),
    }


def timed_numba(peer, axes: dict, settings) -> tuple[float, dict]:
    """The numba peer on every state of the grid, both laws: seconds and outcomes."""
    states = builders.states_of(axes)
    seconds, codes = builders.timed(
        lambda: {law: builders.run_peer(peer, states, law, settings)[0] for law in LAWS}
    )
    return seconds, codes


def bench_grid(
    name: str, axes: dict, refine: dict, run_full: bool, peer, workdir, whole=False
) -> dict:
    """One grid: adaptive, full (optional), the adaptive sweep as a new process (``whole``)
    and the peer, with their comparison."""
    settings = parse_config(builders.sweep_text(axes, LAWS)).settings
    # Warm: the tiny sweeps pay the compile (first run) and then give the fixed costs.
    for kind in (refine, None):
        timed_run(builders.TINY_AXES, kind, workdir, "warmup")
    fixed_adaptive, _ = timed_run(builders.TINY_AXES, refine, workdir, "tiny_adaptive")
    fixed_full, _ = timed_run(builders.TINY_AXES, None, workdir, "tiny_full")
    adaptive_s, adaptive = timed_run(axes, refine, workdir, f"{name}_adaptive")
    record = {
        "grid": name,
        "states": int(np.prod([s[2] if isinstance(s, tuple) else 1 for s in axes.values()])),
        "refine": refine,
        "adaptive_s": adaptive_s - fixed_adaptive,
        "adaptive_fixed_s": fixed_adaptive,
        "adaptive_file_mib": adaptive["file_mib"],
        "integrated_share": {law: float(adaptive[law]["simulated"].mean()) for law in LAWS},
    }
    reference_name = "numba"
    if run_full:
        full_s, full = timed_run(axes, None, workdir, f"{name}_full")
        record["full_s"] = full_s - fixed_full
        record["full_fixed_s"] = fixed_full
        record["full_file_mib"] = full["file_mib"]
        reference_name = "full"
    if whole:
        record["whole_process_s"] = whole_process(axes, refine, workdir)
    builders.compile_peer(peer)
    numba_s, numba = timed_numba(peer, axes, settings)
    record["numba_s"] = numba_s
    record["adaptive_over_numba"] = numba_s / record["adaptive_s"]
    if whole:
        record["whole_process_over_numba"] = numba_s / record["whole_process_s"]
    if run_full:
        record["adaptive_over_full"] = record["full_s"] / record["adaptive_s"]
    record["reference"] = reference_name
    reference = full if run_full else {law: {"outcome": numba[law]} for law in LAWS}
    record["differences"] = {
        law: differences(adaptive[law]["outcome"], reference[law]["outcome"]) for law in LAWS
    }
    record["numba_vs_reference"] = (
        {law: differences(numba[law], full[law]["outcome"]) for law in LAWS} if run_full else None
    )
    return record


def print_record(r: dict) -> None:
    share = ", ".join(f"{law} {s:.2%}" for law, s in r["integrated_share"].items())
    print(f"\n{r['grid']}: {r['states']:,} states, [refine] {r['refine']}")
    print(
        f"  adaptive {r['adaptive_s']:.2f} s (+{r['adaptive_fixed_s']:.2f} s fixed, "
        f"file {r['adaptive_file_mib']:.1f} MiB), integrated: {share}"
    )
    if "full_s" in r:
        print(
            f"  full sweep {r['full_s']:.2f} s (+{r['full_fixed_s']:.2f} s fixed, "
            f"file {r['full_file_mib']:.1f} MiB): adaptive is {r['adaptive_over_full']:.1f}x"
        )
    print(
        f"  numba, full grid {r['numba_s']:.2f} s: adaptive is {r['adaptive_over_numba']:.1f}x "
        "(net of the tiny sweep)"
    )
    if "whole_process_s" in r:
        print(
            f"  vhip-roa sweep as a new process, warm cache, nothing subtracted: "
            f"{r['whole_process_s']:.2f} s, {r['whole_process_over_numba']:.1f}x the numba peer"
        )
    for law, d in r["differences"].items():
        print(
            f"  {law} against {r['reference']}: {d['differ']} outcomes differ "
            f"({d['differ'] / r['states']:.1e} of the states), balanced differ "
            f"{d['balanced_differ']}; {d['pairs'] or ''}"
        )
    for law, d in (r["numba_vs_reference"] or {}).items():
        print(f"  (numba against full, {law}: {d['differ']} differ, {d['pairs'] or ''})")


def build_parser(prog=None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=prog,
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument(
        "--sizes",
        type=int,
        nargs="*",
        default=[1001, 2001, 4001],
        metavar="N",
        help="Fig 6 slices of N x N states",
    )
    parser.add_argument(
        "--grid4d",
        type=int,
        nargs=4,
        default=[100, 10, 100, 10],
        metavar=("NX", "NZ", "NXD", "NZD"),
        help="a 4D grid (0 0 0 0: none)",
    )
    parser.add_argument(
        "--skip-full",
        nargs="*",
        default=["fig6_4001"],
        metavar="GRID",
        help="grids (fig6_N, grid4d_AxBxCxD) without the full sweep: compared with the peer",
    )
    parser.add_argument("--coarse", type=int, default=16, help="[refine] coarse")
    parser.add_argument("--audit", type=float, default=0.002, help="[refine] audit")
    parser.add_argument(
        "--boundaries",
        choices=("outcome", "balance"),
        default="outcome",
        help="[refine] boundaries: every outcome boundary, or the balance boundary only",
    )
    parser.add_argument(
        "--whole-process",
        action="store_true",
        help="also time the adaptive sweep as a new vhip-roa sweep process (warm cache)",
    )
    builders.add_peer_option(parser)
    parser.add_argument(
        "--json",
        type=Path,
        default=None,
        metavar="PATH",
        help="write every figure to this JSON file",
    )
    return parser


def run(args) -> list:
    """Every grid of ``args`` (``--sizes``, ``--grid4d``): the records."""
    refine = {"coarse": args.coarse, "audit": args.audit, "audit_rounds": 3}
    if args.boundaries != "outcome":  # without the key: the default, today's fingerprint
        refine["boundaries"] = args.boundaries
    grids = [(f"fig6_{n}", builders.fig6_axes(n)) for n in args.sizes]
    if any(args.grid4d):
        grids.append(
            ("grid4d_" + "x".join(map(str, args.grid4d)), builders.grid4d_axes(args.grid4d))
        )
    peer = builders.load_peer(args.peer)
    records = []
    with tempfile.TemporaryDirectory(prefix="vhip_refine_") as tmp:
        for name, axes in grids:
            run_full = name not in args.skip_full
            record = bench_grid(
                name, axes, refine, run_full, peer, Path(tmp), whole=args.whole_process
            )
            print_record(record)
            records.append(record)
    return records


def main(argv=None, prog=None) -> int:
    args = build_parser(prog).parse_args(argv)
    header = builders.machine_header()
    print(
        f"# python -m experiments refine, {header['date']}, {header['cpu_count']} CPUs, "
        f"{header['cpu_model']}, {header['jax_devices']} XLA device(s), rtol "
        f"{SolverSettings().rtol:g}"
    )
    records = run(args)
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(
            json.dumps({"header": header, "refine": records}, indent=2, default=str)
        )
        print(f"\nwrote {args.json}")
    return 0
