"""Region-of-attraction figures of a result file.

- :func:`plot_fig6`: the ``(x0, xd0)`` plane at ``zd0 = 0``, ``z0 = zf`` (the paper's Fig 6);
  a file swept under ``[limits]`` gets one panel per controller, the states the limits
  remove from its closed form a class of their own (:func:`plot_fig6_limits`).
- :func:`plot_fig5`: the 3D slice at ``zd0 = 0`` with axes ``x0, xd0, z0`` (Fig 5), and the
  same data on a few ``z0`` slices beside it.
- :func:`plot_slice`: any 2D slice of a 4D result, outcome codes as categories.

Simulated maps are drawn as they are stored; the closed forms (drawn as their registry
entries say: a region's boundary, or a line) only appear beside them.
"""

import json
from pathlib import Path

import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from vhip_jax.closed_forms import LINE, REGION
from vhip_jax.errors import ResultFileError, UsageError
from vhip_jax.outcomes import LIMIT_OUTCOMES, NOT_COMPUTED, NOT_COMPUTED_NAME, Outcome
from vhip_jax.plotting.slices import resolve_slice
from vhip_jax.plotting.style import (
    AXIS_SYMBOLS,
    FILL_ALPHA,
    LINE_COLORS,
    OUTCOME_COLORS,
    REGION_COLORS,
    axis_label,
    check_output_path,
    cycled,
    save_figure,
    states_text,
)

import matplotlib  # noqa: E402  (after style, which selects the backend)
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import to_rgb  # noqa: E402

FIGURES = ("fig6", "fig5", "slice")
#: Fill of the states that the limits remove from a closed-form region (Fig 6 of a file
#: swept under ``[limits]``).
LIMITS_REMOVED_COLOR = "#d4d4d4"
#: Colours of classes of balanced states that cannot take a controller's colour (never a
#: controller's).
SPARE_COLORS = ("#e7298a", "#66a61e", "#e6ab02", "#a6761d")


# --------------------------------------------------------------------------------------
# What a figure shows


def selected_controllers(result, requested=None) -> list:
    """Names of the requested controllers (default: all), each checked to be in ``result``."""
    if requested is None:
        return list(result.controllers)
    names = [requested] if isinstance(requested, str) else list(requested)
    for name in names:
        result.controller(name)  # a clear error if absent
    return names


def default_controller(result, preferred: str = "orbital_energy") -> str:
    """``preferred`` if the result holds it, else its first controller."""
    if preferred in result.controllers:
        return preferred
    if not result.controllers:
        raise ResultFileError(f"{str(result.path)!r} holds no controller")
    return next(iter(result.controllers))


def region_color(result, name: str) -> str:
    return cycled(REGION_COLORS, list(result.controllers).index(name))


def line_color(result, name: str) -> str:
    return cycled(LINE_COLORS, list(result.controllers).index(name))


def model_text(result) -> str:
    """``"g = 9.8 m/s², zf = 1 m"`` from the result's attributes."""
    return f"$g$ = {result.g:g} m/s$^2$, $z_f$ = {result.z_final:g} m"


def fill_color(color, alpha: float = FILL_ALPHA) -> tuple:
    """``color`` at opacity ``alpha`` over white, as an opaque RGB tuple: a region filled with
    it shows exactly the colour of its legend entry, whatever lies beneath."""
    rgb = np.asarray(to_rgb(color))
    return tuple(float(c) for c in alpha * rgb + (1.0 - alpha))


def completeness_note(result) -> str:
    """A title suffix for a result file whose sweep did not finish."""
    return "" if result.complete else " (INCOMPLETE sweep)"


# --------------------------------------------------------------------------------------
# Drawing helpers


def dress_plane(ax, x, y):
    """Limits, axes through the foot and labels of the ``(x0, xd0)`` plane."""
    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(y[0], y[-1])
    ax.axhline(0, color="0.6", linewidth=0.6, zorder=0)
    ax.axvline(0, color="0.6", linewidth=0.6, zorder=0)
    ax.set_xlabel(axis_label("x0"))
    ax.set_ylabel(axis_label("xd0"))


