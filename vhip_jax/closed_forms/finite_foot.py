"""Closed forms of a finite foot: the capture band, (25) about the constant CoP ``r*``, and
(25) at the best constant CoP over the foot, exactly.

The best constant CoP (``best_constant_cop``, "(25) union"): the union over the CoPs
``r`` [m] in the foot ``[-heel, toe]`` of (25) at the shifted state ``(x0 - r, z0, xd0, zd0)``
(the region of the orbital energy controller (20) about a CoP held still at ``r``), plus the
states at rest above a CoP in the foot. It contains ``orbital_energy_25_cop``, whose CoP is
one of these ``r``.

Exact, not a scan over ``r``. With ``t = -a = xd0 / (r - x0)`` [1/s] (``a < 0``: the CoP lies
ahead of the CoM, on the side it moves to), the left side of (25) divided by ``t`` is

    h(t) = 7 g / t - 20 zd0 - 20 z0 t + sqrt(9 g^2 / t^2 + 120 g zf),

of the sign of (25)'s left side. For ``g > 0``, ``zf > 0``:

- ``z0 >= 0``: every term of ``h`` decreases (strictly), so (25) holds exactly for ``t >= t*``
  (the dilation property) and the best CoP is the one nearest the CoM on the side it moves
  to: a foot edge, or, for a CoM above the foot, a CoP just ahead of it (``r -> x0``,
  ``t -> inf``), where ``h -> -inf`` for ``z0 > 0`` and ``h -> sqrt(120 g zf) - 20 zd0`` for
  ``z0 = 0`` (the limit is not reached: it must be < 0).
- ``z0 < 0`` (below the ground; for completeness): ``h`` is strictly convex, its minimum lies
  in ``[sqrt(0.35 g / -z0), sqrt(0.5 g / -z0)]`` (bisection on ``h'``), and (25) holds for some
  ``r`` iff it holds at that minimum clipped to the range of ``t`` the foot allows.

A CoM within ``FOOT_ROUNDING`` of a foot edge is on it, as in ``orbital_energy_25_cop`` and the
simulation's ``foot_distance``: no CoP lies beyond it. NumPy only; broadcasts.
"""

import numpy as np

from vhip_jax.closed_forms.point_foot import (
    FOOT_ROUNDING,
    capture_point_offset,
    orbital_energy_condition,
)


def capture_band(x0, z0, xd0, zd0, g, foot):
    """0-step capturability on a finite foot: ``-heel <= x0 + sqrt(z0 / g) xd0 <= toe`` at
    ``zd0 = 0`` (Koolen et al., IJRR 2012). The region of ``lip_capture``, whose CoP steers
    the capture point (``xi' = w0 (xi - r)``) and whose constant ``u = g / z0`` keeps the
    height only from ``zd0 = 0``."""
    xi0 = capture_point_offset(x0, z0, xd0, g)
    # Closed, to the grid's rounding: from a capture point on an edge, the CoP holds the
    # edge (xi' = 0) and the CoM comes to rest above it.
    heel, toe = foot.heel + FOOT_ROUNDING, foot.toe + FOOT_ROUNDING
    return (-heel <= xi0) & (xi0 <= toe) & (zd0 == 0)


def constant_cop_choice(x0, z0, xd0, g, heel, toe):
    """``r* = clip(x0 + sqrt(z0 / g) xd0, -heel, toe)`` [m]: the CoP ``orbital_energy_cop``
    holds still, the capture point where it lies in the foot."""
    return np.clip(capture_point_offset(x0, z0, xd0, g), -heel, toe)


def orbital_energy_cop_condition(x0, z0, xd0, zd0, g, z_final, foot):
    """(25) about the constant CoP ``r*`` (:func:`constant_cop_choice`): (25) at
    ``(x0 - r*, z0, xd0, zd0)``, plus the states already at rest above ``r*`` (``xd0 = 0``,
    ``zd0 = 0``, ``z0 = zf`` with ``x0`` in the foot). The region of ``orbital_energy_cop``."""
    r = constant_cop_choice(x0, z0, xd0, g, foot.heel, foot.toe)
    # A start above r* to the grid's rounding (x0 at a foot edge) is above it: there (20)
    # is undefined, as at x0 = 0 on a point foot (the simulation's foot_distance, 1e-12 m).
    lever = np.where(np.abs(x0 - r) <= FOOT_ROUNDING, 0.0, x0 - r)
    # At rest exactly above r*: the law holds it there (off by a rounding it is singular).
    at_rest = (x0 - r == 0) & (xd0 == 0) & (zd0 == 0) & (z0 == z_final)
    return orbital_energy_condition(lever, z0, xd0, zd0, g, z_final) | at_rest


