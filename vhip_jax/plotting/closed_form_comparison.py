"""One controller's simulated map beside the closed form it is compared with, on a plane
(``(x0, xd0)`` arrays of shape ``(len(x), len(y))``): its balanced states as dots where that
form is a line (the LIP); where it and a region disagree, small light dots at the states their
own trajectories explain (:mod:`vhip_jax.analysis.disagreement_reasons`, one colour in every
figure: ``EXPLAINED_COLOR``) and ``x`` markers at the unexplained ones; and the two for every
controller of a Fig 6 plane (:func:`draw_simulated_regions`, :func:`draw_disagreements`)."""

import numpy as np
from matplotlib.lines import Line2D

from vhip_jax.analysis.disagreement_reasons import (
    AGREES,
    LABELS,
    LIMITS,
    REASON_WORDS,
    REASONS,
    UNEXPLAINED,
    disagreement_reasons,
)
from vhip_jax.closed_forms import LINE, REGION
from vhip_jax.plotting.legend_words import disagree_head, law_words
from vhip_jax.plotting.plane_drawing import line_color
from vhip_jax.plotting.region_classes import draw_region_classes
from vhip_jax.plotting.style import EXPLAINED_COLOR, EXPLAINED_MARKERSIZE, states_text

#: The code of an unexplained disagreement in :func:`reason_codes`.
UNEXPLAINED_CODE = LABELS.index(UNEXPLAINED)


def compared_with_line(result, name) -> bool:
    """Whether controller ``name`` is compared with a closed form that is a line (the LIP)."""
    form = result.paired_form(name)  # no values read: a line's are a float per state
    return form is not None and form.kind == LINE


def reason_codes(result, name) -> np.ndarray:
    """Controller ``name``'s disagreement codes on the grid (4D int8,
    :meth:`vhip_jax.analysis.disagreement_reasons.DisagreementReasons.grid`): ``AGREES``
    where it agrees with its closed-form region, else the place of the state's reason in
    ``LABELS``."""
    return disagreement_reasons(result, name).grid()


def explained_mask(codes) -> np.ndarray:
    """Where ``codes`` (of :func:`reason_codes`) mark a disagreement with a reason."""
    codes = np.asarray(codes)
    return (codes != AGREES) & (codes != UNEXPLAINED_CODE)


def draw_explained(ax, x, y, mask) -> int:
    """Small light dots (``EXPLAINED_COLOR``) at the states of ``mask``: disagreements
    their own trajectories explain; returns their count."""
    i, j = np.nonzero(np.asarray(mask, bool))
    if len(i):
        ax.plot(
            x[i],
            y[j],
            "o",
            color=EXPLAINED_COLOR,
            markersize=EXPLAINED_MARKERSIZE,
            markeredgewidth=0,
            zorder=4.5,
        )
    return len(i)


def draw_disagreement(ax, x, y, simulated, closed_form, color, computed=True, explained=None):
    """Where the simulated and closed-form regions differ among the ``computed`` states (a
    sweep still running has not computed them all): small light dots at those of
    ``explained`` (a mask of the plane, :func:`explained_mask`), ``x`` markers at the rest;
    returns the count of ``x`` markers, the unexplained disagreements. Every plane figure
    marks its disagreements with this (Fig 6, its foot and limits variants, and the ``z0``
    slices of Fig 5)."""
    differ = np.asarray(simulated, bool) != np.asarray(closed_form, bool)
    differ &= np.asarray(computed, bool)
    if explained is not None:
        explained = differ & np.asarray(explained, bool)
        draw_explained(ax, x, y, explained)
        differ &= ~explained
    i, j = np.nonzero(differ)
    if len(i):
        ax.plot(x[i], y[j], "x", color=color, markersize=6, markeredgewidth=1.5, zorder=5)
    return len(i)


def explained_text(codes) -> str:
    """``"beyond the horizon 8,815, singular after a climb 3,031"``: the explained codes
    among ``codes`` by reason, in words."""
    codes = np.asarray(codes)
    found = np.bincount(codes[codes >= 0].astype(np.intp), minlength=len(LABELS))
    return ", ".join(
        f"{REASON_WORDS[r]} {found[LABELS.index(r)]:,}" for r in REASONS if found[LABELS.index(r)]
    )


def explained_handle(head: str, codes) -> list:
    """The legend entry of the explained disagreements among ``codes`` (of the states
    drawn): ``"<head>, explained (beyond the horizon 12,003): 12,003 states"``; none when
    there are none."""
    count = int(np.count_nonzero(explained_mask(codes)))
    if not count:
        return []
    label = f"{head}, explained ({explained_text(codes)}): {states_text(count)}"
    return [
        Line2D(
            [],
            [],
            color=EXPLAINED_COLOR,
            marker="o",
            markersize=4,
            markeredgewidth=0,
            linestyle="",
            label=label,
        )
    ]


def draw_on_line(ax, x, y, cut, result, name) -> list:
    """A controller compared with a line (the LIP): its balanced states as dots."""
    balanced = cut.take(result.controller(name)["balanced"]).astype(bool)
    label = f"{law_words(name)}, simulated: balanced ({states_text(int(balanced.sum()))})"
    color = line_color(result, name)
    i, j = np.nonzero(balanced)
    ax.plot(x[i], y[j], "o", color=color, markersize=4, zorder=4)
    return [Line2D([], [], color=color, marker="o", linestyle="", label=label)]


def draw_controller_disagreement(ax, x, y, cut, result, name, color, removed=None) -> list:
    """Where controller ``name`` and the region it is compared with disagree: small light
    dots at the disagreements their trajectories explain, ``x`` markers at the others; and
    their legend handles (none unless it is compared with a region).

    Args:
        cut: the :class:`vhip_jax.core.grid_slice.Slice` drawn.
        removed: the states of the plane that the limits remove from the region (a file
            swept under ``[limits]``), drawn as a class of their own: those whose reason is
            the limits get no dot.
    """
    form = result.paired_form(name)
    if form is None or form.kind != REGION:
        return []
    values = result.closed_form[form.name]
    data = result.controller(name)
    codes = cut.take(reason_codes(result, name))
    counted = cut.take(data.computed)
    if removed is not None:  # their class says it: no dot on top
        counted = counted & ~(np.asarray(removed, bool) & (codes == LABELS.index(LIMITS)))
    explained = explained_mask(codes)
    count = draw_disagreement(
        ax, x, y, cut.take(data["balanced"]), cut.take(values), color, counted, explained
    )
    head = disagree_head(name, form)
    return [
        *explained_handle(head, np.where(counted, codes, AGREES)),
        Line2D(
            [],
            [],
            color=color,
            marker="x",
            linestyle="",
            markeredgewidth=1.5,
            label=f"{head}, unexplained: {states_text(count)}",
        ),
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
    handles = draw_region_classes(ax, x, y, regions)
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
