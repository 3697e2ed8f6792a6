"""Grids of initial states ``(x0, z0, xd0, zd0)`` and their fixed-size chunks."""

import dataclasses
import math

import numpy as np

AXIS_NAMES = ("x0", "z0", "xd0", "zd0")
AXIS_UNITS = {"x0": "m", "z0": "m", "xd0": "m/s", "zd0": "m/s"}
#: The axes' symbols in figures and captions (matplotlib mathtext).
AXIS_SYMBOLS = {"x0": r"$x_0$", "z0": r"$z_0$", "xd0": r"$\dot x_0$", "zd0": r"$\dot z_0$"}
AXIS_LONG_NAMES = {
    "x0": "initial horizontal CoM position relative to the foot",
    "z0": "initial CoM height",
    "xd0": "initial horizontal CoM velocity",
    "zd0": "initial vertical CoM velocity",
}


@dataclasses.dataclass(frozen=True)
class Grid:
    """A 4D tensor grid of initial states, flattened in C order (``zd0`` fastest).

    Attributes:
        axes: the four 1-D strictly increasing axes, keyed by ``AXIS_NAMES``.
    """

    axes: dict

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(self.axes[name]) for name in AXIS_NAMES)

    @property
    def size(self) -> int:
        return math.prod(self.shape)

    def states(self, start: int, stop: int) -> np.ndarray:
        """Initial states with flat indices ``[start, stop)``, shape ``(stop - start, 4)``."""
        index = np.unravel_index(np.arange(start, stop), self.shape)
        return np.stack([self.axes[n][i] for n, i in zip(AXIS_NAMES, index)], axis=1)

    def states_at(self, indices) -> np.ndarray:
        """Initial states at the given flat indices, shape ``(len(indices), 4)``."""
        index = np.unravel_index(np.asarray(indices, np.int64), self.shape)
        return np.stack([self.axes[n][i] for n, i in zip(AXIS_NAMES, index)], axis=1)

    def num_chunks(self, chunk_size: int) -> int:
        return -(-self.size // chunk_size)

    def chunk_bounds(self, chunk: int, chunk_size: int) -> tuple[int, int]:
        """Flat index range ``[start, stop)`` of chunk number ``chunk``."""
        start = chunk * chunk_size
        return start, min(start + chunk_size, self.size)


def flat_range_slabs(start: int, stop: int, shape: tuple[int, ...]):
    """Split the C-order flat index range ``[start, stop)`` into rectangular hyperslabs.

    Yields ``(selection, offset, length)``: an HDF5/NumPy index tuple, and where its
    ``length`` elements sit in the flat range. At most ``2 * len(shape)`` slabs.
    """

    def split(a, b, dims):
        if a >= b:
            return
        if len(dims) == 1:
            yield (slice(a, b),), a, b - a
            return
        inner = math.prod(dims[1:])
        i0, r0 = divmod(a, inner)
        i1, r1 = divmod(b, inner)
        if i0 == i1:
            for sel, off, n in split(r0, r1, dims[1:]):
                yield (slice(i0, i0 + 1),) + sel, i0 * inner + off, n
            return
        if r0:
            for sel, off, n in split(r0, inner, dims[1:]):
                yield (slice(i0, i0 + 1),) + sel, i0 * inner + off, n
            i0 += 1
        if i1 > i0:
            full = tuple(slice(0, d) for d in dims[1:])
            yield (slice(i0, i1),) + full, i0 * inner, (i1 - i0) * inner
        if r1:
            for sel, off, n in split(0, r1, dims[1:]):
                yield (slice(i1, i1 + 1),) + sel, i1 * inner + off, n

    for selection, offset, length in split(start, stop, tuple(shape)):
        yield selection, offset - start, length


def slab_shape(selection) -> tuple[int, ...]:
    return tuple(s.stop - s.start for s in selection)


def flat_index_in_box(index: np.ndarray, shape: tuple[int, ...], box: tuple):
    """Which C-order flat indices of a ``shape`` grid fall in ``box`` and where.

    ``box`` holds one basic index per axis: an ``int`` (the axis is dropped) or a ``slice``
    with a positive step. Returns ``(inside, positions)``: a boolean mask over ``index``
    and, for the indices inside, their position along each kept axis of ``grid[box]``.
    """
    coordinates = np.unravel_index(np.asarray(index), shape)
    inside = np.ones(len(index), bool)
    kept = []
    for axis, (selection, size) in enumerate(zip(box, shape)):
        c = coordinates[axis]
        if isinstance(selection, slice):
            start, stop, step = selection.indices(size)
            if step <= 0:
                raise ValueError(f"axis {axis}: a box takes positive steps only, got {step}")
            inside &= (c >= start) & (c < stop) & ((c - start) % step == 0)
            kept.append((c, start, step))
        else:
            inside &= c == int(selection) % size
    positions = tuple((c[inside] - start) // step for c, start, step in kept)
    return inside, positions


def box_shape(box: tuple, shape: tuple[int, ...]) -> tuple[int, ...]:
    """The shape of ``grid[box]`` for a ``shape`` grid (see :func:`flat_index_in_box`)."""
    return tuple(len(range(*s.indices(n))) for s, n in zip(box, shape) if isinstance(s, slice))
