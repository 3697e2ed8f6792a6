"""``vhip-roa plot`` and ``vhip-roa plot-trajectory``: figures are drawn, errors are clear."""

import matplotlib.image
import numpy as np
import pytest

import vhip_jax
from helpers import G, small_config
from vhip_jax.cli import main
from vhip_jax.cli.types import parse_fix
from vhip_jax.plotting.trajectory_figures import densify

GRID = {"x0": (-0.4, 0.4, 9), "z0": (0.8, 1.2, 3), "xd0": (-1.5, 1.5, 11)}
SOLVER = {"chunk_size": 128}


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
    with pytest.raises(vhip_jax.UsageError, match="--axes applies to --figure slice only"):
        plot_result(result, "fig6", tmp_path / "fig6.png", axes=("x0", "xd0"))
    assert not (tmp_path / "fig6.png").exists()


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
