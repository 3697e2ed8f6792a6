"""``vhip-roa plot --xlim/--ylim/--size/--dpi``, ``--show-simulated`` on fine grids, and
titles that fit: the figures zoom to the window and draw only its states, the PNG has the
asked-for pixels, the integrated states turn into a density where dots would merge, and no
title or legend runs off the figure."""

import re

import matplotlib.image
import numpy as np
import pytest
from matplotlib.collections import QuadMesh
from matplotlib.figure import Figure

import vhip_jax
from helpers import config_text
from vhip_jax.cli import main
from vhip_jax.plotting import fig6_figure, roa_figures, slice_figure, style
from vhip_jax.plotting.view import WINDOW_COUNTS, View, WindowOutsideGridError

#: 201 x 201 states of the Fig 6 plane: fine enough that, at 150 dpi and the slice's own
#: size, a dot per state would merge with its neighbours; boundary-adaptive, so that only a
#: share of the states is integrated.
GRID = {"x0": (-0.5, 0.5, 201), "xd0": (-1.5, 1.5, 201)}
REFINE = "[refine]\ncoarse = 8\n"
#: Small chunks: the cheapest lane program to compile.
SOLVER = {"chunk_size": 256}


@pytest.fixture(scope="module")
def path(tmp_path_factory):
    """A boundary-adaptive sweep of the LIP, the cheapest law, on :data:`GRID`."""
    config = vhip_jax.parse_config(config_text(["lip"], grid=GRID, solver=SOLVER) + REFINE)
    out = tmp_path_factory.mktemp("aim") / "lip.h5"
    return vhip_jax.run_sweep(config, out, progress=False)


@pytest.fixture
def drawn(monkeypatch):
    """The figures drawn, kept as they are saved."""
    figures = []
    save = style.save_figure

    def keep(fig, output):
        figures.append(fig)
        return save(fig, output)

    for module in (fig6_figure, slice_figure):
        monkeypatch.setattr(module, "save_figure", keep)
    return figures


def plot(path, out, *extra) -> int:
    return main(["plot", str(path), "-o", str(out), *extra])


def meshes(ax) -> list:
    return [c for c in ax.collections if isinstance(c, QuadMesh)]


def legend_of(fig):
    (legend,) = [*fig.legends, *(ax.get_legend() for ax in fig.axes if ax.get_legend())]
    return legend


def assert_inside(fig):
    """Every title, the suptitle and every legend lies inside the rendered figure."""
    fig.canvas.draw()
    box = fig.bbox
    texts = [ax.title for ax in fig.axes if ax.title.get_text()] + list(fig.texts)
    legends = [*fig.legends, *(ax.get_legend() for ax in fig.axes if ax.get_legend())]
    assert texts
    for artist in [*texts, *legends]:
        extent = artist.get_window_extent()
        assert box.x0 - 1 <= extent.x0 and extent.x1 <= box.x1 + 1, artist
        assert box.y0 - 1 <= extent.y0 and extent.y1 <= box.y1 + 1, artist


def test_xlim_ylim_zoom_and_draw_only_the_window(path, tmp_path, drawn):
    result = vhip_jax.read_result_file(path)
    x0, xd0 = result.grid.axes["x0"], result.grid.axes["xd0"]
    out = tmp_path / "slice.png"
    assert plot(path, out, "--figure", "slice", "--xlim", "-0.1:0.1", "--ylim=-0.3:0.3") == 0
    (ax,) = drawn[-1].axes
    assert ax.get_xlim() == (-0.1, 0.1) and ax.get_ylim() == (-0.3, 0.3)
    (cells,) = meshes(ax)
    inside_x = np.sum((x0 >= -0.1) & (x0 <= 0.1))
    inside_y = np.sum((xd0 >= -0.3) & (xd0 <= 0.3))
    # The window's states and at most one beyond each edge: not the 161 x 161 plane.
    assert inside_y <= cells.get_array().shape[0] <= inside_y + 2
    assert inside_x <= cells.get_array().shape[1] <= inside_x + 2
    # The legend counts what is drawn, and says so.
    legend = legend_of(drawn[-1])
    assert legend.get_title().get_text() == WINDOW_COUNTS
    outcomes = [
        re.fullmatch(r"[A-Z_]+ \(([\d,]+) states?\)", t.get_text()) for t in legend.get_texts()
    ]
    assert sum(int(m.group(1).replace(",", "")) for m in outcomes if m) == cells.get_array().size

    assert plot(path, out, "--figure", "fig6", "--xlim", "-0.2:0", "--ylim", "0:1.5") == 0
    (ax,) = drawn[-1].axes
    assert ax.get_xlim() == (-0.2, 0.0) and ax.get_ylim() == (0.0, 1.5)
    assert all(m.get_array().size < 0.25 * x0.size * xd0.size for m in meshes(ax))
    # A window partly outside the grid zooms as asked; no window: the whole plane.
    assert plot(path, out, "--figure", "slice", "--xlim", "-1:0") == 0
    assert drawn[-1].axes[0].get_xlim() == (-1.0, 0.0)
    assert plot(path, out, "--figure", "fig6") == 0
    assert drawn[-1].axes[0].get_xlim() == (x0[0], x0[-1])
    assert legend_of(drawn[-1]).get_title().get_text() == ""


