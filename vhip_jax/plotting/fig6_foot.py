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
from vhip_jax.plotting.closed_form_comparison import draw_disagreements, draw_simulated_regions
from vhip_jax.plotting.plane_drawing import (
    closed_form_handle,
    finish_plane,
)
from vhip_jax.plotting.ratio_lines import draw_plane_closed_form
from vhip_jax.plotting.style import save_figure, states_text

#: The closed form drawn by its edges, the foot's.
BAND = "capture_band"
#: How the foot itself is drawn on the ``xd0 = 0`` axis.
FOOT_COLOR = "black"


def plot_fig6_foot(result, output, names, window, view) -> Path:
    """Fig 6 of a file with a finite foot: every simulated region of ``names`` as classes
    that do not overlap (as the point-foot Fig 6 draws them), the capture band by its two
    edge lines, the foot on the ``xd0 = 0`` axis, the closed forms that need the foot and
    those the drawn controllers are compared with (each with its count of states in the
    plane), and ``x`` markers where a controller and its closed form disagree.

    ``window`` is the :class:`vhip_jax.plotting.view.PlaneWindow` drawn, ``view`` the
    :class:`vhip_jax.plotting.view.View` that sizes the figure."""
    x, y = window.x, window.y
    fig = view.figure((9.0, 9.4))
    ax = fig.subplots()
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
    finish_plane(fig, ax, window, result, handles, ncols=1, fontsize=7.5)
    return save_figure(fig, output)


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
    ax.plot([-foot.heel, foot.toe], [0, 0], color=FOOT_COLOR, lw=5, solid_capstyle="butt", zorder=6)
    handles.append(
        Line2D(
            [],
            [],
            color=FOOT_COLOR,
            lw=5,
            label=f"the {foot.describe()}: the CoP's range, at rest above it",
        )
    )
    return handles
