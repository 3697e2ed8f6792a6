"""Fig 6 of a file with a finite foot (``[model] foot``): the ``(x0, xd0)`` plane with the
foot's closed forms, the capture band (its edges: the capture point at the heel and at the
toe), (25) shifted to the constant CoP ``r*`` and any other form that needs the foot (the
union over constant CoPs, where the file holds it), beside every simulated region.

A point-foot file keeps the paper's Fig 6 (:mod:`vhip_jax.plotting.fig6_figure`).
"""

from pathlib import Path

import numpy as np
from matplotlib.lines import Line2D

from vhip_jax.analysis.foot_regions import capture_band_mask
from vhip_jax.closed_forms import CLOSED_FORMS, REGION
from vhip_jax.plotting.closed_form_comparison import (
    compared_with_line,
    draw_disagreements,
    draw_simulated_regions,
)
from vhip_jax.plotting.legend_words import law_words
from vhip_jax.plotting.plane_drawing import (
    closed_form_handle,
    completeness_note,
    dress_plane,
    model_text,
)
from vhip_jax.plotting.ratio_lines import draw_plane_closed_form
from vhip_jax.plotting.region_classes import panel_groups
from vhip_jax.plotting.style import save_figure, states_text
from vhip_jax.plotting.view import legend_title

#: The closed form drawn by its edges, the foot's.
BAND = "capture_band"
#: How the foot itself is drawn on the ``xd0 = 0`` axis.
FOOT_COLOR = "black"
#: The law each other law is set against where one panel would hold too many classes:
#: the LIP's capture law, whose region is the band.
REFERENCE = "lip_capture"
#: Width of one panel [in].
PANEL_WIDTH = 7.0


def plot_fig6_foot(result, output, names, window, view) -> Path:
    """Fig 6 of a file with a finite foot: every simulated region of ``names`` as classes
    that do not overlap (as the point-foot Fig 6 draws them), the capture band by its two
    edge lines, the foot on the ``xd0 = 0`` axis, the closed forms that need the foot and
    those the drawn controllers are compared with (each with its count of states in the
    plane), and ``x`` markers where a controller and its closed form disagree.

    Where the laws' classes would be more than five on one panel (four laws on a foot give
    seven), each law gets a panel of its own against :data:`REFERENCE` (or the first law)
    (:func:`vhip_jax.plotting.region_classes.panel_groups`). ``window`` is the
    :class:`vhip_jax.plotting.view.PlaneWindow` drawn, ``view`` the
    :class:`vhip_jax.plotting.view.View` that sizes the figure."""
    groups = foot_panels(result, names, window)
    if len(groups) == 1:
        fig = view.figure((9.0, 9.4))
        axes = [fig.subplots()]
    else:
        fig = view.figure((0.4 + PANEL_WIDTH * len(groups), 9.4))
        axes = list(fig.subplots(1, len(groups), sharey=True, squeeze=False)[0])
    for ax, group in zip(axes, groups):
        handles = draw_foot_panel(ax, result, window, group)
        dress_plane(ax, window.x, window.y, window)
        if ax is not axes[0]:
            ax.set_ylabel("")
        if len(groups) > 1:
            law, reference = group[1], group[0]  # panel_groups puts the reference first
            ax.set_title(f"{law_words(law)} against {law_words(reference)}", fontsize=10)
        ax.legend(
            handles=handles,
            loc="upper center",
            bbox_to_anchor=(0.5, -0.08),
            fontsize=7.5,
            title=legend_title(window),
            title_fontsize=7.5,
        )
    title = (
        f"States from which balance is achieved: {window.describe()}\n{model_text(result)}"
        + completeness_note(result)
    )
    if len(groups) == 1:
        axes[0].set_title(title)
    else:
        fig.suptitle(title)
    return save_figure(fig, output)


def foot_panels(result, names, window) -> list:
    """The laws of each panel: the laws drawn as regions grouped by
    :func:`vhip_jax.plotting.region_classes.panel_groups`, with the laws drawn as dots (a
    line's) in every panel."""
    dots = [n for n in names if compared_with_line(result, n)]
    regions = {
        n: window.take(result.controller(n)["balanced"]).astype(bool)
        for n in names
        if n not in dots
    }
    if not regions:
        return [list(names)]
    return [group + dots for group in panel_groups(regions, REFERENCE)]


def draw_foot_panel(ax, result, window, names) -> list:
    """One panel of :func:`plot_fig6_foot`: the regions of ``names``, the band's edges, the
    foot, the foot's closed forms and those ``names`` are compared with, and the
    disagreements of ``names``; its legend handles."""
    x, y = window.x, window.y
    handles = draw_simulated_regions(ax, x, y, window, result, names)
    handles += draw_band_edges(ax, x, result, window)
    for form_name in foot_plane_forms(result, names):
        form = result.closed_forms[form_name]
        values = window.take(result.closed_form[form_name])
        if draw_plane_closed_form(ax, result, window, form, values):
            count = f" ({states_text(int(np.sum(values.astype(bool))))})"
            label = form.label + (count if form.kind == REGION else "")
            handles.append(closed_form_handle(form, label))
    handles += draw_disagreements(ax, x, y, window, result, names)
    return handles


def foot_plane_forms(result, names) -> list:
    """Names of the closed forms drawn as outlines (the band is drawn by its edges): those
    that need the foot, and those a drawn controller is compared with, in the file's order."""
    paired = {result.controller(n).closed_form for n in names}
    return [
        name
        for name, form in result.closed_forms.items()
        if name != BAND and (form.needs_foot or name in paired)
    ]


def draw_band_edges(ax, x, result, cut) -> list:
    """The capture band's edges, ``x0 + sqrt(z0 / g) xd0 = -heel`` and ``= toe`` (the
    capture point at the heel and at the toe), and the foot on the ``xd0 = 0`` axis; their
    legend handles. The band holds at ``zd0 = 0`` only: on another plane only the foot."""
    foot = result.foot
    form = CLOSED_FORMS[BAND]
    handles = []
    if cut.values.get("zd0", 0.0) == 0:
        scale = np.sqrt(result.g / cut.values["z0"])  # xd0 per metre of capture point
        for edge in (-foot.heel, foot.toe):
            ax.plot(x, (edge - x) * scale, color=form.color, linestyle=form.linestyle, lw=1.6)
        count = int(cut.take(capture_band_mask(result)).sum())
        label = (
            f"{form.label}, $h$ = {foot.heel:g} m, $t$ = {foot.toe:g} m "
            f"({states_text(count)}): edges, the capture point at the heel and the toe"
        )
        handles.append(Line2D([], [], color=form.color, linestyle=form.linestyle, label=label))
    return handles + draw_foot_bar(ax, foot)


def draw_foot_bar(ax, foot) -> list:
    """The foot ``[-heel, toe]`` [m] as a bar on the ``xd0 = 0`` axis (nothing for a point
    foot); its legend handle."""
    if foot.is_point:
        return []
    ax.plot([-foot.heel, foot.toe], [0, 0], color=FOOT_COLOR, lw=5, solid_capstyle="butt", zorder=6)
    label = f"the {foot.describe()}: the CoP's range, at rest above it"
    return [Line2D([], [], color=FOOT_COLOR, lw=5, label=label)]
