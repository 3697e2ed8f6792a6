"""Where a figure cuts the 4D grid of a result file."""

import dataclasses

import numpy as np

from vhip_jax.core.errors import ResultFileError, UsageError
from vhip_jax.core.grid import AXIS_NAMES, AXIS_SYMBOLS, AXIS_UNITS


class UnfixedAxisError(UsageError):
    """A figure leaves out an axis that has several grid values, and no value was given
    for it.

    Attributes:
        axis: the axis name.
        count: how many grid values it has.
        path: the result file.
    """

    def __init__(self, axis: str, count: int, path):
        self.axis, self.count, self.path = axis, count, path
        super().__init__(
            f"{axis} has {count} values in {str(path)!r}: choose the one to draw, "
            f"e.g. fixed={{{axis!r}: VALUE}}"
        )


class FixedShownAxisError(UsageError):
    """A value was given for an axis that the figure shows.

    Attributes:
        axis: the axis name.
    """

    def __init__(self, axis: str):
        self.axis = axis
        super().__init__(f"{axis} is an axis of this figure, it cannot be fixed")


@dataclasses.dataclass(frozen=True)
class Slice:
    """Where a figure cuts the 4D grid.

    Attributes:
        axes: the axes that vary on the figure, in plotting order.
        indices: grid index of every other axis.
        values: the grid value [m or m/s] at each of those indices.
    """

    axes: tuple
    indices: dict
    values: dict

    def take(self, array: np.ndarray) -> np.ndarray:
        """The part of a 4D ``(x0, z0, xd0, zd0)`` array on this slice, axes in order."""
        index = tuple(self.indices.get(name, slice(None)) for name in AXIS_NAMES)
        kept = [name for name in AXIS_NAMES if name not in self.indices]
        return np.transpose(array[index], [kept.index(name) for name in self.axes])

    def describe(self) -> str:
        """E.g. ``"z0 = 1 m, zd0 = 0 m/s"``."""
        return ", ".join(
            f"{AXIS_SYMBOLS[n]} = {self.values[n]:.4g} {AXIS_UNITS[n]}"
            for n in AXIS_NAMES
            if n in self.values
        )


def nearest_index(axis: np.ndarray, name: str, value: float) -> int:
    """Index of the grid value of ``axis`` nearest ``value``; refused outside the grid."""
    spacing = np.max(np.diff(axis)) if len(axis) > 1 else 0.0
    tolerance = 0.5 * spacing + 1e-9 * max(1.0, abs(value))
    if value < axis[0] - tolerance or value > axis[-1] + tolerance:
        span = f"{axis[0]:g}" if len(axis) == 1 else f"[{axis[0]:g}, {axis[-1]:g}]"
        raise ResultFileError(
            f"{name} = {value:g} {AXIS_UNITS[name]} is outside the result's {name} grid {span}"
        )
    return int(np.argmin(np.abs(axis - value)))


def resolve_slice(result, axes, fixed: dict, defaults: dict) -> Slice:
    """The slice with ``axes`` varying and every other axis at its nearest grid value.

    Args:
        result: a :class:`vhip_jax.SweepResult`.
        axes: names of the axes that vary (each needs at least two grid values).
        fixed: requested values [m or m/s] of other axes, by name.
        defaults: values used for axes not in ``fixed``; an axis in neither must have a
            single grid value.

    Raises:
        FixedShownAxisError: an axis of ``axes`` is in ``fixed``.
        UnfixedAxisError: an axis left out has several values and is in neither dict.
    """
    grid_axes = result.grid.axes
    for name in axes:
        if len(grid_axes[name]) < 2:
            raise ResultFileError(
                f"{str(result.path)!r} has a single {name} value ({grid_axes[name][0]:g} "
                f"{AXIS_UNITS[name]}): this figure needs {name} to vary"
            )
    for name in fixed:
        if name in axes:
            raise FixedShownAxisError(name)
    indices, values = {}, {}
    for name in AXIS_NAMES:
        if name in axes:
            continue
        axis = grid_axes[name]
        wanted = fixed.get(name, defaults.get(name))
        if wanted is None and len(axis) > 1:
            raise UnfixedAxisError(name, len(axis), result.path)
        index = 0 if wanted is None else nearest_index(axis, name, wanted)
        indices[name], values[name] = index, float(axis[index])
    return Slice(tuple(axes), indices, values)
