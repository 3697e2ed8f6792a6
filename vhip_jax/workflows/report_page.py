"""The report's pages: a self-contained ``index.html`` (CSS inline, images beside it) and
``index.md``, from the rows and figures :mod:`vhip_jax.workflows.report` computed."""

import html
from pathlib import Path

import numpy as np

from vhip_jax.analysis.disagreement_reasons import REASON_WORDS, REASONS, reasons_legend

CROSS_COLUMNS = (
    ("sweep", "sweep"),
    ("differs", "differs from the reference"),
    ("controller", "controller"),
    ("balanced_fraction", "balanced fraction"),
    ("slope_simulated", "slope a0*/sqrt(g/z0), simulated"),
    ("slope_closed_form", "slope, closed form"),
    ("closed_form", "closed form"),
    ("agreement", "agreement with the closed form"),
    ("seconds", "compute time [s]"),
)
PAIR_COLUMNS = (
    ("sweep", "sweep"),
    ("differs", "differs from the reference"),
    ("controller_a", "controller A"),
    ("controller_b", "controller B"),
    ("changed", "states whose outcome differs"),
    ("states", "states"),
    ("balanced_a", "balanced under A"),
    ("balanced_b", "balanced under B"),
    ("iou", "IoU of the balanced sets"),
)
PAIR_NOTE = (
    "Each pair of a sweep's controllers compared state by state over the whole grid, as "
    "'vhip-roa compare FILE --controllers A B' does; states not computed count as "
    "NOT_COMPUTED."
)
MEMBER_COLUMNS = (
    "controller",
    "closed form",
    "agreement",
    "IoU",
    "disagreeing",
    "explained",
    "unexplained",
    "max boundary dist",
    "median boundary dist",
    "time [s]",
    "states/s",
)

STYLE = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; margin: 2em auto;
       max-width: 1180px; padding: 0 1.5em; color: #222; line-height: 1.45; }
