"""A human-readable summary of a result file (``vhip-roa info``)."""

import numpy as np

from vhip_jax.analysis.audit_bound import drawn_from, inferred_error_bound, percent_at_most
from vhip_jax.analysis.comparison import compare_result
from vhip_jax.analysis.disagreement_reasons import reasons_text
from vhip_jax.core.result_fields import FIELDS_BY_NAME
from vhip_jax.core.grid import AXIS_NAMES, AXIS_UNITS
from vhip_jax.core.outcomes import NOT_COMPUTED_NAME


def _field_range(name, values, known) -> str:
    """``name [units] min .. max`` over the states of mask ``known`` (finite values)."""
    field = FIELDS_BY_NAME.get(name)
    units = f" [{field.units}]" if field is not None and field.units != "1" else ""
    finite = values[known & np.isfinite(values)] if values.dtype.kind == "f" else values[known]
    if not finite.size:
        return f"{name}{units}: -"
    return f"{name}{units} {finite.min():.4g} .. {finite.max():.4g}"


def _range_of(data, field: str, known) -> str | None:
    """The range of ``field`` of a controller over the states of ``known``: a sparse
    field's stored values as they are (they are the integrated states'), no dense copy."""
    if field in ("outcome", "balanced"):
        return None
    fields = data.fields
    if field in getattr(fields, "sparse", ()):
        values = fields.stored(field)
        return _field_range(field, values, np.ones(values.shape, bool))
    return _field_range(field, fields.read(field), known)


def share(part: int, whole: int) -> str:
    """``2.2 % (8,952 of 40,401)``."""
    percent = f"{100 * part / whole:.1f} %" if whole else "-"
    return f"{percent} ({part:,} of {whole:,})"


def _last_round(result) -> str:
    """Where a boundary-adaptive sweep stands, from its round tables: ``round 4 under way
    (round 3 written last: orbital_energy refine, clipped audit)``."""
    last = {
        name: data.rounds[-1]
        for name, data in result.controllers.items()
        if data.refined and data.rounds
    }
    if not last:
        return "refinement round 0 (lattice) under way"
    number = max(r["round"] for r in last.values())
    phases = ", ".join(f"{n} {r['phase']}" for n, r in last.items() if r["round"] == number)
    return f"refinement round {number + 1} under way (round {number} written last: {phases})"


def _progress_of(result, data) -> str:
    """What one controller's line says of its progress: chunks done, or for a refined
    sweep its integrated share (and while it runs, its last round)."""
    size = result.grid.size
    if not data.refined:
        done = data.chunks_done
        return f"{int(done.sum())}/{len(done)} chunks" if done is not None else ""
    integrated = f"integrated {share(data.integrated, size)}"
    if result.complete:
        return integrated
    if not data.rounds:
        return f"no round written yet, {integrated} so far"
    last = data.rounds[-1]
    return f"round {last['round']} ({last['phase']}) written last, {integrated} so far"


def _mismatch_words(found: dict) -> str:
    """``{"SINGULAR->TIMEOUT": 1}`` in words: ``inferred SINGULAR, integrated TIMEOUT 1``
    (the file's keys run from the inferred outcome to the integrated one)."""
    parts = []
    for key, count in found.items():
        inferred, _, integrated = str(key).partition("->")
        parts.append(f"inferred {inferred}, integrated {integrated or '?'} {count:,}")
    return "; ".join(parts)


