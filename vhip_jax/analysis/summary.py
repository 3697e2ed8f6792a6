"""A human-readable summary of a result file (``vhip-roa info``)."""

import numpy as np

from vhip_jax.analysis.comparison import compare_result
from vhip_jax.result_fields import FIELDS_BY_NAME
from vhip_jax.sweep.grid import AXIS_NAMES, AXIS_UNITS


def _field_range(name, values, computed) -> str:
    field = FIELDS_BY_NAME.get(name)
    units = f" [{field.units}]" if field is not None and field.units != "1" else ""
    finite = (
        values[computed & np.isfinite(values)] if values.dtype.kind == "f" else values[computed]
    )
    if not finite.size:
        return f"{name}{units}: -"
    return f"{name}{units} {finite.min():.4g} .. {finite.max():.4g}"


def describe(result) -> str:
    """Grid, settings, per-controller chunks done, outcome counts, ranges of the result
    fields and agreement with the closed forms, of a :class:`vhip_jax.SweepResult`."""
    from vhip_jax.sweep.output_lock import running_sweep

    a = result.attrs
    done = sum(int(d.sum()) for n, d in result.progress.items() if n in result.controllers)
    total = sum(len(d) for n, d in result.progress.items() if n in result.controllers)
    writer = None if result.complete else running_sweep(result.path)
    if result.complete:
        status = "complete"
    elif writer is not None:
        status = f"RUNNING (sweep process {writer}): {done}/{total} chunks done so far"
    else:
        status = f"INCOMPLETE, {done}/{total} chunks done (resume with vhip-roa sweep ... --resume)"
    lines = [
        f"{result.path}: {status}",
        f"model: g = {a['g']} m/s^2, z_final = {a['z_final']} m, "
        f"allow_pulling = {bool(a.get('allow_pulling', False))}",
        f"limits: {a.get('limits_description', 'none')}",
        f"solver: {a.get('solver')}, rtol = {a.get('rtol')}, atol = {a.get('atol')}, "
        f"t_max = {a.get('t_max')} s, max_steps = {a.get('max_steps')}, "
        f"chunk_size = {a.get('chunk_size')}",
        f"grid: {result.grid.size} states, shape {result.grid.shape}",
    ]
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
        done = data.chunks_done
        chunks = f"{int(done.sum())}/{len(done)} chunks" if done is not None else ""
        rate = (
            f", {result.grid.size / data.seconds:,.0f} states/s (compile included)"
            if data.seconds and result.complete
            else ""
        )
        source = f" (plug-in {data.reference})" if data.reference != name else ""
        lines.append(f"{name}{source}: {chunks}{rate}")
        counts = entry["outcome_counts"]
        lines.append("  outcomes: " + ", ".join(f"{k} {v}" for k, v in counts.items() if v))
        computed = data.computed
        ranges = [
            _field_range(field, values, computed)
            for field, values in data.fields.items()
            if field not in ("outcome", "balanced")
        ]
        lines.append("  " + "; ".join(ranges))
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
            removed = entry.get("closed_form_removed", {})
            if removed:
                lines.append(
                    "  closed-form states that did not balance: "
                    + ", ".join(f"{k} {v}" for k, v in removed.items())
                )
            if report.get("limits", "none") != "none" and c["simulated_only"]:
                lines.append(
                    f"  ERROR: {c['simulated_only']} states balance outside the closed form, "
                    "which no limit can widen"
                )
    return "\n".join(lines)
