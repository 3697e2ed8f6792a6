"""Every command's faults in one line and exit 2, before it computes: outputs that cannot
be written (under a regular file, a folder given as a file, a file given as a folder, a
file system that takes no file), a full disk while saving, ``z0 <= 0``, a ray without a
bracket, a sweep refused before its first chunk (nothing left behind); and ``info``'s foot,
``--version``, and ``paper`` saying which sweeps it reused.

Everything runs in this process through :func:`vhip_jax.cli.main`; the one sweep is a
25-state ``lip`` file, and what a command would compute is replaced by a function that
fails the test, so that a check that comes too late shows.
"""

import errno

import pytest

import vhip_jax
from helpers import LANES
from vhip_jax.cli import main
from vhip_jax.core.errors import ConfigError
from vhip_jax.sweep import store as store_module
from vhip_jax.sweep.local_executor import LocalExecutor
from vhip_jax.sweep.output_lock import lock_path
from vhip_jax.sweep.journal import journal_dir
from vhip_jax.sweep.run import SweepRun, run_or_reuse

CONFIG = """
[model]
g = 9.8
z_final = 1.0
foot = {{ heel = 0.05, toe = 0.04 }}

[controllers]
names = ["lip"]

[grid]
x0  = {{ start = -0.5, stop = 0.5, num = {num} }}
z0  = {{ value = {z0} }}
xd0 = {{ start = -1.5, stop = 1.5, num = {num} }}
zd0 = {{ value = 0.0 }}

[solver]
lanes_per_device = {lanes}
"""


def config_text(num=5, z0=1.0):
    return CONFIG.format(num=num, z0=z0, lanes=LANES)


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """A swept 5 x 5 file and its config; the first run_or_reuse computes, the second
    reuses."""
    folder = tmp_path_factory.mktemp("swept")
    config_path = folder / "tiny.toml"
    config_path.write_text(config_text())
    config = vhip_jax.parse_config(config_text())
    first = run_or_reuse(config, folder / "tiny.h5", progress=False)
    second = run_or_reuse(config, folder / "tiny.h5", progress=False)
    assert (first.how, second.how) == ("computed", "reused")
    return config_path, first.path


def _never(*args, **kwargs):
    raise AssertionError("computed before the output was checked")


@pytest.fixture
def no_compute(monkeypatch):
    """Make every computation of the commands fail the test."""
    from vhip_jax.plotting import roa_figures
    from vhip_jax.solve import trajectory
    from vhip_jax.sweep import run
    from vhip_jax.workflows import paper, report

    for module, name in (
        (trajectory, "simulate_trajectory"),
        (trajectory, "simulate_runs"),
        (roa_figures, "draw_figure"),
        (run, "run_or_reuse"),
        (paper, "run_or_reuse"),
        (report, "run_or_reuse"),
        (LocalExecutor, "run"),
    ):
        monkeypatch.setattr(module, name, _never)


def _one_line_exit_2(capsys, argv):
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def _bad_outputs(tmp_path, suffix):
    """``(output, what its error names)``: under a regular file, a folder, /proc."""
    blocker = tmp_path / "somefile.txt"
    blocker.write_text("a file, not a folder")
    folder = tmp_path / f"folder{suffix}"
    folder.mkdir()
    return [
        (blocker / f"out{suffix}", "cannot create a folder below the file"),
        (folder, "is a folder"),
        (f"/proc/vhip_jax_test/out{suffix}", "no file can be created"),
    ]


def _commands(swept, output):
    config_path, result = swept
    return {
        "plot": ["plot", str(result), "--figure", "fig6", "-o", output],
        "plot slice": ["plot", str(result), "--figure", "slice", "-o", output],
        "plot-trajectory": [
            "plot-trajectory",
            "--state",
            "-0.3,1,0.8,0",
            "--controller",
            "lip",
            "-o",
            output,
        ],
        "simulate": ["simulate", "--x0", "-0.3", "--z0", "1", "--xd0", "0.8", "-o", output],
        "sweep": ["sweep", str(config_path), "-o", output, "-q", "--force"],
    }


@pytest.mark.parametrize("suffix", [".png", ".h5"])
def test_file_outputs_that_cannot_be_written_are_one_line_before_computing(
    tmp_path, capsys, swept, no_compute, suffix
):
    for output, named in _bad_outputs(tmp_path, suffix):
        for name, argv in _commands(swept, str(output)).items():
            if (suffix == ".png") != name.startswith("plot"):
                continue
            line = _one_line_exit_2(capsys, argv)
            assert str(output) in line and named in line, (name, line)


def test_folder_outputs_that_cannot_be_written_are_one_line_before_computing(
    tmp_path, capsys, swept, no_compute
):
    config_path, _ = swept
    blocker = tmp_path / "somefile.txt"
    blocker.write_text("a file, not a folder")
    for output, named in (
        (blocker, "it is a file, not a folder"),
        (blocker / "below", "cannot create a folder below the file"),
        ("/proc/vhip_jax_test", "no file can be created"),
    ):
        for argv in (
            ["paper", "-o", str(output), "-q"],
            ["report", str(config_path), "-o", str(output), "-q"],
        ):
            line = _one_line_exit_2(capsys, argv)
            assert str(output) in line and named in line, (argv, line)
    # The library refuses the same, for callers without the command line.
    from vhip_jax.workflows.paper import reproduce_paper
    from vhip_jax.workflows.report import write_report

    for call in (lambda: reproduce_paper(blocker), lambda: write_report([config_path], blocker)):
        with pytest.raises(vhip_jax.VhipError, match="is a file, not a folder"):
            call()


