"""What the ``(x0, xd0)`` plane figures share: which controllers a figure shows, their
colours, the title texts, and drawing the plane, its cells, contours and closed forms (how
one controller is drawn beside its closed form: :mod:`vhip_jax.plotting.closed_form_comparison`).

Arrays drawn on a plane have shape ``(len(x), len(y))``, ``x`` and ``y`` the grid values of
its horizontal and vertical axes [m or m/s].
"""

import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.lines import Line2D

from vhip_jax.closed_forms import REGION
from vhip_jax.core.errors import ResultFileError
from vhip_jax.plotting.class_colors import law_line_color
from vhip_jax.plotting.style import axis_label
from vhip_jax.plotting.view import legend_title


#: The narrowest figure whose plane legend has more than one column [in].
TWO_COLUMN_WIDTH = 7.0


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


def line_color(result, name: str) -> str:
    """Line and marker colour of controller ``name``: its law's, by name, the same in every
    figure (:func:`vhip_jax.plotting.class_colors.law_line_color`; ``result`` is kept for
    the callers)."""
    return law_line_color(name)


def model_text(result, *, foot: bool = True) -> str:
    """``"g = 9.8 m/s², zf = 1 m"`` from the result's attributes, (unless ``foot`` is false)
    the foot where it is finite (``", foot [-0.05, 0.1] m"``), and the control where it is
    sampled (``", sampled at 100 Hz (10 ms)"``, docs/digital.md)."""
    text = f"$g$ = {result.g:g} m/s$^2$, $z_f$ = {result.z_final:g} m"
    if foot and not result.foot.is_point:
        text = f"{text}, {result.foot.describe()}"
    control = getattr(result, "control", None)  # a stand-in without one: continuous
    if control is not None and not control.continuous:
        text = f"{text}, {control.describe()}"
    return text


def completeness_note(result) -> str:
    """A title suffix for a result file whose sweep did not finish."""
    return "" if result.complete else " (INCOMPLETE sweep)"


# --------------------------------------------------------------------------------------
# Drawing helpers


def dress_plane(ax, x, y, window=None):
    """Limits (the ``window``'s, a :class:`vhip_jax.plotting.view.PlaneWindow`, else the
    ends of ``x`` and ``y``), axes through the foot and labels of the ``(x0, xd0)`` plane."""
    if window is None:
        ax.set_xlim(x[0], x[-1])
        ax.set_ylim(y[0], y[-1])
    else:
        window.apply_limits(ax)
    ax.axhline(0, color="0.6", linewidth=0.6, zorder=0)
    ax.axvline(0, color="0.6", linewidth=0.6, zorder=0)
    ax.set_xlabel(axis_label("x0"))
    ax.set_ylabel(axis_label("xd0"))


#: Cells of a plane [-] above which a uniform grid is drawn as an image, not a mesh: a
#: 4001 x 4001 mesh took 7 s to build and 16 s to render, in 4 GB.
IMAGE_CELLS = 250_000
#: Cells per axis an image keeps at most [-]: about two per pixel of a 1,000 px wide axes.
IMAGE_SIDE = 2_000


def uniform_step(values) -> float | None:
    """The spacing of ``values`` if they are evenly spaced (to 1e-6 of a step), else None."""
    values = np.asarray(values, float)
    if values.size < 2:
        return None
    steps = np.diff(values)
    step = (values[-1] - values[0]) / (values.size - 1)
    return step if step > 0 and np.allclose(steps, step, rtol=1e-6, atol=0) else None


def pooled(mask, factor: int) -> np.ndarray:
    """``mask`` (2D) in blocks of ``factor`` x ``factor`` cells, each true where any of its
    cells is (a one-cell feature stays visible), the last blocks padded with false."""
    if factor == 1:
        return np.asarray(mask, bool)
    rows = -(-mask.shape[0] // factor) * factor
    cols = -(-mask.shape[1] // factor) * factor
    padded = np.zeros((rows, cols), bool)
    padded[: mask.shape[0], : mask.shape[1]] = mask
    return padded.reshape(rows // factor, factor, cols // factor, factor).any(axis=(1, 3))


def draw_cells(ax, x, y, mask, color, alpha=0.35):
    """Fill the grid cells where ``mask`` (shape ``(len(x), len(y))``) is true: a mesh of
    the cells, or, for a large evenly spaced grid, an image of them pooled to at most
    :data:`IMAGE_SIDE` blocks a side (what the pixels can show, in a fraction of the time
    and memory)."""
    mask = np.asarray(mask, bool)
    dx, dy = uniform_step(x), uniform_step(y)
    if mask.size > IMAGE_CELLS and dx is not None and dy is not None:
        factor = max(1, -(-max(mask.shape) // IMAGE_SIDE))
        blocks = pooled(mask, factor)
        left, bottom = x[0] - dx / 2, y[0] - dy / 2
        extent = (
            left,
            left + blocks.shape[0] * factor * dx,
            bottom,
            bottom + blocks.shape[1] * factor * dy,
        )
        ax.imshow(
            np.where(blocks, 1.0, np.nan).T,
            origin="lower",
            extent=extent,
            aspect="auto",
            interpolation="nearest",
            cmap=ListedColormap([color]),
            vmin=0,
            vmax=1,
            alpha=alpha,
        )
        ax.set_xlim(x[0], x[-1])  # imshow widens them to its extent; dress_plane sets them
        ax.set_ylim(y[0], y[-1])
        return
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
    """Contour of ``values`` (shape ``(len(x), len(y))``) at ``level``; False if none. On a
    grid finer than :data:`IMAGE_SIDE` a side, of every k-th value (the line moves by less
    than a pixel, and contouring 16M values took 1 s each)."""
    values = np.asarray(values, float)
    step = max(1, -(-max(values.shape) // IMAGE_SIDE))
    if step > 1:
        x, y, values = x[::step], y[::step], values[::step, ::step]
    values = values.T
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


def closed_form_handle(form, label=None) -> Line2D:
    """Legend entry of a closed form drawn as :func:`draw_closed_form` draws it."""
    return Line2D(
        [], [], color=form.color, linestyle=form.linestyle, linewidth=1.6, label=label or form.label
    )


def finish_plane(fig, ax, window, result, handles, *, ncols: int, fontsize: float):
    """A Fig 6 plane's axes (:func:`dress_plane` to the
    :class:`vhip_jax.plotting.view.PlaneWindow` ``window``), its title (the slice, the
    model and whether the sweep finished) and its legend of ``handles`` below it, in
    ``ncols`` (one below :data:`TWO_COLUMN_WIDTH`; titled when its counts are a window's)."""
    dress_plane(ax, window.x, window.y, window)
    ax.set_title(
        f"States from which balance is achieved: {window.describe()}\n{model_text(result)}"
        + completeness_note(result)
    )
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncols=ncols if fig.get_figwidth() >= TWO_COLUMN_WIDTH else 1,
        fontsize=fontsize,
        title=legend_title(window),
        title_fontsize=fontsize,
    )
