"""``vhip-roa plot`` and ``vhip-roa plot-trajectory``: figures are drawn, errors are clear."""

import argparse

import matplotlib.image
import numpy as np
import pytest
from matplotlib.collections import QuadMesh
from matplotlib.figure import Figure
from matplotlib.patches import Patch

import vhip_jax
from helpers import G, config_text, keep_drawn, small_config
from vhip_jax.analysis.disagreement_reasons import LABELS, UNEXPLAINED, disagreement_reasons
from vhip_jax.cli import main, plot_commands
from vhip_jax.cli.types import parse_fix
from vhip_jax.closed_forms import CLOSED_FORMS
from vhip_jax.controllers import display_name
from vhip_jax.core.grid_slice import FixedShownAxisError, UnfixedAxisError
from vhip_jax.core.outcomes import LIMIT_OUTCOMES
from vhip_jax.plotting import (
    closed_form_comparison,
    fig5_figure,
    fig6_figure,
    fig6_foot,
    foot_figure,
    limits_panels,
    roa_figures,
    slice_figure,
)
from vhip_jax.plotting.region_classes import draw_region_classes, region_classes
from vhip_jax.plotting.trajectory_figures import densify

GRID = {"x0": (-0.4, 0.4, 9), "z0": (0.8, 1.2, 3), "xd0": (-1.5, 1.5, 11)}
#: 256 states a chunk: the 297 states of GRID fill two chunks, as a real sweep fills many.
SOLVER = {"chunk_size": 256}


@pytest.fixture(scope="module")
def result_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("plot") / "small.h5"
    return vhip_jax.run_sweep(small_config(grid=GRID, solver=SOLVER), path, progress=False)


@pytest.fixture(scope="module")
def flat_result_path(tmp_path_factory):
    """A single z0 value (z_final) and a single zd0 value."""
    path = tmp_path_factory.mktemp("plot") / "flat.h5"
    config = small_config(["lip"], grid={**GRID, "z0": 1.0}, solver=SOLVER)
    return vhip_jax.run_sweep(config, path, progress=False)


@pytest.fixture(scope="module")
def limited_path(tmp_path_factory):
    """A Fig 6 plane swept under a leg-force maximum: the limits remove states from the
    closed forms of orbital_energy and clipped, and saturated (which saturates to it)
    fails inside its closed form without breaking a limit."""
    path = tmp_path_factory.mktemp("plot") / "limited.h5"
    config = small_config(
        ["orbital_energy", "clipped", "saturated"],
        grid={**GRID, "z0": 1.0},
        solver=SOLVER,
        limits="leg_force = { max = 2 }",
    )
    return vhip_jax.run_sweep(config, path, progress=False)


@pytest.fixture
def drawn(monkeypatch):
    """The figures the plotting functions draw, kept (drawn) as they are saved."""
    modules = (fig6_figure, fig6_foot, foot_figure, limits_panels, fig5_figure, slice_figure)
    return keep_drawn(monkeypatch, *modules, draw=True)


def legend_labels(fig) -> list:
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    return [text.get_text() for legend in legends for text in legend.get_texts()]


def plane(array):
    """The ``(x0, xd0)`` plane of a 4D array whose z0 and zd0 axes have one value."""
    assert array.shape[1] == 1 and array.shape[3] == 1
    return array[:, 0, :, 0]


def assert_drawn(path):
    """The image exists and is not blank."""
    assert path.stat().st_size > 1000
    image = matplotlib.image.imread(path)
    assert image.ndim == 3 and np.var(image[..., :3]) > 1e-3


