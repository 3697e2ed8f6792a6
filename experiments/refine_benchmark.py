"""The boundary-adaptive sweep against the full sweep and the numba baseline on the full grid.

Run through ``python experiments/bench_throughput.py --refine`` (which sets one XLA device
per core first). For each grid, both laws (``orbital_energy`` and ``clipped``) in one sweep:

1. ``adaptive``: :func:`vhip_jax.run_sweep` with ``[refine]`` (the file written, as a user
   gets it), warm: after a tiny refined sweep that pays the compile, whose wall time (the
   fixed costs of any sweep) is subtracted;
2. ``full``: the same sweep without ``[refine]`` (skipped where ``--refine-skip-full``
   names the grid), its tiny sweep's time subtracted alike;
3. ``numba``: ``experiments/numba_baseline.py`` on every state of the grid, both laws, its
   compile paid beforehand.

It prints the wall times, the integrated share, the ratios, and the outcome differences of
the adaptive map from the full sweep (or, where skipped, from numba) by outcome pair, with
the balanced differences.
"""

import collections
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

from vhip_jax import Outcome, parse_config, run_sweep

LAWS = ("orbital_energy", "clipped")
G, Z_FINAL = 9.8, 1.0  # [m/s^2], [m]
TINY_AXES = {"x0": (-0.5, 0.5, 9), "z0": (1.0,), "xd0": (-1.5, 1.5, 9), "zd0": (0.0,)}


def fig6_axes(size: int) -> dict:
    """A Fig 6 slice of ``size`` x ``size`` states: x0 [m], xd0 [m/s] at z0 = zf, zd0 = 0."""
    return {"x0": (-0.5, 0.5, size), "z0": (Z_FINAL,), "xd0": (-1.5, 1.5, size), "zd0": (0.0,)}


def grid4d_axes(shape) -> dict:
    """A 4D grid with z0 != zf and zd0 != 0; ``shape`` = points along x0, z0, xd0, zd0."""
    ranges = ((-0.5, 0.5), (0.8, 1.2), (-1.5, 1.5), (-0.3, 0.3))
    return {n: (*r, k) for n, r, k in zip(("x0", "z0", "xd0", "zd0"), ranges, shape)}


def _axis_text(spec) -> str:
    if len(spec) == 1:
        return f"{{ value = {spec[0]!r} }}"
    return f"{{ start = {spec[0]!r}, stop = {spec[1]!r}, num = {spec[2]} }}"


def config_text(axes: dict, refine: dict | None) -> str:
    """A two-law sweep over ``axes``, with a ``[refine]`` section when given."""
    lines = [
        f"[model]\ng = {G!r}\nz_final = {Z_FINAL!r}",
        "[controllers]\nnames = [" + ", ".join(f'"{law}"' for law in LAWS) + "]",
        "[grid]\n" + "\n".join(f"{n} = {_axis_text(s)}" for n, s in axes.items()),
    ]
    if refine is not None:
        lines.append("[refine]\n" + "\n".join(f"{k} = {v!r}" for k, v in refine.items()))
    return "\n\n".join(lines) + "\n"


def timed_run(axes: dict, refine, workdir: Path, tag: str) -> tuple[float, dict]:
    """Wall time [s] of one sweep (file written) and, per law, its outcome codes and (for
    an adaptive sweep) the integrated mask, flattened in grid order."""
    config = parse_config(config_text(axes, refine))
    path = workdir / f"{tag}.h5"
    started = time.perf_counter()
    run_sweep(config, path, force=True, progress=False)
    seconds = time.perf_counter() - started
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


def timed_numba(axes: dict, settings, timed_law) -> tuple[float, dict]:
    """The numba baseline on every state of the grid, both laws (``timed_law``: the
    throughput benchmark's ``timed_numba``): seconds and outcomes."""
    grid = parse_config(config_text(axes, None)).grid
    states = grid.states(0, grid.size)
    runs = {law: timed_law(states, law, settings) for law in LAWS}
    return sum(r["run_s"] for r in runs.values()), {law: r["outcome"] for law, r in runs.items()}


def bench_grid(name: str, axes: dict, refine: dict, run_full: bool, baseline, workdir) -> dict:
    """One grid: adaptive, full (optional) and numba, with their comparison."""
    compile_baseline, timed_law = baseline
    settings = parse_config(config_text(axes, None)).settings
    # Warm: the tiny sweeps pay the compile (first run) and then give the fixed costs.
    for kind in (refine, None):
        timed_run(TINY_AXES, kind, workdir, "warmup")
    fixed_adaptive, _ = timed_run(TINY_AXES, refine, workdir, "tiny_adaptive")
    fixed_full, _ = timed_run(TINY_AXES, None, workdir, "tiny_full")
    adaptive_s, adaptive = timed_run(axes, refine, workdir, f"{name}_adaptive")
    record = {
        "grid": name,
        "states": int(np.prod([s[2] if len(s) == 3 else 1 for s in axes.values()])),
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
    compile_baseline()
    numba_s, numba = timed_numba(axes, settings, timed_law)
    record["numba_s"] = numba_s
    record["adaptive_over_numba"] = numba_s / record["adaptive_s"]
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
    print(f"  numba, full grid {r['numba_s']:.2f} s: adaptive is {r['adaptive_over_numba']:.1f}x")
    for law, d in r["differences"].items():
        print(
            f"  {law} against {r['reference']}: {d['differ']} outcomes differ "
            f"({d['differ'] / r['states']:.1e} of the states), balanced differ "
            f"{d['balanced_differ']}; {d['pairs'] or ''}"
        )
    for law, d in (r["numba_vs_reference"] or {}).items():
        print(f"  (numba against full, {law}: {d['differ']} differ, {d['pairs'] or ''})")


def run(args, baseline) -> list:
    """Every grid of ``args`` (``--refine-sizes``, ``--refine-grid4d``): the records.
    ``baseline``: ``(compile_baseline, timed_numba)`` of the throughput benchmark."""
    refine = {"coarse": args.refine_coarse, "audit": args.refine_audit, "audit_rounds": 3}
    grids = [(f"fig6_{n}", fig6_axes(n)) for n in args.refine_sizes]
    if args.refine_grid4d:
        grids.append(
            ("grid4d_" + "x".join(map(str, args.refine_grid4d)), grid4d_axes(args.refine_grid4d))
        )
    records = []
    with tempfile.TemporaryDirectory(prefix="vhip_refine_") as tmp:
        for name, axes in grids:
            run_full = name not in args.refine_skip_full
            record = bench_grid(name, axes, refine, run_full, baseline, Path(tmp))
            print_record(record)
            records.append(record)
    return records
