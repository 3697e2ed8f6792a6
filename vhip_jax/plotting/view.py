"""Where a figure looks and how large it is drawn: the window of its plane (the limits of
the horizontal and vertical axes), the figure's size [in] and resolution [dots per inch],
and the part of a slice inside the window (:class:`PlaneWindow`), so that a zoom into a
fine grid draws only the states it shows.
"""

import dataclasses
import math

import numpy as np
from matplotlib.figure import Figure

from vhip_jax.core.errors import UsageError
from vhip_jax.core.grid import AXIS_UNITS
from vhip_jax.plotting.style import DPI

#: Agg draws at most 2^16 pixels a side; this leaves room below it.
MAX_PIXELS_PER_SIDE = 32768
#: The most pixels a figure may have: 4 bytes each in Agg's buffer, 400 MB.
MAX_PIXELS = 100_000_000


class WindowOutsideGridError(UsageError):
    """A window (axis limits) that holds no value of the grid axis it limits.

    Attributes:
        option: ``"xlim"`` or ``"ylim"``.
        axis: the grid axis it limits, e.g. ``"x0"``.
        limits: the requested ``(low, high)`` [m or m/s].
        span: the grid's ``(first, last)`` value [m or m/s].
    """

    def __init__(self, option: str, axis: str, limits, span):
        self.option, self.axis, self.limits, self.span = option, axis, tuple(limits), tuple(span)
        unit = AXIS_UNITS[axis]
        super().__init__(
            f"{option} [{limits[0]:g}, {limits[1]:g}] {unit} is outside the {axis} grid "
            f"[{span[0]:g}, {span[1]:g}] {unit}"
        )


def _check_range(name: str, value) -> tuple | None:
    """``value`` as ``(low, high)`` of finite numbers with ``low < high``, or None."""
    if value is None:
        return None
    low, high = (float(v) for v in value)
    if not (math.isfinite(low) and math.isfinite(high)):
        raise UsageError(f"{name} ({low:g}, {high:g}) must be finite")
    if low >= high:
        raise UsageError(f"{name} ({low:g}, {high:g}) is empty: the first value must be smaller")
    return low, high


@dataclasses.dataclass(frozen=True)
class View:
    """How a figure is aimed and sized; every field None keeps the figure's own choice.

    Attributes:
        xlim: ``(low, high)`` of the plane's horizontal axis, in its unit [m or m/s]; the
            figure zooms to it and draws only the grid states of the window.
        ylim: the same for the vertical axis.
        size: ``(width, height)`` of the figure [in] (default: the figure's own).
        dpi: resolution of the saved figure [dots per inch] (default :data:`DPI`).
    """

    xlim: tuple | None = None
    ylim: tuple | None = None
    size: tuple | None = None
    dpi: float | None = None

    def __post_init__(self):
        object.__setattr__(self, "xlim", _check_range("xlim", self.xlim))
        object.__setattr__(self, "ylim", _check_range("ylim", self.ylim))
        if self.size is not None:
            width, height = (float(v) for v in self.size)
            if not all(math.isfinite(v) and v > 0 for v in (width, height)):
                raise UsageError(f"size ({width:g}, {height:g}) [in] must be two numbers > 0")
            object.__setattr__(self, "size", (width, height))
        if self.dpi is not None:
            if not (math.isfinite(self.dpi) and self.dpi > 0):
                raise UsageError(f"dpi {self.dpi:g} must be > 0")

    def figure(self, size) -> Figure:
        """A constrained-layout figure of this view's size (else ``size`` [in]) and
        resolution; refused when it would have more pixels than Agg can draw."""
        width, height = self.size or size
        dpi = self.dpi or DPI
        pixels = (round(width * dpi), round(height * dpi))
        if max(pixels) > MAX_PIXELS_PER_SIDE or pixels[0] * pixels[1] > MAX_PIXELS:
            raise UsageError(
                f"a figure of {width:g} x {height:g} in at {dpi:g} dpi would be "
                f"{pixels[0]:,} x {pixels[1]:,} pixels: at most {MAX_PIXELS_PER_SIDE:,} a "
                f"side and {MAX_PIXELS:,} in all; choose a smaller size or dpi"
            )
        return Figure(figsize=(width, height), dpi=dpi, layout="constrained")