@pytest.mark.parametrize(
    "extra",
    [
        ["--figure", "fig6"],
        ["--figure", "fig6", "--controller", "clipped", "--fix", "z0=0.8"],
        ["--figure", "fig5"],
        ["--figure", "fig5", "--controller", "orbital_energy"],
        ["--figure", "slice", "--controller", "orbital_energy"],
        ["--figure", "slice", "--axes", "x0,z0", "--fix", "xd0=0.6", "--fix", "zd0=0"],
        ["--figure", "slice", "--controller", "lip", "--fix", "z0=1.2"],
    ],
)
def test_plot_draws_each_figure(result_path, tmp_path, capsys, extra):
    out = tmp_path / "figure.png"
    assert main(["plot", str(result_path), "-o", str(out), *extra]) == 0
    assert str(out) in capsys.readouterr().out
    assert_drawn(out)


def test_plot_result_takes_parsed_values(result_path, tmp_path):
    from vhip_jax.plotting.roa_figures import plot_result

    result = vhip_jax.read_result_file(result_path)
    out = tmp_path / "slice.png"
    fixed = {"xd0": 0.6, "zd0": 0.0}
    assert plot_result(result, "slice", out, controller="clipped", fixed=fixed, axes=("x0", "z0"))
    assert_drawn(out)
    with pytest.raises(vhip_jax.UsageError, match="option axes applies to figure slice only"):
        plot_result(result, "fig6", tmp_path / "fig6.png", axes=("x0", "xd0"))
    assert not (tmp_path / "fig6.png").exists()


def test_library_errors_name_no_flags_and_the_command_line_words_them(
    result_path, tmp_path, capsys
):
    result = vhip_jax.read_result_file(result_path)
    out = tmp_path / "slice.png"
    # xd0 (11 values) is neither shown nor fixed, and x0 is shown and fixed.
    with pytest.raises(UnfixedAxisError) as unfixed:
        roa_figures.plot_result(result, "slice", out, axes=("x0", "z0"))
    with pytest.raises(FixedShownAxisError) as fixed:
        roa_figures.plot_result(result, "slice", out, fixed={"x0": 0.0})
    with pytest.raises(vhip_jax.UsageError) as family:
        roa_figures.draw_figure("foot", [result], out)
    for error in (unfixed, fixed, family):
        assert "--" not in str(error.value), str(error.value)
    assert (unfixed.value.axis, unfixed.value.count) == ("xd0", 11)
    assert "fixed={'xd0': VALUE}" in str(unfixed.value)
    assert not out.exists()
    for extra, message in (
        (["--axes", "x0,z0"], "xd0 has 11 values in "),
        (["--axes", "x0,z0"], ": choose one with --fix xd0=VALUE"),
        (["--fix", "x0=0"], "--fix x0: x0 is an axis of this figure, it cannot be fixed"),
    ):
        assert main(["plot", str(result_path), "--figure", "slice", "-o", str(out), *extra]) == 2
        assert message in capsys.readouterr().err
    argv = ["plot", str(result_path), "-o", str(out), "--figure"]
    assert main([*argv, "foot"]) == 2
    assert "--figure foot needs two or more result files (one per foot), got 1" in (
        capsys.readouterr().err
    )
    assert (
        main(["plot", str(result_path), str(result_path), "-o", str(out), "--figure", "fig6"]) == 2
    )
    assert "--figure fig6 draws one result file, got 2" in capsys.readouterr().err
    assert main([*argv, "fig5", "--axes", "x0,z0"]) == 2
    assert "--axes applies to --figure slice only, not fig5" in capsys.readouterr().err


def test_the_command_line_takes_its_figures_from_the_registry():
    commands = argparse.ArgumentParser().add_subparsers()
    plot_commands.add_commands(commands)
    (figure,) = [action for action in commands.choices["plot"]._actions if action.dest == "figure"]
    assert figure.choices == list(roa_figures.FIGURES)
    for kind in roa_figures.FIGURES.values():
        assert f"{kind.name}: {kind.description}" in figure.help
        assert kind.takes("controller")
    assert roa_figures.figures_taking("axes") == ["slice"]
    assert roa_figures.figures_taking("fixed") == ["fig6", "fig5", "slice"]
    assert [k.name for k in roa_figures.FIGURES.values() if k.family] == ["limits", "foot"]