h1 { font-size: 1.7em; margin-bottom: 0.2em; }
h2 { font-size: 1.3em; margin-top: 2em; border-bottom: 2px solid #e3e3e3; padding-bottom: 0.2em; }
h3 { font-size: 1.05em; margin-top: 1.6em; }
.summary { background: #f4f7fb; border-left: 4px solid #3b6ea8; padding: 0.8em 1.2em;
           margin: 1em 0 1.5em 0; }
.summary ul { margin: 0.3em 0; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
th, td { border: 1px solid #d5d9de; padding: 0.35em 0.7em; text-align: right; }
th { background: #eef1f5; text-align: center; }
td.text { text-align: left; }
tr:nth-child(even) td { background: #fafbfc; }
tr.reference td { font-weight: 600; }
figure { margin: 1em 1% 1em 0; display: inline-block; vertical-align: top; width: 48%; }
figure img { max-width: 100%; border: 1px solid #e3e3e3; }
figcaption { font-size: 0.88em; color: #555; margin-top: 0.3em; }
.note { font-size: 0.88em; color: #555; }
"""


def _fmt(value, spec=".4g") -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return f"{int(value):,}"  # a count in full: 40,401, not 4.04e+04
    if isinstance(value, (float, np.floating)):
        return format(value, spec)
    return str(value)


def cross_cells(row: dict) -> list[str]:
    specs = {
        "balanced_fraction": ".4f",
        "agreement": ".4%",
        "seconds": ".1f",
        "slope_simulated": ".6f",
        "slope_closed_form": ".6f",
    }
    cells = [_fmt(row[key], specs.get(key, ".4g")) for key, _ in CROSS_COLUMNS]
    slope = row.get("slope")
    if slope is not None and slope.sampled:
        cells[[key for key, _ in CROSS_COLUMNS].index("slope_simulated")] = sampled_slope_cell(
            slope
        )
    return cells


def sampled_slope_cell(slope) -> str:
    """A sampled sweep's simulated slope (:class:`vhip_jax.workflows.report.Slope`): the
    lower end with the rays it holds on and the fast end, ``"-0.779503 (lower end, all 4
    rays; fast end -1.497 .. -1.341)"``, or ``"- (sampled: ...)"`` with the reason."""
    if slope.simulated is None:
        return f"- ({slope.reason})" if slope.reason else "-"
    from vhip_jax.workflows.report import SLOPE_RAYS_X0

    if len(slope.rays) == len(SLOPE_RAYS_X0):
        rays = f"all {len(slope.rays)} rays"
    else:
        rays = "rays x0 = " + ", ".join(f"{x:g}" for x in slope.rays)
    if slope.fast_end is None:
        fast = "balanced up to the fastest scanned speed"
    else:
        fast = f"fast end {slope.fast_end[0]:.3f} .. {slope.fast_end[1]:.3f}"
    return f"{slope.simulated:.6f} (lower end, {rays}; {fast})"


def slopes_note(rows) -> str:
    """What the slope columns mean, under the cross-sweep table (sampled sweeps: what is
    measured instead)."""
    from vhip_jax.workflows.report import SLOPE_RAYS_X0, SLOPE_SCAN

    note = (
        "Slopes by bisection on simulated outcomes along xd0 rays at zd0 = 0 and the sweep's "
        "own z0 slice (none under limits, where a ray's balanced set can have two ends)."
    )
    if any(r.get("slope") is not None and r["slope"].sampled for r in rows):
        rays = ", ".join(f"{x:g}" for x in SLOPE_RAYS_X0)
        note += (
            " Under sampled control a ray's balanced set has two ends (the law's input grows "
            "without bound along a ray, and a held input loses the fast states), so the "
            "continuous case's bracket, balanced at its fast end, is not tried: the "
            "simulated slope is that of the lower end, the one the closed form predicts, "
            f"bisected from a scan of {SLOPE_SCAN} speeds -a0 = 0.05 .. 50 sqrt(g/z0) of each "
            f"ray (x0 = {rays} m), the mean over the rays where a scanned speed balances; "
            "the fast end lies between the two values shown (a0 / sqrt(g/z0), to the scan's "
            "resolution)."
        )
    return note + " Compute time includes each process's first compile."


def pair_cells(row: dict) -> list[str]:
    return [_fmt(row[key], ".4f" if key == "iou" else ".4g") for key, _ in PAIR_COLUMNS]


def member_rows(member) -> list[list[str]]:
    rows = []
    for name, entry in member.comparison["controllers"].items():
        seconds = member.result.controller(name).seconds
        rate = entry["states"] / seconds if seconds else None
        compared = "confusion" in entry
        closed = entry["closed_form"] or "none"
        if entry["closed_form"] and not compared:
            closed += " (a line)"
        distance = entry.get("boundary_distance", {})
        rows.append(
            [
                name,
                closed,
                _fmt(entry.get("agreement"), ".4%") if compared else "-",
                _fmt(entry.get("iou"), ".4f") if compared else "-",
                _fmt(entry.get("disagreements")),
                _explained_cell(entry),
                _fmt(entry.get("disagreements_unexplained")),
                _fmt(distance.get("max"), ".3g"),
                _fmt(distance.get("median"), ".3g"),
                _fmt(seconds, ".1f"),
                _fmt(rate, ",.0f"),
            ]
        )
    return rows


def _explained_cell(entry: dict) -> str:
    """``"8,815 beyond the horizon, 3,031 singular after a climb"``, ``"0"``, or ``"-"``
    without a region to compare with."""
    counts = entry.get("disagreements_explained")
    if counts is None:
        return "-"
    parts = [f"{counts[r]:,} {REASON_WORDS[r]}" for r in REASONS if counts.get(r)]
    return ", ".join(parts) or "0"


def reasons_note(member) -> str | None:
    """What the explained and unexplained columns mean, where a controller disagrees."""
    entries = member.comparison["controllers"].values()
    if not any(e.get("disagreements") for e in entries):
        return None
    return reasons_legend(any(e.get("inferred") for e in entries))


def refine_note(member) -> str | None:
    """For a boundary-adaptive sweep: its integrated share and audit per controller, and
    what that means for the numbers; None for a full sweep."""
    result = member.result
    if not result.refined:
        return None
    parts = []
    for name, entry in member.comparison["controllers"].items():
        audit = result.controller(name).refine or {}
        parts.append(
            f"{name} integrated {entry['integrated']:,} of {entry['states']:,} states "
            f"({entry['integrated'] / entry['states']:.1%}), {entry['inferred']:,} inferred, "
            f"audit {audit.get('verdict', 'not finished')}"
        )
    return (
        "Boundary-adaptive sweep: "
        + "; ".join(parts)
        + ". Counts, fractions, agreements and boundary distances are over every state, "
        "inferred ones included (no float field enters the report: they are known at the "
        "integrated states only); states/s are grid states per second of integration."
    )


def what_varies(members) -> str:
    """What varies across the family, by name (``"g, rtol, z0"``); "nothing but the
    sources (...)" only where every file holds a fingerprint and nothing else differs."""
    varying = sorted({name for m in members[1:] for name in m.what})
    if varying:
        return ", ".join(varying)
    if len(members) == 1:
        return "nothing (a single sweep)"
    sources = ", ".join(m.source or m.name for m in members)
    if all(m.fingerprinted for m in members[1:]):
        return f"nothing but the sources ({sources})"
    return f"nothing found but the sources ({sources})"


def summary(members, rows) -> list[str]:
    """The summary's lines: what varies (and what differs that changes no outcome, or
    could not be compared), and the headline numbers."""
    lines = [
        f"{len(members)} sweeps; reference: {members[0].name}; what varies: " + what_varies(members)
    ]
    neutral = [f"{m.name}: {'; '.join(m.neutral)}" for m in members[1:] if m.neutral]
    if neutral:
        lines.append(
            "result-neutral bookkeeping (no outcome changes), not shown as differences: "
            + "; ".join(neutral)
        )
    unknown = [m.name for m in members[1:] if not m.fingerprinted]
    if unknown:
        lines.append(
            f"no fingerprint to compare for {', '.join(unknown)} (its file or the "
            "reference's lacks resolved_config): compared on the model, the slice, the "
            "grid's shape, the limits and the foot only"
        )
    for controller in dict.fromkeys(r["controller"] for r in rows):
        mine = [r for r in rows if r["controller"] == controller]
        fractions = [r["balanced_fraction"] for r in mine if r["balanced_fraction"] is not None]
        text = f"{controller}: balanced fraction {min(fractions):.4f} .. {max(fractions):.4f}"
        agreements = [r["agreement"] for r in mine if r["agreement"] is not None]
        if agreements:
            text += f", agreement with the closed form at least {min(agreements):.4%}"
        text += _slope_words(mine)
        lines.append(text)
    refined = [m.name for m in members if m.result.refined]
    if refined:
        lines.append(f"boundary-adaptive sweeps (outcomes partly inferred): {', '.join(refined)}")
    return lines


def _slope_words(rows) -> str:
    """How close the simulated slopes of one controller's rows come to the closed form's:
    continuous control, and apart the lower ends under sampled control (with the sweep
    farthest off), which sampling moves."""

    def error(row):
        closed = row["slope_closed_form"]
        return abs(row["slope_simulated"] - closed) / abs(closed)

    def is_sampled(row):
        return row.get("slope") is not None and row["slope"].sampled

    measured = [r for r in rows if r["slope_simulated"] is not None and r["slope_closed_form"]]
    sampled = [r for r in measured if is_sampled(r)]
    continuous = [r for r in measured if not is_sampled(r)]
    missing = [r["sweep"] for r in rows if is_sampled(r) and r["slope_simulated"] is None]
    words = []
    if continuous:
        within = max(error(r) for r in continuous)
        words.append(f"simulated slope within {within:.1e} of the closed form")
        if sampled or missing:
            words[-1] += " under continuous control"
    none_found = f"none found: {', '.join(missing)}" if missing else ""
    if sampled:
        worst = max(sampled, key=error)
        where = f"farthest: {worst['sweep']}" + (f"; {none_found}" if missing else "")
        words.append(
            f"{'the' if continuous else 'simulated slope:'} lower end under sampled control "
            f"within {error(worst):.1e} of it ({where})"
        )
    elif missing:
        words.append(f"no lower end under sampled control ({none_found})")
    return "".join(", " + w for w in words)


def _title(index: int, member) -> str:
    """A sweep's heading: its name and what differs (the first is the reference)."""
    return f"{member.name} ({'reference' if index == 0 else member.differs})"


def _markdown(members, rows, figures, pairs) -> str:
    md = ["# Sweep family report", ""]
    md += [f"- {line}" for line in summary(members, rows)] + [""]
    md += ["## Sweeps compared with each other", ""]
    md += [
        "| " + " | ".join(title for _, title in CROSS_COLUMNS) + " |",
        "|" + "---|" * len(CROSS_COLUMNS),
    ]
    md += ["| " + " | ".join(cross_cells(r)) + " |" for r in rows]
    md += ["", slopes_note(rows), ""]
    if pairs:
        md += ["## Controllers compared with each other", ""]
        md += [
            "| " + " | ".join(title for _, title in PAIR_COLUMNS) + " |",
            "|" + "---|" * len(PAIR_COLUMNS),
        ]
        md += ["| " + " | ".join(pair_cells(r)) + " |" for r in pairs]
        md += ["", PAIR_NOTE, ""]
    md += ["## Figures", ""]
    for figure in figures:
        md += [f"![{figure['caption']}]({figure['file']})", "", f"*{figure['caption']}*", ""]
    md += ["## Each sweep against its closed forms", ""]
    for index, member in enumerate(members):
        md += [
            f"### {_title(index, member)}",
            "",
            "| " + " | ".join(MEMBER_COLUMNS) + " |",
            "|" + "---|" * len(MEMBER_COLUMNS),
        ]
        md += ["| " + " | ".join(r) + " |" for r in member_rows(member)]
        md.append("")
        for note in (reasons_note(member), refine_note(member)):
            if note:
                md += [note, ""]
    return "\n".join(md)


def _table(header, rows, reference_rows=(), text_columns=3) -> str:
    cells = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = [f"<table><thead><tr>{cells}</tr></thead><tbody>"]
    for index, row in enumerate(rows):
        kind = ' class="reference"' if index in reference_rows else ""
        tds = "".join(
            f'<td class="text">{html.escape(v)}</td>'
            if i < text_columns
            else f"<td>{html.escape(v)}</td>"
            for i, v in enumerate(row)
        )
        body.append(f"<tr{kind}>{tds}</tr>")
    body.append("</tbody></table>")
    return "".join(body)


def _html(members, rows, figures, pairs) -> str:
    items = "".join(f"<li>{html.escape(line)}</li>" for line in summary(members, rows))
    parts = [
        "<!doctype html><html lang=en><head><meta charset=utf-8>",
        "<meta name=viewport content='width=device-width, initial-scale=1'>",
        f"<title>Sweep family report</title><style>{STYLE}</style></head><body>",
        "<h1>Sweep family report</h1>",
        f"<section class=summary id=summary><strong>Summary</strong><ul>{items}</ul></section>",
        "<h2>Sweeps compared with each other</h2>",
        _table(
            [t for _, t in CROSS_COLUMNS],
            [cross_cells(r) for r in rows],
            {i for i, r in enumerate(rows) if r["reference"]},
        ),
        f"<p class=note>{html.escape(slopes_note(rows))}</p>",
    ]
    if pairs:
        parts += [
            "<h2>Controllers compared with each other</h2>",
            _table(
                [t for _, t in PAIR_COLUMNS],
                [pair_cells(r) for r in pairs],
                {i for i, r in enumerate(pairs) if r["reference"]},
                text_columns=4,
            ),
            f"<p class=note>{html.escape(PAIR_NOTE)}</p>",
        ]
    parts.append("<h2>Figures</h2>")
    for figure in figures:
        caption = html.escape(figure["caption"])
        parts.append(
            f"<figure><img src='{html.escape(figure['file'])}' alt='{caption}'>"
            f"<figcaption>{caption}</figcaption></figure>"
        )
    parts.append("<h2>Each sweep against its closed forms</h2>")
    for index, member in enumerate(members):
        parts.append(f"<h3>{html.escape(_title(index, member))}</h3>")
        parts.append(_table(MEMBER_COLUMNS, member_rows(member)))
        for note in (reasons_note(member), refine_note(member)):
            if note:
                parts.append(f"<p class=note>{html.escape(note)}</p>")
    parts.append("</body></html>")
    return "\n".join(parts)


def write_pages(output_dir: Path, members, rows, figures, pairs=()) -> Path:
    """Write ``index.md`` and ``index.html`` (``pairs``: the rows of controller pairs, a
    table when any); returns ``index.md``."""
    index = output_dir / "index.md"
    index.write_text(_markdown(members, rows, figures, pairs))
    (output_dir / "index.html").write_text(_html(members, rows, figures, pairs))
    return index
