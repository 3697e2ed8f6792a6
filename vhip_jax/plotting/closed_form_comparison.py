"""One controller's simulated map beside the closed form it is compared with, on a plane
(``(x0, xd0)`` arrays of shape ``(len(x), len(y))``): its balanced states as dots where that
form is a line (the LIP), ``x`` markers where it and a region disagree; and the two for every
controller of a Fig 6 plane (:func:`draw_simulated_regions`, :func:`draw_disagreements`)."""

import numpy as np
from matplotlib.lines import Line2D

from vhip_jax.closed_forms import LINE, REGION
from vhip_jax.plotting.plane_drawing import line_color, region_color
from vhip_jax.plotting.region_classes import draw_region_classes
from vhip_jax.plotting.style import states_text


def compared_with_line(result, name) -> bool:
    """Whether controller ``name`` is compared with a closed form that is a line (the LIP)."""
    form = result.paired_form(name)  # no values read: a line's are a float per state
    return form is not None and form.kind == LINE


def draw_disagreement(ax, x, y, simulated, closed_form, color, computed=True):
    """``x`` markers where the simulated and closed-form regions differ, among the
    ``computed`` states (a sweep still running has not computed them all); returns the
    count. Every plane figure marks its disagreements with this (Fig 6, its foot and
    limits variants, and the ``z0`` slices of Fig 5)."""
    differ = np.asarray(simulated, bool) != np.asarray(closed_form, bool)
    i, j = np.nonzero(differ & np.asarray(computed, bool))
    if len(i):
        ax.plot(x[i], y[j], "x", color=color, markersize=6, markeredgewidth=1.5, zorder=5)
    return len(i)


def draw_on_line(ax, x, y, cut, result, name) -> list:
    """A controller compared with a line (the LIP): its balanced states as dots."""
    balanced = cut.take(result.controller(name)["balanced"]).astype(bool)
    label = f"{name}, simulated: balanced ({states_text(int(balanced.sum()))})"
    color = line_color(result, name)
    i, j = np.nonzero(balanced)
    ax.plot(x[i], y[j], "o", color=color, markersize=4, zorder=4)
    return [Line2D([], [], color=color, marker="o", linestyle="", label=label)]


def draw_controller_disagreement(ax, x, y, cut, result, name, color, removed=None) -> list:
    """``x`` markers where controller ``name`` and the region it is compared with disagree,
    and their legend handle (none unless it is compared with a region).

    Args:
        cut: the :class:`vhip_jax.core.grid_slice.Slice` drawn.
        removed: the states of the plane that the limits remove from the region (a file
            swept under ``[limits]``): left out, the rest counted as not explained by them.
    """
    form = result.paired_form(name)
    if form is None or form.kind != REGION:
        return []
    values = result.closed_form[form.name]
    data = result.controller(name)
    counted = cut.take(data.computed)
    if removed is not None:
        counted = counted & ~removed
    count = draw_disagreement(
        ax, x, y, cut.take(data["balanced"]), cut.take(values), color, counted
    )
    what = "disagree" if removed is None else "disagree, not explained by the limits"
    return [
        Line2D(
            [],
            [],
            color=color,
            marker="x",
            linestyle="",
            markeredgewidth=1.5,
            label=f"{name} vs {form.name} {what}: {states_text(count)}",
        )
    ]


def disagreement_colors(result, names) -> dict:
    """Colour of each controller's disagreement markers: its closed form's colour, or its
    own line colour where another drawn controller is compared with the same form."""
    forms = {}
    for name in names:
        form = result.paired_form(name)
        if form is not None and form.kind == REGION:
            forms[name] = form
    shared = {f.name for f in forms.values() if sum(g.name == f.name for g in forms.values()) > 1}
    return {n: line_color(result, n) if f.name in shared else f.color for n, f in forms.items()}


def draw_simulated_regions(ax, x, y, cut, result, names) -> list:
    """Every controller of ``names`` on plane ``cut``: those compared with a region as
    classes of cells that do not overlap (:func:`draw_region_classes`), those compared
    with a line as dots; their legend handles."""
    drawn_as_lines = [n for n in names if compared_with_line(result, n)]
    regions = {
        n: cut.take(result.controller(n)["balanced"]).astype(bool)
        for n in names
        if n not in drawn_as_lines
    }
    handles = draw_region_classes(ax, x, y, regions, {n: region_color(result, n) for n in regions})
    for name in drawn_as_lines:
        handles += draw_on_line(ax, x, y, cut, result, name)
    return handles


def draw_disagreements(ax, x, y, cut, result, names) -> list:
    """``x`` markers where each controller of ``names`` and its closed-form region disagree
    on plane ``cut`` (colours: :func:`disagreement_colors`); their legend handles."""
    colors = disagreement_colors(result, names)
    handles = []
    for name in names:
        handles += draw_controller_disagreement(ax, x, y, cut, result, name, colors.get(name))
    return handles
