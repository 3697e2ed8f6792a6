import os

import numpy as np
import pytest

import vhip_jax.float64  # noqa: F401  (JAX in float64 before any test builds an array)

import jax

# The CLI's on-disk compilation cache stays out of the tests (and out of the home folder);
# tests/test_cli.py turns it on where it is the subject.
os.environ.setdefault("VHIP_JAX_COMPILE_CACHE", "off")

# JAX's backend starts here, before any test: the CLI's main() asks for one CPU device per
# core (XLA_FLAGS) when it is the first to start it, which made the test process's device
# count depend on which test ran first (and so on pytest-xdist's scheduling). It is one
# CPU device now, whatever the order; the device-count tests compare it with two in a
# subprocess.
jax.devices()


@pytest.fixture
def rng():
    return np.random.default_rng(20161115)


def _memory_maps() -> int:
    try:
        with open(f"/proc/{os.getpid()}/maps") as maps:
            return sum(1 for _ in maps)
    except OSError:
        return 0


@pytest.fixture(autouse=True)
def _few_compiled_programs():
    """Drop JAX's compiled programs when the session maps many memory regions: each
    compiled program maps hundreds, and past Linux's vm.max_map_count (65,530) the next
    compile crashes the process."""
    yield
    if _memory_maps() > 30_000:
        import gc

        import jax

        jax.clear_caches()
        gc.collect()
