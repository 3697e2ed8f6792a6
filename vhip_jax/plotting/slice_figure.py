"""Any 2D slice of a 4D result: one controller's outcome codes as categories, with its
closed form."""

import math
from pathlib import Path

import numpy as np
from matplotlib.colors import BoundaryNorm, LinearSegmentedColormap, ListedColormap, LogNorm
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from vhip_jax.core.outcomes import NOT_COMPUTED, NOT_COMPUTED_NAME, Outcome
from vhip_jax.plotting.plane_drawing import (
    closed_form_handle,
    completeness_note,
    default_controller,
    model_text,
    selected_controllers,
)
from vhip_jax.core.grid_slice import resolve_slice
from vhip_jax.plotting.ratio_lines import draw_plane_closed_form
from vhip_jax.plotting.style import (
    OUTCOME_COLORS,
    axis_label,
    check_output_path,
    save_figure,
    states_text,
)
from vhip_jax.plotting.view import DEFAULT_VIEW, legend_title, plane_window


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
#: The narrowest figure whose legend goes beside the axes, not below them [in].
LEGEND_BESIDE_WIDTH = 6.0
#: The size of a density bin of integrated states on screen, at least [px].
DENSITY_BIN_PIXELS = 3.0
#: The shade of integrated states: white, from faint (a few in a bin) to opaque (all).
DENSITY_COLOR = "white"
DENSITY_COLORMAP = LinearSegmentedColormap.from_list(
    "integrated_share", [(1.0, 1.0, 1.0, 0.2), (1.0, 1.0, 1.0, 1.0)]
)
#: Behind the colour bar, so that its white shades show.
DENSITY_BAR_BACKGROUND = "0.3"


def plot_slice(
    result,
    output,
    *,
    controller=None,
    axes=("x0", "xd0"),
    fixed=None,
    show_simulated=False,
    view=None,
) -> Path:
    """A 2D slice of the outcome codes of one controller, with its closed form.

    Axes not in ``axes`` sit at their nearest grid value to ``fixed`` (default ``z0 = zf``
    and ``zd0 = 0``; others must be fixed unless they have a single value). Inferred
    outcomes of a boundary-adaptive sweep are drawn like integrated ones; with
    ``show_simulated`` the integrated states are marked (:func:`mark_simulated`): a dot
    each where the dots stay apart on screen, else their density.

    Args:
        view: a :class:`vhip_jax.plotting.view.View`: the window (``xlim`` of the
            horizontal axis, ``ylim`` of the vertical one [m or m/s]; only its states are
            drawn, the legend's counts are its), the size [in] and the resolution [dpi].
    """
    output = check_output_path(output)
    view = view or DEFAULT_VIEW
    name = selected_controllers(result, controller or default_controller(result))[0]
    defaults = {"z0": result.z_final, "zd0": 0.0}
    cut = resolve_slice(result, tuple(axes), fixed or {}, defaults)
    window = plane_window(result, cut, view)
    x, y = window.x, window.y
    codes = window.take(result.controller(name)["outcome"]).astype(int)
    fig = view.figure((7.5, 6.2))
    ax = fig.subplots()
    categories = list(OUTCOME_COLORS)
    cmap = ListedColormap([OUTCOME_COLORS[c] for c in categories])
    norm = BoundaryNorm(np.arange(min(categories) - 0.5, max(categories) + 1.5), cmap.N)
    ax.pcolormesh(x, y, codes.T, shading="nearest", cmap=cmap, norm=norm, rasterized=True)
    handles = _outcome_handles(codes)
    pairing = result.paired_closed_form(name)
    if pairing is not None:
        form, values = pairing
        if draw_plane_closed_form(ax, result, window, form, window.take(values), "white"):
            draw_plane_closed_form(ax, result, window, form, window.take(values))
            handles.append(closed_form_handle(form))
    window.apply_limits(ax)
    ax.set_xlabel(axis_label(cut.axes[0]))
    ax.set_ylabel(axis_label(cut.axes[1]))
    ax.set_title(
        f"{name}: simulated outcome, {cut.describe()}\n{model_text(result)}"
        + completeness_note(result)
    )
    legend = {"fontsize": 8, "title": legend_title(window), "title_fontsize": 8}
    if fig.get_figwidth() >= LEGEND_BESIDE_WIDTH:
        legend.update(loc="center left", bbox_to_anchor=(1.01, 0.5))
        place = ax.legend
    else:  # beside a narrow figure's axes it would leave them no room
        legend.update(loc="outside lower center", ncols=2)
        place = fig.legend
    if show_simulated:
        place(handles=handles, **legend)  # its room counts in the cells' size on screen
        simulated = window.take(result.controller(name).simulated).astype(bool)
        handles.append(mark_simulated(fig, ax, x, y, simulated))
        for drawn in [*fig.legends, ax.get_legend()]:
            if drawn is not None:
                drawn.remove()
    place(handles=handles, **legend)
    return save_figure(fig, output)


def marker_pixels(fig) -> float:
    """The diameter of a :data:`SIMULATED_MARKER` dot on ``fig`` [px]."""
    marker = SIMULATED_MARKER
    return (marker["markersize"] + 2 * marker["markeredgewidth"]) * fig.dpi / 72.0