def test_a_full_disk_while_saving_a_figure_is_one_line(tmp_path, capsys, swept, monkeypatch):
    from matplotlib.figure import Figure

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(Figure, "savefig", full)
    output = tmp_path / "fig6.png"
    line = _one_line_exit_2(capsys, ["plot", str(swept[1]), "--figure", "fig6", "-o", str(output)])
    assert str(output) in line and "No space left on device" in line


def test_z0_at_or_below_the_ground_is_refused_in_one_line(capsys, no_compute):
    for z0 in (-1.0, 0.0):
        with pytest.raises(ConfigError) as raised:
            vhip_jax.parse_config(config_text(z0=z0))
        assert "\n" not in str(raised.value) and "z0 must be > 0" in str(raised.value)
    line = _one_line_exit_2(capsys, ["simulate", "--x0", "-0.3", "--z0", "-1", "--xd0", "0.8"])
    assert "--z0 -1" in line and "> 0" in line


def test_a_ray_without_a_bracket_says_why(capsys, monkeypatch):
    from vhip_jax.analysis import thresholds

    monkeypatch.setattr(thresholds, "_balanced", lambda controller, x0, *rest: x0 != x0)
    assert main(["threshold", "-c", "lip", "--iterations", "1"]) == 0
    out = capsys.readouterr().out
    assert "nan" not in out and "bracket?" not in out
    assert "no bracket at x0 = -0.4, z0 = 1, zd0 = 0: balanced at neither end" in out
    assert main(["threshold", "-c", "lip", "--iterations", "1", "--json"]) == 0
    assert '"no_bracket": "balanced at neither end' in capsys.readouterr().out


def test_a_sweep_refused_for_disk_space_leaves_nothing_behind(tmp_path, capsys, monkeypatch):
    """A 1e10-state grid, whose closed forms do not fit, is refused before it starts."""
    usage = store_module.shutil.disk_usage(tmp_path)
    monkeypatch.setattr(store_module.shutil, "disk_usage", lambda _: usage._replace(free=1 << 30))
    monkeypatch.setattr(LocalExecutor, "run", lambda *args: iter(_never, None))
    config = tmp_path / "huge.toml"
    config.write_text(config_text(num=100_000))
    output = tmp_path / "huge.h5"
    line = _one_line_exit_2(capsys, ["sweep", str(config), "-o", str(output), "-q"])
    assert "not enough free space" in line and "Nothing was kept" in line
    assert "--resume" not in line
    assert not output.exists() and not lock_path(output).exists()
    assert not journal_dir(output).exists()


def test_info_prints_the_foot(capsys, swept):
    assert main(["info", str(swept[1])]) == 0
    assert "foot: heel = 0.05 m, toe = 0.04 m (CoP r in [-0.05, 0.04] m)" in capsys.readouterr().out


def test_version(capsys):
    from vhip_jax.core.version import package_version

    with pytest.raises(SystemExit) as exited:
        main(["--version"])
    assert exited.value.code == 0
    assert capsys.readouterr().out.strip() == f"vhip-roa {package_version()}"


def test_paper_says_which_sweeps_it_reused(tmp_path, capsys, monkeypatch):
    from vhip_jax.workflows import paper

    done = {"fig6": "reused", "fig5": "computed", "limits": "resumed"}

    def reuse(config, path, progress=True):
        return SweepRun(path, done.get(path.stem, "computed"))

    class Stop(vhip_jax.VhipError):
        pass

    def stop(path):
        raise Stop("stopped after the sweeps")

    monkeypatch.setattr(paper, "run_or_reuse", reuse)
    monkeypatch.setattr(paper, "_figures_of", lambda name, path: {})  # no sweep's figures
    monkeypatch.setattr(paper, "read_result_file", stop)
    with pytest.raises(Stop):
        paper.reproduce_paper(tmp_path / "paper")
    out = capsys.readouterr().out
    assert "reused if already complete" not in out
    assert "configs/fig6.toml: reused (complete)" in out
    assert "configs/fig5.toml: computed" in out
    assert "configs/limits/realistic.toml: resumed" in out
    assert "configs/foot/hrp4.toml: computed" in out


def test_a_sweep_that_fails_before_its_first_chunk_leaves_nothing_behind(tmp_path, monkeypatch):
    """Its file made, its closed forms fail: the file, the journal and the lock go."""

    def fail(store):
        raise store.failed("writing the closed forms to", OSError(errno.EACCES, "Denied"))

    monkeypatch.setattr(store_module.ResultStore, "write_closed_forms", fail)
    monkeypatch.setattr(LocalExecutor, "run", lambda *args: iter(_never, None))
    output = tmp_path / "out.h5"
    with pytest.raises(vhip_jax.ResultFileError) as raised:
        vhip_jax.run_sweep(vhip_jax.parse_config(config_text()), output, progress=False)
    assert "Denied" in str(raised.value) and "Nothing was kept" in str(raised.value)
    assert "resume=True" not in str(raised.value)
    assert not any(tmp_path.iterdir())


def test_a_refused_sweep_keeps_what_another_left(tmp_path, monkeypatch):
    """An existing output refused (no force, no resume) keeps its file and its journal."""
    from vhip_jax.sweep.journal import Journal

    monkeypatch.setattr(LocalExecutor, "run", lambda *args: iter(_never, None))
    output = tmp_path / "out.h5"
    output.write_bytes(b"another sweep's file")
    Journal(output).start("another sweep's fingerprint")
    with pytest.raises(vhip_jax.ResultFileError, match="exists"):
        vhip_jax.run_sweep(vhip_jax.parse_config(config_text()), output, progress=False)
    assert output.read_bytes() == b"another sweep's file" and Journal(output).exists()