def draw_cells(ax, x, y, mask, color, alpha=0.35):
    """Fill the grid cells where ``mask`` (shape ``(len(x), len(y))``) is true."""
    values = np.where(mask, 1.0, np.nan).T
    ax.pcolormesh(
        x,
        y,
        values,
        shading="nearest",
        cmap=ListedColormap([color]),
        vmin=0,
        vmax=1,
        alpha=alpha,
        linewidth=0,
        rasterized=True,
    )


def draw_level(ax, x, y, values, level, color, linestyle) -> bool:
    """Contour of ``values`` (shape ``(len(x), len(y))``) at ``level``; False if none."""
    values = np.asarray(values, float).T
    finite = values[np.isfinite(values)]
    if (
        not finite.size
        or finite.min() > level
        or finite.max() < level
        or finite.min() == finite.max()
    ):
        return False
    ax.contour(x, y, values, levels=[level], colors=[color], linestyles=[linestyle], linewidths=1.6)
    return True


def draw_closed_form(ax, x, y, form, values, color=None) -> bool:
    """A closed form on a 2D slice: a region's boundary or a line (zero of its distance)."""
    if form.kind == REGION:
        return draw_level(
            ax, x, y, np.asarray(values, float), 0.5, color or form.color, form.linestyle
        )
    return draw_level(ax, x, y, values, 0.0, color or form.color, form.linestyle)


def draw_disagreement(ax, x, y, simulated, closed_form, color, computed=True):
    """``x`` markers where the simulated and closed-form regions differ, among the
    ``computed`` states (a sweep still running has not computed them all); returns the
    count."""
    differ = np.asarray(simulated, bool) != np.asarray(closed_form, bool)
    i, j = np.nonzero(differ & np.asarray(computed, bool))
    if len(i):
        ax.plot(x[i], y[j], "x", color=color, markersize=6, markeredgewidth=1.5, zorder=5)
    return len(i)


def closed_form_handle(form, label=None) -> Line2D:
    return Line2D(
        [], [], color=form.color, linestyle=form.linestyle, linewidth=1.6, label=label or form.label
    )


# --------------------------------------------------------------------------------------
# Fig 6


def plot_fig6(result, output, *, controllers=None, fixed=None) -> Path:
    """The ``(x0, xd0)`` plane at ``zd0 = 0``, ``z0 = zf`` (nearest grid values), like Fig 6.

    Simulated regions are filled cells in classes that do not overlap: each cell takes the
    colour of the set of controllers that balance it (one controller's colour where it
    alone does, the smallest region's where regions nest, as the orbital-energy region
    sits inside the clipped one). A controller compared with a line (the LIP) is drawn as
    dots: it balances only on the line. Every closed form of the file is drawn (region
    boundaries and lines), and ``x`` markers show the states where a simulated map and the
    region it is compared with disagree.

    A file swept under ``[limits]`` gets one panel per controller instead (see
    :func:`plot_fig6_limits`).

    Args:
        result: a :class:`vhip_jax.SweepResult`.
        output: ``.png`` or ``.pdf`` file.
        controllers: names to draw (default: all in the file).
        fixed: values of the axes not shown, e.g. ``{"z0": 1.0}`` [m, m/s] (defaults
            ``z0 = z_final``, ``zd0 = 0``; nearest grid values).
    """
    output = check_output_path(output)
    names = selected_controllers(result, controllers)
    cut = resolve_slice(result, ("x0", "xd0"), fixed or {}, {"z0": result.z_final, "zd0": 0.0})
    if has_limits(result):
        return plot_fig6_limits(result, output, names, cut)
    x, y = result.grid.axes["x0"], result.grid.axes["xd0"]
    fig, ax = plt.subplots(figsize=(8.6, 6.6), layout="constrained")
    drawn_as_lines = [n for n in names if _compared_with_line(result, n)]
    regions = {
        n: cut.take(result.controller(n)["balanced"]).astype(bool)
        for n in names
        if n not in drawn_as_lines
    }
    handles = draw_region_classes(ax, x, y, regions, {n: region_color(result, n) for n in regions})
    for name in drawn_as_lines:
        handles += _draw_on_line(ax, x, y, cut, result, name)
    for form_name, form in result.closed_forms.items():
        if draw_closed_form(ax, x, y, form, cut.take(result.closed_form[form_name])):
            handles.append(closed_form_handle(form))
    colors = disagreement_colors(result, names)
    for name in names:
        handles += _draw_disagreements(ax, x, y, cut, result, name, colors.get(name))
    dress_plane(ax, x, y)
    ax.set_title(
        f"States from which balance is achieved: {cut.describe()}\n{model_text(result)}"
        + completeness_note(result)
    )
    fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=8)
    return save_figure(fig, output)


