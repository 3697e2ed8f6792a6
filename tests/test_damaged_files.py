"""A truncated result file fails every reader at once, in one line naming the file.

Every case runs in one subprocess with a time limit, so that a reader that hangs fails the
test instead of hanging the suite.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np

import vhip_jax
from helpers import config_text
from vhip_jax.sweep.output_lock import output_lock
from vhip_jax.sweep.result_layout import FORMAT_VERSION
from vhip_jax.sweep.result_reader import open_for_reading
from vhip_jax.sweep.run import SweepRun, run_or_reuse

ROOT = Path(__file__).resolve().parents[1]
#: A lip-only Fig 6 slice of 71 x 71 states: a file over 100 KB [bytes], swept in seconds.
GRID = {"x0": (-0.5, 0.5, 71), "xd0": (-1.5, 1.5, 71)}
#: Each call on a damaged file ends within this [s].
LIMIT_S = 10.0

READERS = r"""
import contextlib, io, json, sys, time
import vhip_jax
from vhip_jax.cli import main

cases = json.loads(sys.argv[1])
report = []
for path in cases:
    commands = (
        ["info", path],
        ["compare", path],
        ["plot", path, "--figure", "fig6", "-o", path + ".png"],
        ["plot", path, "--figure", "slice", "-o", path + ".slice.png"],
    )
    for command in commands:
        errors = io.StringIO()
        start = time.monotonic()
        with contextlib.redirect_stderr(errors), contextlib.redirect_stdout(io.StringIO()):
            code = main(command)
        report.append([command, code, errors.getvalue(), time.monotonic() - start])
    for name in ("read_result_file", "open_result"):
        start = time.monotonic()
        try:
            result = getattr(vhip_jax, name)(path)
            if name == "read_result_file":
                result.controller("lip")["outcome"]
            outcome = "returned"
        except vhip_jax.ResultFileError as error:
            outcome = f"{type(error).__name__}: {error}"
        report.append([[name, path], None, outcome, time.monotonic() - start])
print(json.dumps(report))
"""


def test_readers_fail_fast_on_truncated_files(tmp_path):
    whole = tmp_path / "whole.h5"
    vhip_jax.run_sweep(
        vhip_jax.parse_config(config_text(["lip"], grid=GRID)), whole, progress=False
    )
    data = whole.read_bytes()
    assert len(data) > 110_000, f"the file is {len(data)} bytes: too small for the cases"
    cases = []
    for size in (1_000, 3_000, 20_000, 100_000, len(data) // 2, len(data) * 9 // 10):
        damaged = tmp_path / f"cut_{size}.h5"
        damaged.write_bytes(data[:size])
        cases.append(str(damaged))
    run = subprocess.run(
        [sys.executable, "-c", READERS, json.dumps(cases)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert run.returncode == 0, run.stderr
    report = json.loads(run.stdout.splitlines()[-1])
    assert len(report) == 6 * len(cases)
    for command, code, words, seconds in report:
        path = command[1]
        assert seconds < LIMIT_S, f"{command} took {seconds:.1f} s"
        if code is None:  # a library call
            assert words.startswith("DamagedResultFile: "), (command, words)
        else:
            assert code == 2, (command, code, words)
            assert len(words.strip().splitlines()) == 1, (command, words)
        assert repr(path) in words and "truncated at" in words, (command, words)
    # The whole file still reads, plainly (no sweep holds it).
    with open_for_reading(whole) as f:
        assert not f.swmr_mode
    assert vhip_jax.read_result_file(whole).controller("lip")["outcome"].size == 71 * 71


def test_a_file_that_is_not_hdf5_is_named(tmp_path):
    path = tmp_path / "notes.h5"
    path.write_text("not a result")
    try:
        vhip_jax.read_result_file(path)
    except vhip_jax.DamagedResultFile as error:
        assert repr(str(path)) in str(error) and "not an HDF5 file" in str(error)
    else:
        raise AssertionError("a text file read as a result file")


def test_a_held_file_that_cannot_be_read_says_busy_not_damaged(tmp_path):
    # A running sweep may be reopening its file at the instant a reader looks: the reader
    # says so and that a second read will do, instead of calling the file damaged.
    path = tmp_path / "held.h5"
    with h5py.File(path, "w", libver="latest") as f:
        f["x0"] = np.zeros(10_000)
    path.write_bytes(path.read_bytes()[:5_000])  # shorter than its end of file
    with output_lock(path):
        try:
            vhip_jax.read_result_file(path)
        except vhip_jax.ResultFileBusy as error:
            assert f"(process {os.getpid()})" in str(error), error
            assert "read it again in a moment" in str(error), error
        else:
            raise AssertionError("a held, unreadable file read as whole")
    try:
        vhip_jax.read_result_file(path)
    except vhip_jax.ResultFileBusy:
        raise AssertionError("a file no sweep holds was called busy") from None
    except vhip_jax.DamagedResultFile:
        pass


def test_a_damaged_cached_sweep_is_swept_again_and_said_so(tmp_path):
    # paper and report keep their sweeps as a cache (run_or_reuse): a cut-off file in it is
    # computed anew, with the damage in the words they print, instead of failing them.
    config = vhip_jax.parse_config(config_text(["lip"], grid={"x0": (-0.5, 0.5, 9)}))
    path = tmp_path / "cache.h5"
    assert run_or_reuse(config, path, progress=False).how == "computed"
    assert run_or_reuse(config, path, progress=False) == SweepRun(path, "reused")
    whole = vhip_jax.read_result_file(path).controller("lip")["outcome"]
    path.write_bytes(path.read_bytes()[:3_000])
    done = run_or_reuse(config, path, progress=False)
    assert done.how == "computed" and done.damage.startswith("truncated at 3,000 of"), done
    assert "the file found there was damaged: truncated at 3,000" in done.describe()
    again = vhip_jax.read_result_file(path)
    assert again.complete
    np.testing.assert_array_equal(again.controller("lip")["outcome"], whole)


def test_a_file_of_a_newer_format_is_refused_not_misread(tmp_path):
    path = tmp_path / "newer.h5"
    config = vhip_jax.parse_config(config_text(["lip"], grid={"x0": (-0.5, 0.5, 5)}))
    vhip_jax.run_sweep(config, path, progress=False)
    with h5py.File(path, "r+") as f:
        assert f.attrs["format_version"] == FORMAT_VERSION
        f.attrs["format_version"] = FORMAT_VERSION + 1
    try:
        vhip_jax.read_result_file(path)
    except vhip_jax.ResultFileError as error:
        words = str(error)
        assert "written by a newer file format" in words and "upgrade vhip_jax" in words
        assert f"version {FORMAT_VERSION + 1}" in words and "\n" not in words
    else:
        raise AssertionError("a file of a newer format was read")