@pytest.mark.parametrize(
    ("extra", "expected"),
    [
        (["--xlim", "0.1:-0.1"], "--xlim '0.1:-0.1': the window is empty"),
        (["--ylim", "1:1"], "--ylim '1:1': the window is empty"),
        (["--xlim", "-0.1"], "--xlim '-0.1': expected two numbers A:B"),
        (["--xlim", "a:b"], "--xlim 'a:b': expected two numbers A:B"),
        (["--xlim", "0:inf"], "--xlim '0:inf': both numbers must be finite"),
        (["--xlim", "0.6:2"], "--xlim 0.6:2: outside the x0 grid [-0.5, 0.5] m"),
        (["--ylim=-9:-2"], "--ylim -9:-2: outside the xd0 grid [-1.5, 1.5] m/s"),
        (["--size", "4"], "--size '4': expected two numbers A:B"),
        (["--size", "4:-3"], "--size '4:-3': width and height [in] must be > 0"),
        (["--dpi", "0"], "--dpi '0': must be >= 1"),
        (["--dpi", "7.5"], "--dpi '7.5': expected a whole number"),
        (["--size", "100:100", "--dpi", "600"], "would be 60,000 x 60,000 pixels"),
    ],
)
def test_a_bad_window_size_or_dpi_is_refused_in_one_line(path, tmp_path, capsys, extra, expected):
    out = tmp_path / "refused.png"
    assert plot(path, out, "--figure", "slice", *extra) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and expected in err, err
    assert not out.exists()


def test_size_and_dpi_set_the_png_pixels(path, tmp_path):
    out = tmp_path / "small.png"
    assert plot(path, out, "--figure", "fig6", "--size", "4:3", "--dpi", "80") == 0
    assert matplotlib.image.imread(out).shape[:2] == (3 * 80, 4 * 80)
    assert plot(path, out, "--figure", "slice", "--dpi", "40") == 0  # the figure's own size
    assert matplotlib.image.imread(out).shape[:2] == (round(6.2 * 40), round(7.5 * 40))
    assert plot(path, out, "--figure", "fig6") == 0  # as before: 8.6 x 6.6 in at 150 dpi
    assert matplotlib.image.imread(out).shape[:2] == (990, 1290)


def test_library_takes_the_same_view(path, tmp_path):
    result = vhip_jax.read_result_file(path)
    out = tmp_path / "api.png"
    roa_figures.plot_result(result, "slice", out, xlim=(0.0, 0.3), size=(5, 4), dpi=50)
    assert matplotlib.image.imread(out).shape[:2] == (200, 250)
    with pytest.raises(WindowOutsideGridError, match="xlim"):
        roa_figures.plot_result(result, "fig6", out, xlim=(2.0, 3.0))
    with pytest.raises(vhip_jax.UsageError, match="empty"):
        View(ylim=(1.0, 0.0))
    with pytest.raises(vhip_jax.UsageError, match="must be two numbers > 0"):
        View(size=(0, 3))


def test_show_simulated_is_a_density_where_dots_would_merge(path, tmp_path, drawn):
    result = vhip_jax.read_result_file(path)
    simulated = result.controller("lip").simulated[:, 0, :, 0]
    count = int(simulated.sum())
    assert 0 < count < simulated.size  # boundary-adaptive: some states inferred
    out = tmp_path / "density.png"
    assert plot(path, out, "--figure", "slice", "--show-simulated") == 0
    fig = drawn[-1]
    labels = [t.get_text() for t in legend_of(fig).get_texts()]
    assert f"integrated states: {count:,} of {simulated.size:,}" in labels[-1]
    assert "shown as density" in labels[-1]
    ax = fig.axes[0]
    assert not [line for line in ax.get_lines() if line.get_marker() == "o"]
    # The shade: the integrated share of each bin [%], which adds up to the count.
    density = [m for m in meshes(ax) if m.cmap is slice_figure.DENSITY_COLORMAP]
    (shade,) = density
    assert shade.norm.vmax == 100.0
    (bar,) = [a for a in fig.axes if a is not ax]
    assert "integrated share of each bin" in bar.get_xlabel() + bar.get_ylabel()
    share = np.ma.filled(shade.get_array(), 0.0)
    assert 0 < share.max() <= 100.0
    # Zoomed in, the cells are large on screen: a dot each, counted in the window.
    args = ["--figure", "slice", "--show-simulated", "--xlim", "-0.05:0.05", "--ylim", "-0.15:0.15"]
    assert plot(path, out, *args) == 0
    ax = drawn[-1].axes[0]
    (dots,) = [line for line in ax.get_lines() if line.get_marker() == "o"]
    x0, xd0 = result.grid.axes["x0"], result.grid.axes["xd0"]
    window = np.ix_(np.abs(x0) <= 0.05 + 1e-9, np.abs(xd0) <= 0.15 + 1e-9)
    assert len(dots.get_xdata()) >= int(simulated[window].sum())
    assert np.all(np.abs(dots.get_xdata()) <= 0.05 + x0[1] - x0[0])


@pytest.mark.parametrize("size", [[], ["--size", "4:3"]])
@pytest.mark.parametrize("figure", [["fig6"], ["slice", "--show-simulated"]])
def test_titles_and_legends_fit_the_figure(path, tmp_path, drawn, figure, size):
    assert plot(path, tmp_path / "t.png", "--figure", *figure, *size) == 0
    assert_inside(drawn[-1])


def test_a_long_title_wraps_outside_mathtext_and_brackets_then_shrinks():
    fig = Figure(figsize=(4, 3), dpi=100, layout="constrained")
    ax = fig.subplots()
    words = ", ".join(f"$z_{{{i}}}$ = {i} m, foot [-0.1, 0.{i}] m" for i in range(12))
    ax.set_title(words)
    fig.suptitle("x" * 80)  # one word: it can only shrink
    style.fit_titles(fig)
    assert_inside(fig)
    lines = ax.get_title().split("\n")
    assert len(lines) > 1 and ax.get_title().replace("\n", " ") == words
    assert all(line.count("$") % 2 == 0 and line.count("[") == line.count("]") for line in lines)
    assert fig.texts[0].get_fontsize() < 12
