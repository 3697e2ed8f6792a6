"""Region-of-attraction figures of a result file, by name (``vhip-roa plot --figure``).

- ``fig6``: the ``(x0, xd0)`` plane at ``zd0 = 0``, ``z0 = zf`` (the paper's Fig 6,
  :func:`vhip_jax.plotting.fig6_figure.plot_fig6`); a file swept under ``[limits]`` gets one
  panel per controller, the states the limits remove from its closed form a class of their
  own (:mod:`vhip_jax.plotting.limits_panels`); a file with a finite foot, the capture band
  by its edges, the foot, and the closed forms that need it (:mod:`vhip_jax.plotting.fig6_foot`).
- ``fig5``: the 3D slice at ``zd0 = 0`` with axes ``x0, xd0, z0`` (Fig 5), and the same
  data on a few ``z0`` slices beside it (:mod:`vhip_jax.plotting.fig5_figure`).
- ``slice``: any 2D slice of a 4D result, outcome codes as categories
  (:mod:`vhip_jax.plotting.slice_figure`).

Simulated maps are drawn as they are stored; the closed forms (drawn as their registry
entries say: a region's boundary, or a line) only appear beside them. What the plane
figures share is in :mod:`vhip_jax.plotting.plane_drawing`.
"""

from vhip_jax.core.errors import UsageError
from vhip_jax.plotting.fig5_figure import plot_fig5
from vhip_jax.plotting.fig6_figure import plot_fig6
from vhip_jax.plotting.slice_figure import plot_slice

FIGURES = ("fig6", "fig5", "slice")


def plot_result(
    result, figure: str, output, *, controller=None, fixed=None, axes=None, show_simulated=False
):
    """Draw ``figure`` (one of ``FIGURES``) of a :class:`vhip_jax.SweepResult` to ``output``.

    Args:
        controller: fig6: a name or names to draw (default all); fig5 and slice: the
            controller (default ``orbital_energy`` if present, as in the paper's Fig 5,
            else the first).
        fixed: values of axes not shown [m, m/s], e.g. ``{"z0": 1.0, "zd0": 0.0}``.
        axes: slice only: the horizontal and vertical axes (default ``("x0", "xd0")``).
        show_simulated: slice only: mark the integrated states (of a boundary-adaptive
            sweep, whose other outcomes were inferred) with small dots.
    """
    if figure not in FIGURES:
        raise UsageError(f"unknown figure {figure!r}; figures: {', '.join(FIGURES)}")
    if axes is not None and figure != "slice":
        raise UsageError(f"--axes applies to --figure slice only, not {figure}")
    if show_simulated and figure != "slice":
        raise UsageError(f"--show-simulated applies to --figure slice only, not {figure}")
    if figure == "fig6":
        return plot_fig6(result, output, controllers=controller, fixed=fixed)
    if figure == "fig5":
        return plot_fig5(result, output, controller=controller, fixed=fixed)
    return plot_slice(
        result,
        output,
        controller=controller,
        axes=axes or ("x0", "xd0"),
        fixed=fixed,
        show_simulated=show_simulated,
    )
