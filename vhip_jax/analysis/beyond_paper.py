"""Beyond the paper: how extreme the balancing actions are, what limits leave of the regions,
and what (20) about a constant CoP does beside the LIP's capture band on a finite foot.

The paper ends: "More work is needed to study the constraints that kinematics and actuation
limits impose on the ability to achieve balance using CoM height control". Every number here
comes from simulated sweeps: the peaks along the trajectories of the balanced states (the
in-step extrema), the balanced states of a sweep under ``[limits]``, and those of sweeps on
a finite foot (beside the capture band and the closed forms, counted with them).
"""

import math

import numpy as np

from vhip_jax.analysis.comparison import kept_fraction
from vhip_jax.analysis.foot_regions import (
    BAND_CONTROLLER,
    BAND_HEIGHT_RATIO,
    band_comparison,
    capture_band_mask,
    plane_at,
)
from vhip_jax.closed_forms import REGION
from vhip_jax.core.outcomes import LIMIT_OUTCOMES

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


#: The closed form of the best constant CoP (the union over r in the foot of (25) shifted).
UNION = "best_constant_cop"


def finite_foot_rows(result, controller: str = "orbital_energy_cop") -> list[dict]:
    """Per ``z0`` value of the grid, on its ``(x0, xd0)`` plane at ``zd0`` nearest 0:
    ``controller``'s balanced set beside the capture band
    (:func:`vhip_jax.analysis.foot_regions.band_comparison`), the band controller's
    balanced count, and the closed form of ``controller`` and the best constant CoP's
    (``UNION``) with the band states each holds, where the file has them (else None)."""
    pairing = result.paired_closed_form(controller)
    forms = {"closed_form": pairing[1] if pairing and pairing[0].kind == REGION else None}
    forms["union"] = result.closed_form[UNION] if UNION in result.closed_form else None
    band = capture_band_mask(result)
    moving = np.ones(result.grid.shape, bool)
    moving[:, :, result.grid.axes["xd0"] == 0, :] = False
    rows = []
    for z0 in result.grid.axes["z0"]:
        cut = plane_at(result, z0=float(z0))
        row = {"z0": float(z0), "ratio": float(z0) / result.z_final}
        row.update(band_comparison(result, controller, cut))
        row["band_controller_balanced"] = (
            int(cut.take(result.controller(BAND_CONTROLLER)["balanced"]).sum())
            if BAND_CONTROLLER in result.controllers
            else None
        )
        in_band, moving_band = cut.take(band), cut.take(band & moving)
        for key, values in forms.items():
            region = None if values is None else cut.take(values).astype(bool)
            row[key] = None if region is None else int(region.sum())
            row[f"{key}_kept"] = None if region is None else int((in_band & region).sum())
            row[f"{key}_lost_moving"] = (
                None if region is None else int((moving_band & ~region).sum())
            )
        rows.append(row)
    return rows


def finite_foot_summary(result, rows, controller: str = "orbital_energy_cop") -> dict:
    """What ``rows`` (:func:`finite_foot_rows`) say below and from ``BAND_HEIGHT_RATIO``:
    below it, the band states ``controller`` and its closed form hold (none expected) and
    those the best constant CoP holds; from it up, the band's moving states each loses
    (none expected) and the states at rest ``controller`` loses."""
    below = [r for r in rows if r["ratio"] < BAND_HEIGHT_RATIO]
    above = [r for r in rows if r["ratio"] >= BAND_HEIGHT_RATIO]

    def span(values):
        return [min(values), max(values)] if values else None

    def total(part, key):
        values = [r[key] for r in part]
        return None if any(v is None for v in values) else sum(values)

    limit_codes = [int(o) for o in LIMIT_OUTCOMES]
    return {
        "controller": controller,
        "foot": result.foot.describe(),
        "z_final": result.z_final,
        "limits": result.limits.describe(),
        "limits_active": result.limits.any,
        "plane": {
            name: [float(result.grid.axes[name][0]), float(result.grid.axes[name][-1]), n]
            for name, n in (("x0", result.grid.shape[0]), ("xd0", result.grid.shape[2]))
        },
        "threshold_ratio": BAND_HEIGHT_RATIO,
        "below": {
            "ratios": span([r["ratio"] for r in below]),
            "band": total(below, "band"),
            "kept": total(below, "kept"),
            "closed_form_kept": total(below, "closed_form_kept"),
            "union_kept": total(below, "union_kept"),
            "added": span([r["added"] for r in below]),
        },
        "above": {
            "ratios": span([r["ratio"] for r in above]),
            "band": total(above, "band"),
            "lost_moving": sum(r["lost"] - r["lost_at_rest"] for r in above),
            "closed_form_lost_moving": total(above, "closed_form_lost_moving"),
            "union_lost_moving": total(above, "union_lost_moving"),
            "lost_at_rest": total(above, "lost_at_rest"),
            "added": span([r["added"] for r in above]),
        },
        "limit_outcomes": {
            name: int(np.isin(data["outcome"], limit_codes).sum())
            for name, data in result.controllers.items()
        },
    }


