"""Beyond the paper: what a law evaluated at a control rate and held keeps of its region.

The closed forms (25) and (7) assume that the law acts continuously; a sampled sweep
(``[controllers] rate``, docs/digital.md) counts the states of each law's closed-form region
that it still balances, by the ratio ``|a| = |xd0 / x0|`` [1/s] that sets how hard (20)
pushes (``u ~ a^4``). A law without a closed-form region (the point-foot LIP, whose closed
form is its line (15)) is compared with the continuous sweep of the same grid, outcome by
outcome.
"""

import numpy as np

from vhip_jax.closed_forms import REGION

#: Edges of the ratio bands ``|xd0 / x0|`` [1/s] the kept states are counted in.
RATIO_EDGES = (0.0, 5.0, 10.0, 20.0, np.inf)


def _ratios(result) -> np.ndarray:
    """``|xd0 / x0|`` [1/s] of every state of the grid (inf at ``x0 = 0``)."""
    x0, _, xd0, _ = np.meshgrid(*result.grid.axes.values(), indexing="ij")
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(x0 == 0, np.inf, np.abs(xd0 / np.where(x0 == 0, 1.0, x0)))


def _band_words(low: float, high: float) -> str:
    return f"|a| >= {low:g}" if np.isinf(high) else f"{low:g} <= |a| < {high:g}"


def sampled_rows(result, continuous=None) -> list[dict]:
    """Per controller of the sampled ``result``: against its closed-form region, the states
    kept (``share`` [-]), the same by ratio band (``bands``) and ``kept_below``, the ratio
    [1/s] below which every state of the region is kept; without a region, and where the
    ``continuous`` result has the same grid and law, the outcomes that differ from it."""
    ratios = _ratios(result)
    rows = []
    for name, data in result.controllers.items():
        balanced = data["balanced"].astype(bool) & data.computed
        pairing = result.paired_closed_form(name)
        row = {"controller": name, "closed_form": None}
        if pairing is not None and pairing[0].kind == REGION:
            region = pairing[1].astype(bool) & data.computed
            kept = balanced & region
            lost = region & ~kept
            row.update(
                closed_form=pairing[0].name,
                equation=pairing[0].equation,
                region=int(region.sum()),
                kept=int(kept.sum()),
                share=float(kept.sum() / region.sum()) if region.any() else None,
                kept_below=float(ratios[lost].min()) if lost.any() else None,
                bands=[
                    {
                        "band": _band_words(low, high),
                        "region": int((region & (ratios >= low) & (ratios < high)).sum()),
                        "kept": int((kept & (ratios >= low) & (ratios < high)).sum()),
                    }
                    for low, high in zip(RATIO_EDGES[:-1], RATIO_EDGES[1:])
                ],
            )
        if (
            continuous is not None
            and name in continuous.controllers
            and continuous.grid.shape == result.grid.shape
        ):
            reference = continuous.controller(name)
            row["differ_from_continuous"] = int((reference["outcome"] != data["outcome"]).sum())
            row["balanced_continuous"] = int(reference["balanced"].astype(bool).sum())
        row["balanced"] = int(balanced.sum())
        rows.append(row)
    return rows


def digital_markdown(rows: list[dict], control: str, figure: str) -> str:
    """The section "Beyond the paper: digital control" of ``claims.md``: ``control`` the
    sweep's control in words (``"sampled at 100 Hz (10 ms)"``), ``figure`` its Fig 6."""
    lines = [
        "## Beyond the paper: digital control",
        "",
        f"The Fig 6 sweep with every law {control}: the law is evaluated at the samples and "
        "its input held in between, on the exact flow (docs/digital.md). The share of each "
        "closed-form region that the sampled law still balances, by the ratio "
        "|a| = |xd0 / x0| [1/s] (the orbital energy law asks for u ~ 10 a^4 z / g, which a "
        "held input cannot follow for long):",
        "",
        "| controller | closed form | states of it | kept | share kept | all kept below |a| "
        "| by band: kept / states |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        if row["closed_form"] is None:
            continue
        share = "-" if row["share"] is None else f"{100 * row['share']:.1f} %"
        below = "all kept" if row["kept_below"] is None else f"{row['kept_below']:.3g}"
        bands = "; ".join(
            f"{b['band']}: {b['kept']:,} / {b['region']:,}" for b in row["bands"] if b["region"]
        )
        lines.append(
            f"| {row['controller']} | {row['equation'] or row['closed_form']} | "
            f"{row['region']:,} | {row['kept']:,} | {share} | {below} | {bands} |"
        )
    others = [r for r in rows if r["closed_form"] is None and "differ_from_continuous" in r]
    if others:
        lines.append("")
    for row in others:
        lines.append(
            f"- {row['controller']} (no closed-form region): {row['balanced']:,} states "
            f"balanced sampled, {row['balanced_continuous']:,} continuous; "
            f"{row['differ_from_continuous']:,} outcomes differ from the continuous sweep."
        )
    lines += ["", f"![Fig 6, every law {control}]({figure})", ""]
    return "\n".join(lines)
