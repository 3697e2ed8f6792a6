"""The region-of-attraction figures of result files, by name: one registry that says what
each figure draws, which options apply to it and how many result files it takes
(``vhip-roa plot --figure`` takes its choices, its help and its checks from it).

- ``fig6``: the ``(x0, xd0)`` plane at ``zd0 = 0``, ``z0 = zf`` (the paper's Fig 6,
  :func:`vhip_jax.plotting.fig6_figure.plot_fig6`); a file swept under ``[limits]`` gets one
  panel per controller, the states the limits remove from its closed form a class of their
  own (:mod:`vhip_jax.plotting.limits_panels`); a file with a finite foot, the capture band
  by its edges, the foot, and the closed forms that need it (:mod:`vhip_jax.plotting.fig6_foot`).
- ``fig5``: the 3D slice at ``zd0 = 0`` with axes ``x0, xd0, z0`` (Fig 5), and the same
  data on a few ``z0`` slices beside it (:mod:`vhip_jax.plotting.fig5_figure`).
- ``slice``: any 2D slice of a 4D result, outcome codes as categories
  (:mod:`vhip_jax.plotting.slice_figure`).
- ``limits``: a family of files under different limits (:mod:`vhip_jax.plotting.limits_figure`).
- ``foot``: a family of files on different feet (:mod:`vhip_jax.plotting.foot_figure`).

Simulated maps are drawn as they are stored; the closed forms (drawn as their registry
entries say: a region's boundary, or a line) only appear beside them. What the plane
figures share is in :mod:`vhip_jax.plotting.plane_drawing`.

Each figure's module is imported when the figure is drawn, so that reading the registry
does not import matplotlib.
"""

import dataclasses
from collections.abc import Callable
from pathlib import Path

from vhip_jax.core.errors import UsageError

#: The options of :func:`draw_figure`, in the order a refusal names them.
OPTIONS = ("controller", "fixed", "axes", "show_simulated", "xlim", "ylim", "size", "dpi")
#: The options of a figure's :class:`vhip_jax.plotting.view.View`: its window, size and
#: resolution (every figure here takes them).
VIEW_OPTIONS = ("xlim", "ylim", "size", "dpi")


@dataclasses.dataclass(frozen=True)
class FigureKind:
    """One figure of result files, by name.

    Attributes:
        name: the figure's name (``vhip-roa plot --figure NAME``).
        description: what it draws, in a sentence.
        options: the options of :data:`OPTIONS` that apply to it.
        family: ``None`` for a figure of one result file; for a figure of a family of
            files (two or more), what each file is, e.g. ``"one per foot"``.
        every_controller: whether it draws every controller (of its file, or of every
            file) unless told one; otherwise it draws one, ``orbital_energy`` by default.
        draw: ``draw(results, output, **options) -> Path``: writes the figure of
            ``results`` (a list of :class:`vhip_jax.SweepResult`) to ``output``.
    """

    name: str
    description: str
    options: tuple
    family: str | None
    every_controller: bool
    draw: Callable = dataclasses.field(repr=False)

    def takes(self, option: str) -> bool:
        """Whether ``option`` (one of :data:`OPTIONS`) applies to this figure."""
        return option in self.options


def _view(options: dict):
    """The :class:`vhip_jax.plotting.view.View` of the view options in ``options``
    (removed from it)."""
    from vhip_jax.plotting.view import View

    return View(**{name: options.pop(name, None) for name in VIEW_OPTIONS})


def _draw_fig6(results, output, *, controller=None, fixed=None, **view) -> Path:
    from vhip_jax.plotting.fig6_figure import plot_fig6

    return plot_fig6(results[0], output, controllers=controller, fixed=fixed, view=_view(view))


def _draw_fig5(results, output, *, controller=None, fixed=None, **view) -> Path:
    from vhip_jax.plotting.fig5_figure import plot_fig5

    return plot_fig5(results[0], output, controller=controller, fixed=fixed, view=_view(view))


def _draw_slice(
    results, output, *, controller=None, fixed=None, axes=None, show_simulated=False, **view
) -> Path:
    from vhip_jax.plotting.slice_figure import plot_slice

    return plot_slice(
        results[0],
        output,
        controller=controller,
        axes=axes or ("x0", "xd0"),
        fixed=fixed,
        show_simulated=show_simulated,
        view=_view(view),
    )


def _draw_limits(results, output, *, controller=None, **view) -> Path:
    from vhip_jax.plotting.limits_figure import plot_limits

    return plot_limits(results, output, controller=controller or "orbital_energy", view=_view(view))


def _draw_foot(results, output, *, controller=None, **view) -> Path:
    from vhip_jax.plotting.foot_figure import plot_foot_family

    return plot_foot_family(results, output, controllers=controller, view=_view(view))


