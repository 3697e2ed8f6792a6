"""Interrupted sweeps resume to the same file; results do not depend on chunking or devices."""

import shutil

import h5py
import numpy as np
import pytest

import vhip_jax
from helpers import kill_sweep_when, small_config, sweep_on_two_devices
from vhip_jax.core.outcomes import NOT_COMPUTED
from vhip_jax.sweep.journal import journal_dir
from vhip_jax.sweep.output_lock import is_same_file, lock_path, output_lock

ResultFileError = vhip_jax.ResultFileError
GRID = {
    "x0": (-0.5, 0.5, 16),
    "z0": (0.9, 1.1, 2),
    "xd0": (-1.5, 1.5, 24),
    "zd0": (-0.2, 0.2, 2),
}


def config(chunk=96, grid=None):
    return small_config(
        ["clipped", "orbital_energy"],
        grid={**GRID, **(grid or {})},
        solver={"chunk_size": chunk},
    )


def assert_same_results(a, b):
    ra, rb = vhip_jax.read_result_file(a), vhip_jax.read_result_file(b)
    assert list(ra.controllers) == list(rb.controllers)
    for controller in ra.controllers:
        for field in vhip_jax.RESULT_FIELDS:
            np.testing.assert_array_equal(
                ra.controllers[controller][field.name],
                rb.controllers[controller][field.name],
                err_msg=f"{controller}/{field.name}",
            )
    assert set(ra.closed_form) == set(rb.closed_form)
    for name, values in ra.closed_form.items():
        np.testing.assert_array_equal(values, rb.closed_form[name])


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    path = tmp_path_factory.mktemp("reference") / "reference.h5"
    vhip_jax.run_sweep(config(), path, progress=False)
    return path


def done_chunks(path):
    journal = journal_dir(path)
    return len(list(journal.glob("*.npz"))) if journal.exists() else 0


def test_sigkill_midway_then_resume_equals_uninterrupted(tmp_path, reference):
    config_path = tmp_path / "sweep.toml"
    config_path.write_text(config().text)
    out = tmp_path / "killed.h5"
    kill_sweep_when(config_path, out, lambda: done_chunks(out) >= 3)
    done_before = done_chunks(out)
    total = 2 * config().grid.num_chunks(96)
    print(f"killed after {done_before} of {total} chunks")
    assert 3 <= done_before < total
    try:  # a file killed mid-write may be unreadable; the journal is what resume needs
        with h5py.File(out, "r") as f:
            assert not f.attrs["complete"]
    except OSError:
        pass
    vhip_jax.run_sweep(config(), out, resume=True, progress=False)
    assert vhip_jax.read_result_file(out).complete
    assert not journal_dir(out).exists()
    assert_same_results(reference, out)


def test_resume_refuses_another_config(tmp_path):
    out = tmp_path / "a.h5"
    vhip_jax.run_sweep(config(), out, progress=False)
    other = config(grid={"xd0": (-1.5, 1.5, 25)})
    with pytest.raises(ResultFileError, match=r"different config: \[grid\] xd0.num: 24 -> 25;"):
        vhip_jax.run_sweep(other, out, resume=True, progress=False)


def test_results_do_not_depend_on_the_chunk_size(tmp_path, reference):
    out = tmp_path / "chunks.h5"
    vhip_jax.run_sweep(config(chunk=250), out, progress=False)
    assert_same_results(reference, out)


def test_results_do_not_depend_on_the_number_of_devices(tmp_path, reference):
    out = tmp_path / "two_devices.h5"
    config_path = tmp_path / "sweep.toml"
    config_path.write_text(config().text)
    sweep_on_two_devices(config_path, out)
    assert_same_results(reference, out)


class InterruptAfter:
    """An executor that computes ``count`` chunks, then behaves as if Ctrl-C was pressed."""

    kind = vhip_jax.LocalExecutor.kind  # the same numbers as a local sweep

    def __init__(self, count):
        self.inner, self.count = vhip_jax.LocalExecutor(), count

    def run(self, config_text, tasks):
        for i, item in enumerate(self.inner.run(config_text, tasks)):
            if i == self.count:
                raise KeyboardInterrupt
            yield item


def test_resume_from_a_result_file_without_journal_keeps_its_chunks(tmp_path, reference):
    out = tmp_path / "copied.h5"
    with pytest.raises(KeyboardInterrupt):
        vhip_jax.run_sweep(config(), out, progress=False, executor=InterruptAfter(5))
    # The states not computed yet read as the fill values (outcome NOT_COMPUTED, NaN).
    partial = vhip_jax.read_result_file(out)
    assert not partial.complete
    chunk_size = config().chunk_size
    computed = {name: data.computed.sum() for name, data in partial.controllers.items()}
    assert computed == {"clipped": 5 * chunk_size, "orbital_energy": 0}
    for data in partial.controllers.values():
        missing = ~data.computed
        assert np.all(data["outcome"][missing] == NOT_COMPUTED)
        for field in vhip_jax.RESULT_FIELDS:
            expected = np.full(missing.sum(), field.fill, field.dtype)
            np.testing.assert_array_equal(data[field.name][missing], expected, field.name)
    counts = vhip_jax.compare_result(partial)["controllers"]["orbital_energy"]["outcome_counts"]
    assert counts["NOT_COMPUTED"] == partial.grid.size
    # The file travels without its journal (copied elsewhere, say) ...
    shutil.rmtree(journal_dir(out))
    # ... is resumed, interrupted again, and resumed from the journal this time.
    with pytest.raises(KeyboardInterrupt):
        vhip_jax.run_sweep(config(), out, resume=True, progress=False, executor=InterruptAfter(2))
    assert len(list(journal_dir(out).glob("*.npz"))) == 5 + 2
    vhip_jax.run_sweep(config(), out, resume=True, progress=False)
    assert_same_results(reference, out)


def test_a_second_sweep_on_the_same_output_is_refused_while_the_first_runs(tmp_path):
    out = tmp_path / "busy.h5"
    with output_lock(out):  # what a running sweep holds
        with pytest.raises(ResultFileError, match="another sweep .* is writing"):
            vhip_jax.run_sweep(config(), out, progress=False)
        with pytest.raises(ResultFileError, match="another sweep"):
            vhip_jax.run_sweep(config(), out, force=True, progress=False)
    assert not out.exists()  # the refused sweeps touched nothing
    vhip_jax.run_sweep(config(), out, progress=False)  # free again
    assert vhip_jax.read_result_file(out).complete
    assert not lock_path(out).exists() and not journal_dir(out).exists()
    with pytest.raises(ResultFileError, match="exists"):
        vhip_jax.run_sweep(config(), out, progress=False)
    assert not lock_path(out).exists()


def test_a_lock_file_removed_by_the_sweep_before_is_not_trusted(tmp_path):
    import fcntl

    out = tmp_path / "race.h5"
    with output_lock(out) as remove_lock_file:
        late = open(lock_path(out), "a+")  # a second sweep opens the file ...
        remove_lock_file()  # ... which the first removes as it completes
    fcntl.flock(late.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)  # ... and then gets the lock
    assert not is_same_file(late, lock_path(out))  # the lock it holds guards nothing
    late.close()
    with output_lock(out) as remove_lock_file:  # a fresh lock file is made and held
        assert lock_path(out).exists()
        remove_lock_file()
