"""What the refinement's checks cost and what they fix, near ``x0 = 0``.

On a Fig 6 slice ``x0`` in ``[-width, width]`` [m], ``xd0`` in ``[-1.5, 1.5]`` [m/s]
(``z0 = zf = 1``, ``zd0 = 0``), for each law (the built-ins ``orbital_energy`` and
``clipped`` and the capture-point plug-in of ``examples/user_controllers.py``, which reads
``a = xd / x``):

1. ``full``: every state integrated, the reference;
2. ``bare``: ``[refine]`` with its checks off (``closed_form_check``, ``mirror_check``,
   ``zero_lines`` all false: the refinement as it was);
3. ``checked``: ``[refine]`` with the defaults (all three on).

It prints per law and mode the wall time of the sweep (one law per sweep, warm: a tiny
sweep of the same law compiles first), the integrated share, the states each check
integrated, the outcomes and balanced states that differ from the full sweep, and the
mirror pairs off (``compare --mirror``'s count)::

    python -m experiments refine-checks [--size 801] [--width 0.05] [--laws ...]
"""

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from experiments import builders

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
LAWS = ("orbital_energy", "clipped", "user_controllers:capture_point")
MODES = {
    "full": None,
    "bare": {
        "closed_form_check": False,
        "follow_errors": False,
        "mirror_check": False,
        "zero_lines": False,
    },
    "checked": {},
}


def sweep(law: str, axes: dict, refine, path: Path) -> tuple[float, object]:
    """Wall time [s] of one sweep of ``law`` over ``axes`` and its result."""
    from vhip_jax import parse_config, read_result_file, run_sweep

    config = parse_config(builders.sweep_text(axes, [law], refine=refine))
    seconds, _ = builders.timed(run_sweep, config, path, force=True, progress=False)
    return seconds, read_result_file(path)


def measure(law: str, axes: dict, workdir: Path) -> dict:
    """Every mode of one law: times, shares, checked states, differences, pairs off."""
    from vhip_jax.analysis.mirror_pairs import count_pairs

    tiny = {**axes, "x0": (-0.01, 0.01, 5), "xd0": (-1.0, 1.0, 5)}
    sweep(law, tiny, {}, workdir / "tiny.h5")  # the compile, paid once
    rows, reference = {}, None
    for mode, refine in MODES.items():
        seconds, result = sweep(law, axes, refine, workdir / f"{mode}.h5")
        name = next(iter(result.controllers))
        data = result.controller(name)
        outcome = data["outcome"]
        row = {"seconds": round(seconds, 2), "integrated": data.integrated / outcome.size}
        if data.refined:
            checked = {}
            for entry in data.rounds:
                if entry["phase"] in ("closed form", "closed form refine", "errors", "mirror"):
                    checked[entry["phase"]] = checked.get(entry["phase"], 0) + entry["states"]
            row["checked"] = checked
            row["audit"] = data.refine.get("verdict")
        pairs = count_pairs(outcome, data.outcome_names, data.simulated if data.refined else None)
        row["mirror_pairs_off"] = pairs["pairs_off"]
        if reference is None:
            reference = outcome
        else:
            row["outcomes_differ"] = int(np.count_nonzero(outcome != reference))
            row["balanced_differ"] = int(np.count_nonzero((outcome == 0) != (reference == 0)))
        rows[mode] = row
    return rows


def main(argv=None, prog=None) -> int:
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n")[0])
    parser.add_argument("--size", type=int, default=801, help="points per axis (default 801)")
    parser.add_argument("--width", type=float, default=0.05, help="|x0| <= width [m]")
    parser.add_argument("--laws", nargs="+", default=list(LAWS), help="laws or plug-ins")
    parser.add_argument("--json", type=Path, help="also write the figures here")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(EXAMPLES))
    axes = {
        "x0": (-args.width, args.width, args.size),
        "z0": builders.Z_FINAL,
        "xd0": (-1.5, 1.5, args.size),
        "zd0": 0.0,
    }
    print(json.dumps(builders.machine_header()))
    print(f"slice {args.size} x {args.size}, |x0| <= {args.width:g} m, |xd0| <= 1.5 m/s")
    figures = {}
    with tempfile.TemporaryDirectory() as folder:
        for law in args.laws:
            figures[law] = measure(law, axes, Path(folder))
            for mode, row in figures[law].items():
                print(f"{law} {mode}: {json.dumps(row)}")
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2))
    return 0
