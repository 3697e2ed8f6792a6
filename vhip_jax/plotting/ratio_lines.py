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


def draw_plane_closed_form(ax, result, window, form, values, color=None) -> bool:
    """A closed form on the plane of ``window``: its ratio line ``xd0 = a0* x0`` clipped to
    the window where :func:`plane_ratio` gives one, else the contour of ``values`` (the
    window's part of the stored form); False where nothing is drawn."""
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
