"""Any 2D slice of a 4D result: one controller's outcome codes as categories, with its
closed form."""

from pathlib import Path

import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from vhip_jax.core.outcomes import NOT_COMPUTED, NOT_COMPUTED_NAME, Outcome
from vhip_jax.plotting.plane_drawing import (
    closed_form_handle,
    completeness_note,
    default_controller,
    draw_closed_form,
    model_text,
    selected_controllers,
)
from vhip_jax.core.grid_slice import resolve_slice
from vhip_jax.plotting.style import OUTCOME_COLORS, axis_label, check_output_path, save_figure


#: The marker of the integrated states (``show_simulated``): white with a black edge, seen
#: on every outcome colour (SINGULAR is black).
SIMULATED_MARKER = {
    "marker": "o",
    "markersize": 2.2,
    "markerfacecolor": "white",
    "markeredgecolor": "black",
    "markeredgewidth": 0.3,
    "linestyle": "",
}


def plot_slice(
    result, output, *, controller=None, axes=("x0", "xd0"), fixed=None, show_simulated=False
) -> Path:
    """A 2D slice of the outcome codes of one controller, with its closed form.

    Axes not in ``axes`` sit at their nearest grid value to ``fixed`` (default ``z0 = zf``
    and ``zd0 = 0``; others must be fixed unless they have a single value). Inferred
    outcomes of a boundary-adaptive sweep are drawn like integrated ones; with
    ``show_simulated`` a small dot marks each integrated state.
    """
    output = check_output_path(output)
    name = selected_controllers(result, controller or default_controller(result))[0]
    defaults = {"z0": result.z_final, "zd0": 0.0}
    cut = resolve_slice(result, tuple(axes), fixed or {}, defaults)
    x, y = (result.grid.axes[n] for n in cut.axes)
    codes = cut.take(result.controller(name)["outcome"]).astype(int)
    fig = Figure(figsize=(7.5, 6.2), layout="constrained")
    ax = fig.subplots()
    categories = list(OUTCOME_COLORS)
    cmap = ListedColormap([OUTCOME_COLORS[c] for c in categories])
    norm = BoundaryNorm(np.arange(min(categories) - 0.5, max(categories) + 1.5), cmap.N)
    ax.pcolormesh(x, y, codes.T, shading="nearest", cmap=cmap, norm=norm, rasterized=True)
    handles = _outcome_handles(codes)
    pairing = result.paired_closed_form(name)
    if pairing is not None:
        form, values = pairing
        if draw_closed_form(ax, x, y, form, cut.take(values), color="white"):
            draw_closed_form(ax, x, y, form, cut.take(values))
            handles.append(closed_form_handle(form))
    if show_simulated:
        handles.append(_mark_simulated(ax, x, y, cut.take(result.controller(name).simulated)))
    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(y[0], y[-1])
    ax.set_xlabel(axis_label(cut.axes[0]))
    ax.set_ylabel(axis_label(cut.axes[1]))
    ax.set_title(
        f"{name}: simulated outcome, {cut.describe()}\n{model_text(result)}"
        + completeness_note(result)
    )
    ax.legend(handles=handles, loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    return save_figure(fig, output)


def _mark_simulated(ax, x, y, mask: np.ndarray):
    """A dot at each integrated state of the slice (``mask``: ``(len(x), len(y))``); the
    legend handle, with their count."""
    i, j = np.nonzero(mask)
    ax.plot(x[i], y[j], rasterized=True, **SIMULATED_MARKER)
    label = f"integrated ({int(mask.sum()):,} of {mask.size:,}; others inferred)"
    return Line2D([], [], label=label, **SIMULATED_MARKER)


def _outcome_handles(codes: np.ndarray) -> list:
    """Legend patches for the outcome codes present in ``codes``, with their counts."""
    handles = []
    for code, color in OUTCOME_COLORS.items():
        count = int(np.sum(codes == code))
        if count:
            label = NOT_COMPUTED_NAME if code == NOT_COMPUTED else Outcome(code).name
            handles.append(Patch(facecolor=color, edgecolor="0.5", label=f"{label} ({count})"))
    return handles