def audit_text(audit: dict | None, inferred: int | None = None, rounds: list | None = None) -> str:
    """The audit of a refined controller in words: which states it sampled (inferred ones,
    integrated as a check) and what it found in each round (the outcome inferred and the one
    integrated), its verdict and what that means, and the upper bound at 95 % confidence on
    the share of the inferred states that are wrong, from the last round's sample
    (:mod:`vhip_jax.analysis.audit_bound`). A clean verdict always comes with its bound.

    Args:
        audit: ``ControllerResult.refine``: ``{"verdict", "rounds": [{"sample",
            "mismatches": {"INFERRED->INTEGRATED": count}}]}``, None until complete.
        inferred: the states inferred in the end (grid size less the integrated ones).
        rounds: ``ControllerResult.rounds``, to count the states the last round drew from.
    """
    if audit is None:
        return "audit: not finished"
    entries = audit.get("rounds", [])
    verdict = audit.get("verdict", "none")
    if inferred == 0:
        return f"audit {verdict}: no state inferred, every state integrated"
    if verdict == "none" or not entries:
        return (
            f"audit {verdict}: no inferred state was sampled ([refine] audit_rounds = 0 or "
            "audit = 0), so nothing bounds how many inferred states are wrong"
        )
    parts = []
    for number, entry in enumerate(entries):
        found = entry.get("mismatches", {})
        text = f"{sum(found.values()):,} of {entry.get('sample', 0):,}"
        text += " sampled inferred states wrong once integrated" if number == 0 else ""
        text += f" ({_mismatch_words(found)})" if found else ""
        parts.append(f"round {number}: {text}" if len(entries) > 1 else text)
    count = len(entries)
    if verdict == "clean":
        meaning = (
            ""
            if count == 1
            else f" (the last of {count} audit rounds found none; the boxes around the "
            "earlier rounds' were integrated)"
        )
    elif verdict == "rounds exhausted":
        rounds_run = "its one audit round" if count == 1 else f"all {count} audit rounds"
        meaning = (
            f" ({rounds_run}, as many as [refine] audit_rounds allows, found wrongly inferred "
            "states; the boxes around the last round's were integrated, not sampled again)"
        )
    else:
        meaning = ""
    bound = inferred_error_bound(audit, inferred, drawn_from(rounds, inferred or 0))
    level = f"{100 * bound['confidence']:g} % confidence"
    source = "that sample" if count == 1 else f"round {bound['round']}'s sample"
    if bound["share"] is not None:
        limit = (
            f"at most {percent_at_most(bound['share'])} % ({bound['states']:,}) of the "
            f"{inferred:,} inferred states are wrong ({level}, from {source})"
        )
    else:
        limit = (
            f"at most {percent_at_most(bound['share_of_drawn'])} % of the states inferred "
            f"when {source} was drawn are wrong ({level})"
        )
    return f"audit {verdict}{meaning}: " + "; ".join(parts) + f"; {limit}"


def closed_forms_line(current: bool | None) -> str:
    """Whether the closed forms stored in a file are this code's, in words
    (:attr:`vhip_jax.SweepResult.closed_forms_current`)."""
    if current is None:
        return (
            "closed forms: as the code that swept computed them (the file does not record "
            "which code: sweep it again to have this code's)"
        )
    if current:
        return "closed forms: as this code computes them"
    return (
        "closed forms: as an earlier version of the code computed them (this code's differ: "
        "sweep again with --force to compare against them)"
    )


def _foot_line(foot) -> str:
    """``foot: point foot``, or ``foot: heel = 0.05 m, toe = 0.1 m (CoP r in [-0.05, 0.1] m)``."""
    if foot.is_point:
        return "foot: point foot"
    return (
        f"foot: heel = {foot.heel:g} m, toe = {foot.toe:g} m "
        f"(CoP r in [{-foot.heel:g}, {foot.toe:g}] m)"
    )


