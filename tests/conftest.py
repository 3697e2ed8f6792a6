import os

import numpy as np
import pytest

import vhip_jax  # noqa: F401  (turns on float64)

# The CLI's on-disk compilation cache stays out of the tests (and out of the home folder);
# tests/test_cli.py turns it on where it is the subject.
os.environ.setdefault("VHIP_JAX_COMPILE_CACHE", "off")

G = 9.8  # [m/s^2]
Z_FINAL = 1.0  # [m]


@pytest.fixture
def rng():
    return np.random.default_rng(20161115)
