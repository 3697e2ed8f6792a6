"""Simulated regions of several controllers in one plane, as classes that do not overlap:
each cell filled once, in the colour of the set of controllers that balance it (Fig 6)."""

import numpy as np
from matplotlib.patches import Patch

from vhip_jax.plotting.legend_words import law_words
from vhip_jax.plotting.plane_drawing import draw_cells
from vhip_jax.plotting.class_colors import class_color
from vhip_jax.plotting.style import states_text

#: The most region classes one panel shows (disagreement classes aside): a figure of more
#: laws draws them in panels, each law against a reference (:func:`panel_groups`).
MAX_CLASSES = 5


def region_classes(regions: dict) -> list:
    """Cells grouped by the set of controllers that balance them.

    Args:
        regions: per controller, its balanced mask (all of one shape).

    Returns:
        ``(members, mask)`` for every set that balances some cell, largest first (among
        equals, more members first); the masks do not overlap and together cover every
        cell some controller balances.
    """
    if not regions:
        return []
    names = list(regions)
    stacked = np.stack([np.asarray(regions[n], bool) for n in names])
    keys = np.tensordot(1 << np.arange(len(names)), stacked.astype(np.int64), axes=1)
    present, counts = np.unique(keys[keys > 0], return_counts=True)
    members = [tuple(n for bit, n in enumerate(names) if int(key) >> bit & 1) for key in present]
    # Largest first; among equals, the class of more controllers (the nested one) first.
    order = sorted(range(len(present)), key=lambda i: (-counts[i], -len(members[i])))
    return [(members[i], keys == present[i]) for i in order]


def panel_groups(regions: dict, reference: str | None = None) -> list:
    """The laws of each panel: all of ``regions`` in one panel where their classes
    (:func:`region_classes`) number at most :data:`MAX_CLASSES`, else one panel per other
    law against ``reference`` (default: the first law), three classes at most each."""
    names = list(regions)
    # n laws give at most 2^n - 1 classes: no need to count them for few laws (a 4001^2 plane).
    if 2 ** len(names) - 1 <= MAX_CLASSES or len(region_classes(regions)) <= MAX_CLASSES:
        return [names]
    reference = reference if reference in regions else names[0]
    return [[reference, n] for n in names if n != reference]


def class_label(members, panel, count: int) -> str:
    """The legend words of the class balanced by exactly ``members`` among ``panel``."""
    count_text = states_text(count)
    if len(panel) == 1:
        return f"{law_words(members[0])}, simulated: balanced ({count_text})"
    others = [law_words(n) for n in panel if n not in members]
    label = f"simulated: balanced by {_join(law_words(n) for n in members)}"
    label += f", not by {_join(others).replace(' and ', ' or ')}" if others else ""
    return label + f" ({count_text})"


def draw_region_classes(ax, x, y, regions: dict) -> list:
    """Fill the non-overlapping classes of :func:`region_classes`, opaque, each in its
    colour from the one table (:func:`vhip_jax.plotting.class_colors.class_color`: a law
    alone in its own colour, every law together in one colour); legend handles, one per
    class, naming its laws."""
    handles = []
    for members, mask in region_classes(regions):
        face = class_color(members, regions)
        draw_cells(ax, x, y, mask, face, alpha=1.0)
        label = class_label(members, list(regions), int(mask.sum()))
        handles.append(Patch(facecolor=face, label=label))
    for name in regions:
        if not np.any(regions[name]):
            handles.append(
                Patch(
                    facecolor="none",
                    edgecolor="0.6",
                    label=f"{law_words(name)}, simulated: balanced (0 states)",
                )
            )
    return handles


def _join(names) -> str:
    """``"a"``, ``"a and b"``, ``"a, b and c"``."""
    names = list(names)
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
