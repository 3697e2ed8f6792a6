"""Agreement between simulated maps and the closed-form regions they are compared with."""

import numpy as np

from vhip_jax.analysis.bound_violations import bound_violations
from vhip_jax.analysis.disagreement_reasons import reasons_at, reasons_legend, reasons_text
from vhip_jax.closed_forms import REGION, ClosedForm
from vhip_jax.core.errors import ResultFileError
from vhip_jax.core.grid import AXIS_NAMES
from vhip_jax.core.outcomes import NOT_COMPUTED, NOT_COMPUTED_NAME, Outcome


def outcome_counts(outcome: np.ndarray) -> dict:
    """Number of states with each outcome, by outcome name (``NOT_COMPUTED`` if any)."""
    codes = np.asarray(outcome)
    # One comparison per outcome: no copy of the codes wider than a mask of them.
    result = {o.name: int(np.count_nonzero(codes == int(o))) for o in Outcome}
    missing = int(np.count_nonzero(codes == NOT_COMPUTED))
    if missing:
        result[NOT_COMPUTED_NAME] = missing
    return result


def agreement(balanced: np.ndarray, closed_form: np.ndarray, computed=None) -> dict:
    """Confusion counts of simulated balance against a closed-form region.

    Args:
        computed: mask of the states that were simulated (all by default); states of an
            unfinished sweep are left out. IoU is None when both regions are empty.
    """
    keep = np.ones(balanced.size, bool) if computed is None else np.asarray(computed).ravel()
    sim = balanced.astype(bool).ravel()[keep]
    ref = closed_form.astype(bool).ravel()[keep]
    both = int((sim & ref).sum())
    either = int((sim | ref).sum())
    return {
        "both": both,
        "simulated_only": int((sim & ~ref).sum()),
        "closed_form_only": int((~sim & ref).sum()),
        "neither": int((~sim & ~ref).sum()),
        "agreement": float((sim == ref).mean()) if sim.size else float("nan"),
        "iou": both / either if either else None,
    }


def closed_form_threshold_xd0(form: ClosedForm, x0, z0, zd0, g: float, z_final: float):
    """Closed-form boundary ``xd0*`` [m/s] on the xd0 ray through each ``(x0, z0, zd0)``,
    or None when the closed form has no ratio threshold.

    The paper's regions depend on ``(x0, xd0)`` only through ``a0 = xd0 / x0``, and by the
    dilation property each ray crosses the boundary once, at ``xd0* = a0* x0``.
    """
    if form.ratio_threshold is None:
        return None
    return form.ratio_threshold(z0, zd0, g, z_final) * x0


def relative_boundary_distance(form: ClosedForm, x0, z0, xd0, zd0, g: float, z_final: float):
    """``|xd0 - xd0*| / |xd0*|`` [-]: how far along its xd0 ray a state is from the
    closed-form boundary (None when the closed form has no ratio threshold)."""
    threshold = closed_form_threshold_xd0(form, x0, z0, zd0, g, z_final)
    if threshold is None:
        return None
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.abs(xd0 - threshold) / np.abs(threshold)


def kept_fraction(result, name: str) -> float:
    """Balanced states over the closed-form region's states, on the computed grid (NaN
    for an empty region): the share of the closed form a limit leaves."""
    pairing = result.paired_closed_form(name)
    if pairing is None or pairing[0].kind != REGION:
        raise ResultFileError(
            f"{str(result.path)!r}: controller {name!r} has no closed-form region to compare with"
        )
    data = result.controller(name)
    region = pairing[1].astype(bool) & data.computed
    if not region.any():
        return float("nan")
    return float((data["balanced"].astype(bool) & region).sum() / region.sum())


