"""Fig 6: the ``(x0, xd0)`` plane at ``zd0 = 0``, ``z0 = zf``, every simulated controller
of a file as non-overlapping classes of cells, with every closed form of the file."""

from pathlib import Path

from vhip_jax.plotting.closed_form_comparison import draw_disagreements, draw_simulated_regions
from vhip_jax.plotting.fig6_foot import plot_fig6_foot
from vhip_jax.plotting.limits_panels import plot_fig6_limits
from vhip_jax.plotting.plane_drawing import (
    closed_form_handle,
    finish_plane,
    selected_controllers,
)
from vhip_jax.core.grid_slice import resolve_slice
from vhip_jax.plotting.ratio_lines import draw_plane_closed_form
from vhip_jax.plotting.style import check_output_path, save_figure
from vhip_jax.plotting.view import DEFAULT_VIEW, plane_window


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
    x, y = window.x, window.y
    fig = view.figure((8.6, 6.6))
    ax = fig.subplots()
    handles = draw_simulated_regions(ax, x, y, window, result, names)
    for form_name, form in result.closed_forms.items():
        if draw_plane_closed_form(
            ax, result, window, form, window.take(result.closed_form[form_name])
        ):
            handles.append(closed_form_handle(form))
    handles += draw_disagreements(ax, x, y, window, result, names)
    finish_plane(fig, ax, window, result, handles, ncols=2, fontsize=8)
    return save_figure(fig, output)