#: The view of a figure nobody aimed: the whole grid, the figure's own size, :data:`DPI`.
DEFAULT_VIEW = View()


def axis_window(values: np.ndarray, limits, option: str, axis: str) -> slice:
    """The indices of grid axis ``values`` that a window ``limits`` needs: every value
    inside it and the nearest one beyond each end (contours and cells then reach the
    window's edges); the whole axis for ``limits`` None.

    Raises:
        WindowOutsideGridError: the window holds no part of the grid's span.
    """
    if limits is None:
        return slice(None)
    low, high = limits
    if high < values[0] or low > values[-1]:
        raise WindowOutsideGridError(option, axis, limits, (values[0], values[-1]))
    start = max(int(np.searchsorted(values, low, side="right")) - 1, 0)
    stop = min(int(np.searchsorted(values, high, side="left")) + 1, len(values))
    if stop - start < 2:  # a window inside one cell: keep two values for cells and contours
        start, stop = max(min(start, len(values) - 2), 0), min(max(stop, 2), len(values))
    return slice(start, stop)


@dataclasses.dataclass(frozen=True)
class PlaneWindow:
    """The part of a slice (:class:`vhip_jax.core.grid_slice.Slice`) that a figure draws:
    its first two axes (the plane's horizontal and vertical ones) cut to a view's window.
    It takes the slice's place wherever a figure draws one: :meth:`take` returns the
    window of the slice's array.

    Attributes:
        cut: the slice.
        x, y: the grid values [m or m/s] of the window's horizontal and vertical axes.
        rows, columns: the index ranges of ``x`` and ``y`` in the grid axes.
        xlim, ylim: the axes' limits: the view's, else the grid's ends.
        windowed: whether the view limits either axis.
    """

    cut: object
    x: np.ndarray
    y: np.ndarray
    rows: slice
    columns: slice
    xlim: tuple
    ylim: tuple
    windowed: bool

    @property
    def axes(self) -> tuple:
        return self.cut.axes

    @property
    def indices(self) -> dict:
        return self.cut.indices

    @property
    def values(self) -> dict:
        return self.cut.values

    def describe(self) -> str:
        """The slice's values (:meth:`vhip_jax.core.grid_slice.Slice.describe`)."""
        return self.cut.describe()

    def take(self, array: np.ndarray) -> np.ndarray:
        """The window of the slice's part of a 4D ``(x0, z0, xd0, zd0)`` array: shape
        ``(len(x), len(y), ...)``."""
        return self.cut.take(array)[self.rows, self.columns]

    def apply_limits(self, ax) -> None:
        """Set ``ax``'s horizontal and vertical limits to the window's."""
        ax.set_xlim(*self.xlim)
        ax.set_ylim(*self.ylim)


def plane_window(result, cut, view: View | None = None) -> PlaneWindow:
    """The window of ``view`` on the plane of ``cut`` (its first two axes) in ``result``'s
    grid; the whole plane when the view sets no limits.

    Raises:
        WindowOutsideGridError: a limit holds no part of its axis' grid.
    """
    view = view or DEFAULT_VIEW
    horizontal, vertical = cut.axes[0], cut.axes[1]
    x_all, y_all = result.grid.axes[horizontal], result.grid.axes[vertical]
    rows = axis_window(x_all, view.xlim, "xlim", horizontal)
    columns = axis_window(y_all, view.ylim, "ylim", vertical)
    return PlaneWindow(
        cut=cut,
        x=x_all[rows],
        y=y_all[columns],
        rows=rows,
        columns=columns,
        xlim=view.xlim or (float(x_all[0]), float(x_all[-1])),
        ylim=view.ylim or (float(y_all[0]), float(y_all[-1])),
        windowed=view.xlim is not None or view.ylim is not None,
    )


#: The title of a legend whose counts are those of a window.
WINDOW_COUNTS = "counts: the states drawn in the window"


def legend_title(window: PlaneWindow) -> str | None:
    """:data:`WINDOW_COUNTS` for a window, None for the whole plane."""
    return WINDOW_COUNTS if window.windowed else None