def plot_fig6_limits(result, output, names, cut) -> Path:
    """Fig 6 of a file swept under ``[limits]``: one panel per controller, each in its own
    colour, with the limits in the title.

    In each panel the states the limits remove from the controller's closed-form region
    (inside it, with a limit outcome: :func:`removed_by_limits`) are a class of their own;
    only the disagreements that the limits do not explain are ``x`` markers.
    """
    x, y = result.grid.axes["x0"], result.grid.axes["xd0"]
    fig, axes = plt.subplots(
        1,
        len(names),
        figsize=(0.4 + 5.0 * len(names), 6.6),
        layout="constrained",
        sharey=True,
        squeeze=False,
    )
    for ax, name in zip(axes[0], names):
        handles = _draw_limits_panel(ax, x, y, cut, result, name)
        dress_plane(ax, x, y)
        if ax is not axes[0][0]:
            ax.set_ylabel("")
        ax.set_title(name, color=line_color(result, name), fontweight="bold")
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.12), fontsize=7.5)
    fig.suptitle(
        f"States from which balance is achieved under the limits: {limits_text(result)}\n"
        f"{cut.describe()}, {model_text(result)}" + completeness_note(result)
    )
    return save_figure(fig, output)


def _draw_limits_panel(ax, x, y, cut, result, name) -> list:
    """One controller of a limited file; returns its legend handles."""
    data = result.controller(name)
    if _compared_with_line(result, name):
        handles = _draw_on_line(ax, x, y, cut, result, name)
    else:
        balanced = cut.take(data["balanced"]).astype(bool)
        color = line_color(result, name)  # strong: it sits on the grey of the removed states
        draw_cells(ax, x, y, balanced, color, alpha=1.0)
        label = f"{name}, simulated: balanced ({states_text(int(balanced.sum()))})"
        handles = [Patch(facecolor=color, edgecolor="0.5", linewidth=0.5, label=label)]
    pairing = result.paired_closed_form(name)
    if pairing is None:
        return handles
    form, values = pairing
    if form.kind == REGION:
        removed = cut.take(removed_by_limits(result, name))
        draw_cells(ax, x, y, removed, LIMITS_REMOVED_COLOR, alpha=1.0)
        handles.append(
            Patch(
                facecolor=LIMITS_REMOVED_COLOR,
                edgecolor="0.5",
                linewidth=0.5,
                label=f"{name}: removed by the limits ({_removed_text(cut, data, removed)})",
            )
        )
    if draw_closed_form(ax, x, y, form, cut.take(values)):
        label = f"closed form {form.equation} ({form.name}), without the limits"
        handles.append(closed_form_handle(form, label))
    handles += _draw_disagreements(ax, x, y, cut, result, name, form.color, limits=True)
    return handles


def _removed_text(cut, data, removed) -> str:
    """``"500 states: FORCE_LIMIT 480, SLIPPED 20"``."""
    codes = cut.take(data["outcome"])[removed]
    parts = [
        f"{data.outcome_names.get(code, str(code))} {count}"
        for code, count in zip(*np.unique(codes, return_counts=True))
    ]
    return states_text(int(removed.sum())) + (": " + ", ".join(parts) if parts else "")