def controller_comparison(result, name: str) -> dict:
    """The comparison entry of one controller of a result file (see :func:`compare_result`)."""
    data = result.controller(name)
    form = result.paired_form(name)
    simulated = data.simulated
    computed = data.computed
    entry = {
        "description": data.description,
        "reference": data.reference,
        "closed_form": form.name if form is not None else None,
        "closed_form_kind": form.kind if form is not None else None,
        "states": int(data["outcome"].size),
        "computed": int(computed.sum()),
        "integrated": data.integrated,
        "inferred": int(np.sum(computed & ~simulated)),
        "outcome_counts": outcome_counts(data["outcome"]),
        # A law that holds its CoP still must balance nothing outside a bound.
        "bound_violations": bound_violations(result, name),
    }
    if form is None or form.kind != REGION:
        return entry  # a line's values (a float per state) are not even read
    values = result.closed_form[form.name]
    stats = agreement(data["balanced"], values, computed)
    disagree = computed & (data["balanced"].astype(bool) != values.astype(bool))
    entry["disagreements_inferred"] = int(np.sum(disagree & ~simulated))
    flat = np.flatnonzero(disagree)
    # Each disagreeing state's reason, from its own trajectory (the closed form only says
    # which states disagree).
    reasons = reasons_at(result, name, flat, values.reshape(-1)[flat])
    entry["disagreements_explained"] = reasons.counts()
    entry["disagreements_unexplained"] = reasons.unexplained
    # The disagreeing states' coordinates from their indices: no mesh of the whole grid.
    where = np.unravel_index(flat, disagree.shape)  # ~10x np.nonzero
    x0, z0, xd0, zd0 = (result.grid.axes[axis][at] for axis, at in zip(AXIS_NAMES, where))
    distance = relative_boundary_distance(form, x0, z0, xd0, zd0, result.g, result.z_final)
    entry["confusion"] = {
        k: stats[k] for k in ("both", "simulated_only", "closed_form_only", "neither")
    }
    entry["agreement"] = stats["agreement"]
    entry["iou"] = stats["iou"]
    entry["disagreements"] = int(disagree.sum())
    # What keeps the closed form's states from balancing (the limits, with [limits]).
    removed = computed & values.astype(bool) & ~data["balanced"].astype(bool)
    entry["closed_form_removed"] = {
        name: count for name, count in outcome_counts(data["outcome"][removed]).items() if count
    }
    have = distance is not None and distance.size > 0
    entry["boundary_distance"] = {
        "max": float(np.max(distance)) if have else None,
        "median": float(np.median(distance)) if have else None,
    }
    return entry


def compare_result(result) -> dict:
    """Every comparison number of a result file under stable keys (``vhip-roa compare --json``).

    Keys: ``file``, ``complete``, ``refined`` (boundary-adaptive; while it runs its counts
    are over the states integrated so far), ``closed_forms_current`` (the stored closed
    forms are this code's; None: the file does not say), ``grid_shape``, ``g``, ``z_final``,
    ``allow_pulling`` and
    ``controllers``: per controller ``description``, ``reference`` (built-in name or
    plug-in import path), ``closed_form`` (name or None) and ``closed_form_kind``
    (``"region"``, ``"line"`` or None), ``states``, ``computed`` (states with an outcome so
    far), ``integrated`` (states integrated: all computed ones of a full sweep) and
    ``inferred`` (computed states whose outcome a boundary-adaptive sweep inferred, 0 for a
    full sweep), ``bound_violations`` (per bound closed form of the file, such as
    ``constant_cop_bound``, the states balanced outside it by a law that holds its CoP
    still: 0 for a correct map; empty for other laws and files without a bound),
    ``outcome_counts`` (by outcome name, ``NOT_COMPUTED`` if any; every state,
    inferred ones included) and, where the closed form
    is a region, ``confusion`` (``both``, ``simulated_only``, ``closed_form_only``,
    ``neither``), ``agreement`` and ``iou`` (fractions of the computed states; IoU None if
    both regions are empty), ``disagreements`` (count) and ``disagreements_inferred`` (how
    many of them were inferred), ``disagreements_explained`` (the disagreeing states by
    reason, from each one's own trajectory: ``limits``, ``singular``, ``horizon``, every key
    present, 0 where none; see :mod:`vhip_jax.analysis.disagreement_reasons`) and
    ``disagreements_unexplained`` (the rest, an int: real mismatches, and inferred
    disagreeing states, which have no trajectory), ``boundary_distance`` (``max``
    and ``median`` of ``|xd0 - xd0*| / |xd0*|`` over the disagreeing states, None if none
    or if the closed form has no ratio threshold) and ``closed_form_removed`` (the states of
    the closed-form region that did not balance, by outcome: with limits, how much of the
    region each limit removes). A line (the LIP's (15)) has no area: nothing is compared
    with it. With ``limits`` (the file's ``[limits]``, ``"none"`` without) the simulated
    region must lie inside the closed-form one: ``confusion.simulated_only`` counts errors.
    """
    return {
        "file": str(result.path),
        "complete": result.complete,
        "refined": bool(result.refined),
        "closed_forms_current": result.closed_forms_current,
        "grid_shape": list(result.grid.shape),
        "g": result.g,
        "z_final": result.z_final,
        "allow_pulling": bool(result.attrs.get("allow_pulling", False)),
        "limits": result.limits.describe(),
        "limits_active": result.limits.any,
        "control_rate": result.control.rate,
        "control_delay": result.control.delay,
        "controllers": {name: controller_comparison(result, name) for name in result.controllers},
    }