def test_plot_writes_pdf(result_path, tmp_path):
    out = tmp_path / "figure.pdf"
    assert main(["plot", str(result_path), "--figure", "slice", "-o", str(out)]) == 0
    assert out.read_bytes().startswith(b"%PDF")


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--fix", "z0"], "expected AXIS=VALUE"),
        (["--fix", "y0=1"], "unknown axis 'y0'"),
        (["--fix", "z0=abc"], "is not a number"),
        (["--fix", "z0=5"], "outside the result's z0 grid"),
        (["--fix", "x0=0"], "is an axis of this figure"),
        (["--controller", "nobody"], "'nobody' is not in"),
        (["--axes", "x0"], "expected two different axes"),
    ],
)
def test_plot_refuses_bad_arguments(result_path, tmp_path, capsys, extra, message):
    out = tmp_path / "figure.png"
    assert main(["plot", str(result_path), "--figure", "slice", "-o", str(out), *extra]) == 2
    err = capsys.readouterr().err
    assert err.startswith("vhip-roa plot: error: ") and message in err
    assert not out.exists()


def test_plot_refuses_missing_file_and_bad_suffix(result_path, tmp_path, capsys):
    missing = tmp_path / "missing.h5"
    assert main(["plot", str(missing), "--figure", "fig6", "-o", str(tmp_path / "a.png")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["plot", str(result_path), "--figure", "fig6", "-o", str(tmp_path / "a.svg")]) == 2
    assert "must end in .png or .pdf" in capsys.readouterr().err


def test_unknown_figure_is_an_argparse_error(result_path, tmp_path):
    with pytest.raises(SystemExit) as exit_info:
        main(["plot", str(result_path), "--figure", "fig7", "-o", str(tmp_path / "a.png")])
    assert exit_info.value.code == 2


def test_figures_need_their_axes_to_vary(flat_result_path, tmp_path, capsys):
    out = tmp_path / "figure.png"
    assert main(["plot", str(flat_result_path), "--figure", "fig5", "-o", str(out)]) == 2
    assert "single z0 value" in capsys.readouterr().err
    argv = ["plot", str(flat_result_path), "--figure", "slice", "--axes", "x0,zd0", "-o", str(out)]
    assert main(argv) == 2
    assert "single zd0 value" in capsys.readouterr().err
    assert main(["plot", str(flat_result_path), "--figure", "fig6", "-o", str(out)]) == 0
    assert_drawn(out)


def test_plot_trajectory_draws_every_combination(tmp_path, capsys):
    out = tmp_path / "trajectories.png"
    argv = [
        "plot-trajectory",
        "--state",
        "-0.3,1,0.8,0",
        "--state",
        "0.2,1,-0.9,0",
        "--controller",
        "clipped",
        "--controller",
        "orbital_energy",
        "-o",
        str(out),
    ]
    assert main(argv) == 0
    assert str(out) in capsys.readouterr().out
    assert_drawn(out)
    assert matplotlib.image.imread(out).shape[0] > 4 * 300  # four rows


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--state", "-0.3,1,0.8", "--controller", "clipped"], "four finite numbers"),
        (["--state", "-0.3,1,0.8,0", "--controller", "nobody"], "unknown controller"),
        (["--state", "-0.3,0,0.8,0", "--controller", "clipped"], "z0 must be > 0"),
    ],
)
def test_plot_trajectory_refuses_bad_arguments(tmp_path, capsys, extra, message):
    assert main(["plot-trajectory", *extra, "-o", str(tmp_path / "t.png")]) == 2
    assert message in capsys.readouterr().err


def test_parse_fix():
    assert parse_fix(["z0=1.0", " zd0 = -0.5"]) == {"z0": 1.0, "zd0": -0.5}
    with pytest.raises(vhip_jax.UsageError, match="given twice"):
        parse_fix(["z0=1", "z0=2"])