def has_limits(result) -> bool:
    """Whether the file was swept under ``[limits]`` (its root attribute ``limits``)."""
    text = result.attrs.get("limits")
    if text is None:
        return False
    try:
        values = json.loads(text.decode() if isinstance(text, bytes) else text)
    except (TypeError, ValueError):
        return limits_text(result) != "none"
    return any(v is not None for v in values.values())


def limits_text(result) -> str:
    """The file's limits in words (root attribute ``limits_description``)."""
    text = result.attrs.get("limits_description", "none")
    return text.decode() if isinstance(text, bytes) else str(text)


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


def _compared_with_line(result, name) -> bool:
    pairing = result.paired_closed_form(name)
    return pairing is not None and pairing[0].kind == LINE


def _join(names) -> str:
    """``"a"``, ``"a and b"``, ``"a, b and c"``."""
    names = list(names)
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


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
        others = [n for n in regions if n not in members]
        if len(regions) == 1:
            label = f"{members[0]}, simulated: balanced ({count})"
        else:
            label = f"simulated: balanced by {_join(members)}"
            label += f", not by {_join(others).replace(' and ', ' or ')}" if others else ""
            label += f" ({count})"
        handles.append(Patch(facecolor=face, label=label))
    for name in regions:
        if not sizes[name]:
            handles.append(
                Patch(
                    facecolor="none",
                    edgecolor="0.6",
                    label=f"{name}, simulated: balanced (0 states)",
                )
            )
    return handles


def _draw_on_line(ax, x, y, cut, result, name) -> list:
    """A controller compared with a line (the LIP): its balanced states as dots."""
    balanced = cut.take(result.controller(name)["balanced"]).astype(bool)
    label = f"{name}, simulated: balanced ({states_text(int(balanced.sum()))})"
    color = line_color(result, name)
    i, j = np.nonzero(balanced)
    ax.plot(x[i], y[j], "o", color=color, markersize=4, zorder=4)
    return [Line2D([], [], color=color, marker="o", linestyle="", label=label)]


def disagreement_colors(result, names) -> dict:
    """Colour of each controller's disagreement markers: its closed form's colour, or its
    own line colour where another drawn controller is compared with the same form."""
    forms = {}
    for name in names:
        pairing = result.paired_closed_form(name)
        if pairing is not None and pairing[0].kind == REGION:
            forms[name] = pairing[0]
    shared = {f.name for f in forms.values() if sum(g.name == f.name for g in forms.values()) > 1}
    return {n: line_color(result, n) if f.name in shared else f.color for n, f in forms.items()}


def _draw_disagreements(ax, x, y, cut, result, name, color, limits=False) -> list:
    """``x`` markers where controller ``name`` and the region it is compared with disagree
    (``limits``: leaving out the states the limits remove); its legend handle."""
    pairing = result.paired_closed_form(name)
    if pairing is None or pairing[0].kind != REGION:
        return []
    form, values = pairing
    data = result.controller(name)
    counted = cut.take(data.computed)
    if limits:
        counted = counted & ~cut.take(removed_by_limits(result, name))
    count = draw_disagreement(
        ax, x, y, cut.take(data["balanced"]), cut.take(values), color, counted
    )
    what = "disagree, not explained by the limits" if limits else "disagree"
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


# --------------------------------------------------------------------------------------
# Fig 5


