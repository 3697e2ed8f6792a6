"""Fig 6: the ``(x0, xd0)`` plane at ``zd0 = 0``, ``z0 = zf``, every simulated controller
of a file as non-overlapping classes of cells, with every closed form of the file."""

from pathlib import Path

from vhip_jax.plotting.closed_form_comparison import draw_disagreements, draw_simulated_regions
from vhip_jax.plotting.fig6_foot import foot_panels, plot_fig6_foot
from vhip_jax.plotting.legend_words import law_words
from vhip_jax.plotting.limits_panels import plot_fig6_limits
from vhip_jax.plotting.plane_drawing import (
    closed_form_handle,
    completeness_note,
    dress_plane,
    finish_plane,
    model_text,
    selected_controllers,
)
from vhip_jax.core.grid_slice import resolve_slice
from vhip_jax.plotting.ratio_lines import draw_plane_closed_form
from vhip_jax.plotting.style import check_output_path, save_figure
from vhip_jax.plotting.view import DEFAULT_VIEW, legend_title, plane_window


def plot_fig6(result, output, *, controllers=None, fixed=None, view=None) -> Path:
    """The ``(x0, xd0)`` plane at ``zd0 = 0``, ``z0 = zf`` (nearest grid values), like Fig 6.

    Simulated regions are filled cells in classes that do not overlap: each cell takes the
    colour of the set of controllers that balance it (one controller's colour where it
    alone does, the smallest region's where regions nest, as the orbital-energy region
    sits inside the clipped one). A controller compared with a line (the LIP) is drawn as
    dots: it balances only on the line. Every closed form of the file is drawn (region
    boundaries and lines), and ``x`` markers show the states where a simulated map and the
    region it is compared with disagree.

    A file swept under ``[limits]`` gets one panel per controller instead (see
    :func:`plot_fig6_limits`); a file with a finite foot, the foot's closed forms and edges
    beside its regions (see :func:`vhip_jax.plotting.fig6_foot.plot_fig6_foot`).

    Args:
        result: a :class:`vhip_jax.SweepResult`.
        output: ``.png`` or ``.pdf`` file.
        controllers: names to draw (default: all in the file).
        fixed: values of the axes not shown, e.g. ``{"z0": 1.0}`` [m, m/s] (defaults
            ``z0 = z_final``, ``zd0 = 0``; nearest grid values).
        view: a :class:`vhip_jax.plotting.view.View`: the window (``xlim`` of ``x0`` [m],
            ``ylim`` of ``xd0`` [m/s]; only its states are drawn, the legend's counts
            are its), the size [in] and the resolution [dpi] (default: the whole plane).
    """
    output = check_output_path(output)
    names = selected_controllers(result, controllers)
    cut = resolve_slice(result, ("x0", "xd0"), fixed or {}, {"z0": result.z_final, "zd0": 0.0})
    view = view or DEFAULT_VIEW
    window = plane_window(result, cut, view)
    if result.limits.any:
        return plot_fig6_limits(result, output, names, window, view)
    if not result.foot.is_point:
        return plot_fig6_foot(result, output, names, window, view)
    groups = foot_panels(result, names, window)  # the same panels as on a foot
    if len(groups) > 1:
        return _plot_point_panels(result, output, groups, window, view)
    fig = view.figure((8.6, 6.6))
    ax = fig.subplots()
    handles = _draw_point_panel(ax, result, window, names)
    finish_plane(fig, ax, window, result, handles, ncols=2, fontsize=8)
    return save_figure(fig, output)


def _draw_point_panel(ax, result, window, names) -> list:
    """The regions of ``names``, every closed form of the file and the disagreements of
    ``names`` on one panel; its legend handles."""
    x, y = window.x, window.y
    handles = draw_simulated_regions(ax, x, y, window, result, names)
    for form_name, form in result.closed_forms.items():
        if draw_plane_closed_form(
            ax, result, window, form, window.take(result.closed_form[form_name])
        ):
            handles.append(closed_form_handle(form))
    return handles + draw_disagreements(ax, x, y, window, result, names)


def _plot_point_panels(result, output, groups, window, view) -> Path:
    """Fig 6 of a point foot whose laws give more than five region classes: one panel per
    law against the first (:func:`vhip_jax.plotting.region_classes.panel_groups`)."""
    fig = view.figure((0.4 + 6.0 * len(groups), 7.4))
    axes = fig.subplots(1, len(groups), sharey=True, squeeze=False)[0]
    for ax, group in zip(axes, groups):
        handles = _draw_point_panel(ax, result, window, group)
        dress_plane(ax, window.x, window.y, window)
        if ax is not axes[0]:
            ax.set_ylabel("")
        ax.set_title(f"{law_words(group[1])} against {law_words(group[0])}", fontsize=10)
        ax.legend(
            handles=handles,
            loc="upper center",
            bbox_to_anchor=(0.5, -0.1),
            fontsize=7.5,
            title=legend_title(window),
            title_fontsize=7.5,
        )
    fig.suptitle(
        f"States from which balance is achieved: {window.describe()}\n{model_text(result)}"
        + completeness_note(result)
    )
    return save_figure(fig, output)