def test_densify_is_exact_on_a_ballistic_phase():
    g = G
    t = np.array([0.0, 0.1, 0.3])
    x, z = -0.3 + 0.8 * t, 1.0 - 0.5 * g * t**2
    state = np.stack([x, z, np.full_like(t, 0.8), -g * t], axis=1)
    dense, force = densify(t, state, np.zeros_like(t), per_step=5)
    assert len(dense) == 11 and np.all(force == 0)
    time = (dense[:, 0] + 0.3) / 0.8
    np.testing.assert_allclose(dense[:, 1], 1.0 - 0.5 * g * time**2, atol=1e-12)


def filled_cells(fig) -> list:
    """Per filled mesh of the first axes: (RGBA of each cell, mask of the cells filled)."""
    meshes = [c for c in fig.axes[0].collections if isinstance(c, QuadMesh)]
    return [(m.get_facecolors(), m.get_facecolors()[:, 3] > 0) for m in meshes]


def test_fig6_regions_do_not_overlap_and_each_colour_is_in_the_legend(result_path, tmp_path, drawn):
    result = vhip_jax.read_result_file(result_path)
    roa_figures.plot_result(result, "fig6", tmp_path / "fig6.png")
    (fig,) = drawn
    meshes = filled_cells(fig)
    assert len(meshes) >= 2
    covered = np.sum([filled for _, filled in meshes], axis=0)
    assert covered.max() == 1  # no cell is painted twice: no blend of two colours
    legend = fig.legends[0]
    patch_colors = {
        tuple(np.round(h.get_facecolor(), 6)) for h in legend.legend_handles if isinstance(h, Patch)
    }
    for colors, filled in meshes:
        assert np.all(colors[filled, 3] == 1.0)  # opaque: what lies beneath never shows
        for color in np.unique(np.round(colors[filled], 6), axis=0):
            assert tuple(color) in patch_colors
    # The classes, counted from the file: the nested region and the rest of clipped's.
    k = int(np.argmin(np.abs(result.grid.axes["z0"] - result.z_final)))
    orbital = result.controller("orbital_energy")["balanced"][:, k, :, 0].astype(bool)
    clipped = result.controller("clipped")["balanced"][:, k, :, 0].astype(bool)
    labels = legend_labels(fig)
    # In words: the laws' display names, no registry key.
    both = "simulated: balanced by orbital energy and clipped orbital energy "
    both += f"({int((orbital & clipped).sum())} "
    only = "simulated: balanced by clipped orbital energy, not by orbital energy "
    only += f"({int((clipped & ~orbital).sum())} "
    assert any(label.startswith(both) for label in labels), labels
    assert any(label.startswith(only) for label in labels), labels
    assert covered.sum() == int((orbital | clipped).sum())
    assert not any("removed by the limits" in label for label in labels)
    assert "limits" not in fig.axes[0].get_title()
    assert "foot" not in fig.axes[0].get_title()  # a point foot: the paper's Fig 6
    assert not any("capture band" in label for label in labels)


def test_region_classes_have_distinct_colours_when_regions_do_not_nest(tmp_path):
    a = np.array([[1, 1, 0, 0]], bool)
    b = np.array([[0, 1, 1, 1]], bool)
    classes = region_classes({"a": a, "b": b})
    assert [members for members, _ in classes] == [("b",), ("a", "b"), ("a",)]
    assert [m.tolist() for _, m in classes] == [
        [[False, False, True, True]],
        [[False, True, False, False]],
        [[True, False, False, False]],
    ]
    ax = Figure().subplots()
    handles = draw_region_classes(ax, np.arange(1.0), np.arange(4.0), {"a": a, "b": b})
    colors = [tuple(h.get_facecolor()) for h in handles]
    assert len(set(colors)) == 3
    assert [h.get_label() for h in handles] == [
        "simulated: balanced by b, not by a (2 states)",
        "simulated: balanced by a and b (1 state)",
        "simulated: balanced by a, not by b (1 state)",
    ]