#: Bisection steps for the minimum of h when z0 < 0 (its bracket spans a factor 1.2).
_BISECTION_STEPS = 60


def best_constant_cop_condition(x0, z0, xd0, zd0, g, z_final, foot):
    """(25) at the best constant CoP in the foot: the union over ``r`` in ``[-heel, toe]`` [m]
    of (25) at ``(x0 - r, z0, xd0, zd0)``, plus the states at rest above a CoP in the foot
    (``x0`` in the foot, ``xd0 = 0``, ``zd0 = 0``, ``z0 = zf``). Exact (module docstring).

    The most the orbital energy controller (20) reaches with any CoP held still; in the
    ``zd0 = 0`` plane with ``z0 >= 0.75 zf`` (the Fig 6 plane among them) it equals
    ``orbital_energy_25_cop``, off it it is larger. ``x0`` [m], ``z0`` [m], ``xd0`` [m/s],
    ``zd0`` [m/s], ``g`` [m/s^2] > 0, ``z_final`` [m] > 0,
    ``foot``: :class:`vhip_jax.core.foot.Foot`.
    Returns a boolean array of the broadcast shape.
    """
    x0, z0, xd0, zd0, g, z_final = np.broadcast_arrays(
        *(np.asarray(v, float) for v in (x0, z0, xd0, zd0, g, z_final))
    )
    heel, toe = float(foot.heel), float(foot.toe)
    x = np.where(np.abs(x0 + heel) <= FOOT_ROUNDING, -heel, x0)
    x = np.where(np.abs(x0 - toe) <= FOOT_ROUNDING, toe, x)
    forward = xd0 > 0
    # Some CoP in the foot lies ahead of the CoM (a < 0): the nearest gives the largest t.
    ahead = np.where(forward, x < toe, (xd0 < 0) & (x > -heel))
    near = np.where(forward, np.maximum(x, -heel), np.minimum(x, toe))  # [m]
    above = near == x  # the CoM is above the foot: r -> x0 gives t -> inf
    with np.errstate(invalid="ignore"):
        limit = (z0 > 0) | ((z0 == 0) & (20 * zd0 > np.sqrt(120 * g * z_final)))
    holds = np.where(above, limit, orbital_energy_condition(x - near, z0, xd0, zd0, g, z_final))
    low = ahead & (z0 < 0)
    if low.any():
        far = np.where(forward, toe, -heel)[low]  # [m]
        holds[low] |= _holds_below_ground(
            x[low], far, near[low], above[low], z0[low], xd0[low], zd0[low], g[low], z_final[low]
        )
    lever = np.abs(x0 - np.clip(x0, -heel, toe))  # [m] 0 above the foot
    at_rest = (lever <= FOOT_ROUNDING) & (xd0 == 0) & (zd0 == 0) & (z0 == z_final)
    return (ahead & holds) | at_rest


def _holds_below_ground(x, far, near, above, z0, xd0, zd0, g, z_final):
    """For ``z0 < 0``: (25) holds for some ``t`` in the foot's range ``[t_far, t_near]``
    [1/s] (``t_near = inf`` above the foot) iff it holds where the convex ``h`` is least."""
    with np.errstate(divide="ignore"):
        t_far = np.abs(xd0 / (far - x))
        t_near = np.where(above, np.inf, np.abs(xd0 / (near - x)))
    # h' = -7 g / t^2 + 20 |z0| - 9 g^2 / (t^3 sqrt(9 g^2 / t^2 + 120 g zf)) increases; it
    # is < 0 below sqrt(0.35 g / |z0|) and >= 0 from sqrt(0.5 g / |z0|).
    low, high = np.sqrt(0.35 * g / -z0), np.sqrt(0.5 * g / -z0)
    for _ in range(_BISECTION_STEPS):
        t = 0.5 * (low + high)
        slope = (
            -7 * g / t**2
            - 20 * z0
            - 9 * g**2 / (t**3 * np.sqrt(9 * g**2 / t**2 + 120 * g * z_final))
        )
        rising = slope >= 0
        high = np.where(rising, t, high)
        low = np.where(rising, low, t)
    best = np.clip(high, t_far, t_near)
    one = np.ones_like(best)
    return orbital_energy_condition(one, z0, -best, zd0, g, z_final) | orbital_energy_condition(
        x - far, z0, xd0, zd0, g, z_final
    )