def finite_foot_markdown(sweeps: list[dict]) -> str:
    """The "Beyond the paper: a finite foot" section of ``claims.md``; ``sweeps``: per
    sweep its ``title``, ``config``, ``summary`` (:func:`finite_foot_summary`) and
    ``rows`` (:func:`finite_foot_rows`)."""
    lines = [
        "## Beyond the paper: a finite foot",
        "",
        "(20) about the constant CoP r* = clip(capture point, foot) (`orbital_energy_cop`,",
        "simulated) beside the LIP's capture band -heel <= x0 + sqrt(z0 / g) xd0 <= toe (the",
        "exact region of `lip_capture`, whose CoP steers the capture point at constant height),",
        "on the Fig 6 plane (zd0 = 0) at each CoM height z0. A state of the band has its capture",
        "point in the foot, so about r* it has a = xd0 / (x0 - r*) = -sqrt(g / z0) exactly, and",
        "(25) holds there iff z0 >= 0.75 zf: (20) about r* should keep none of the band below",
        "that height and every moving state of it from there up. *Kept*: band states it balances;",
        "*added*: states it balances outside the band; *lost*: band states it does not balance",
        "(in brackets those at rest, xd0 = 0, above r* = x0, where (20) about r* is singular:",
        "balanced at t = 0 only at z0 = zf). *Union*: the best constant CoP, the union over r",
        "in the foot of (25) shifted by r (closed form `best_constant_cop`).",
    ]
    for sweep in sweeps:
        s, below, above = sweep["summary"], sweep["summary"]["below"], sweep["summary"]["above"]
        x0, xd0 = s["plane"]["x0"], s["plane"]["xd0"]
        lines += [
            "",
            f"### {sweep['title']}",
            "",
            f"`{sweep['config']}`: {s['foot']}, zf = {s['z_final']:g} m, limits: {s['limits']}; "
            f"plane x0 in [{x0[0]:g}, {x0[1]:g}] m ({x0[2]} values), xd0 in "
            f"[{xd0[0]:g}, {xd0[1]:g}] m/s ({xd0[2]} values).",
            "",
        ]
        if below["ratios"] is not None:
            text = (
                f"- Below {s['threshold_ratio']:g} zf (z0/zf {_span(below['ratios'], '.3g')}): "
                f"{s['controller']} balances {below['kept']} of the band's {below['band']} "
                f"states ((25) shifted: {_count(below['closed_form_kept'])}) and "
                f"{_span(below['added'], 'd')} states outside it per plane."
            )
            if below["union_kept"] is not None:
                text += (
                    f" The union (closed form) holds {below['union_kept']} of the band's "
                    "states: there (20) about a constant CoP other than the capture point "
                    "balances them."
                )
            lines.append(text)
        if above["ratios"] is not None:
            lines.append(
                f"- From {s['threshold_ratio']:g} zf up (z0/zf {_span(above['ratios'], '.3g')}): "
                f"of the band's {above['band']} states it loses {above['lost_moving']} that "
                f"move ((25) shifted: {_count(above['closed_form_lost_moving'])}, the union: "
                f"{_count(above['union_lost_moving'])}) and {_count(above['lost_at_rest'])} at "
                f"rest, and adds {_span(above['added'], 'd')} states per plane."
            )
        if s["limits_active"]:
            outcomes = ", ".join(f"{n} {c}" for n, c in s["limit_outcomes"].items())
            lines.append(f"- States with a limit outcome, whole grid: {outcomes}.")
        lines += [
            "",
            "| z0 [m] | z0/zf | band | lip_capture balanced | (25) shifted | union "
            "| balanced | kept | added | lost (at rest) |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in sweep["rows"]:
            cells = [f"{r['z0']:.4g}", f"{r['ratio']:.3f}", r["band"]]
            cells += [_count(r[k]) for k in ("band_controller_balanced", "closed_form", "union")]
            cells += [r["balanced"], r["kept"], r["added"], f"{r['lost']} ({r['lost_at_rest']})"]
            lines.append("| " + " | ".join(map(str, cells)) + " |")
    lines += [
        "",
        "*(25) shifted*: the closed form of `orbital_energy_cop` (`orbital_energy_25_cop`);",
        "*balanced*, *kept*, *added*, *lost*: `orbital_energy_cop`, simulated; counts of the",
        "plane's grid states.",
        "",
    ]
    return "\n".join(lines)


def _count(value) -> str:
    return "-" if value is None else str(value)


def _span(values, spec: str) -> str:
    """``"0.6 .. 0.72"``, or one value."""
    low, high = (format(v, spec) for v in values)
    return low if low == high else f"{low} .. {high}"
