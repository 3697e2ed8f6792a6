"""``vhip-roa info``: a human-readable summary of a result file."""

from vhip_jax.comparison import agreement, closed_form_name, outcome_counts
from vhip_jax.grid import AXIS_NAMES, AXIS_UNITS
from vhip_jax.results_file import read_result_file


def describe(path) -> str:
    """Grid, settings, per-controller outcome counts and closed-form agreement."""
    result = read_result_file(path)
    a = result.attrs
    lines = [
        f"{path}: {'complete' if result.complete else 'INCOMPLETE (resume with vhip-roa sweep ... --resume)'}",
        f"model: g = {a['g']} m/s^2, z_final = {a['z_final']} m, allow_pulling = {bool(a['allow_pulling'])}",
        f"solver: {a['solver']}, rtol = {a['rtol']}, atol = {a['atol']}, t_max = {a['t_max']} s, "
        f"max_steps = {a['max_steps']}, chunk_size = {a['chunk_size']}",
        f"grid: {result.grid.size} states, shape {result.grid.shape}",
    ]
    for name in AXIS_NAMES:
        axis = result.grid.axes[name]
        span = f"{axis[0]:g}" if len(axis) == 1 else f"{axis[0]:g} .. {axis[-1]:g} ({len(axis)} values)"
        lines.append(f"  {name:>4} [{AXIS_UNITS[name]}]: {span}")
    for controller, data in result.controllers.items():
        done = result.progress.get(controller)
        chunks = f"{int(done.sum())}/{len(done)} chunks" if done is not None else ""
        seconds = data["seconds"]
        rate = (
            f", {result.grid.size / seconds:,.0f} states/s (compile included)"
            if seconds and result.complete else ""
        )
        lines.append(f"{controller}: {chunks}{rate}")
        counts = outcome_counts(data["outcome"])
        lines.append("  outcomes: " + ", ".join(f"{k} {v}" for k, v in counts.items() if v))
        reference = closed_form_name(controller, bool(a["allow_pulling"]))
        if reference is None:
            lines.append("  closed form: none applies")
            continue
        stats = agreement(data["balanced"], result.closed_form[reference], data["outcome"] >= 0)
        iou = "n/a (both empty)" if stats["iou"] is None else f"{stats['iou']:.4f}"
        lines.append(
            f"  vs closed form {reference}: agreement {stats['agreement']:.4%}, IoU {iou}, "
            f"balanced in both {stats['both']}, simulated only {stats['simulated_only']}, "
            f"closed form only {stats['closed_form_only']}"
        )
    return "\n".join(lines)
