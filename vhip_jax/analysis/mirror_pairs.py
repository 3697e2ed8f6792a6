"""Mirror pairs of a result file (``vhip-roa compare FILE --mirror``).

The VHIP is symmetric under ``x -> -x``: the mirror of a start ``(x0, z0, xd0, zd0)`` is
``(-x0, z0, -xd0, zd0)``, and a law symmetric in the same way (``Controller.mirror_symmetric``)
on a symmetric foot gives both the same outcome. On a grid whose ``x0`` and ``xd0`` axes are
mirror images by index, state ``(i, j, k, l)`` mirrors to ``(n - 1 - i, j, m - 1 - k, l)``;
a pair whose outcomes differ is an error of the map (a boundary-adaptive sweep inferred one
side wrongly) or of the integration.

Counts work on one controller's outcome array at a time, through views of it and its mirror
(a 4001 x 4001 file: 16 MB of int8 and a few boolean masks of half of it), never a mesh or
per-state strings.
"""

import numpy as np

from vhip_jax.core.errors import VhipError
from vhip_jax.core.mirror import MIRROR
from vhip_jax.core.mirror import mirror_problems as grid_mirror_problems
from vhip_jax.core.outcomes import NOT_COMPUTED, Outcome


class MirrorNotApplicable(VhipError):
    """The file's grid or foot has no mirror pairs to compare (a one-line reason)."""


def mirror_problems(result) -> list[str]:
    """What keeps the grid and the foot of a :class:`vhip_jax.SweepResult` from having
    mirror pairs (:func:`vhip_jax.core.mirror.mirror_problems`)."""
    return grid_mirror_problems(result.grid.axes, result.foot)