def constant_cop_bound_condition(x0, z0, xd0, zd0, g, z_final, foot):
    """(7) at the best constant CoP in the foot, the outer bound of every law that holds its
    CoP still on a finite foot: the union over ``r`` in ``[-heel, toe]`` [m] of (5), (7) at
    the shifted state ``(x0 - r, z0, xd0, zd0)``, plus the states at rest in ``x`` above the
    foot with ``z0 > 0`` (a CoP held under the CoM leaves a vertical motion, which an
    unbounded ``u >= 0`` brings to rest at any height). (7) is necessary for any law with
    ``u >= 0`` about a CoP held still, so a constant-CoP law balances nothing outside it.

    Exact, not a scan over ``r``. With ``tau = (x0 - r) / -xd0 > 0`` [s] (the CoP ahead of
    the CoM, on the side it moves to), (7) at the shifted state reads
    ``q(tau) = z0 + zd0 tau - g tau^2 / 2 > 0``, concave in ``tau``, greatest at
    ``tau = zd0 / g``: (7) holds for some ``r`` iff it holds at that ``tau`` clipped to the
    foot's range of ``tau`` (from the CoP nearest the CoM ahead of it to the farthest edge;
    from ``0``, open, for a CoM above the foot, where it holds in the limit iff ``z0 > 0``).
    On a plane of one ``z0 > 0`` and ``zd0`` its boundary is two rays of (7)'s ratio
    ``a0*`` through the foot's edges, ``xd0 = a0* (x0 + heel)`` behind the heel and
    ``xd0 = a0* (x0 - toe)`` ahead of the toe, and the vertical lines above the edges.

    ``x0`` [m], ``z0`` [m], ``xd0`` [m/s], ``zd0`` [m/s], ``g`` [m/s^2] > 0, ``z_final`` [m]
    (unused: (7) does not depend on it), ``foot``: :class:`vhip_jax.core.foot.Foot`.
    Returns a boolean array of the broadcast shape.
    """
    x0, z0, xd0, zd0, g = np.broadcast_arrays(
        *(np.asarray(v, float) for v in (x0, z0, xd0, zd0, g))
    )
    heel, toe = float(foot.heel), float(foot.toe)
    x = np.where(np.abs(x0 + heel) <= FOOT_ROUNDING, -heel, x0)
    x = np.where(np.abs(x0 - toe) <= FOOT_ROUNDING, toe, x)
    forward = xd0 > 0
    ahead = np.where(forward, x < toe, (xd0 < 0) & (x > -heel))
    near = np.where(forward, np.maximum(x, -heel), np.minimum(x, toe))  # [m]
    far = np.where(forward, toe, -heel)  # [m]
    speed = np.abs(xd0)  # [m/s]
    with np.errstate(divide="ignore", invalid="ignore"):
        tau_near = np.abs(near - x) / speed  # [s] 0 above the foot
        tau_far = np.abs(far - x) / speed
        tau = np.clip(zd0 / g, tau_near, tau_far)
        q = z0 + zd0 * tau - 0.5 * g * tau**2  # [m] zcrit at the best CoP
    # At tau = 0 (above the foot, q decreasing) the bound is not reached: the limit z0 > 0.
    holds = np.where(tau > 0, q > 0, z0 > 0)
    above = np.abs(x0 - np.clip(x0, -heel, toe)) <= FOOT_ROUNDING
    vertical = above & (xd0 == 0) & (z0 > 0)
    return (ahead & holds) | vertical
