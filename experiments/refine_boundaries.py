"""What ``[refine] boundaries = "balance"`` saves: the refinement replayed on full-grid
outcome arrays, in both modes.

A full sweep of the grid gives every state's outcome; the refinement
(:class:`vhip_jax.sweep.refinement.Refinement`, with the sweep's default settings and
checks but the closed-form check) is then run on those arrays as if they came from
integration, once refining every outcome boundary (``"outcome"``) and once only the
balanced / not balanced one (``"balance"``). Printed per law and grid: the share of states
integrated, the balanced states inferred wrongly, and the outcomes inferred wrongly::

    python -m experiments refine-boundaries [--grids 100,10,100,10 128,20,128,20]
        [--coarse 16 16,4,16,4]
"""

import argparse
import itertools
import tempfile
from pathlib import Path

import h5py
import numpy as np

from experiments import builders
from vhip_jax import parse_config, run_sweep
from vhip_jax.sweep.refinement import RefineChecks, Refinement, RefineSettings

LAWS = builders.LAWS


def full_outcomes(shape, workdir: Path) -> dict:
    """Per law, the outcome array of a full sweep of the 4D grid of ``shape``."""
    config = parse_config(builders.sweep_text(builders.grid4d_axes(shape), LAWS))
    path = workdir / "full.h5"
    run_sweep(config, path, force=True, progress=False)
    with h5py.File(path, "r") as f:
        return {law: f[law]["outcome"][()] for law in LAWS}


def replay(truth: np.ndarray, boundaries: str, coarse=16) -> dict:
    """The refinement of ``truth`` in mode ``boundaries`` with the lattice spacing
    ``coarse`` (one, or one per axis): integrated share, wrong states."""
    settings = RefineSettings(boundaries=boundaries, coarse=coarse)
    refinement = Refinement(truth.shape, settings, seed=0, checks=RefineChecks(mirror=True))
    asked = refinement.first_round()
    while asked.size:
        asked = refinement.next_round(truth.flat[asked])
    final = refinement.final_outcome()
    return {
        "integrated": float(np.mean(refinement.outcome != -1)),
        "balanced_wrong": int(np.sum((final == 0) != (truth == 0))),
        "outcome_wrong": int(np.sum(final != truth)),
    }


def main(argv=None, prog=None) -> int:
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--grids",
        nargs="+",
        default=["100,10,100,10", "128,20,128,20"],
        help="4D grid shapes (x0, z0, xd0, zd0), comma-separated",
    )
    parser.add_argument(
        "--coarse",
        nargs="+",
        default=["16"],
        help="lattice spacings to compare: an integer, or four comma-separated (per axis)",
    )
    args = parser.parse_args(argv)
    spacings = [tuple(int(n) for n in c.split(",")) if "," in c else int(c) for c in args.coarse]
    print(builders.machine_header())
    with tempfile.TemporaryDirectory() as folder:
        for text in args.grids:
            shape = tuple(int(n) for n in text.split(","))
            outcomes = full_outcomes(shape, Path(folder))
            for (law, truth), coarse in itertools.product(outcomes.items(), spacings):
                rows = {mode: replay(truth, mode, coarse) for mode in ("outcome", "balance")}
                print(
                    f"{'x'.join(map(str, shape))} {law}, coarse {coarse}: "
                    + "; ".join(
                        f"{mode}: {r['integrated']:.1%} integrated, "
                        f"{r['balanced_wrong']} balanced wrong, {r['outcome_wrong']} outcomes "
                        "wrong"
                        for mode, r in rows.items()
                    ),
                    flush=True,
                )
    return 0