def plot_fig5(result, output, *, controller=None, fixed=None) -> Path:
    """3D slice at ``zd0 = 0`` (nearest grid value), axes ``x0, xd0, z0``, like Fig 5, and
    beside it the same data on a few ``z0`` slices.

    Left: the boundary of the controller's simulated balanced states (on each ``(x0, z0)``
    line of the grid, midway between the last state that fails and the first that
    balances) is a surface; the closed-form boundary ``xd0 = a0*(z0) x0`` (both nappes of
    the cone, within the plotted box) is a wireframe beside it, and red ``x`` markers show
    every grid state where simulation and closed form disagree. Right: the ``(x0, xd0)``
    plane at up to ``Z0_SLICES`` grid values of ``z0`` (:func:`z0_slice_indices`), one
    colour each, the simulated boundary (solid) beside the closed form's (dashed).
    """
    output = check_output_path(output)
    name = selected_controllers(result, controller or default_controller(result))[0]
    cut = resolve_slice(result, ("x0", "xd0", "z0"), fixed or {}, {"zd0": 0.0})
    axes = result.grid.axes
    balanced = cut.take(result.controller(name)["balanced"]).astype(bool)
    fig = plt.figure(figsize=(15, 7.4), layout="constrained")
    grid = fig.add_gridspec(1, 2, width_ratios=(1.15, 1))
    ax = fig.add_subplot(grid[0], projection="3d", computed_zorder=False)
    handles = _draw_simulated_surface(ax, axes, balanced, name, line_color(result, name))
    pairing = result.paired_closed_form(name)
    if pairing is not None and pairing[0].kind == REGION:
        form, values = pairing
        if form.ratio_threshold is not None:
            handles += _draw_closed_form_surface(ax, result, cut, form)
        count = _draw_disagreement_3d(ax, result, cut, name, values)
        handles.append(
            Line2D(
                [],
                [],
                color="red",
                marker="x",
                linestyle="",
                markeredgewidth=1.5,
                label=f"{name} vs {form.name} disagree: {states_text(count)}",
            )
        )
    ax.set_xlim(axes["x0"][0], axes["x0"][-1])
    ax.set_ylim(axes["xd0"][0], axes["xd0"][-1])
    ax.set_zlim(axes["z0"][0], axes["z0"][-1])
    ax.set_xlabel(axis_label("x0"))
    ax.set_ylabel(axis_label("xd0"))
    ax.set_zlabel(axis_label("z0"))
    ax.view_init(elev=28, azim=-58)
    ax.set_title("boundary surface in 3D", fontsize=10)
    fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=8)
    _draw_z0_slices(fig.add_subplot(grid[1]), result, cut, name, balanced)
    fig.suptitle(
        f"{name}: states from which balance is achieved, {cut.describe()}\n"
        f"{model_text(result)}" + completeness_note(result),
        fontsize=11,
    )
    return save_figure(fig, output)


#: How many ``z0`` values the 2D panel of Fig 5 shows (at most).
Z0_SLICES = 5


def z0_slice_indices(z0, count: int = Z0_SLICES) -> list:
    """Up to ``count`` indices of the ``z0`` grid, evenly spread, both ends included."""
    return sorted({int(round(v)) for v in np.linspace(0, len(z0) - 1, min(count, len(z0)))})