def cell_pixels(fig, ax, x, y) -> tuple:
    """The width and height of a grid cell on screen [px], once the layout is done (the
    legend drawn: it takes its share of the figure)."""
    engine = fig.get_layout_engine()
    if engine is not None:
        engine.execute(fig)
    box = ax.get_window_extent()
    (x_low, x_high), (y_low, y_high) = ax.get_xlim(), ax.get_ylim()
    dx = (x[-1] - x[0]) / (len(x) - 1) if len(x) > 1 else x_high - x_low
    dy = (y[-1] - y[0]) / (len(y) - 1) if len(y) > 1 else y_high - y_low
    return box.width * dx / (x_high - x_low), box.height * dy / (y_high - y_low)


def mark_simulated(fig, ax, x, y, mask: np.ndarray):
    """Mark the integrated states of the slice (``mask``: ``(len(x), len(y))``) and return
    the legend handle, with their count.

    A dot each (:data:`SIMULATED_MARKER`) where a cell is at least a dot wide and high on
    screen, so that dots never merge; otherwise the share of integrated states in bins of
    about :data:`DENSITY_BIN_PIXELS` on screen, shaded with a colour bar
    (:func:`draw_simulated_density`): dots of a fine grid would cover the figure."""
    count, states = int(mask.sum()), mask.size
    width, height = cell_pixels(fig, ax, x, y)
    if min(width, height) >= marker_pixels(fig):
        i, j = np.nonzero(mask)
        ax.plot(x[i], y[j], rasterized=True, **SIMULATED_MARKER)
        label = f"integrated ({count:,} of {states:,}; others inferred)"
        return Line2D([], [], label=label, **SIMULATED_MARKER)
    if count == states:  # a shade over every state would only hide the outcomes
        label = f"integrated states: all {states:,} (none inferred; not marked)"
        return Patch(facecolor="none", edgecolor="none", label=label)
    cells = (
        max(1, math.ceil(DENSITY_BIN_PIXELS / width)),
        max(1, math.ceil(DENSITY_BIN_PIXELS / height)),
    )
    draw_simulated_density(fig, ax, x, y, mask, cells)
    label = f"integrated states: {count:,} of {states:,}\n(shown as density; others inferred)"
    return Patch(facecolor=DENSITY_COLOR, edgecolor="0.5", label=label)


def bin_edges(values: np.ndarray, size: int) -> tuple:
    """The start index of each bin of ``size`` grid values, and the bins' edges [axis unit]
    (cell edges: midway between grid values, half a spacing beyond the ends)."""
    starts = np.arange(0, len(values), size)
    if len(values) > 1:
        middles = 0.5 * (values[1:] + values[:-1])
        cell_edges = np.concatenate(
            [
                [values[0] - (middles[0] - values[0])],
                middles,
                [values[-1] + (values[-1] - middles[-1])],
            ]
        )
    else:
        cell_edges = np.array([values[0] - 0.5, values[0] + 0.5])
    return starts, cell_edges[np.append(starts, len(values))]


def draw_simulated_density(fig, ax, x, y, mask: np.ndarray, cells: tuple) -> None:
    """Shade the share of integrated states of ``mask`` in bins of ``cells`` (columns,
    rows of grid states), bins with none left clear, with a colour bar below the axes."""
    x_starts, x_edges = bin_edges(x, cells[0])
    y_starts, y_edges = bin_edges(y, cells[1])
    counts = np.add.reduceat(np.add.reduceat(mask.astype(np.int64), x_starts, 0), y_starts, 1)
    sizes = np.outer(np.diff(np.append(x_starts, len(x))), np.diff(np.append(y_starts, len(y))))
    share = np.ma.masked_equal(100.0 * counts / sizes, 0.0)
    mesh = ax.pcolormesh(
        x_edges,
        y_edges,
        share.T,
        cmap=DENSITY_COLORMAP,
        norm=LogNorm(vmin=100.0 / max(int(sizes.max()), 2), vmax=100.0),
        shading="flat",
        linewidth=0,
        rasterized=True,
        zorder=1.5,
    )
    # Below the axes when the legend is beside them, else beside: the figure's spare side.
    side = "bottom" if ax.get_legend() is not None else "right"
    bar = fig.colorbar(mesh, ax=ax, location=side, shrink=0.9, aspect=30, pad=0.02)
    bar.ax.set_facecolor(DENSITY_BAR_BACKGROUND)
    low = mesh.norm.vmin
    ticks = [low, *(t for t in (1, 10, 100) if t > 1.5 * low)]
    bar.set_ticks(ticks, labels=[f"{t:.2g}" if t < 10 else f"{t:.0f}" for t in ticks])
    bar.set_label(
        f"integrated share of each bin\nof {cells[0]} x {cells[1]} states [%]", fontsize=8
    )
    bar.ax.tick_params(labelsize=7)
    bar.minorticks_off()


def _outcome_handles(codes: np.ndarray) -> list:
    """Legend patches for the outcome codes present in ``codes``, with their counts."""
    handles = []
    for code, color in OUTCOME_COLORS.items():
        count = int(np.sum(codes == code))
        if count:
            label = NOT_COMPUTED_NAME if code == NOT_COMPUTED else Outcome(code).name
            handles.append(
                Patch(facecolor=color, edgecolor="0.5", label=f"{label} ({states_text(count)})")
            )
    return handles
