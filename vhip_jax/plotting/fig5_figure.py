"""Fig 5: the 3D slice at ``zd0 = 0`` with axes ``x0, xd0, z0`` of one controller, its
simulated boundary a surface beside the closed form's, and the same data on a few ``z0``
slices of the ``(x0, xd0)`` plane."""

from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from vhip_jax.closed_forms import REGION
from vhip_jax.plotting.closed_form_comparison import (
    UNEXPLAINED_CODE,
    draw_disagreement,
    explained_handle,
    explained_mask,
    reason_codes,
)
from vhip_jax.plotting.legend_words import disagree_head, law_words
from vhip_jax.plotting.plane_drawing import (
    completeness_note,
    default_controller,
    draw_level,
    dress_plane,
    line_color,
    model_text,
    selected_controllers,
)
from vhip_jax.core.grid_slice import resolve_slice
from vhip_jax.plotting.style import (
    AXIS_SYMBOLS,
    EXPLAINED_COLOR,
    EXPLAINED_MARKERSIZE,
    axis_label,
    check_output_path,
    save_figure,
    states_text,
)
from vhip_jax.plotting.view import DEFAULT_VIEW, legend_title, plane_window

#: How many ``z0`` values the 2D panel of Fig 5 shows (at most).
Z0_SLICES = 5


def plot_fig5(result, output, *, controller=None, fixed=None, view=None) -> Path:
    """3D slice at ``zd0 = 0`` (nearest grid value), axes ``x0, xd0, z0``, like Fig 5, and
    beside it the same data on a few ``z0`` slices.

    Left: the boundary of the controller's simulated balanced states (on each ``(x0, z0)``
    line of the grid, midway between the last state that fails and the first that
    balances) is a surface; the closed-form boundary ``xd0 = a0*(z0) x0`` (both nappes of
    the cone, within the plotted box) is a wireframe beside it, and red ``x`` markers show
    every grid state where simulation and closed form disagree. Right: the ``(x0, xd0)``
    plane at up to ``Z0_SLICES`` grid values of ``z0`` (:func:`z0_slice_indices`), one
    colour each, the simulated boundary (solid) beside the closed form's (dashed).

    ``view`` (a :class:`vhip_jax.plotting.view.View`) sets the window of both panels
    (``xlim`` of ``x0`` [m], ``ylim`` of ``xd0`` [m/s]; only its states are drawn and
    counted), the figure's size [in] and resolution [dpi].
    """
    output = check_output_path(output)
    view = view or DEFAULT_VIEW
    name = selected_controllers(result, controller or default_controller(result))[0]
    cut = resolve_slice(result, ("x0", "xd0", "z0"), fixed or {}, {"zd0": 0.0})
    window = plane_window(result, cut, view)
    axes = {"x0": window.x, "xd0": window.y, "z0": result.grid.axes["z0"]}
    balanced = window.take(result.controller(name)["balanced"]).astype(bool)
    fig = view.figure((15, 7.4))
    grid = fig.add_gridspec(1, 2, width_ratios=(1.15, 1))
    ax = fig.add_subplot(grid[0], projection="3d", computed_zorder=False)
    handles = _draw_simulated_surface(ax, axes, balanced, name, line_color(result, name))
    pairing = result.paired_closed_form(name)
    codes = None  # the disagreements' reasons in the window (x0, xd0, z0)
    if pairing is not None and pairing[0].kind == REGION:
        form, values = pairing
        if form.ratio_threshold is not None:
            handles += _draw_closed_form_surface(ax, result, window, axes, form)
        codes = window.take(reason_codes(result, name))
        codes = np.where(window.take(result.controller(name).computed), codes, -1)
        count = _draw_disagreement_3d(ax, axes, codes)
        head = disagree_head(name, form)
        handles += explained_handle(head, codes)
        handles.append(
            Line2D(
                [],
                [],
                color="red",
                marker="x",
                linestyle="",
                markeredgewidth=1.5,
                label=f"{head}, unexplained: {states_text(count)}",
            )
        )
    window.apply_limits(ax)
    ax.set_zlim(axes["z0"][0], axes["z0"][-1])
    ax.set_xlabel(axis_label("x0"))
    ax.set_ylabel(axis_label("xd0"))
    ax.set_zlabel(axis_label("z0"))
    ax.view_init(elev=28, azim=-58)
    ax.set_title("boundary surface in 3D", fontsize=10)
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncols=2,
        fontsize=8,
        title=legend_title(window),
        title_fontsize=8,
    )
    _draw_z0_slices(fig.add_subplot(grid[1]), result, window, axes, name, balanced, codes)
    fig.suptitle(
        f"{name}: states from which balance is achieved, {cut.describe()}\n"
        f"{model_text(result)}" + completeness_note(result),
        fontsize=11,
    )
    return save_figure(fig, output)


def z0_slice_indices(z0, count: int = Z0_SLICES) -> list:
    """Up to ``count`` indices of the ``z0`` grid, evenly spread, both ends included."""
    return sorted({int(round(v)) for v in np.linspace(0, len(z0) - 1, min(count, len(z0)))})


