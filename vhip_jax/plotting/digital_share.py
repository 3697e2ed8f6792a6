"""The share of a law's continuous region that sampled control keeps, against the rate.

One panel per law, the control rate [Hz] on a log axis, one line per delay [samples]
(``python -m experiments digital-share``; docs/digital.md).
"""

import math

from matplotlib.figure import Figure

from vhip_jax.plotting.class_colors import law_line_color
from vhip_jax.plotting.legend_words import law_words

#: Line styles by delay [samples], so that the delays read apart in grey too.
DELAY_STYLES = ("-", "--", ":", "-.")


def share_figure(rows, *, title: str = "") -> Figure:
    """A figure of ``rows`` (dicts with ``law``, ``reference`` (the words of what the share
    is of), ``delay`` [samples], ``rate`` [Hz] and ``share`` [-], 0 to 1)."""
    laws = list(dict.fromkeys(row["law"] for row in rows))
    columns = min(2, len(laws))
    lines = math.ceil(len(laws) / columns)
    figure = Figure(figsize=(5.2 * columns, 3.8 * lines), layout="constrained")
    axes = figure.subplots(lines, columns, squeeze=False).ravel()
    for ax, law in zip(axes, laws):
        mine = [row for row in rows if row["law"] == law]
        for delay in sorted({row["delay"] for row in mine}):
            points = sorted((r["rate"], r["share"]) for r in mine if r["delay"] == delay)
            plural = "" if delay == 1 else "s"
            ax.plot(
                [p[0] for p in points],
                [100 * p[1] for p in points],
                DELAY_STYLES[delay % len(DELAY_STYLES)],
                marker="o",
                markersize=3.5,
                color=law_line_color(law),
                alpha=1.0 - 0.25 * min(delay, 2),
                label=f"delay {delay} sample{plural}",
            )
        ax.set_xscale("log")
        ax.set_ylim(-3, 103)
        ax.set_xlabel("control rate [Hz]")
        ax.set_ylabel(f"kept of {mine[0]['reference']} [%]")
        ax.set_title(law_words(law))
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
    for ax in axes[len(laws) :]:
        ax.set_visible(False)
    if title:
        figure.suptitle(title)
    return figure
