"""Figures drawn in a second process (``vhip_jax.workflows.figure_worker``): the same
files as drawn in this one, errors brought back, bad settings refused."""

import pytest

import vhip_jax
from helpers import small_config
from vhip_jax import cli
from vhip_jax.core.errors import OutputPathError, UsageError
from vhip_jax.solve.trajectory import simulate_runs
from vhip_jax.plotting.trajectory_figures import plot_trajectories
from vhip_jax.workflows import figure_worker
from vhip_jax.workflows.figure_worker import FigureWorker, ResultAt, draw_reading, draw_result

GRID = {"x0": (-0.4, 0.4, 7), "xd0": (-1.5, 1.5, 9)}


@pytest.fixture(scope="module")
def result_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("worker") / "small.h5"
    return vhip_jax.run_sweep(small_config(["lip"], grid=GRID), path, progress=False)


def test_figures_drawn_in_the_worker_are_the_files_drawn_here(result_path, tmp_path, monkeypatch):
    runs = simulate_runs(((-0.3, 1.0, 0.8, 0.0),), ["lip"], 9.8, 1.0, allow_pulling=False)
    drawn = {}
    for worker in ("0", "1"):
        monkeypatch.setenv("VHIP_JAX_FIGURE_WORKER", worker)
        folder = tmp_path / f"worker{worker}"
        with FigureWorker() as figures:
            assert (figures._pool is not None) == (worker == "1")
            figures.draw(draw_result, result_path, "fig6", folder / "fig6.png")
            figures.draw(plot_trajectories, runs, folder / "runs.png")
        drawn[worker] = {p.name: p.read_bytes() for p in folder.iterdir()}
    assert set(drawn["1"]) == {"fig6.png", "runs.png"}
    assert drawn["1"] == drawn["0"]


def test_a_figure_s_error_in_the_worker_comes_back(result_path, tmp_path, monkeypatch):
    monkeypatch.setenv("VHIP_JAX_FIGURE_WORKER", "1")
    with pytest.raises(UsageError, match="must end in .png or .pdf"):
        with FigureWorker() as figures:
            figures.draw(draw_result, result_path, "fig6", tmp_path / "fig6.svg")
    assert not (tmp_path / "fig6.svg").exists()


@pytest.mark.parametrize("setting, wanted", [("1", True), ("0", False), (None, False)])
def test_the_setting_chooses_the_worker(monkeypatch, setting, wanted):
    """Unset (a library caller, whose script a spawned process would import again): none."""
    if setting is None:
        monkeypatch.delenv("VHIP_JAX_FIGURE_WORKER", raising=False)
    else:
        monkeypatch.setenv("VHIP_JAX_FIGURE_WORKER", setting)
    assert figure_worker.worker_wanted() is wanted


def test_the_command_turns_the_worker_on_unless_told_otherwise(monkeypatch):
    monkeypatch.delenv("VHIP_JAX_FIGURE_WORKER", raising=False)
    monkeypatch.setattr(cli, "cpu_cores", lambda: 2)
    cli.use_figure_worker()
    assert figure_worker.worker_wanted()
    monkeypatch.setenv("VHIP_JAX_FIGURE_WORKER", "0")
    cli.use_figure_worker()
    assert not figure_worker.worker_wanted()
    monkeypatch.delenv("VHIP_JAX_FIGURE_WORKER")
    monkeypatch.setattr(cli, "cpu_cores", lambda: 1)
    cli.use_figure_worker()
    assert not figure_worker.worker_wanted()


def test_a_bad_setting_is_refused_in_one_line(monkeypatch):
    monkeypatch.setenv("VHIP_JAX_FIGURE_WORKER", "yes")
    with pytest.raises(UsageError, match=r"VHIP_JAX_FIGURE_WORKER='yes': give 1 .* or 0"):
        figure_worker.worker_wanted()


def test_draw_reading_reads_each_result_file_given_once_wherever_it_is(result_path):
    seen = []
    at = ResultAt(result_path)
    draw_reading(lambda *args, **kwargs: seen.append((args, kwargs)), [("ref", at)], at, n=3)
    (labelled, result), options = seen[0]
    assert labelled[0][0] == "ref" and labelled[0][1] is result
    assert list(result.controllers) == ["lip"] and options == {"n": 3}


def _fail_to_write(output):
    raise OutputPathError(output, "No space left on device")


def test_an_error_of_the_package_raised_in_the_worker_comes_back_as_itself(tmp_path, monkeypatch):
    """An error whose ``__init__`` takes other arguments than its message pickles whole:
    the command still says it in one line (not as a broken process pool)."""
    monkeypatch.setenv("VHIP_JAX_FIGURE_WORKER", "1")
    with pytest.raises(OutputPathError, match="No space left on device") as raised:
        with FigureWorker() as figures:
            figures.draw(_fail_to_write, tmp_path / "fig.png")
    assert raised.value.path == str(tmp_path / "fig.png")