def test_fig6_under_limits_draws_what_the_limits_remove_as_a_class(limited_path, tmp_path, drawn):
    result = vhip_jax.read_result_file(limited_path)
    out = tmp_path / "limited.png"
    assert main(["plot", str(limited_path), "--figure", "fig6", "-o", str(out)]) == 0
    assert_drawn(out)
    (fig,) = drawn
    description = result.attrs["limits_description"]
    assert description != "none" and description in fig.get_suptitle()
    labels = legend_labels(fig)
    limit_codes = [int(o) for o in LIMIT_OUTCOMES]
    removed_total = unexplained_total = 0
    for name in result.controllers:
        data = result.controller(name)
        balanced = plane(data["balanced"]).astype(bool)
        closed = plane(result.closed_form[data.closed_form]).astype(bool)
        outcome = plane(data["outcome"])
        removed = closed & np.isin(outcome, limit_codes)
        # Crossed: the disagreements no reason explains (the removed ones have the limits).
        codes = plane(disagreement_reasons(result, name).grid())
        unexplained = codes == LABELS.index(UNEXPLAINED)
        assert not (unexplained & removed).any()
        removed_total += int(removed.sum())
        unexplained_total += int(unexplained.sum())
        words = display_name(name)
        assert f"{words}, simulated: balanced ({int(balanced.sum())} state" in " | ".join(labels)
        removed_labels = [t for t in labels if t.startswith(f"{words}: removed by the limits (")]
        assert len(removed_labels) == 1
        assert removed_labels[0].startswith(
            f"{words}: removed by the limits ({int(removed.sum())} "
        )
        equation = CLOSED_FORMS[data.closed_form].equation
        what = f"{words} vs {equation} disagree, unexplained: "
        assert [t for t in labels if t.startswith(what)] == [
            what + ("1 state" if unexplained.sum() == 1 else f"{int(unexplained.sum())} states")
        ]
    assert removed_total > 0 and unexplained_total > 0  # both classes are exercised
    # One panel per controller, each titled with it in words, in its own colour.
    assert [ax.get_title() for ax in fig.axes] == [display_name(n) for n in result.controllers]
    fills = [
        tuple(h.get_facecolor())
        for ax in fig.axes
        for h in ax.get_legend().legend_handles
        if isinstance(h, Patch) and "simulated: balanced" in h.get_label()
    ]
    assert len(fills) == 3 and len(set(fills)) == 3


def test_fig5_has_a_panel_of_z0_slices(result_path, tmp_path, drawn, monkeypatch):
    marked = []  # the disagreements of each z0 slice, by the function every figure uses

    def draw_disagreement(ax, *args, **kwargs):
        marked.append(closed_form_comparison.draw_disagreement(ax, *args, **kwargs))
        return marked[-1]

    monkeypatch.setattr(fig5_figure, "draw_disagreement", draw_disagreement)
    result = vhip_jax.read_result_file(result_path)
    roa_figures.plot_result(result, "fig5", tmp_path / "fig5.png", controller="clipped")
    (fig,) = drawn
    assert len(fig.axes) == 2
    three_d, plane_ax = fig.axes
    assert three_d.name == "3d" and plane_ax.name == "rectilinear"
    z0, x0, xd0 = (result.grid.axes[n] for n in ("z0", "x0", "xd0"))
    balanced = result.controller("clipped")["balanced"][:, :, :, 0].astype(bool)  # x0, z0, xd0
    closed = result.closed_form["necessary_7"][:, :, :, 0].astype(bool)
    labels = legend_labels(fig)
    solid = [line for line in plane_ax.get_lines() if line.get_marker() == "o"]
    dashed = [line for line in plane_ax.get_lines() if line.get_linestyle() == "--"]
    assert len(solid) == len(dashed) == len(z0) == 3  # this grid: every z0 value
    for k, (line, guide) in enumerate(zip(solid, dashed)):
        disagree = int((balanced[:, k] != closed[:, k]).sum())
        assert f"$z_0$ = {z0[k]:.3g} m ({disagree} state" in " | ".join(labels)
        assert marked[k] == disagree
        # The simulated boundary lies between a failing and a balanced grid value of xd0.
        for i, y in enumerate(line.get_ydata()):
            if not np.isfinite(y) or x0[i] == 0:
                continue
            inside = xd0 > y if x0[i] < 0 else xd0 < y
            assert balanced[i, k][inside][0 if x0[i] < 0 else -1]
            if y not in (xd0[0], xd0[-1]):
                assert not balanced[i, k][~inside][-1 if x0[i] < 0 else 0]
        # The closed form's boundary passes between its region and the rest.
        slope = guide.get_ydata()[-1] / guide.get_xdata()[-1]
        for i in np.nonzero(x0)[0]:
            np.testing.assert_array_equal(
                closed[i, k], xd0 > slope * x0[i] if x0[i] < 0 else xd0 < slope * x0[i]
            )