def _draw_z0_slices(ax, result, cut, name, balanced) -> None:
    """The 2D panel of Fig 5: the ``(x0, xd0)`` plane at a few ``z0``, one colour each."""
    axes = result.grid.axes
    x0, xd0, z0 = axes["x0"], axes["xd0"], axes["z0"]
    boundary = simulated_boundary(balanced, x0, xd0)
    data = result.controller(name)
    pairing = result.paired_closed_form(name)
    form, closed = (pairing[0], cut.take(pairing[1]).astype(bool)) if pairing else (None, None)
    compared = form is not None and form.kind == REGION
    computed = cut.take(data.computed)
    indices = z0_slice_indices(z0)
    colors = matplotlib.colormaps["viridis"](np.linspace(0.0, 0.85, len(indices)))
    handles = []
    for color, k in zip(colors, indices):
        ax.plot(x0, boundary[:, k], "-", marker="o", markersize=2.5, color=color, linewidth=1.4)
        label = f"{AXIS_SYMBOLS['z0']} = {z0[k]:.3g} m"
        if compared:
            ratio = None
            if form.ratio_threshold is not None and z0[k] > 0:
                zd0 = cut.values["zd0"]
                ratio = form.ratio_threshold(z0[k : k + 1], zd0, result.g, result.z_final)[0]
            if ratio is not None and np.isfinite(ratio):
                ax.plot(x0, ratio * x0, "--", color=color, linewidth=1.2)
            else:
                draw_level(ax, x0, xd0, closed[:, :, k], 0.5, color, "--")
            i, j = np.nonzero((balanced[:, :, k] != closed[:, :, k]) & computed[:, :, k])
            if len(i):
                ax.plot(x0[i], xd0[j], "x", color=color, markersize=6, markeredgewidth=1.5)
            label += f" ({states_text(len(i))} disagree)"
        handles.append(Line2D([], [], color=color, linewidth=2.5, label=label))
    handles.append(
        Line2D([], [], color="0.2", marker="o", markersize=2.5, label=f"{name}, simulated boundary")
    )
    if compared:
        handles.append(
            Line2D([], [], color="0.2", linestyle="--", label=f"closed form {form.equation}")
        )
        handles.append(
            Line2D(
                [],
                [],
                color="0.2",
                marker="x",
                linestyle="",
                markeredgewidth=1.5,
                label="disagreement (colour of its z0)".replace("z0", AXIS_SYMBOLS["z0"]),
            )
        )
    dress_plane(ax, x0, xd0)
    ax.set_title(f"the same data at {len(indices)} values of {AXIS_SYMBOLS['z0']}", fontsize=10)
    ax.legend(handles=handles, loc="upper right", fontsize=8)


def simulated_boundary(balanced, x0, xd0):
    """``xd0`` [m/s] of the simulated boundary on each ``(x0, z0)`` line of a 3D slice
    (``balanced`` of shape ``(x0, xd0, z0)``): midway between the last failing and the first
    balanced grid value, from below where ``x0 < 0`` (balance needs ``xd0`` large enough),
    from above where ``x0 > 0``; NaN where the line has no balanced state or ``x0 = 0``."""
    boundary = np.full((len(x0), balanced.shape[2]), np.nan)
    for i, x in enumerate(x0):
        if x == 0:
            continue
        for k in range(balanced.shape[2]):
            (where,) = np.nonzero(balanced[i, :, k])
            if not where.size:
                continue
            if x < 0:
                j = where[0]
                boundary[i, k] = xd0[j] if j == 0 else 0.5 * (xd0[j - 1] + xd0[j])
            else:
                j = where[-1]
                boundary[i, k] = xd0[j] if j == len(xd0) - 1 else 0.5 * (xd0[j] + xd0[j + 1])
    return boundary


def _draw_simulated_surface(ax, axes, balanced, name, color) -> list:
    """The simulated boundary as a surface, one sheet per side of the foot."""
    x0, xd0, z0 = axes["x0"], axes["xd0"], axes["z0"]
    boundary = simulated_boundary(balanced, x0, xd0)
    for side in (x0 < 0, x0 > 0):
        if side.sum() < 2:
            continue
        x_mesh, z_mesh = np.meshgrid(x0[side], z0, indexing="ij")
        sheet = np.ma.masked_invalid(boundary[side])
        ax.plot_surface(
            x_mesh,
            sheet,
            z_mesh,
            color=color,
            alpha=0.55,
            linewidth=0.2,
            edgecolor=color,
            shade=True,
            zorder=2,
        )
    label = f"{name}, simulated boundary ({int(balanced.sum())} states balanced)"
    return [Patch(facecolor=color, alpha=0.55, label=label)]


