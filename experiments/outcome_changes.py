"""Where the outcomes of two result files of one grid differ: per controller, the count,
how many lie off a given x0 column, and the transitions by outcome name.

    python -m experiments outcome-changes OLD.h5 NEW.h5 [--column-x0 0.0] [--fields]

``--fields`` also compares every other result field both files hold, bit for bit (NaN
equal to NaN), and names the fields only one of them holds.

Used to list what a change of the decision rule moved (results/bench/x0_zero_changes_*).
"""

import argparse
import collections

import numpy as np

import vhip_jax


def main(argv=None, prog=None) -> int:
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument("old")
    parser.add_argument("new")
    parser.add_argument("--column-x0", type=float, default=0.0, help="x0 [m] to single out")
    parser.add_argument("--fields", action="store_true", help="compare every field too")
    args = parser.parse_args(argv)
    old, new = vhip_jax.read_result_file(args.old), vhip_jax.read_result_file(args.new)
    x0 = old.grid.axes["x0"]
    for name, a in old.controllers.items():
        b = new.controller(name)
        changed = np.argwhere(a["outcome"] != b["outcome"])
        pairs = collections.Counter(
            (
                a.outcome_names[int(a["outcome"][tuple(i)])],
                b.outcome_names[int(b["outcome"][tuple(i)])],
            )
            for i in changed
        )
        off = int(np.count_nonzero(x0[changed[:, 0]] != args.column_x0)) if len(changed) else 0
        listed = ", ".join(f"{p} -> {q}: {n}" for (p, q), n in sorted(pairs.items()))
        print(
            f"  {name}: {len(changed)} of {a['outcome'].size} changed, {off} of them off "
            f"x0 = {args.column_x0:g}" + (f"; {listed}" if listed else "")
        )
        if args.fields:
            shared = [f for f in a.fields if f in b.fields and f != "outcome"]
            differ = [f for f in shared if not np.array_equal(a[f], b[f], equal_nan=True)]
            only = sorted(set(a.fields) ^ set(b.fields))
            print(
                f"    fields identical bit for bit: {len(shared) - len(differ)} of "
                f"{len(shared)}"
                + (f"; differ: {', '.join(differ)}" if differ else "")
                + (f"; in one file only: {', '.join(only)}" if only else "")
            )

    return 0
