import os

import numpy as np
import pytest

import vhip_jax.float64  # noqa: F401  (JAX in float64 before any test builds an array)

# The CLI's on-disk compilation cache stays out of the tests (and out of the home folder);
# tests/test_cli.py turns it on where it is the subject.
os.environ.setdefault("VHIP_JAX_COMPILE_CACHE", "off")


@pytest.fixture
def rng():
    return np.random.default_rng(20161115)
