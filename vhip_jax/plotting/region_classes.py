"""Simulated regions of several controllers in one plane, as classes that do not overlap:
each cell filled once, in the colour of the set of controllers that balance it (Fig 6)."""

import numpy as np
from matplotlib.colors import to_rgb
from matplotlib.patches import Patch

from vhip_jax.plotting.legend_words import law_words
from vhip_jax.plotting.plane_drawing import draw_cells
from vhip_jax.plotting.style import FILL_ALPHA, REGION_COLORS, states_text

#: Colours of classes of balanced states that cannot take a controller's colour (never a
#: controller's).
SPARE_COLORS = ("#e7298a", "#66a61e", "#e6ab02", "#a6761d")


def fill_color(color, alpha: float = FILL_ALPHA) -> tuple:
    """``color`` at opacity ``alpha`` over white, as an opaque RGB tuple: a region filled with
    it shows exactly the colour of its legend entry, whatever lies beneath."""
    rgb = np.asarray(to_rgb(color))
    return tuple(float(c) for c in alpha * rgb + (1.0 - alpha))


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


def draw_region_classes(ax, x, y, regions: dict, colors: dict) -> list:
    """Fill the non-overlapping classes of :func:`region_classes`, opaque; legend handles.

    A class takes the colour of its smallest controller (the one with the fewest balanced
    states: where regions nest, the inner one's colour), or a spare colour if a larger
    class already holds it. Each colour drawn has a legend entry naming its controllers.
    """
    sizes = {n: int(np.sum(m)) for n, m in regions.items()}
    taken, handles = set(), []
    spare = (c for c in (*REGION_COLORS, *SPARE_COLORS) if c not in colors.values())
    for members, mask in region_classes(regions):
        smallest = min(members, key=lambda n: (sizes[n], -list(regions).index(n)))
        color = colors[smallest] if colors[smallest] not in taken else next(spare, "0.6")
        taken.add(color)
        face = fill_color(color)
        draw_cells(ax, x, y, mask, face, alpha=1.0)
        count = states_text(int(mask.sum()))
        others = [law_words(n) for n in regions if n not in members]
        if len(regions) == 1:
            label = f"{law_words(members[0])}, simulated: balanced ({count})"
        else:
            label = f"simulated: balanced by {_join(law_words(n) for n in members)}"
            label += f", not by {_join(others).replace(' and ', ' or ')}" if others else ""
            label += f" ({count})"
        handles.append(Patch(facecolor=face, label=label))
    for name in regions:
        if not sizes[name]:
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
