"""Interrupted sweeps resume to the same file; results do not depend on chunking or devices."""

import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from vhip_jax.config import parse_config
from vhip_jax.errors import ResultFileError
from vhip_jax.journal import journal_dir
from vhip_jax.results_file import STATE_VARIABLES, read_result_file
from vhip_jax.sweep import run_sweep

CONFIG = """
[model]
g = 9.8
z_final = 1.0
[controllers]
names = ["clipped", "orbital_energy"]
[grid]
x0  = { start = -0.5, stop = 0.5, num = 16 }
z0  = { start = 0.9, stop = 1.1, num = 2 }
xd0 = { start = -1.5, stop = 1.5, num = 24 }
zd0 = { start = -0.2, stop = 0.2, num = 2 }
[solver]
chunk_size = {chunk}
batch_size = 64
"""


def config(chunk=96):
    return parse_config(CONFIG.replace("{chunk}", str(chunk)))


def assert_same_results(a, b):
    ra, rb = read_result_file(a), read_result_file(b)
    for controller in ra.controllers:
        for variable in STATE_VARIABLES:
            np.testing.assert_array_equal(
                ra.controllers[controller][variable],
                rb.controllers[controller][variable],
                err_msg=f"{controller}/{variable}",
            )
    for name, values in ra.closed_form.items():
        np.testing.assert_array_equal(values, rb.closed_form[name])


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    path = tmp_path_factory.mktemp("reference") / "reference.h5"
    run_sweep(config(), path, progress=False)
    return path


def _done_chunks(path):
    journal = journal_dir(path)
    return len(list(journal.glob("*.npz"))) if journal.exists() else 0


def test_sigkill_midway_then_resume_equals_uninterrupted(tmp_path, reference):
    config_path = tmp_path / "sweep.toml"
    config_path.write_text(config().text)
    out = tmp_path / "killed.h5"
    process = subprocess.Popen(
        [sys.executable, "-m", "vhip_jax", "sweep", str(config_path), "-o", str(out), "-q"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 240
    while _done_chunks(out) < 3 and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert process.poll() is None, "the sweep finished before it could be killed"
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    done_before = _done_chunks(out)
    total = 2 * config().grid.num_chunks(96)
    print(f"killed after {done_before} of {total} chunks")
    assert 3 <= done_before < total
    try:  # a file killed mid-write may be unreadable; the journal is what resume needs
        with h5py.File(out, "r") as f:
            assert not f.attrs["complete"]
    except OSError:
        pass
    run_sweep(config(), out, resume=True, progress=False)
    assert read_result_file(out).complete
    assert not journal_dir(out).exists()
    assert_same_results(reference, out)


def test_resume_refuses_another_config(tmp_path):
    out = tmp_path / "a.h5"
    run_sweep(config(), out, progress=False)
    other = parse_config(config().text.replace("num = 24", "num = 25"))
    with pytest.raises(ResultFileError, match="different config"):
        run_sweep(other, out, resume=True, progress=False)


def test_results_do_not_depend_on_the_chunk_size(tmp_path, reference):
    out = tmp_path / "chunks.h5"
    run_sweep(config(chunk=250), out, progress=False)
    assert_same_results(reference, out)


def test_results_do_not_depend_on_the_number_of_devices(tmp_path, reference):
    out = tmp_path / "two_devices.h5"
    config_path = tmp_path / "sweep.toml"
    config_path.write_text(config().text)
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=2")
    code = (
        "import jax, sys; assert jax.local_device_count() == 2, jax.devices();"
        "from vhip_jax.cli import main; sys.exit(main(sys.argv[1:]))"
    )
    subprocess.run(
        [sys.executable, "-c", code, "sweep", str(config_path), "-o", str(out), "-q"],
        check=True,
        env=env,
    )
    assert_same_results(reference, out)


class _InterruptAfter:
    """An executor that computes ``count`` chunks, then behaves as if Ctrl-C was pressed."""

    def __init__(self, count):
        from vhip_jax.sweep import LocalExecutor

        self.inner, self.count = LocalExecutor(), count

    def run(self, config_text, tasks):
        for i, item in enumerate(self.inner.run(config_text, tasks)):
            if i == self.count:
                raise KeyboardInterrupt
            yield item


def test_resume_from_a_result_file_without_journal_keeps_its_chunks(tmp_path, reference):
    out = tmp_path / "copied.h5"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(config(), out, progress=False, executor=_InterruptAfter(5))
    # The file travels without its journal (copied elsewhere, say) ...
    import shutil

    shutil.rmtree(journal_dir(out))
    # ... is resumed, interrupted again, and resumed from the journal this time.
    with pytest.raises(KeyboardInterrupt):
        run_sweep(config(), out, resume=True, progress=False, executor=_InterruptAfter(2))
    assert len(list(journal_dir(out).glob("*.npz"))) == 5 + 2
    run_sweep(config(), out, resume=True, progress=False)
    assert_same_results(reference, out)


def test_a_second_sweep_on_the_same_output_is_refused_while_the_first_runs(tmp_path):
    from vhip_jax.output_lock import lock_path, output_lock

    out = tmp_path / "busy.h5"
    with output_lock(out):  # what a running sweep holds
        with pytest.raises(ResultFileError, match="another sweep .* is writing"):
            run_sweep(config(), out, progress=False)
        with pytest.raises(ResultFileError, match="another sweep"):
            run_sweep(config(), out, force=True, progress=False)
    assert not out.exists()  # the refused sweeps touched nothing
    run_sweep(config(), out, progress=False)  # free again
    assert read_result_file(out).complete
    assert not lock_path(out).exists() and not journal_dir(out).exists()
    with pytest.raises(ResultFileError, match="exists"):
        run_sweep(config(), out, progress=False)
    assert not lock_path(out).exists()


def test_a_lock_file_removed_by_the_sweep_before_is_not_trusted(tmp_path):
    import fcntl

    from vhip_jax.output_lock import _same_file, lock_path, output_lock

    out = tmp_path / "race.h5"
    with output_lock(out) as remove_lock_file:
        late = open(lock_path(out), "a+")  # a second sweep opens the file ...
        remove_lock_file()  # ... which the first removes as it completes
    fcntl.flock(late.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)  # ... and then gets the lock
    assert not _same_file(late, lock_path(out))  # the lock it holds guards nothing
    late.close()
    with output_lock(out) as remove_lock_file:  # a fresh lock file is made and held
        assert lock_path(out).exists()
        remove_lock_file()