def _draw_z0_slices(ax, result, window, axes, name, balanced, codes) -> None:
    """The 2D panel of Fig 5: the ``(x0, xd0)`` plane at a few ``z0``, one colour each, in
    ``window`` (a :class:`vhip_jax.plotting.view.PlaneWindow`; ``axes``: its grid values;
    ``codes``: the disagreements' reasons there, None without a region to compare with)."""
    x0, xd0, z0 = axes["x0"], axes["xd0"], axes["z0"]
    boundary = simulated_boundary(balanced, x0, xd0)
    data = result.controller(name)
    pairing = result.paired_closed_form(name)
    form, closed = (pairing[0], window.take(pairing[1]).astype(bool)) if pairing else (None, None)
    compared = form is not None and form.kind == REGION
    computed = window.take(data.computed)
    indices = z0_slice_indices(z0)
    colors = colormaps["viridis"](np.linspace(0.0, 0.85, len(indices)))
    handles = []
    for color, k in zip(colors, indices):
        ax.plot(x0, boundary[:, k], "-", marker="o", markersize=2.5, color=color, linewidth=1.4)
        label = f"{AXIS_SYMBOLS['z0']} = {z0[k]:.3g} m"
        if compared:
            ratio = None
            if form.ratio_threshold is not None and z0[k] > 0:
                zd0 = window.values["zd0"]
                ratio = form.ratio_threshold(z0[k : k + 1], zd0, result.g, result.z_final)[0]
            if ratio is not None and np.isfinite(ratio):
                ax.plot(x0, ratio * x0, "--", color=color, linewidth=1.2)
            else:
                draw_level(ax, x0, xd0, closed[:, :, k], 0.5, color, "--")
            explained = explained_mask(codes[:, :, k])
            count = draw_disagreement(
                ax, x0, xd0, balanced[:, :, k], closed[:, :, k], color, computed[:, :, k], explained
            )
            shown = int(explained.sum())
            label += f" ({states_text(count + shown)} disagree"
            label += f", {shown:,} of them explained)" if shown else ")"
        handles.append(Line2D([], [], color=color, linewidth=2.5, label=label))
    handles.append(
        Line2D(
            [],
            [],
            color="0.2",
            marker="o",
            markersize=2.5,
            label=f"{law_words(name)}, simulated boundary",
        )
    )
    if compared:
        handles.append(
            Line2D(
                [], [], color="0.2", linestyle="--", label=f"{form.label}: boundary at each $z_0$"
            )
        )
        shown = np.isin(np.arange(axes["z0"].size), indices)[None, None, :]
        handles += explained_handle("disagreement", np.where(shown, codes, -1))
        handles.append(
            Line2D(
                [],
                [],
                color="0.2",
                marker="x",
                linestyle="",
                markeredgewidth=1.5,
                label="disagreement, unexplained (colour of its z0)".replace(
                    "z0", AXIS_SYMBOLS["z0"]
                ),
            )
        )
    dress_plane(ax, x0, xd0, window)
    ax.set_title(f"the same data at {len(indices)} values of {AXIS_SYMBOLS['z0']}", fontsize=10)
    ax.legend(
        handles=handles,
        loc="upper right",
        fontsize=8,
        title=legend_title(window),
        title_fontsize=8,
    )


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
    label = f"{law_words(name)}, simulated boundary ({states_text(int(balanced.sum()))} balanced)"
    return [Patch(facecolor=color, alpha=0.55, label=label)]


def _draw_closed_form_surface(ax, result, window, axes, form) -> list:
    """Wireframe of the closed-form boundary ``xd0 = a0*(z0, zd0) x0`` inside the box of
    ``window`` (a :class:`vhip_jax.plotting.view.PlaneWindow`) and the ``z0`` grid."""
    z0 = axes["z0"][axes["z0"] > 0]
    ratio = form.ratio_threshold(z0, window.values["zd0"], result.g, result.z_final)  # [1/s]
    (x_low, x_high), (xd_low, xd_high) = window.xlim, window.ylim
    for side, x_edge in ((-1, x_low), (1, x_high)):
        if side * x_edge <= 0:
            continue
        xd_edge = xd_high if side < 0 else xd_low
        reach = np.minimum(abs(x_edge), abs(xd_edge / ratio))  # largest |x0| inside the box
        x = side * np.linspace(0.0, 1.0, 15)[:, None] * reach[None, :]
        sheet = (x, ratio[None, :] * x, np.broadcast_to(z0, x.shape))  # x0, xd0, z0
        ax.plot_surface(*sheet, color=form.color, alpha=0.25, linewidth=0, shade=False, zorder=1)
        ax.plot_wireframe(*sheet, color=form.color, linewidth=0.5, rstride=2, cstride=2, zorder=1)
    return [
        Patch(
            facecolor=form.color,
            alpha=0.35,
            edgecolor=form.color,
            label=f"boundary of {form.label}",
        )
    ]


def _draw_disagreement_3d(ax, axes, codes) -> int:
    """Small light dots at the explained disagreements and red ``x`` markers at the
    unexplained ones of ``codes`` (the window's reason codes, ``axes``: its grid values);
    returns the count of ``x`` markers."""
    i, j, k = np.nonzero(explained_mask(codes))
    if len(i):
        ax.scatter(
            axes["x0"][i],
            axes["xd0"][j],
            axes["z0"][k],
            marker="o",
            color=EXPLAINED_COLOR,
            s=EXPLAINED_MARKERSIZE**2,
            linewidths=0,
            zorder=3,
        )
    i, j, k = np.nonzero(codes == UNEXPLAINED_CODE)
    if len(i):
        ax.scatter(
            axes["x0"][i], axes["xd0"][j], axes["z0"][k], marker="x", color="red", s=20, zorder=3
        )
    return len(i)
