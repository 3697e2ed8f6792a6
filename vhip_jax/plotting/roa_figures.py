"""Region-of-attraction figures of a result file.

- :func:`plot_fig6`: the ``(x0, xd0)`` plane at ``zd0 = 0``, ``z0 = zf`` (the paper's Fig 6).
- :func:`plot_fig5`: the 3D slice at ``zd0 = 0`` with axes ``x0, xd0, z0`` (Fig 5).
- :func:`plot_slice`: any 2D slice of a 4D result, outcome codes as categories.

Simulated maps are drawn as they are stored; the closed forms (drawn as their registry
entries say: a region's boundary, or a line) only appear beside them.
"""

from pathlib import Path

import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from vhip_jax.closed_forms import LINE, REGION
from vhip_jax.errors import ResultFileError, UsageError
from vhip_jax.outcomes import NOT_COMPUTED, NOT_COMPUTED_NAME, Outcome
from vhip_jax.plotting.slices import resolve_slice
from vhip_jax.plotting.style import (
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

import matplotlib.pyplot as plt  # noqa: E402  (after style, which selects the backend)

FIGURES = ("fig6", "fig5", "slice")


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


def closed_form_handle(form) -> Line2D:
    return Line2D(
        [], [], color=form.color, linestyle=form.linestyle, linewidth=1.6, label=form.label
    )


# --------------------------------------------------------------------------------------
# Fig 6


def plot_fig6(result, output, *, controllers=None, fixed=None) -> Path:
    """The ``(x0, xd0)`` plane at ``zd0 = 0``, ``z0 = zf`` (nearest grid values), like Fig 6.

    Simulated regions are filled cells (a controller compared with a line, the LIP, as
    dots: it balances only on the line), every closed form of the file is drawn (region
    boundaries and lines), and ``x`` markers show the states where a simulated map and the
    region it is compared with disagree.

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
    x, y = result.grid.axes["x0"], result.grid.axes["xd0"]
    fig, ax = plt.subplots(figsize=(7.5, 6.2), layout="constrained")
    handles = []
    by_size = sorted(names, key=lambda n: -int(result.controller(n)["balanced"].sum()))
    for name in by_size:  # largest region first, so that nested ones stay visible
        handles += _draw_simulated(ax, x, y, cut, result, name)
    for form_name, form in result.closed_forms.items():
        if draw_closed_form(ax, x, y, form, cut.take(result.closed_form[form_name])):
            handles.append(closed_form_handle(form))
    handles += _draw_all_disagreements(ax, x, y, cut, result, names)
    dress_plane(ax, x, y)
    ax.set_title(
        f"States from which balance is achieved: {cut.describe()}\n{model_text(result)}"
        + completeness_note(result)
    )
    fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=8)
    return save_figure(fig, output)


def _draw_simulated(ax, x, y, cut, result, name) -> list:
    """One controller's simulated balanced states; returns its legend handles."""
    balanced = cut.take(result.controller(name)["balanced"]).astype(bool)
    label = f"{name}, simulated: balanced ({states_text(int(balanced.sum()))})"
    pairing = result.paired_closed_form(name)
    if pairing is not None and pairing[0].kind == LINE:
        color = line_color(result, name)
        i, j = np.nonzero(balanced)
        ax.plot(x[i], y[j], "o", color=color, markersize=4, zorder=4)
        return [Line2D([], [], color=color, marker="o", linestyle="", label=label)]
    color = region_color(result, name)
    draw_cells(ax, x, y, balanced, color, alpha=FILL_ALPHA)
    return [Patch(facecolor=color, alpha=FILL_ALPHA, label=label)]


def _draw_all_disagreements(ax, x, y, cut, result, names) -> list:
    """``x`` markers for every controller compared with a region; legend handles."""
    handles = []
    for name in names:
        pairing = result.paired_closed_form(name)
        if pairing is None or pairing[0].kind != REGION:
            continue
        form, values = pairing
        data = result.controller(name)
        count = draw_disagreement(
            ax,
            x,
            y,
            cut.take(data["balanced"]),
            cut.take(values),
            form.color,
            cut.take(data.computed),
        )
        handles.append(
            Line2D(
                [],
                [],
                color=form.color,
                marker="x",
                linestyle="",
                markeredgewidth=1.5,
                label=f"{name} vs {form.name} disagree: {states_text(count)}",
            )
        )
    return handles


# --------------------------------------------------------------------------------------
# Fig 5


def plot_fig5(result, output, *, controller=None, fixed=None) -> Path:
    """3D slice at ``zd0 = 0`` (nearest grid value), axes ``x0, xd0, z0``, like Fig 5.

    The boundary of the controller's simulated balanced states (on each ``(x0, z0)`` line
    of the grid, midway between the last state that fails and the first that balances) is
    a surface; the closed-form boundary ``xd0 = a0*(z0) x0`` (both nappes of the cone,
    within the plotted box) is a wireframe beside it, and red ``x`` markers show every grid
    state where simulation and closed form disagree.
    """
    output = check_output_path(output)
    name = selected_controllers(result, controller or default_controller(result))[0]
    cut = resolve_slice(result, ("x0", "xd0", "z0"), fixed or {}, {"zd0": 0.0})
    axes = result.grid.axes
    balanced = cut.take(result.controller(name)["balanced"]).astype(bool)
    fig = plt.figure(figsize=(8.5, 7.5), layout="constrained")
    ax = fig.add_subplot(projection="3d", computed_zorder=False)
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
    ax.set_title(
        f"{name}: states from which balance is achieved, {cut.describe()}\n"
        f"{model_text(result)}" + completeness_note(result),
        fontsize=10,
    )
    fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=8)
    return save_figure(fig, output)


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
