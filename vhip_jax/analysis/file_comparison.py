"""Two result files of the same grid compared state by state (``vhip-roa compare A.h5 B.h5``).

Outcomes are matched by name, from each file's own ``flag_meanings``, so files written by
versions with fewer outcome codes compare with newer ones; states not computed in a file
count as ``NOT_COMPUTED``.
"""

import numpy as np

from vhip_jax.errors import ResultFileError
from vhip_jax.outcomes import NOT_COMPUTED_NAME
from vhip_jax.sweep.grid import AXIS_NAMES


def check_same_grid(a, b) -> None:
    """A one-line :class:`ResultFileError` naming the first axis where the grids differ."""
    for name in AXIS_NAMES:
        first, second = a.grid.axes[name], b.grid.axes[name]
        if first.shape != second.shape or not np.array_equal(first, second):
            raise ResultFileError(
                f"{str(a.path)!r} and {str(b.path)!r} have different {name} grids "
                f"({_span(first)} against {_span(second)}): compare files of one grid"
            )


def _span(axis) -> str:
    if len(axis) == 1:
        return f"{axis[0]:g}"
    return f"{axis[0]:g} .. {axis[-1]:g}, {len(axis)} values"


def outcome_names(data) -> np.ndarray:
    """Each state's outcome name (``NOT_COMPUTED`` where not computed), by the file's own
    code table."""
    codes = data["outcome"].astype(np.int64)
    names = np.full(codes.shape, NOT_COMPUTED_NAME, dtype=object)
    for code, name in data.outcome_names.items():
        names[codes == code] = name
    return names


def compare_controller(first, second) -> dict:
    """The state-by-state comparison of one controller in two files."""
    names_a, names_b = outcome_names(first).ravel(), outcome_names(second).ravel()
    transitions: dict = {}
    pairs, counts = np.unique(np.stack([names_a, names_b]).astype(str), axis=1, return_counts=True)
    for (name_a, name_b), count in zip(pairs.T, counts):
        transitions.setdefault(str(name_a), {})[str(name_b)] = int(count)
    both = first.computed.ravel() & second.computed.ravel()
    balanced_a = first["balanced"].astype(bool).ravel()
    balanced_b = second["balanced"].astype(bool).ravel()
    union = int(np.sum((balanced_a | balanced_b) & both))
    return {
        "states": int(names_a.size),
        "computed_in_both": int(both.sum()),
        "changed": int(np.sum(names_a != names_b)),
        "transitions": transitions,
        "balanced_a": int(np.sum(balanced_a & first.computed.ravel())),
        "balanced_b": int(np.sum(balanced_b & second.computed.ravel())),
        "iou": int(np.sum(balanced_a & balanced_b & both)) / union if union else None,
    }


def compare_files(a, b) -> dict:
    """Two :class:`vhip_jax.SweepResult` of one grid, state by state, under stable keys.

    Keys: ``file_a``, ``file_b``, ``grid_shape``, ``only_in_a`` and ``only_in_b``
    (controllers in one file only) and ``controllers``: per controller in both,
    ``states``, ``computed_in_both``, ``changed`` (states whose outcome name differs),
    ``transitions`` (outcome name in A, then outcome name in B, to a count; every state,
    ``NOT_COMPUTED`` included), ``balanced_a`` and ``balanced_b`` (balanced states computed
    in each file) and ``iou`` (of the two balanced sets, over the states computed in both;
    None if both are empty).
    """
    check_same_grid(a, b)
    shared = [name for name in a.controllers if name in b.controllers]
    return {
        "file_a": str(a.path),
        "file_b": str(b.path),
        "grid_shape": list(a.grid.shape),
        "only_in_a": [name for name in a.controllers if name not in b.controllers],
        "only_in_b": [name for name in b.controllers if name not in a.controllers],
        "controllers": {
            name: compare_controller(a.controller(name), b.controller(name)) for name in shared
        },
    }


def file_comparison_markdown(report: dict) -> str:
    """The two-file comparison as Markdown: a summary table and one transition matrix per
    controller (rows: outcome in A, columns: outcome in B)."""
    lines = [
        f"Comparison of `{report['file_a']}` (A) with `{report['file_b']}` (B), grid "
        f"{' x '.join(map(str, report['grid_shape']))}",
        "",
        "| controller | changed | balanced in A | balanced in B | IoU of the balanced sets |",
        "|---|---|---|---|---|",
    ]
    for name, entry in report["controllers"].items():
        iou = "-" if entry["iou"] is None else f"{entry['iou']:.4f}"
        lines.append(
            f"| {name} | {entry['changed']} | {entry['balanced_a']} | {entry['balanced_b']} "
            f"| {iou} |"
        )
    for side in ("only_in_a", "only_in_b"):
        if report[side]:
            lines += ["", f"Only in {side[-1].upper()}: {', '.join(report[side])}"]
    for name, entry in report["controllers"].items():
        rows = list(entry["transitions"])
        columns = sorted({b for row in entry["transitions"].values() for b in row})
        lines += ["", f"{name}: states by outcome in A (rows) and in B (columns)", ""]
        lines.append("| A \\ B | " + " | ".join(columns) + " |")
        lines.append("|---|" + "---|" * len(columns))
        for row in rows:
            cells = [str(entry["transitions"][row].get(column, 0)) for column in columns]
            lines.append(f"| {row} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