# --------------------------------------------------------------------------------------
# A finite foot

FOOT_CONTROLLERS = ("orbital_energy", "orbital_energy_cop", "lip_capture")
#: x0 in steps of 0.1 m off the foot edges (+-0.1, +-0.2 m): no state starts at an edge,
#: where rounding decides; xd0 = 0 is on the grid (states at rest above the foot).
FOOT_GRID = {"x0": (-0.45, 0.45, 10), "z0": 1.0, "xd0": (-1.5, 1.5, 11)}
#: Heel = toe [m] of each member of the foot family (0: a point foot, no foot attributes).
HALF_LENGTHS = (0.0, 0.1, 0.2)


def foot_config(half_length, controllers=FOOT_CONTROLLERS, **options):
    text = config_text(controllers, grid=FOOT_GRID, solver=SOLVER, **options)
    if half_length:
        foot = f"foot = {{ heel = {half_length!r}, toe = {half_length!r} }}\n"
        text = text.replace("[controllers]", foot + "[controllers]", 1)
    return vhip_jax.parse_config(text)


@pytest.fixture(scope="module")
def foot_family(tmp_path_factory):
    """One sweep of the Fig 6 plane per foot of ``HALF_LENGTHS``, by half-length."""
    folder = tmp_path_factory.mktemp("foot")
    return {
        h: vhip_jax.run_sweep(foot_config(h), folder / f"foot_{h}.h5", progress=False)
        for h in HALF_LENGTHS
    }


def plane_mesh(result):
    """``x0, xd0`` [m, m/s] over the plane of a file with one z0 and one zd0 value."""
    return np.meshgrid(result.grid.axes["x0"], result.grid.axes["xd0"], indexing="ij")


def band_by_hand(result, half_length):
    """The capture band at z0 = 1 m, zd0 = 0: -h <= x0 + xd0 / sqrt(g) <= h."""
    x0, xd0 = plane_mesh(result)
    xi = x0 + xd0 / np.sqrt(G)
    return (-half_length <= xi) & (xi <= half_length)


def orbital_energy_25_by_hand(result, half_length):
    """(25) at z0 = zf = 1 m, zd0 = 0, about the CoP r* = clip(capture point, foot), and the
    states at rest above r* (the paper's (25) for a point foot, half_length = 0)."""
    x0, xd0 = plane_mesh(result)
    lever = x0 - np.clip(x0 + xd0 / np.sqrt(G), -half_length, half_length)
    with np.errstate(divide="ignore", invalid="ignore"):
        a = xd0 / lever
        holds = (a < 0) & (7 * G - 20 * a**2 + np.sqrt(9 * G**2 + 120 * a**2 * G) <= 0)
    return holds | ((lever == 0) & (xd0 == 0))


