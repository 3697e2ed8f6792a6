"""Large evenly spaced planes are drawn as pooled images, small or uneven ones as meshes."""

import matplotlib.figure
import numpy as np
from matplotlib.collections import QuadMesh
from matplotlib.image import AxesImage

from vhip_jax.plotting.plane_drawing import IMAGE_SIDE, draw_cells, draw_level, pooled


def test_a_large_uniform_plane_is_an_image_that_keeps_a_one_cell_line():
    x, y = np.linspace(-0.5, 0.5, 4001), np.linspace(-1.5, 1.5, 3001)
    mask = np.zeros((x.size, y.size), bool)
    mask[2000, :] = True  # one column of cells: narrower than a pixel
    mask[:100, :50] = True
    ax = matplotlib.figure.Figure().add_subplot()
    draw_cells(ax, x, y, mask, "C0")
    (image,) = [a for a in ax.get_children() if isinstance(a, AxesImage)]
    assert not [a for a in ax.get_children() if isinstance(a, QuadMesh)]
    data = np.ma.getdata(image.get_array())
    assert max(data.shape) <= IMAGE_SIDE
    filled = np.isfinite(data)  # (y, x) blocks
    factor = -(-x.size // IMAGE_SIDE)
    assert filled[:, 2000 // factor].all() and filled.sum(axis=1).min() >= 1
    # The image covers the cells as a mesh would: from the first to the last cell's edge.
    left, right, bottom, top = image.get_extent()
    dx, dy = x[1] - x[0], y[1] - y[0]
    assert np.isclose(left, x[0] - dx / 2) and right >= x[-1] + dx / 2 - 1e-12
    assert np.isclose(bottom, y[0] - dy / 2) and top >= y[-1] + dy / 2 - 1e-12
    assert ax.get_xlim() == (x[0], x[-1]) and ax.get_ylim() == (y[0], y[-1])


def test_small_or_uneven_planes_stay_meshes():
    for x in (np.linspace(0, 1, 11), np.geomspace(1, 2, 1001)):
        y = np.linspace(0, 1, 1001)
        ax = matplotlib.figure.Figure().add_subplot()
        draw_cells(ax, x, y, np.ones((x.size, y.size), bool), "C1")
        assert [a for a in ax.get_children() if isinstance(a, QuadMesh)]
        assert not [a for a in ax.get_children() if isinstance(a, AxesImage)]


def test_pooling_is_any_over_blocks():
    mask = np.zeros((5, 7), bool)
    mask[4, 6] = True
    np.testing.assert_array_equal(pooled(mask, 2), [[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1]])
    np.testing.assert_array_equal(pooled(mask, 1), mask)


def test_a_contour_of_a_fine_plane_follows_the_boundary():
    x, y = np.linspace(-1, 1, 4001), np.linspace(-1, 1, 4001)
    values = (x[:, None] > 0.25 * y[None, :]).astype(float)  # boundary x = y / 4
    ax = matplotlib.figure.Figure().add_subplot()
    assert draw_level(ax, x, y, values, 0.5, "k", "-")
    (path,) = [p for c in ax.collections for p in c.get_paths() if len(p.vertices)]
    xs, ys = path.vertices.T
    assert np.abs(xs - ys / 4).max() < 2 * (x[1] - x[0]) * -(-x.size // IMAGE_SIDE)
