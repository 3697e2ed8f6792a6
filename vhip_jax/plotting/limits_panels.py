"""Fig 6 of a file swept under ``[limits]``: one panel per controller, and what the limits
remove from each controller's closed-form region (the states inside it with a limit
outcome: FORCE_LIMIT, LEG_LENGTH_LIMIT, SLIPPED).

The file's limits are :attr:`vhip_jax.SweepResult.limits`.
"""

from pathlib import Path

import numpy as np
from matplotlib.patches import Patch

from vhip_jax.closed_forms import REGION
from vhip_jax.core.outcomes import LIMIT_OUTCOMES
from vhip_jax.plotting.closed_form_comparison import (
    compared_with_line,
    draw_controller_disagreement,
    draw_on_line,
)
from vhip_jax.plotting.class_colors import law_color
from vhip_jax.plotting.fig6_foot import BAND, PANEL_WIDTH, draw_band_edges
from vhip_jax.plotting.legend_words import law_words
from vhip_jax.plotting.plane_drawing import (
    closed_form_handle,
    completeness_note,
    draw_cells,
    dress_plane,
    line_color,
    model_text,
)
from vhip_jax.plotting.ratio_lines import draw_plane_closed_form
from vhip_jax.plotting.style import save_figure, states_text
from vhip_jax.plotting.view import legend_title

#: Fill of the states that the limits remove from a closed-form region (Fig 6 of a file
#: swept under ``[limits]``).
LIMITS_REMOVED_COLOR = "#d4d4d4"


def plot_fig6_limits(result, output, names, window, view) -> Path:
    """Fig 6 of a file swept under ``[limits]``: one panel per controller, each in its own
    colour, with the limits in the title.

    In each panel the states the limits remove from the controller's closed-form region
    (inside it, with a limit outcome: :func:`removed_by_limits`) are a class of their own;
    only the disagreements that the limits do not explain are ``x`` markers. ``window`` is
    the :class:`vhip_jax.plotting.view.PlaneWindow` drawn, ``view`` the
    :class:`vhip_jax.plotting.view.View` that sizes the figure.
    """
    x, y = window.x, window.y
    # A foot's panel is wider: its legend holds the band's edges and the foot.
    width = 5.0 if result.foot.is_point else PANEL_WIDTH
    fig = view.figure((0.4 + width * len(names), 6.6 if result.foot.is_point else 7.4))
    axes = fig.subplots(1, len(names), sharey=True, squeeze=False)
    for ax, name in zip(axes[0], names):
        handles = _draw_limits_panel(ax, x, y, window, result, name)
        dress_plane(ax, x, y, window)
        if ax is not axes[0][0]:
            ax.set_ylabel("")
        ax.set_title(law_words(name), color=line_color(result, name), fontweight="bold")
        ax.legend(
            handles=handles,
            loc="upper center",
            bbox_to_anchor=(0.5, -0.12),
            fontsize=7.5,
            title=legend_title(window),
            title_fontsize=7.5,
        )
    fig.suptitle(
        f"States from which balance is achieved under the limits: {result.limits.describe()}\n"
        f"{window.describe()}, {model_text(result)}" + completeness_note(result)
    )
    return save_figure(fig, output)


def _draw_limits_panel(ax, x, y, cut, result, name) -> list:
    """One controller of a limited file; returns its legend handles."""
    data = result.controller(name)
    if compared_with_line(result, name):
        handles = draw_on_line(ax, x, y, cut, result, name)
    else:
        balanced = cut.take(data["balanced"]).astype(bool)
        color = law_color(name)  # the one table's: a law alone, as in every figure
        draw_cells(ax, x, y, balanced, color, alpha=1.0)
        label = f"{law_words(name)}, simulated: balanced ({states_text(int(balanced.sum()))})"
        handles = [Patch(facecolor=color, edgecolor="0.5", linewidth=0.5, label=label)]
    if not result.foot.is_point:  # the foot and, at zd0 = 0, the capture band's edges
        handles += draw_band_edges(ax, x, result, cut)
    pairing = result.paired_closed_form(name)
    if pairing is None:
        return handles
    form, values = pairing
    removed = None
    if form.kind == REGION:
        removed = cut.take(removed_by_limits(result, name))
        what = f"{law_words(name)}: removed by the limits"
        draw_cells(ax, x, y, removed, LIMITS_REMOVED_COLOR, alpha=1.0)
        handles.append(
            Patch(
                facecolor=LIMITS_REMOVED_COLOR,
                edgecolor="0.5",
                linewidth=0.5,
                label=f"{what} ({_removed_text(cut, data, removed)})",
            )
        )
    edges = form.name == BAND and not result.foot.is_point  # drawn by its edges above
    if not edges and draw_plane_closed_form(ax, result, cut, form, cut.take(values)):
        label = f"{form.label}, without the limits"
        handles.append(closed_form_handle(form, label))
    handles += draw_controller_disagreement(ax, x, y, cut, result, name, form.color, removed)
    return handles


def _removed_text(cut, data, removed) -> str:
    """``"500 states: FORCE_LIMIT 480, SLIPPED 20"``."""
    codes = cut.take(data["outcome"])[removed]
    parts = [
        f"{data.outcome_names.get(code, str(code))} {count:,}"
        for code, count in zip(*np.unique(codes, return_counts=True))
    ]
    return states_text(int(removed.sum())) + (": " + ", ".join(parts) if parts else "")


def limit_codes(data) -> list:
    """The stored codes of the limit outcomes (``LIMIT_OUTCOMES``), by the file's names."""
    names = {o.name for o in LIMIT_OUTCOMES}
    if data.outcome_names:
        return [code for code, name in data.outcome_names.items() if name in names]
    return [int(o) for o in LIMIT_OUTCOMES]


def removed_by_limits(result, name) -> np.ndarray:
    """The states (4D mask) that the limits remove from controller ``name``'s closed-form
    region: inside it, with a limit outcome (FORCE_LIMIT, LEG_LENGTH_LIMIT, SLIPPED)."""
    data = result.controller(name)
    pairing = result.paired_closed_form(name)
    if pairing is None or pairing[0].kind != REGION:
        return np.zeros(result.grid.shape, bool)
    return pairing[1].astype(bool) & np.isin(data["outcome"], limit_codes(data))