def test_fig6_with_a_foot_draws_the_band_its_edges_the_shifted_region_and_the_foot(
    foot_family, tmp_path, drawn
):
    h = 0.1
    result = vhip_jax.read_result_file(foot_family[h])
    out = tmp_path / "foot_fig6.png"
    assert main(["plot", str(foot_family[h]), "--figure", "fig6", "-o", str(out)]) == 0
    assert_drawn(out)
    (fig,) = drawn
    ax = fig.axes[0]
    assert "foot [-0.1, 0.1] m" in ax.get_title() and "$z_f$ = 1 m" in ax.get_title()
    labels = legend_labels(fig)
    band = band_by_hand(result, h)
    shifted = orbital_energy_25_by_hand(result, h)
    point = orbital_energy_25_by_hand(result, 0.0)
    assert 0 < band.sum() < shifted.sum() and point.sum() > 0
    (band_label,) = [t for t in labels if t.startswith("capture band:")]
    assert f"$h$ = 0.1 m, $t$ = 0.1 m ({int(band.sum())} states)" in band_label
    shifted_words = "(25) shifted: orbital energy's region about the CoP $r^*$"
    assert f"{shifted_words} ({int(shifted.sum())} states)" in labels
    assert f"(25): orbital energy's region ({int(point.sum())} states)" in labels
    # The best constant CoP is (25) about r* on this plane (z0 = zf, zd0 = 0).
    union_words = "(25) union: orbital energy's region at the best constant CoP"
    assert f"{union_words} ({int(shifted.sum())} states)" in labels
    # The closed forms no drawn controller is compared with are left out.
    assert not any(t.startswith(("(5), (7):", "(15):")) for t in labels)
    # The band's edges: the capture point at the heel and at the toe.
    edges = [
        line
        for line in ax.get_lines()
        if line.get_linestyle() == "-." and len(line.get_xdata()) == len(result.grid.axes["x0"])
    ]
    capture_points = [line.get_xdata() + line.get_ydata() / np.sqrt(G) for line in edges]
    assert len(capture_points) == 2
    for edge, values in zip((-h, h), capture_points):
        np.testing.assert_allclose(values, edge, atol=1e-12)
    (foot,) = [line for line in ax.get_lines() if line.get_linewidth() == 5]
    assert list(foot.get_xdata()) == [-h, h] and list(foot.get_ydata()) == [0, 0]
    assert "the foot [-0.1, 0.1] m: the CoP's range, at rest above it" in labels
    # Every simulated region is drawn, each cell once, and each class is counted.
    balanced = {n: plane(result.controller(n)["balanced"]).astype(bool) for n in FOOT_CONTROLLERS}
    covered = np.sum([filled for _, filled in filled_cells(fig)], axis=0)
    assert covered.max() == 1
    assert covered.sum() == int(np.logical_or.reduce(list(balanced.values())).sum())
    everything = (
        balanced["orbital_energy"] & balanced["orbital_energy_cop"] & balanced["lip_capture"]
    )
    label = "simulated: balanced by orbital energy, orbital energy about r* and capture-point LIP"
    assert f"{label} ({int(everything.sum())} states)" in labels
    # Each controller against its closed form, by hand.
    for name, reference, form in (
        ("orbital_energy", point, "orbital_energy_25"),
        ("orbital_energy_cop", shifted, "orbital_energy_25_cop"),
        ("lip_capture", band, "capture_band"),
    ):
        count = int((balanced[name] != reference).sum())
        reasons = disagreement_reasons(result, name)
        assert reasons.explained + reasons.unexplained == count
        head = f"{display_name(name)} vs {CLOSED_FORMS[form].equation} disagree"
        what = f"{head}, unexplained: {reasons.unexplained} state"
        assert what in " | ".join(labels)


def test_fig6_with_a_foot_under_limits_names_the_foot(tmp_path, drawn):
    # orbital_energy under limits: the program limited_path's sweep compiled (a foot and
    # the limits' values are run-time numbers).
    config = foot_config(0.1, ["orbital_energy"], limits="friction = 0.2")
    path = vhip_jax.run_sweep(config, tmp_path / "limited_foot.h5", progress=False)
    roa_figures.plot_result(vhip_jax.read_result_file(path), "fig6", tmp_path / "f.png")
    (fig,) = drawn
    assert "mu = 0.2" in fig.get_suptitle() and "foot [-0.1, 0.1] m" in fig.get_suptitle()


