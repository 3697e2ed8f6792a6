"""Closed-form boundaries drawn from their formula, not from the grid: a region of (5)-(7)
or (25) depends on ``(x0, xd0)`` through ``a0 = xd0 / x0`` only, so on a plane of one
``z0`` and one ``zd0`` its boundary is the line ``xd0 = a0* x0`` through the foot, with
``a0*`` [1/s] from the form's ``ratio_threshold``. A contour of the grid's mask would draw
it as a staircase of cells (the (7) line at 201^2). Forms without a ratio threshold keep
their contour (:func:`vhip_jax.plotting.plane_drawing.draw_closed_form`).
"""

import numpy as np

from vhip_jax.closed_forms import REGION
from vhip_jax.plotting.plane_drawing import draw_closed_form

#: The artist id of a boundary line, ``"ratio_line:<form name>"`` (tests find it by it).
GID_PREFIX = "ratio_line:"


def plane_ratio(result, window, form) -> float | None:
    """``a0*`` [1/s] of ``form`` on the ``(x0, xd0)`` plane of ``window`` (a
    :class:`vhip_jax.plotting.view.PlaneWindow`), or None where the line does not apply:
    another plane, a form without a ratio threshold, ``z0 <= 0`` (the threshold needs
    ``z0 > 0``) or a threshold that is not finite."""
    if form.kind != REGION or form.ratio_threshold is None:
        return None
    if tuple(window.axes[:2]) != ("x0", "xd0") or not {"z0", "zd0"} <= set(window.values):
        return None
    z0, zd0 = float(window.values["z0"]), float(window.values["zd0"])
    if not z0 > 0:
        return None
    ratio = float(np.asarray(form.ratio_threshold(z0, zd0, result.g, result.z_final)).item())
    return ratio if np.isfinite(ratio) and ratio != 0 else None


def clipped_segment(ratio: float, xlim, ylim) -> tuple | None:
    """The part of the line ``y = ratio x`` inside the box ``xlim`` x ``ylim`` [m, m/s]:
    ``(x, y)`` arrays of its two ends, or None where the line misses the box."""
    ends = sorted((ylim[0] / ratio, ylim[1] / ratio))  # where y crosses the box's y limits
    low, high = max(xlim[0], ends[0]), min(xlim[1], ends[1])
    if not low < high:
        return None
    x = np.array([low, high])
    return x, ratio * x


def plane_z0_zd0(window) -> tuple | None:
    """``(z0, zd0)`` of an ``(x0, xd0)`` plane with ``z0 > 0``, else None."""
    if tuple(window.axes[:2]) != ("x0", "xd0") or not {"z0", "zd0"} <= set(window.values):
        return None
    z0, zd0 = float(window.values["z0"]), float(window.values["zd0"])
    return (z0, zd0) if z0 > 0 else None


def shifted_boundary(ratio: float, heel: float, toe: float, xlim, ylim) -> list:
    """The boundary of a point-foot ratio region moved to a foot's edges (a bound such as
    ``constant_cop_bound``) across the box ``xlim`` x ``ylim`` [m, m/s] (the axes clip what
    lies beyond): behind the heel the ray ``xd0 = a0* (x0 + heel)`` (``xd0 > 0``), then the
    vertical ``x0 = -heel`` below the axis; the vertical ``x0 = toe`` above the axis, then
    the ray ``xd0 = a0* (x0 - toe)`` ahead of the toe (``xd0 < 0``). Two ``(x, y)`` pairs of
    arrays, one polyline per edge."""
    left = min(xlim[0], -heel)
    right = max(xlim[1], toe)
    heel_side = (
        np.array([left, -heel, -heel]),
        np.array([ratio * (left + heel), 0.0, min(ylim[0], 0.0)]),
    )
    toe_side = (
        np.array([toe, toe, right]),
        np.array([max(ylim[1], 0.0), 0.0, ratio * (right - toe)]),
    )
    return [heel_side, toe_side]


def draw_shifted_bound(ax, result, window, form, color=None) -> bool:
    """A bound with a ``shifted_ratio_threshold`` on the plane of ``window``, drawn from its
    formula (:func:`shifted_boundary`); False where it does not apply."""
    plane = plane_z0_zd0(window) if form.kind == REGION else None
    if form.shifted_ratio_threshold is None or plane is None or result.foot.is_point:
        return False
    ratio = float(np.asarray(form.shifted_ratio_threshold(*plane, result.g, result.z_final)))
    if not np.isfinite(ratio) or ratio >= 0:
        return False
    for x, y in shifted_boundary(
        ratio, result.foot.heel, result.foot.toe, window.xlim, window.ylim
    ):
        ax.plot(
            x,
            y,
            color=color or form.color,
            linestyle=form.linestyle,
            linewidth=1.6,
            zorder=4,
            gid=GID_PREFIX + form.name,
        )
    return True


def draw_plane_closed_form(ax, result, window, form, values, color=None) -> bool:
    """A closed form on the plane of ``window``: its ratio line ``xd0 = a0* x0`` clipped to
    the window where :func:`plane_ratio` gives one, a bound's rays through the foot's edges
    where it has a ``shifted_ratio_threshold`` (:func:`draw_shifted_bound`), else the
    contour of ``values`` (the window's part of the stored form); False where nothing is
    drawn."""
    if draw_shifted_bound(ax, result, window, form, color):
        return True
    ratio = plane_ratio(result, window, form)
    if ratio is None:
        return draw_closed_form(ax, window.x, window.y, form, values, color)
    segment = clipped_segment(ratio, window.xlim, window.ylim)
    if segment is None:
        return False
    ax.plot(
        *segment,
        color=color or form.color,
        linestyle=form.linestyle,
        linewidth=1.6,
        zorder=4,
        gid=GID_PREFIX + form.name,
    )
    return True
