"""Beyond the paper: how extreme the balancing actions are, and what limits leave of the regions.

The paper ends: "More work is needed to study the constraints that kinematics and actuation
limits impose on the ability to achieve balance using CoM height control". Every number here
comes from simulated sweeps: the peaks along the trajectories of the balanced states (the
in-step extrema), and the balanced states of a sweep under ``[limits]``.
"""

import math

import numpy as np

from vhip_jax.analysis.comparison import kept_fraction
from vhip_jax.closed_forms import REGION

from vhip_jax.outcomes import LIMIT_OUTCOMES

#: The peaks reported, as (result field, label, unit).
PEAKS = (
    ("max_leg_force", "peak leg force u |q| / g", "weights"),
    ("max_leg_length", "peak leg length |q|", "m"),
    ("max_z", "peak CoM height z", "m"),
)
PERCENTILES = (10, 50, 90)


def extreme_actions(result, controllers=("orbital_energy", "clipped")) -> list[dict]:
    """Per controller and peak: percentiles over the balanced states that were integrated
    (every balanced state of a full sweep; of a boundary-adaptive one, whose other states
    have no trajectory, those of its lattice, refinement and audit: ``integrated_only``)."""
    rows = []
    for name in controllers:
        if name not in result.controllers:
            continue
        data = result.controller(name)
        balanced = data["balanced"].astype(bool)
        integrated = balanced & data.simulated
        for field, label, unit in PEAKS:
            if field not in data.fields:
                continue
            values = data.fields.read(field)[integrated]
            values = values[np.isfinite(values)]
            row = {
                "controller": name,
                "quantity": label,
                "unit": unit,
                "states": int(values.size),
                "balanced": int(balanced.sum()),
                "integrated_only": data.refined,
            }
            for p in PERCENTILES:
                row[f"p{p}"] = float(np.percentile(values, p)) if values.size else None
            row["max"] = float(values.max()) if values.size else None
            rows.append(row)
    return rows


def limited_regions(limited, unlimited) -> list[dict]:
    """Per controller of the limited sweep: balanced states with and without the limits,
    the share of the closed-form region kept, and the count of each limit outcome."""
    rows = []
    for name, data in limited.controllers.items():
        pairing = limited.paired_closed_form(name)
        is_region = pairing is not None and pairing[0].kind == REGION
        region = pairing[1].astype(bool) if is_region else None
        kept = kept_fraction(limited, name) if region is not None else None
        balanced = data["balanced"].astype(bool)
        reference = None
        # Without leg-force limits the saturated controller is the clipped one.
        same = "clipped" if name == "saturated" and name not in unlimited.controllers else name
        if same in unlimited.controllers and unlimited.grid.shape == limited.grid.shape:
            reference = int(unlimited.controller(same)["balanced"].sum())
        counts = {o.name: int(np.sum(data["outcome"] == o)) for o in LIMIT_OUTCOMES}
        rows.append(
            {
                "controller": name,
                "balanced": int(balanced.sum()),
                "balanced_without_limits": reference,
                "closed_form": pairing[0].name if pairing is not None else None,
                "closed_form_kept": kept if region is not None and not math.isnan(kept) else None,
                "outside_closed_form": int((balanced & ~region).sum())
                if region is not None
                else None,
                "limit_outcomes": counts,
            }
        )
    return rows


def beyond_markdown(actions: list[dict], regions: list[dict], limits: str) -> str:
    """The "Beyond the paper" section of ``claims.md``."""

    def fmt(v):
        return "-" if v is None else f"{v:.3g}"

    def quantity(row):
        return row["quantity"].replace("|", "\\|")  # a bar would end the table cell

    lines = [
        "## Beyond the paper: extreme control actions and limits",
        "",
        "Peaks along the simulated trajectories of the balanced states of the Fig 5 sweep",
        "(in-step extrema: every accepted step is sampled inside, not only at its ends):",
        "",
        "| controller | quantity | states | 10 % | median | 90 % | max | unit |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in actions:
        lines.append(
            f"| {r['controller']} | {quantity(r)} | {r['states']} | {fmt(r['p10'])} "
            f"| {fmt(r['p50'])} | {fmt(r['p90'])} | {fmt(r['max'])} | {r['unit']} |"
        )
    refined = {r["controller"]: r["balanced"] for r in actions if r.get("integrated_only")}
    if refined:
        counts = ", ".join(f"{name} {count:,}" for name, count in refined.items())
        lines += [
            "",
            "The sweep is boundary-adaptive: the peaks are over its integrated balanced states "
            f"only (column states; balanced states in all, inferred included: {counts}); an "
            "inferred state has no trajectory. The integrated states crowd the region's "
            "boundary, so these percentiles are not those of the whole region.",
        ]
    lines += [
        "",
        f"The same grid under realistic limits ({limits}):",
        "",
        "| controller | balanced | without limits | share of the closed form kept "
        "| outside the closed form | FORCE_LIMIT | LEG_LENGTH_LIMIT | SLIPPED |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in regions:
        c = r["limit_outcomes"]
        lines.append(
            f"| {r['controller']} | {r['balanced']} | {r['balanced_without_limits'] or '-'} "
            f"| {fmt(r['closed_form_kept'])} | {fmt(r['outside_closed_form'])} "
            f"| {c['FORCE_LIMIT']} | {c['LEG_LENGTH_LIMIT']} | {c['SLIPPED']} |"
        )
    lines += [
        "",
        "No limit can widen a region: a balanced state outside the closed form would be an",
        "error. `saturated` clips (20) to the leg-force bounds; the vertical-force box is not",
        "a leg-force bound, so it can still break it.",
        "",
    ]
    return "\n".join(lines)