def test_foot_family_figure_draws_shares_against_foot_length(foot_family, tmp_path, drawn):
    out = tmp_path / "foot.png"
    paths = [str(foot_family[h]) for h in (0.2, 0.0, 0.1)]  # sorted by the figure
    assert main(["plot", *paths, "--figure", "foot", "-o", str(out)]) == 0
    assert_drawn(out)
    (fig,) = drawn
    share, differences, plane_ax = fig.axes
    results = {h: vhip_jax.read_result_file(foot_family[h]) for h in HALF_LENGTHS}
    lengths = [200 * h for h in HALF_LENGTHS]  # heel + toe [cm]
    states = results[0.0].grid.size  # the plane: one z0 and one zd0 value

    def curve(ax, label):
        (line,) = [line for line in ax.get_lines() if line.get_label() == label]
        np.testing.assert_allclose(line.get_xdata(), lengths)
        return np.asarray(line.get_ydata())

    band = {h: band_by_hand(results[h], h) for h in HALF_LENGTHS}
    assert band[0.0].sum() == 0  # a point foot: foot length 0, no band
    np.testing.assert_allclose(
        curve(share, "capture band (closed form)"),
        [100 * band[h].sum() / states for h in HALF_LENGTHS],
    )
    for name in FOOT_CONTROLLERS:
        balanced = {h: plane(results[h].controller(name)["balanced"]) == 1 for h in HALF_LENGTHS}
        np.testing.assert_allclose(
            curve(share, display_name(name)),
            [100 * balanced[h].sum() / states for h in HALF_LENGTHS],
        )
        if name == "lip_capture":  # the band's own law: not beside itself
            assert not [t for t in legend_labels(fig) if t.startswith("capture-point LIP:")]
            continue
        added = [100 * (balanced[h] & ~band[h]).sum() / states for h in HALF_LENGTHS]
        lost = [100 * (band[h] & ~balanced[h]).sum() / states for h in HALF_LENGTHS]
        words = display_name(name)
        np.testing.assert_allclose(curve(differences, f"{words}: balanced outside the band"), added)
        np.testing.assert_allclose(curve(differences, f"{words}: band states not balanced"), lost)
    # The plane of the largest foot: orbital_energy_cop's sets beside the band.
    largest = results[0.2]
    balanced = plane(largest.controller("orbital_energy_cop")["balanced"]) == 1
    labels = [t.get_text() for t in plane_ax.get_legend().get_texts()]
    kept, outside = int((band[0.2] & balanced).sum()), int((balanced & ~band[0.2]).sum())
    law = "orbital energy about r*"
    assert f"band states {law} balances ({kept} states)" in labels
    assert f"added: {law} balances outside the band ({outside} states)" in labels
    lost = int((band[0.2] & ~balanced).sum())
    assert f"lost: band states {law} does not balance ({lost} state" in " ".join(labels)
    assert "foot [-0.2, 0.2] m" in plane_ax.get_title()
    assert kept > 0 and outside > 0


def test_foot_family_figure_refuses_what_is_not_one_family(foot_family, tmp_path, capsys):
    out = str(tmp_path / "foot.png")
    one, other = str(foot_family[0.1]), str(foot_family[0.2])
    moon = vhip_jax.run_sweep(
        foot_config(0.1, ["lip_capture"], g=1.62), tmp_path / "moon.h5", progress=False
    )
    for argv, message in (
        ([one], "two or more result files"),
        ([one, one], "every file has the same foot [-0.1, 0.1] m"),
        ([other, str(moon)], "differ in the foot only; these also differ in: g"),
        ([one, other, "--controller", "clipped"], "controller 'clipped' is not in"),
        ([one, other, "--fix", "z0=1"], "--fix does not apply to --figure foot"),
    ):
        assert main(["plot", *argv, "--figure", "foot", "-o", out]) == 2
        assert message in capsys.readouterr().err