def inferred_lines(entries: dict) -> list[str]:
    """One sentence per controller of a boundary-adaptive sweep (``inferred`` > 0): how many
    states were integrated and how many of those counted were inferred."""
    lines = []
    for name, e in entries.items():
        if not e.get("inferred"):
            continue
        text = (
            f"{name}: {e['integrated']:,} of {e['states']:,} states integrated, "
            f"{e['inferred']:,} inferred (boundary-adaptive sweep)"
        )
        if e.get("disagreements"):
            text += (
                f"; of the {e['disagreements']:,} disagreeing with the closed form, "
                f"{e['disagreements_inferred']:,} inferred"
            )
        lines.append(text + ".")
    if lines:
        lines.append("Counts are over every state, inferred ones included.")
    return lines


def reason_lines(entries: dict) -> list[str]:
    """One sentence per controller compared with a region: its disagreeing states, those
    explained by reason and those unexplained; then what the reasons mean."""
    lines = []
    for name, e in entries.items():
        if "disagreements_explained" not in e:
            continue
        head = f"{name} vs {e['closed_form']}: "
        if not e["disagreements"]:
            lines.append(head + "no disagreeing state.")
            continue
        text = reasons_text(
            e["disagreements_explained"],
            e["disagreements_unexplained"],
            e.get("disagreements_inferred", 0),
        )
        lines.append(head + f"{e['disagreements']:,} disagreeing states, {text}.")
    if lines:
        lines.append(reasons_legend(any(e.get("inferred") for e in entries.values())))
    return lines


def comparison_markdown(report: dict) -> str:
    """The comparison report as Markdown tables (``vhip-roa compare --markdown``)."""
    lines = [
        f"Comparison for `{report['file']}` (grid {' x '.join(map(str, report['grid_shape']))}, "
        f"g = {report['g']} m/s^2, z_final = {report['z_final']} m"
        f"{', pulling allowed' if report['allow_pulling'] else ''}"
        f"{', limits: ' + report['limits'] if report.get('limits_active') else ''})",
        "",
        "| controller | closed form | agreement | IoU | both | sim only | closed form only "
        "| neither | max boundary dist | median boundary dist |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]

    def fmt(v):
        return "-" if v is None else f"{v:.3g}"

    for name, e in report["controllers"].items():
        if "confusion" not in e:
            what = "none" if e["closed_form"] is None else f"{e['closed_form']} (a line)"
            lines.append(f"| {name} | {what} | - | - | - | - | - | - | - | - |")
            continue
        c = e["confusion"]
        iou = "-" if e["iou"] is None else format(e["iou"], ".4f")
        lines.append(
            f"| {name} | {e['closed_form']} | {e['agreement']:.4%} | {iou} | {c['both']} "
            f"| {c['simulated_only']} | {c['closed_form_only']} | {c['neither']} "
            f"| {fmt(e['boundary_distance']['max'])} | {fmt(e['boundary_distance']['median'])} |"
        )
    reasons = reason_lines(report["controllers"])
    if reasons:
        lines += ["", *reasons]
    inferred = inferred_lines(report["controllers"])
    if inferred:
        lines += ["", *inferred]
    if not report["complete"]:
        counted = (
            "the states integrated so far; the refinement infers the others when it ends"
            if report.get("refined")
            else "the states computed so far"
        )
        lines += ["", f"The sweep is running: counts over {counted}."]
    names = [o.name for o in Outcome]
    if any(NOT_COMPUTED_NAME in e["outcome_counts"] for e in report["controllers"].values()):
        names.append(NOT_COMPUTED_NAME)
    lines += ["", "| controller | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for name, e in report["controllers"].items():
        counts = e["outcome_counts"]
        lines.append(f"| {name} | " + " | ".join(str(counts.get(n, 0)) for n in names) + " |")
    return "\n".join(lines)
