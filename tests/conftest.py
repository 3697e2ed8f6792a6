import numpy as np
import pytest

import vhip_jax  # noqa: F401  (turns on float64)

G = 9.8  # [m/s^2]
Z_FINAL = 1.0  # [m]


@pytest.fixture
def rng():
    return np.random.default_rng(20161115)