def pair_blocks(values: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """Views ``(side, mirror)`` of a 4D per-state array over every mirror pair once: the
    states with ``i < n - 1 - i``, and on the middle ``x0`` row (odd ``n``) those with
    ``k < m - 1 - k``; states that are their own mirror are left out."""
    nx, nxd = values.shape[0], values.shape[2]
    mirrored = values[::-1, :, ::-1, :]
    half = nx // 2
    blocks = [(values[:half], mirrored[:half])]
    if nx % 2:
        row = slice(half, half + 1)
        blocks.append((values[row, :, : nxd // 2], mirrored[row, :, : nxd // 2]))
    return blocks


def pair_counts(shape) -> tuple[int, int]:
    """``(pairs, own mirror)``: the mirror pairs of a grid of ``shape`` and the states that
    are their own mirror (``x0 = 0`` and ``xd0 = 0`` on odd axes)."""
    nx, nz, nxd, nzd = shape
    own = (nx % 2) * (nxd % 2) * nz * nzd
    return (nx * nz * nxd * nzd - own) // 2, own


def count_pairs(outcome: np.ndarray, names: dict, simulated=None, x0=None) -> dict:
    """The mirror pairs of one controller's outcome codes (4D), both sides computed.

    Args:
        outcome: outcome codes (``NOT_COMPUTED`` where not computed yet).
        names: outcome name by code (``ControllerResult.outcome_names``).
        simulated: mask of the integrated states (a refined sweep), or None (all).
        x0: the ``x0`` axis [m], for the largest ``|x0|`` of a pair off; or None.

    Returns:
        ``pairs`` (both sides computed), ``pairs_off`` (outcomes differ),
        ``pairs_off_inferred`` (of those, with a side inferred; 0 without ``simulated``),
        ``balanced_off`` (exactly one side BALANCED), ``transitions`` (``"A <-> B"``: pairs
        off, A's code below B's) and ``x0_max_off`` [m] (None where no pair is off).
    """
    by_name = {name: code for code, name in names.items()}
    balanced = by_name.get(Outcome.BALANCED.name, int(Outcome.BALANCED))
    counts = dict(pairs=0, pairs_off=0, pairs_off_inferred=0, balanced_off=0)
    codes = []
    rows_off = np.zeros(outcome.shape[0], bool)  # x0 indices holding a pair off
    sim_blocks = pair_blocks(simulated) if simulated is not None else None
    for number, (side, twin) in enumerate(pair_blocks(outcome)):
        known = (side != NOT_COMPUTED) & (twin != NOT_COMPUTED)
        counts["pairs"] += int(np.count_nonzero(known))
        off = known & (side != twin)
        counts["pairs_off"] += int(np.count_nonzero(off))
        one_balanced = known & ((side == balanced) != (twin == balanced))
        counts["balanced_off"] += int(np.count_nonzero(one_balanced))
        low, high = side[off].astype(np.int16), twin[off].astype(np.int16)
        codes.append(np.minimum(low, high) * 256 + np.maximum(low, high))
        if sim_blocks is not None:
            sim_side, sim_twin = sim_blocks[number]
            inferred = off & ~(sim_side & sim_twin)
            counts["pairs_off_inferred"] += int(np.count_nonzero(inferred))
        rows = np.flatnonzero(off.any(axis=(1, 2, 3)))
        start = 0 if number == 0 else outcome.shape[0] // 2
        rows_off[start + rows] = True
        rows_off[outcome.shape[0] - 1 - (start + rows)] = True
    keys, tally = np.unique(np.concatenate(codes), return_counts=True)
    counts["transitions"] = {
        f"{_name(names, int(k) // 256)} <-> {_name(names, int(k) % 256)}": int(n)
        for k, n in zip(keys, tally)
    }
    x0_off = None
    if x0 is not None and rows_off.any():
        x0_off = float(np.abs(np.asarray(x0)[rows_off]).max())
    counts["x0_max_off"] = x0_off
    return counts


def _name(names: dict, code: int) -> str:
    return names.get(code, str(code))


def law_problem(data) -> str | None:
    """Why a controller's pairs are not compared: its law is not known to be symmetric
    (``ControllerResult.mirror_symmetric`` False, or None in a file that does not record
    it); None where it is."""
    if data.mirror_symmetric is None:
        return (
            "the file does not record whether its law is mirror-symmetric (written before "
            "result files kept Controller.mirror_symmetric): not known to be"
        )
    if not data.mirror_symmetric:
        return "its law is not marked mirror-symmetric (Controller.mirror_symmetric = False)"
    return None


def mirror_report(result) -> dict:
    """The mirror pairs of every controller of a :class:`vhip_jax.SweepResult`, one
    controller's outcomes read at a time (none kept).

    Returns:
        ``{"file", "mirror_of", "pairs_total", "own_mirror", "mirror": {controller: {...}}}``:
        per controller ``mirror_symmetric`` (None: not recorded), ``applies``, ``reason``
        (why not, else None) and, where it applies, the counts of :func:`count_pairs`
        (``pairs``, ``pairs_off``, ``pairs_off_inferred``, ``balanced_off``,
        ``transitions``, ``x0_max_off`` [m]); None where it does not.

    Raises:
        MirrorNotApplicable: the grid or the foot is not symmetric (:func:`mirror_problems`).
    """
    problems = mirror_problems(result)
    if problems:
        raise MirrorNotApplicable(
            f"{str(result.path)!r} has no mirror pairs: " + "; ".join(problems)
        )
    total, own = pair_counts(result.grid.shape)
    entries = {}
    for name, data in result.controllers.items():
        reason = law_problem(data)
        entry = {"mirror_symmetric": data.mirror_symmetric, "applies": reason is None}
        entry["reason"] = reason
        if reason is None:
            outcome = data.fields.read("outcome")
            simulated = data.simulated if data.refined else None
            entry.update(
                count_pairs(outcome, data.outcome_names, simulated, result.grid.axes["x0"])
            )
            del outcome, simulated
        else:
            entry.update(
                dict.fromkeys(
                    (
                        "pairs",
                        "pairs_off",
                        "pairs_off_inferred",
                        "balanced_off",
                        "transitions",
                        "x0_max_off",
                    )
                )
            )
        entries[name] = entry
    return {
        "file": str(result.path),
        "mirror_of": MIRROR,
        "refined": bool(result.refined),
        "pairs_total": total,
        "own_mirror": own,
        "mirror": entries,
    }


def mirror_text(report: dict) -> str:
    """A header line and one line per controller of :func:`mirror_report`."""
    total = report["pairs_total"]
    own = report["own_mirror"]
    lines = [
        f"mirror pairs {report['mirror_of']} of {report['file']}: {total:,} pairs"
        + (f", {own:,} {'state its' if own == 1 else 'states their'} own mirror" if own else "")
    ]
    for name, entry in report["mirror"].items():
        if not entry["applies"]:
            lines.append(f"{name}: not compared: {entry['reason']}")
            continue
        pairs, off = entry["pairs"], entry["pairs_off"]
        text = f"{name}: {off:,} of {pairs:,} pairs off"
        if pairs < total:
            text += f" ({total - pairs:,} pairs not computed yet)"
        if off:
            details = [", ".join(f"{k} {v:,}" for k, v in entry["transitions"].items())]
            if report["refined"]:
                details.append(f"{entry['pairs_off_inferred']:,} with a side inferred")
            details.append(f"balanced on one side only {entry['balanced_off']:,}")
            details.append(f"all at |x0| <= {entry['x0_max_off']:.6g} m")
            text += " (" + "; ".join(details) + ")"
        lines.append(text)
    return "\n".join(lines)
