"""Outcome maps of one grid compared state by state: two result files
(``vhip-roa compare A.h5 B.h5``) or two controllers of one file (``vhip-roa compare OUT.h5
--controllers A B``), both by :func:`compare_outcomes`.

Outcomes are matched by name, from each file's own ``flag_meanings``, so files written by
versions with fewer outcome codes compare with newer ones; states not computed in a file
count as ``NOT_COMPUTED``.
"""

import numpy as np

from vhip_jax.core.errors import ResultFileError, UsageError
from vhip_jax.core.outcomes import NOT_COMPUTED_NAME
from vhip_jax.core.grid import AXIS_NAMES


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


def decode_outcomes(codes, table: dict) -> np.ndarray:
    """The outcome name of each code by ``table`` (code to name, a file's ``flag_values``
    and ``flag_meanings``); ``NOT_COMPUTED`` for any other code. An object array whose
    elements are the table's few strings, shared: 8 bytes per state, no string each."""
    positions, codes_present = code_positions(codes)
    names = np.array([table.get(int(c), NOT_COMPUTED_NAME) for c in codes_present], object)
    return names[positions]


def code_positions(codes) -> tuple[np.ndarray, np.ndarray]:
    """``(positions, present)``: ``codes == present[positions]``, with ``present`` the
    distinct codes. In one pass for the files' int8 codes (every int8 is "present")."""
    codes = np.asarray(codes)
    if codes.dtype.kind not in "iu":
        raise TypeError(f"outcome codes must be integers, got {codes.dtype}")
    if codes.dtype.itemsize == 1:
        low = -128 if codes.dtype.kind == "i" else 0
        return codes.astype(np.int16) - low, np.arange(low, low + 256)
    present, positions = np.unique(codes, return_inverse=True)
    return positions.reshape(codes.shape), present


def outcome_names(data) -> np.ndarray:
    """Each state's outcome name (``NOT_COMPUTED`` where not computed), by the file's own
    code table."""
    return decode_outcomes(data["outcome"], data.outcome_names)


