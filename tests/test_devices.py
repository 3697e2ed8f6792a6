"""One XLA device per core: set through XLA_FLAGS before JAX starts, and only then."""

import os
import subprocess
import sys

import pytest

from vhip_jax.solve.devices import DEVICE_COUNT_FLAG, cpu_cores, use_one_device_per_core


def test_a_new_process_gets_one_device_per_core_without_importing_jax():
    code = (
        "import sys\n"
        "from vhip_jax.solve.devices import use_one_device_per_core\n"
        "count = use_one_device_per_core()\n"
        "assert 'jax' not in sys.modules, 'the device set-up imported JAX'\n"
        "import jax\n"
        "assert jax.local_device_count() == count, (jax.devices(), count)\n"
        "print(count)\n"
    )
    env = {"PATH": "/usr/bin:/bin", "JAX_PLATFORMS": "cpu"}
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    assert int(done.stdout) == cpu_cores()


def test_a_device_count_the_user_chose_wins(monkeypatch):
    monkeypatch.setenv("XLA_FLAGS", f"--{DEVICE_COUNT_FLAG}=3")
    assert use_one_device_per_core() is None  # and no warning (an error in the tests)


def test_after_jax_started_it_says_so_and_leaves_the_flags(monkeypatch):
    monkeypatch.setenv("XLA_FLAGS", "--xla_cpu_enable_fast_math=false")
    # conftest.py started JAX's backend before any test
    with pytest.warns(RuntimeWarning, match="after JAX started its backend"):
        assert use_one_device_per_core() is None
    assert os.environ["XLA_FLAGS"] == "--xla_cpu_enable_fast_math=false"
