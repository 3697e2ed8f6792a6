"""A sweep whose writes fail ends with one line naming the file, keeps its journal, and
``--resume`` then completes it identically."""

import errno
import os
import subprocess
import sys
import uuid

import h5py
import numpy as np
import pytest

import vhip_jax
from helpers import LANES
from vhip_jax.cli import main
from vhip_jax.sweep import store as store_module
from vhip_jax.sweep.journal import Journal

CONFIG = (
    """
[model]
g = 9.8
z_final = 1.0

[controllers]
names = ["orbital_energy", "clipped"]

[grid]
x0  = { start = -0.5, stop = 0.5, num = 41 }
z0  = { value = 1.0 }
xd0 = { start = -1.5, stop = 1.5, num = 41 }
zd0 = { value = 0.0 }

[solver]
chunk_size = 512
"""
    + f"lanes_per_device = {LANES}\n"
)


def _fields(path):
    with h5py.File(path, "r") as f:
        assert f.attrs["complete"]
        return {
            (name, field.name): f[name][field.name][()]
            for name in ("orbital_energy", "clipped")
            for field in vhip_jax.RESULT_FIELDS
        }


def _assert_identical(path, reference):
    got, want = _fields(path), _fields(reference)
    for key, values in want.items():
        np.testing.assert_array_equal(got[key], values, err_msg=str(key))


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    path = tmp_path_factory.mktemp("reference") / "reference.h5"
    vhip_jax.run_sweep(vhip_jax.parse_config(CONFIG), path, progress=False)
    return path


def _fail_on_call(number, real, error):
    calls = {"count": 0}

    def failing(*args, **kwargs):
        calls["count"] += 1
        if calls["count"] == number:
            raise error
        return real(*args, **kwargs)

    return failing


def test_a_failed_hdf5_write_is_one_error_and_resume_completes(tmp_path, monkeypatch, reference):
    config = vhip_jax.parse_config(CONFIG)
    path = tmp_path / "out.h5"
    full = OSError(errno.ENOSPC, "No space left on device")
    # The 20th range written: past the closed forms, inside the controllers' chunks.
    monkeypatch.setattr(
        store_module, "write_flat_range", _fail_on_call(20, store_module.write_flat_range, full)
    )
    with pytest.raises(vhip_jax.ResultFileError) as raised:
        vhip_jax.run_sweep(config, path, progress=False)
    message = str(raised.value)
    assert "\n" not in message
    assert str(path) in message and "No space left on device" in message
    assert "resume=True" in message and "--" not in message
    journal = Journal(path)
    assert journal.exists()
    recorded = sum(len(journal.chunks(name)) for name in ("orbital_energy", "clipped"))
    assert 0 < recorded < 2 * config.grid.num_chunks(config.chunk_size)

    monkeypatch.undo()
    vhip_jax.run_sweep(config, path, resume=True, progress=False)
    assert not journal.exists()
    _assert_identical(path, reference)


def test_a_failed_journal_write_is_one_error_and_resume_completes(tmp_path, monkeypatch, reference):
    config = vhip_jax.parse_config(CONFIG)
    path = tmp_path / "out.h5"
    denied = PermissionError(errno.EACCES, "Permission denied")
    monkeypatch.setattr(Journal, "record", _fail_on_call(3, Journal.record, denied))
    with pytest.raises(vhip_jax.ResultFileError) as raised:
        vhip_jax.run_sweep(config, path, progress=False)
    message = str(raised.value)
    assert "\n" not in message and "Permission denied" in message
    assert "journal" in message and "resume=True" in message
    assert len(Journal(path).chunks("orbital_energy")) == 2

    monkeypatch.undo()
    vhip_jax.run_sweep(config, path, resume=True, progress=False)
    _assert_identical(path, reference)


def test_too_little_space_is_refused_before_writing(tmp_path, monkeypatch):
    usage = store_module.shutil.disk_usage(tmp_path)
    monkeypatch.setattr(
        store_module.shutil, "disk_usage", lambda _: usage._replace(free=200 * 1024)
    )
    with pytest.raises(vhip_jax.ResultFileError, match="not enough free space .*Nothing was"):
        vhip_jax.run_sweep(vhip_jax.parse_config(CONFIG), tmp_path / "out.h5", progress=False)
    assert not any(tmp_path.iterdir())  # refused before its first chunk: nothing left


def _cli(*args, cwd):
    environment = {**os.environ, "VHIP_JAX_COMPILE_CACHE": "off"}
    command = [sys.executable, "-m", "vhip_jax", *args]
    return subprocess.run(command, capture_output=True, text=True, env=environment, cwd=cwd)


def test_an_output_that_cannot_be_created_is_one_line(tmp_path):
    config = tmp_path / "small.toml"
    config.write_text(CONFIG)
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    done = _cli("sweep", str(config), "-o", str(blocker / "out.h5"), "-q", cwd=tmp_path)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr
    assert str(blocker) in lines[0] and "cannot create" in lines[0]


@pytest.fixture
def small_disk(tmp_path):
    """A 1.3 MB tmpfs (needs root, as CI has); skipped where mounting is not allowed."""
    mount_point = tmp_path / f"disk-{uuid.uuid4().hex[:6]}"
    mount_point.mkdir()
    mounted = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=1300k", "tmpfs", str(mount_point)],
        capture_output=True,
    )
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {mounted.stderr.decode().strip()}")
    yield mount_point
    subprocess.run(["umount", "-l", str(mount_point)], check=False)


def test_a_full_disk_ends_in_one_line_and_resume_after_freeing_space(
    tmp_path, small_disk, reference
):
    config = tmp_path / "small.toml"
    config.write_text(CONFIG)
    output = small_disk / "out.h5"
    done = _cli("sweep", str(config), "-o", str(output), "-q", cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert str(output) in lines[0] and "--resume" in lines[0]
    assert Journal(output).exists() and Journal(output).chunks("orbital_energy")

    subprocess.run(["mount", "-o", "remount,size=8m", str(small_disk)], check=True)
    # The resume in this process: the reference's compiled programs, not a second
    # process's start and compiles (the failed write needed its own process).
    assert main(["sweep", str(config), "-o", str(output), "-q", "--resume"]) == 0
    _assert_identical(output, reference)
