"""Empirical RoA boundaries: bisection on simulated outcomes along xd0 rays.

By the dilation property the balanced set on the ray ``xd0 = a0 x0`` (``a0 < 0``, fixed
``x0, z0, zd0``) is one interval ``a0 <= a0*``, so ``a0*`` can be found by bisection on
the outcome of simulations, vectorized over many rays at once (one batch per iteration).
"""

from typing import NamedTuple

import numpy as np

from vhip_jax.outcomes import Outcome
from vhip_jax.batch_runner import simulate_states
from vhip_jax.simulation import SolverSettings


class RayThresholds(NamedTuple):
    """Result of :func:`empirical_ratio_threshold` (arrays, one entry per ray).

    Attributes:
        ratio: bisected ``a0* = xd0* / x0`` [1/s] (NaN where the bracket was invalid).
        xd0: ``a0* x0`` [m/s].
        width: final bracket width in ``a0`` [1/s].
        bracket_ok: the slow end was not balanced and the fast end was.
    """

    ratio: np.ndarray
    xd0: np.ndarray
    width: np.ndarray
    bracket_ok: np.ndarray


def _balanced(controller_name, x0, z0, a0, zd0, g, z_final, allow_pulling, settings):
    states = np.stack([x0, z0, a0 * x0, zd0], axis=1)
    result = simulate_states(
        states, g, z_final, controller_name=controller_name, allow_pulling=allow_pulling,
        settings=settings,
    )
    return np.asarray(result.outcome) == Outcome.BALANCED


def empirical_ratio_threshold(
    controller_name: str,
    x0,
    z0,
    zd0,
    g: float,
    z_final: float,
    *,
    allow_pulling: bool = False,
    settings: SolverSettings = SolverSettings(),
    iterations: int = 40,
    slow: float = 0.05,
    fast: float = 50.0,
) -> RayThresholds:
    """Bisect ``a0*`` on every ray ``(x0, z0, zd0)`` by simulating ``controller_name``.

    Args:
        x0, z0, zd0: ray definitions [m, m, m/s], broadcast together (``x0 != 0``).
        g, z_final: model [m/s^2, m].
        iterations: bisection steps in ``log(-a0)``; 40 gives ~1e-11 relative width.
        slow, fast: bracket ``-a0`` in units of ``sqrt(g / z0)``.
    """
    x0, z0, zd0 = (np.asarray(v, float) for v in np.broadcast_arrays(x0, z0, zd0))
    shape = x0.shape
    x0, z0, zd0 = x0.ravel(), z0.ravel(), zd0.ravel()
    scale = np.sqrt(g / z0)
    low = np.log(slow * scale)  # log(-a0), not balanced
    high = np.log(fast * scale)  # balanced

    def balanced(log_speed):
        return _balanced(controller_name, x0, z0, -np.exp(log_speed), zd0, g, z_final,
                         allow_pulling, settings)

    bracket_ok = ~balanced(low) & balanced(high)
    for _ in range(iterations):
        mid = 0.5 * (low + high)
        inside = balanced(mid)
        high = np.where(inside, mid, high)
        low = np.where(inside, low, mid)
    ratio = np.where(bracket_ok, -np.exp(0.5 * (low + high)), np.nan)
    width = np.exp(high) - np.exp(low)
    return RayThresholds(
        ratio.reshape(shape), (ratio * x0).reshape(shape), width.reshape(shape),
        bracket_ok.reshape(shape),
    )