#: Every figure, by name, in the order the help lists them.
FIGURES = {
    kind.name: kind
    for kind in (
        FigureKind(
            "fig6",
            "the (x0, xd0) plane at zd0 = 0, z0 = z_final with every closed form (the LIP "
            "line (15), (25), (7)) and every simulated controller (a file with a foot gets "
            "the capture band, (25) shifted and the foot; a file swept under [limits], one "
            "panel per controller)",
            ("controller", "fixed", *VIEW_OPTIONS),
            None,
            True,
            _draw_fig6,
        ),
        FigureKind(
            "fig5",
            "3D slice at zd0 = 0 (axes x0, xd0, z0) of one controller (the orbital energy "
            "one by default, as in the paper)",
            ("controller", "fixed", *VIEW_OPTIONS),
            None,
            False,
            _draw_fig5,
        ),
        FigureKind(
            "slice",
            "outcome codes of one controller on any 2D slice",
            ("controller", "fixed", "axes", "show_simulated", *VIEW_OPTIONS),
            None,
            False,
            _draw_slice,
        ),
        FigureKind(
            "limits",
            "several files of one limit family (configs/limits/), their nested balanced "
            "regions and the share of the closed-form region each keeps",
            ("controller", *VIEW_OPTIONS),
            "one per limit value",
            False,
            _draw_limits,
        ),
        FigureKind(
            "foot",
            "several files of one foot family (configs/foot/), the balanced share of the "
            "plane against foot length (heel + toe) and what height variation adds to the "
            "LIP's capture band",
            ("controller", *VIEW_OPTIONS),
            "one per foot",
            True,
            _draw_foot,
        ),
    )
}


def figure_kind(name: str) -> FigureKind:
    """The figure called ``name``; refused with the names there are."""
    if name not in FIGURES:
        raise UsageError(f"unknown figure {name!r}; figures: {', '.join(FIGURES)}")
    return FIGURES[name]


def figures_taking(option: str) -> list:
    """Names of the figures that ``option`` (one of :data:`OPTIONS`) applies to."""
    return [name for name, kind in FIGURES.items() if kind.takes(option)]


def draw_figure(name: str, results, output, **options) -> Path:
    """Draw figure ``name`` of ``results`` (a list of :class:`vhip_jax.SweepResult`) to
    ``output`` (``.png`` or ``.pdf``); returns its path.

    Args:
        options: any of :data:`OPTIONS` (see :func:`plot_result`); one given (not None,
            False or empty) that does not apply to the figure is refused, as is a count of
            files the figure does not take.
    """
    kind = figure_kind(name)
    for option, value in options.items():
        if option not in OPTIONS:
            raise TypeError(f"draw_figure() got an unexpected option {option!r}")
        if value and not kind.takes(option):
            takers = " and ".join(figures_taking(option))
            raise UsageError(f"the option {option} applies to figure {takers} only, not {name}")
    results = list(results)
    if kind.family is None and len(results) != 1:
        raise UsageError(f"figure {name} draws one result file, got {len(results)}")
    if kind.family is not None and len(results) < 2:
        raise UsageError(
            f"figure {name} draws two or more result files ({kind.family}), got {len(results)}"
        )
    taken = {option: value for option, value in options.items() if kind.takes(option)}
    return kind.draw(results, output, **taken)


def plot_result(
    result,
    figure: str,
    output,
    *,
    controller=None,
    fixed=None,
    axes=None,
    show_simulated=False,
    xlim=None,
    ylim=None,
    size=None,
    dpi=None,
) -> Path:
    """Draw ``figure`` (a figure of one file in ``FIGURES``) of a
    :class:`vhip_jax.SweepResult` to ``output``.

    Args:
        controller: fig6: a name or names to draw (default all); fig5 and slice: the
            controller (default ``orbital_energy`` if present, as in the paper's Fig 5,
            else the first).
        fixed: values of axes not shown [m, m/s], e.g. ``{"z0": 1.0, "zd0": 0.0}``.
        axes: slice only: the horizontal and vertical axes (default ``("x0", "xd0")``).
        show_simulated: slice only: mark the integrated states (of a boundary-adaptive
            sweep, whose other outcomes were inferred): small dots, or their density
            where dots would merge.
        xlim, ylim: ``(low, high)`` of the plane's horizontal and vertical axes [m or m/s]
            (fig6 and fig5: ``x0`` and ``xd0``; slice: its ``axes``): the figure zooms to
            them and draws only the states inside (default: the whole grid).
        size: ``(width, height)`` of the figure [in] (default: the figure's own).
        dpi: resolution [dots per inch] (default 150).
    """
    return draw_figure(
        figure,
        [result],
        output,
        controller=controller,
        fixed=fixed,
        axes=axes,
        show_simulated=show_simulated,
        xlim=xlim,
        ylim=ylim,
        size=size,
        dpi=dpi,
    )