def describe(result) -> str:
    """Grid, settings (the foot and the limits among them), per-controller chunks done (a
    refined sweep: the integrated share, the audit and, while it runs, its round), outcome
    counts, ranges of the result fields (over the integrated states of a refined sweep) and
    agreement with the closed forms, of a :class:`vhip_jax.SweepResult`."""
    from vhip_jax.sweep.output_lock import running_sweep

    a = result.attrs
    done = sum(int(d.sum()) for n, d in result.progress.items() if n in result.controllers)
    total = sum(len(d) for n, d in result.progress.items() if n in result.controllers)
    writer = None if result.complete else running_sweep(result.path)
    where = _last_round(result) if result.refined else f"{done}/{total} chunks done"
    if result.complete:
        status = "complete"
    elif writer is not None:
        status = f"RUNNING (sweep process {writer}): {where} so far"
    else:
        status = f"INCOMPLETE, {where} (resume with vhip-roa sweep ... --resume)"
    lines = [
        f"{result.path}: {status}",
        f"model: g = {a['g']} m/s^2, z_final = {a['z_final']} m, "
        f"allow_pulling = {bool(a.get('allow_pulling', False))}",
        _foot_line(result.foot),
        f"control: {result.control.describe()}",
        f"limits: {result.limits.describe()}",
        f"solver: {a.get('solver')}, rtol = {a.get('rtol')}, atol = {a.get('atol')}, "
        f"t_max = {a.get('t_max')} s, max_steps = {a.get('max_steps')}, "
        f"chunk_size = {a.get('chunk_size')}",
        f"grid: {result.grid.size} states, shape {result.grid.shape}",
        closed_forms_line(result.closed_forms_current),
    ]
    if result.refine is not None:
        settings = ", ".join(f"{k} = {v}" for k, v in result.refine.items())
        lines.append(
            f"boundary-adaptive ([refine] {settings}): outcomes integrated or inferred, "
            "the other fields known at the integrated states only"
        )
    for name in AXIS_NAMES:
        axis = result.grid.axes[name]
        span = (
            f"{axis[0]:g}"
            if len(axis) == 1
            else f"{axis[0]:g} .. {axis[-1]:g} ({len(axis)} values)"
        )
        lines.append(f"  {name:>4} [{AXIS_UNITS[name]}]: {span}")
    report = compare_result(result)
    for name, entry in report["controllers"].items():
        data = result.controller(name)
        rate = ""
        if data.seconds and result.complete:
            rate = f", {result.grid.size / data.seconds:,.0f} states/s (compile included)"
            if data.refined:
                # The controllers' rounds overlap: each is timed from its start to its
                # results, so the rate is a lower bound.
                per_second = data.integrated / data.seconds
                rate += f", at least {per_second:,.0f} integrated states/s"
        source = f" (plug-in {data.reference})" if data.reference != name else ""
        lines.append(f"{name}{source}: {_progress_of(result, data)}{rate}")
        if data.refined and result.complete:
            inferred = result.grid.size - data.integrated
            lines.append("  " + audit_text(data.refine, inferred, data.rounds))
        counts = entry["outcome_counts"]
        if data.refined and not entry["computed"]:
            lines.append("  outcomes: written when the refinement ends")
        else:
            # A running refined sweep: its integrated states' (the rest is not known yet).
            running = data.refined and not result.complete
            what = "outcomes of the integrated states so far" if running else "outcomes"
            shown = {
                k: v for k, v in counts.items() if v and not (running and k == NOT_COMPUTED_NAME)
            }
            lines.append(f"  {what}: " + ", ".join(f"{k} {v}" for k, v in shown.items()))
        # The fields beside the outcome are known at the integrated states only.
        known = data.simulated if data.refined else data.computed
        ranges = [_range_of(data, field, known) for field in data.fields]
        ranges = [text for text in ranges if text is not None]
        over = "over the integrated states: " if data.refined else ""
        lines.append("  " + over + "; ".join(ranges))
        if entry["closed_form"] is None:
            lines.append("  closed form: none applies")
        elif "confusion" not in entry:
            lines.append(f"  closed form: {entry['closed_form']} (a line: no area to compare)")
        else:
            c = entry["confusion"]
            iou = "n/a (both empty)" if entry["iou"] is None else f"{entry['iou']:.4f}"
            lines.append(
                f"  vs closed form {entry['closed_form']}: agreement {entry['agreement']:.4%}, "
                f"IoU {iou}, balanced in both {c['both']}, simulated only "
                f"{c['simulated_only']}, closed form only {c['closed_form_only']}"
            )
            if entry["disagreements"]:
                text = reasons_text(
                    entry["disagreements_explained"],
                    entry["disagreements_unexplained"],
                    entry["disagreements_inferred"],
                )
                lines.append(f"  disagreeing with it: {entry['disagreements']:,} states, {text}")
            removed = entry.get("closed_form_removed", {})
            if removed:
                lines.append(
                    "  closed-form states that did not balance: "
                    + ", ".join(f"{k} {v}" for k, v in removed.items())
                )
            for bound, outside in entry.get("bound_violations", {}).items():
                verdict = (
                    "none"
                    if not outside
                    else f"{outside:,} (a wrong map, or a law that does not hold its CoP still)"
                )
                lines.append(
                    f"  balanced outside the bound {bound} (any law holding its CoP still): "
                    f"{verdict}"
                )
            if result.limits.any and c["simulated_only"]:
                lines.append(
                    f"  ERROR: {c['simulated_only']} states balance outside the closed form, "
                    "which no limit can widen"
                )
    return "\n".join(lines)