def compare_outcomes(first, second) -> dict:
    """Two :class:`vhip_jax.sweep.result_reader.ControllerResult` of one grid (one controller
    in two files, or two controllers of one file) compared state by state, each decoded by
    its own code table: the keys of a controller in :func:`compare_files`."""
    # Counted on code pairs, decoded once per pair present: no name per state.
    positions_a, present_a = code_positions(first["outcome"].ravel())
    positions_b, present_b = code_positions(second["outcome"].ravel())
    names_a = [first.outcome_names.get(int(c), NOT_COMPUTED_NAME) for c in present_a]
    names_b = [second.outcome_names.get(int(c), NOT_COMPUTED_NAME) for c in present_b]
    pair = positions_a.astype(np.int64) * len(present_b) + positions_b
    counts = np.bincount(pair, minlength=len(present_a) * len(present_b))
    differs = np.array([a != b for a in names_a for b in names_b])
    transitions: dict = {}
    for code_pair in np.flatnonzero(counts):
        name_a, name_b = names_a[code_pair // len(present_b)], names_b[code_pair % len(present_b)]
        row = transitions.setdefault(name_a, {})
        row[name_b] = row.get(name_b, 0) + int(counts[code_pair])
    changed = differs[pair]
    computed_a, computed_b = first.computed.ravel(), second.computed.ravel()
    both = computed_a & computed_b
    balanced_a = first["balanced"].astype(bool).ravel()
    balanced_b = second["balanced"].astype(bool).ravel()
    union = int(np.sum((balanced_a | balanced_b) & both))
    inferred_a = computed_a & ~first.simulated.ravel()
    inferred_b = computed_b & ~second.simulated.ravel()
    return {
        "states": int(pair.size),
        "computed_in_both": int(both.sum()),
        "changed": int(np.sum(changed)),
        "transitions": {a: dict(sorted(row.items())) for a, row in sorted(transitions.items())},
        "balanced_a": int(np.sum(balanced_a & computed_a)),
        "balanced_b": int(np.sum(balanced_b & computed_b)),
        "iou": int(np.sum(balanced_a & balanced_b & both)) / union if union else None,
        "inferred_a": int(inferred_a.sum()),
        "inferred_b": int(inferred_b.sum()),
        "changed_inferred": int(np.sum(changed & (inferred_a | inferred_b))),
    }


def compare_files(a, b) -> dict:
    """Two :class:`vhip_jax.SweepResult` of one grid, state by state, under stable keys.

    Keys: ``file_a``, ``file_b``, ``grid_shape``, ``only_in_a`` and ``only_in_b``
    (controllers in one file only) and ``controllers``: per controller in both,
    ``states``, ``computed_in_both``, ``changed`` (states whose outcome name differs),
    ``transitions`` (outcome name in A, then outcome name in B, to a count; every state,
    ``NOT_COMPUTED`` included), ``balanced_a`` and ``balanced_b`` (balanced states computed
    in each file), ``iou`` (of the two balanced sets, over the states computed in both;
    None if both are empty), ``inferred_a`` and ``inferred_b`` (states whose outcome a
    boundary-adaptive sweep inferred in each, 0 for a full sweep; they are counted in
    everything above) and ``changed_inferred`` (changed states inferred in A or B).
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
            name: compare_outcomes(a.controller(name), b.controller(name)) for name in shared
        },
    }


def compare_controllers(result, name_a: str, name_b: str) -> dict:
    """Two controllers of one :class:`vhip_jax.SweepResult` (one grid by construction),
    state by state, under stable keys: ``file``, ``grid_shape``, ``controller_a``,
    ``controller_b``, then those of a controller in :func:`compare_files` (A being
    ``name_a`` and B ``name_b``)."""
    if name_a == name_b:
        raise UsageError(f"controller {name_a!r} compared with itself: give two different ones")
    first, second = result.controller(name_a), result.controller(name_b)
    return {
        "file": str(result.path),
        "grid_shape": list(result.grid.shape),
        "controller_a": name_a,
        "controller_b": name_b,
        **compare_outcomes(first, second),
    }


def _inferred_lines(entries: dict) -> list[str]:
    """Where A or B was a boundary-adaptive sweep: how many of the states counted were
    inferred (nothing for full sweeps)."""
    lines = [
        f"{name}: {e['inferred_a']:,} states inferred in A, {e['inferred_b']:,} in B; of the "
        f"{e['changed']:,} changed, {e['changed_inferred']:,} inferred in A or B."
        for name, e in entries.items()
        if e.get("inferred_a") or e.get("inferred_b")
    ]
    if lines:
        lines = ["", *lines, "Counts are over every state, inferred ones included."]
    return lines


def _summary_table(first_column: str, entries: dict) -> list[str]:
    """One row per compared entry: changed states, balanced counts, IoU (then how many
    states were inferred, where any were)."""
    lines = [
        f"| {first_column} | changed | balanced in A | balanced in B | IoU of the balanced sets |",
        "|---|---|---|---|---|",
    ]
    for name, entry in entries.items():
        iou = "-" if entry["iou"] is None else f"{entry['iou']:.4f}"
        lines.append(
            f"| {name} | {entry['changed']} | {entry['balanced_a']} | {entry['balanced_b']} "
            f"| {iou} |"
        )
    return lines + _inferred_lines(entries)


def _transition_table(title: str, transitions: dict) -> list[str]:
    """The transition matrix: rows the outcome in A, columns the outcome in B."""
    columns = sorted({b for row in transitions.values() for b in row})
    lines = ["", title, "", "| A \\ B | " + " | ".join(columns) + " |"]
    lines.append("|---|" + "---|" * len(columns))
    for row, counts in transitions.items():
        cells = [str(counts.get(column, 0)) for column in columns]
        lines.append(f"| {row} | " + " | ".join(cells) + " |")
    return lines


def file_comparison_markdown(report: dict) -> str:
    """The two-file comparison as Markdown: a summary table and one transition matrix per
    controller (rows: outcome in A, columns: outcome in B)."""
    lines = [
        f"Comparison of `{report['file_a']}` (A) with `{report['file_b']}` (B), grid "
        f"{' x '.join(map(str, report['grid_shape']))}",
        "",
        *_summary_table("controller", report["controllers"]),
    ]
    for side in ("only_in_a", "only_in_b"):
        if report[side]:
            lines += ["", f"Only in {side[-1].upper()}: {', '.join(report[side])}"]
    for name, entry in report["controllers"].items():
        title = f"{name}: states by outcome in A (rows) and in B (columns)"
        lines += _transition_table(title, entry["transitions"])
    return "\n".join(lines)


def controller_comparison_markdown(report: dict) -> str:
    """:func:`compare_controllers` as Markdown: the summary row and the transition matrix
    (rows: outcome under A, columns: outcome under B)."""
    a, b = report["controller_a"], report["controller_b"]
    pair = f"{a} vs {b}"
    return "\n".join(
        [
            f"Comparison of controller `{a}` (A) with `{b}` (B) in `{report['file']}`, grid "
            f"{' x '.join(map(str, report['grid_shape']))}",
            "",
            *_summary_table("controllers", {pair: report}),
            *_transition_table(
                f"{pair}: states by outcome under A (rows) and under B (columns)",
                report["transitions"],
            ),
        ]
    )