def _draw_closed_form_surface(ax, result, cut, form) -> list:
    """Wireframe of the closed-form boundary ``xd0 = a0*(z0, zd0) x0`` inside the box."""
    axes = result.grid.axes
    z0 = axes["z0"][axes["z0"] > 0]
    ratio = form.ratio_threshold(z0, cut.values["zd0"], result.g, result.z_final)  # [1/s] < 0
    for side, x_edge in ((-1, axes["x0"][0]), (1, axes["x0"][-1])):
        if side * x_edge <= 0:
            continue
        xd_edge = axes["xd0"][-1] if side < 0 else axes["xd0"][0]
        reach = np.minimum(abs(x_edge), abs(xd_edge / ratio))  # largest |x0| inside the box
        x = side * np.linspace(0.0, 1.0, 15)[:, None] * reach[None, :]
        ax.plot_surface(
            x,
            ratio[None, :] * x,
            np.broadcast_to(z0, x.shape),
            color=form.color,
            alpha=0.25,
            linewidth=0,
            shade=False,
            zorder=1,
        )
        ax.plot_wireframe(
            x,
            ratio[None, :] * x,
            np.broadcast_to(z0, x.shape),
            color=form.color,
            linewidth=0.5,
            rstride=2,
            cstride=2,
            zorder=1,
        )
    return [
        Patch(
            facecolor=form.color,
            alpha=0.35,
            edgecolor=form.color,
            label=f"boundary of {form.label}",
        )
    ]


def _draw_disagreement_3d(ax, result, cut, name, values) -> int:
    """Red ``x`` markers where the simulated map and the closed form disagree."""
    simulated = cut.take(result.controller(name)["balanced"]).astype(bool)
    closed = cut.take(values).astype(bool)
    i, j, k = np.nonzero((simulated != closed) & cut.take(result.controller(name).computed))
    if len(i):
        axes = result.grid.axes
        ax.scatter(
            axes["x0"][i], axes["xd0"][j], axes["z0"][k], marker="x", color="red", s=20, zorder=3
        )
    return len(i)


# --------------------------------------------------------------------------------------
# Any 2D slice


def plot_slice(result, output, *, controller=None, axes=("x0", "xd0"), fixed=None) -> Path:
    """A 2D slice of the outcome codes of one controller, with its closed form.

    Axes not in ``axes`` sit at their nearest grid value to ``fixed`` (default ``z0 = zf``
    and ``zd0 = 0``; others must be fixed unless they have a single value).
    """
    output = check_output_path(output)
    name = selected_controllers(result, controller or default_controller(result))[0]
    defaults = {"z0": result.z_final, "zd0": 0.0}
    cut = resolve_slice(result, tuple(axes), fixed or {}, defaults)
    x, y = (result.grid.axes[n] for n in cut.axes)
    codes = cut.take(result.controller(name)["outcome"]).astype(int)
    fig, ax = plt.subplots(figsize=(7.5, 6.2), layout="constrained")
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


def _outcome_handles(codes: np.ndarray) -> list:
    """Legend patches for the outcome codes present in ``codes``, with their counts."""
    handles = []
    for code, color in OUTCOME_COLORS.items():
        count = int(np.sum(codes == code))
        if count:
            label = NOT_COMPUTED_NAME if code == NOT_COMPUTED else Outcome(code).name
            handles.append(Patch(facecolor=color, edgecolor="0.5", label=f"{label} ({count})"))
    return handles


def plot_result(result, figure: str, output, *, controller=None, fixed=None, axes=None):
    """Draw ``figure`` (one of ``FIGURES``) of a :class:`vhip_jax.SweepResult` to ``output``.

    Args:
        controller: fig6: a name or names to draw (default all); fig5 and slice: the
            controller (default ``orbital_energy`` if present, as in the paper's Fig 5,
            else the first).
        fixed: values of axes not shown [m, m/s], e.g. ``{"z0": 1.0, "zd0": 0.0}``.
        axes: slice only: the horizontal and vertical axes (default ``("x0", "xd0")``).
    """
    if figure not in FIGURES:
        raise UsageError(f"unknown figure {figure!r}; figures: {', '.join(FIGURES)}")
    if axes is not None and figure != "slice":
        raise UsageError(f"--axes applies to --figure slice only, not {figure}")
    if figure == "fig6":
        return plot_fig6(result, output, controllers=controller, fixed=fixed)
    if figure == "fig5":
        return plot_fig5(result, output, controller=controller, fixed=fixed)
    return plot_slice(
        result, output, controller=controller, axes=axes or ("x0", "xd0"), fixed=fixed
    )
