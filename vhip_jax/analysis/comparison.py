"""Agreement between simulated maps and the closed-form regions they are compared with."""

import numpy as np

from vhip_jax.controllers import get_controller
from vhip_jax.outcomes import Outcome


def closed_form_name(controller_name: str, allow_pulling: bool) -> str | None:
    """The closed form a controller's simulated map should match, or None.

    (25) describes the orbital energy controller under unilateral contact only.
    """
    controller = get_controller(controller_name)
    return None if allow_pulling and controller.may_pull else controller.closed_form


def outcome_counts(outcome: np.ndarray) -> dict:
    """Number of states with each outcome, by outcome name."""
    counts = np.bincount(outcome.ravel().astype(np.int64) + 1, minlength=len(Outcome) + 1)
    result = {o.name: int(counts[int(o) + 1]) for o in Outcome}
    if counts[0]:
        result["NOT_COMPUTED"] = int(counts[0])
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


def closed_form_threshold_xd0(region: str, x0, z0, zd0, g: float, z_final: float):
    """Closed-form boundary ``xd0*`` [m/s] on the xd0 ray through each ``(x0, z0, zd0)``.

    Both regions depend on ``(x0, xd0)`` only through ``a0 = xd0 / x0``, and by the
    dilation property each ray crosses the boundary once, at ``xd0* = a0* x0``.
    """
    from vhip_jax.closed_forms import RATIO_THRESHOLDS

    return RATIO_THRESHOLDS[region](z0, zd0, g, z_final) * x0


def relative_boundary_distance(region: str, x0, z0, xd0, zd0, g: float, z_final: float):
    """``|xd0 - xd0*| / |xd0*|`` [-]: how far along its xd0 ray a state is from the boundary."""
    threshold = closed_form_threshold_xd0(region, x0, z0, zd0, g, z_final)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.abs(xd0 - threshold) / np.abs(threshold)


def compare_result(result) -> dict:
    """Every comparison number of a result file under stable keys (``vhip-roa compare --json``).

    Keys: ``file``, ``complete``, ``grid_shape``, ``g``, ``z_final``, ``allow_pulling`` and
    ``controllers``: per controller ``closed_form`` (region name or None), ``states``,
    ``outcome_counts`` (by outcome name) and, where a closed form applies, ``confusion``
    (``both``, ``simulated_only``, ``closed_form_only``, ``neither``), ``agreement`` and
    ``iou`` (fractions; IoU None if both regions are empty), ``disagreements`` (count) and ``boundary_distance`` (``max`` and
    ``median`` of ``|xd0 - xd0*| / |xd0*|`` over the disagreeing states, None if none).
    """
    g, z_final = float(result.attrs["g"]), float(result.attrs["z_final"])
    pulling = bool(result.attrs["allow_pulling"])
    x0, z0, xd0, zd0 = np.meshgrid(*result.grid.axes.values(), indexing="ij")
    report = {
        "file": str(result.path),
        "complete": result.complete,
        "grid_shape": list(result.grid.shape),
        "g": g,
        "z_final": z_final,
        "allow_pulling": pulling,
        "controllers": {},
    }
    for name, data in result.controllers.items():
        entry = {
            "closed_form": closed_form_name(name, pulling),
            "states": int(data["outcome"].size),
            "outcome_counts": outcome_counts(data["outcome"]),
        }
        region = entry["closed_form"]
        if region is not None:
            computed = data["outcome"] >= 0
            stats = agreement(data["balanced"], result.closed_form[region], computed)
            disagree = computed & (
                data["balanced"].astype(bool) != result.closed_form[region].astype(bool)
            )
            distance = relative_boundary_distance(
                region, x0[disagree], z0[disagree], xd0[disagree], zd0[disagree], g, z_final
            )
            entry["confusion"] = {k: stats[k] for k in ("both", "simulated_only", "closed_form_only", "neither")}
            entry["agreement"] = stats["agreement"]
            entry["iou"] = stats["iou"]
            entry["disagreements"] = int(disagree.sum())
            entry["boundary_distance"] = {
                "max": float(np.max(distance)) if distance.size else None,
                "median": float(np.median(distance)) if distance.size else None,
            }
        report["controllers"][name] = entry
    return report


def comparison_markdown(report: dict) -> str:
    """The comparison report as a Markdown table (``vhip-roa compare --markdown``)."""
    lines = [
        f"Comparison for `{report['file']}` (grid {' x '.join(map(str, report['grid_shape']))}, "
        f"g = {report['g']} m/s^2, z_final = {report['z_final']} m"
        f"{', pulling allowed' if report['allow_pulling'] else ''})",
        "",
        "| controller | closed form | agreement | IoU | both | sim only | closed form only "
        "| neither | max boundary dist | median boundary dist |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]

    def fmt(v):
        return "-" if v is None else f"{v:.3g}"

    for name, e in report["controllers"].items():
        if e["closed_form"] is None:
            lines.append(f"| {name} | none | - | - | - | - | - | - | - | - |")
            continue
        c = e["confusion"]
        lines.append(
            f"| {name} | {e['closed_form']} | {e['agreement']:.4%} | {'-' if e['iou'] is None else format(e['iou'], '.4f')} | {c['both']} "
            f"| {c['simulated_only']} | {c['closed_form_only']} | {c['neither']} "
            f"| {fmt(e['boundary_distance']['max'])} | {fmt(e['boundary_distance']['median'])} |"
        )
    lines += ["", "| controller | " + " | ".join(o.name for o in Outcome) + " |",
              "|---|" + "---|" * len(Outcome)]
    for name, e in report["controllers"].items():
        counts = e["outcome_counts"]
        lines.append(f"| {name} | " + " | ".join(str(counts[o.name]) for o in Outcome) + " |")
    return "\n".join(lines)
