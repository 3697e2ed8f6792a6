"""The paper's closed forms on a point foot: (5) and (7), (15), (25) and their boundaries
as ratios ``a0* = xd0* / x0``.

Nothing here classifies a simulated state. All functions broadcast and accept NumPy
arrays. ``a0 = xd0 / x0`` [1/s], ``b0 = zd0 - a0 z0`` [m/s] as in (21).
"""

import math

import numpy as np

#: (26) steepest balancing ratio of the orbital energy controller at z0 = zf, zd0 = 0, in
#: units of sqrt(g / z0): a0 <= -sqrt((5 + sqrt(15)) / 10) ~ -0.94197.
SLOPE_ORBITAL_ENERGY_26 = -math.sqrt((5 + math.sqrt(15)) / 10)
#: (27) necessary condition (7) at zd0 = 0, in units of sqrt(g / z0): a0 < -1/sqrt(2).
SLOPE_NECESSARY_27 = -1 / math.sqrt(2)
#: (15) the LIP's capture-point line, in units of sqrt(g / z0).
SLOPE_CAPTURE_POINT_15 = -1.0
#: [m] a start this close to the CoP is above it (as ``[balance] foot_distance``).
FOOT_ROUNDING = 1e-12


def zcrit(x, z, xd, zd, g):
    """(7) height [m] at which the ballistic trajectory (6) from the state reaches x = 0."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return z - zd * x / xd - g * x**2 / (2 * xd**2)


def necessary_condition(x, z, xd, zd, g):
    """(5) and (7): ``x xd < 0`` and ``zcrit > 0``. Exactly the clipped controller's region."""
    with np.errstate(invalid="ignore"):
        return (x * xd < 0) & (zcrit(x, z, xd, zd, g) > 0)


def orbital_energy_condition(x0, z0, xd0, zd0, g, z_final):
    """(25): ``a0 < 0`` and ``7 g + 20 a0 b0 + sqrt(9 g^2 + 120 a0^2 g zf) <= 0``.

    The region of attraction of the orbital energy controller (20) under unilateral
    contact (it fails as soon as it would need ``u < 0``).
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        a0 = xd0 / x0
        b0 = zd0 - a0 * z0
        lhs = 7 * g + 20 * a0 * b0 + np.sqrt(9 * g**2 + 120 * a0**2 * g * z_final)
        return (a0 < 0) & (lhs <= 0)


def capture_point_offset(x0, z0, xd0, g):
    """(15) ``x0 + sqrt(z0 / g) xd0`` [m]: zero on the LIP's balancing line (NaN for z0 < 0)."""
    with np.errstate(invalid="ignore"):
        return x0 + np.sqrt(z0 / g) * xd0


def necessary_ratio_threshold(z0, zd0, g):
    """Boundary of (7) as a ratio ``a0* = xd0* / x0`` [1/s] (negative): (7) holds iff
    ``a0 < a0*``. From ``z0 w^2 + zd0 w - g / 2 = 0`` with ``w = -a0``; needs ``z0 > 0``."""
    return -(np.sqrt(zd0**2 + 2 * g * z0) - zd0) / (2 * z0)


def orbital_energy_ratio_threshold(z0, zd0, g, z_final, iterations=200):
    """Boundary of (25) as a ratio ``a0* = xd0* / x0`` [1/s], by bisection on (25).

    By the dilation property (proved for ``z0 > 0``) (25) holds for every ``a0 <= a0*``
    and for no ``a0`` in ``(a0*, 0)``, so bisection in ``log(-a0)`` is exact to round-off.
    """
    z0, zd0, g, z_final = np.broadcast_arrays(
        *(np.asarray(v, float) for v in (z0, zd0, g, z_final))
    )

    def holds(a0):
        return orbital_energy_condition(np.ones_like(a0), z0, a0, zd0, g, z_final)

    low, high = np.full(z0.shape, -30.0), np.full(z0.shape, 30.0)  # log(-a0)
    for _ in range(iterations):
        mid = 0.5 * (low + high)
        inside = holds(-np.exp(mid))
        high = np.where(inside, mid, high)
        low = np.where(inside, low, mid)
    return -np.exp(high)


def cop_shift_equivalent(x0, slope):
    """Centre-of-pressure shift [m] that gives the LIP the same lower limit on ``xd0``.

    A LIP whose CoP moves by ``d`` balances at ``xd0 = -(x0 - d) sqrt(g / z0)``; equating
    with ``xd0 = slope x0 sqrt(g / z0)`` gives ``|d| = |x0| (1 + slope)``
    (2.3 cm for (26) and 11.7 cm for (27) at ``x0 = -0.4 m``).
    """
    return abs(x0) * (1 + slope)
