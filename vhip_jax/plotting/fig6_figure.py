"""Fig 6: the ``(x0, xd0)`` plane at ``zd0 = 0``, ``z0 = zf``, every simulated controller
of a file as non-overlapping classes of cells, with every closed form of the file."""

from pathlib import Path

from vhip_jax.closed_forms import REGION
from vhip_jax.plotting.closed_form_comparison import (
    compared_with_line,
    draw_controller_disagreement,
    draw_on_line,
)
from vhip_jax.plotting.limits_panels import has_limits, plot_fig6_limits
from vhip_jax.plotting.plane_drawing import (
    closed_form_handle,
    completeness_note,
    draw_closed_form,
    dress_plane,
    line_color,
    model_text,
    region_color,
    selected_controllers,
)
from vhip_jax.plotting.region_classes import draw_region_classes
from vhip_jax.plotting.slices import resolve_slice
from vhip_jax.plotting.style import check_output_path, save_figure

import matplotlib.pyplot as plt  # noqa: E402  (after style, which selects the backend)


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
    drawn_as_lines = [n for n in names if compared_with_line(result, n)]
    regions = {
        n: cut.take(result.controller(n)["balanced"]).astype(bool)
        for n in names
        if n not in drawn_as_lines
    }
    handles = draw_region_classes(ax, x, y, regions, {n: region_color(result, n) for n in regions})
    for name in drawn_as_lines:
        handles += draw_on_line(ax, x, y, cut, result, name)
    for form_name, form in result.closed_forms.items():
        if draw_closed_form(ax, x, y, form, cut.take(result.closed_form[form_name])):
            handles.append(closed_form_handle(form))
    colors = disagreement_colors(result, names)
    for name in names:
        handles += draw_controller_disagreement(ax, x, y, cut, result, name, colors.get(name))
    dress_plane(ax, x, y)
    ax.set_title(
        f"States from which balance is achieved: {cut.describe()}\n{model_text(result)}"
        + completeness_note(result)
    )
    fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=8)
    return save_figure(fig, output)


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
