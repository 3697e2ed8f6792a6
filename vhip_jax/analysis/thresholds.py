"""Empirical RoA boundaries: bisection on simulated outcomes along xd0 rays.

By the dilation property the balanced set on the ray ``xd0 = a0 x0`` (``a0 < 0``, fixed
``x0, z0, zd0``) is one interval ``a0 <= a0*``, so ``a0*`` can be found by bisection on
the outcome of simulations, vectorized over many rays at once (one batch per iteration).
"""

from typing import NamedTuple

import numpy as np

from vhip_jax.core.outcomes import Outcome
from vhip_jax.solve.dispatch import simulate_states
from vhip_jax.solve.settings import SolverSettings
from vhip_jax.controllers.plugins import as_controller


class RayThresholds(NamedTuple):
    """Result of :func:`empirical_ratio_threshold` (arrays, one entry per ray).

    Attributes:
        ratio: bisected ``a0* = xd0* / x0`` [1/s] (NaN where the bracket was invalid).
        xd0: ``a0* x0`` [m/s].
        width: final bracket width in ``a0`` [1/s].
        bracket_ok: the slow end was not balanced and the fast end was.
        slow_balanced, fast_balanced: the outcome at each end of the starting bracket,
            which says why a bracket was invalid (:func:`bracket_problem`).
        slow_xd0, fast_xd0: those ends as ``xd0`` [m/s].
    """

    ratio: np.ndarray
    xd0: np.ndarray
    width: np.ndarray
    bracket_ok: np.ndarray
    slow_balanced: np.ndarray
    fast_balanced: np.ndarray
    slow_xd0: np.ndarray
    fast_xd0: np.ndarray


def bracket_problem(slow_balanced: bool, fast_balanced: bool, slow_xd0, fast_xd0) -> str | None:
    """Why a ray's starting bracket holds no boundary, in words (None where it does)."""
    slow, fast = f"xd0 = {slow_xd0:.4g} m/s", f"xd0 = {fast_xd0:.4g} m/s"
    if slow_balanced and not fast_balanced:
        return (
            f"balanced at the slow end ({slow}) but not at the fast end ({fast}): the balanced "
            "states of this ray are not one interval (the dilation property does not hold)"
        )
    if slow_balanced:
        return (
            f"balanced at both ends ({slow} and {fast}): the boundary lies nearer xd0 = 0 "
            "than the bracket reaches"
        )
    if not fast_balanced:
        return (
            f"balanced at neither end ({slow} nor {fast}): no state of this ray within the "
            "bracket balances"
        )
    return None


def _balanced(controller, x0, z0, a0, zd0, g, z_final, allow_pulling, settings):
    states = np.stack([x0, z0, a0 * x0, zd0], axis=1)
    result = simulate_states(
        states, g, z_final, controller=controller, allow_pulling=allow_pulling, settings=settings
    )
    return result["outcome"] == Outcome.BALANCED


def empirical_ratio_threshold(
    controller,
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
    """Bisect ``a0*`` on every ray ``(x0, z0, zd0)`` by simulating ``controller``.

    Args:
        controller: a :class:`vhip_jax.Controller`, built-in name or plug-in path.
        x0, z0, zd0: ray definitions [m, m, m/s], broadcast together (``x0 != 0``).
        g, z_final: model [m/s^2, m].
        iterations: bisection steps in ``log(-a0)``; 40 gives ~1e-11 relative width.
        slow, fast: bracket ``-a0`` in units of ``sqrt(g / z0)``.
    """
    controller = as_controller(controller)
    x0, z0, zd0 = (np.asarray(v, float) for v in np.broadcast_arrays(x0, z0, zd0))
    shape = x0.shape
    x0, z0, zd0 = x0.ravel(), z0.ravel(), zd0.ravel()
    scale = np.sqrt(g / z0)
    low = np.log(slow * scale)  # log(-a0), not balanced
    high = np.log(fast * scale)  # balanced

    def balanced(log_speed):
        return _balanced(
            controller, x0, z0, -np.exp(log_speed), zd0, g, z_final, allow_pulling, settings
        )

    slow_balanced, fast_balanced = balanced(low), balanced(high)
    bracket_ok = ~slow_balanced & fast_balanced
    slow_xd0, fast_xd0 = -np.exp(low) * x0, -np.exp(high) * x0
    for _ in range(iterations):
        mid = 0.5 * (low + high)
        inside = balanced(mid)
        high = np.where(inside, mid, high)
        low = np.where(inside, low, mid)
    ratio = np.where(bracket_ok, -np.exp(0.5 * (low + high)), np.nan)
    width = np.exp(high) - np.exp(low)
    return RayThresholds(
        ratio.reshape(shape),
        (ratio * x0).reshape(shape),
        width.reshape(shape),
        bracket_ok.reshape(shape),
        slow_balanced.reshape(shape),
        fast_balanced.reshape(shape),
        slow_xd0.reshape(shape),
        fast_xd0.reshape(shape),
    )


def threshold_table(
    controller,
    x0,
    z0,
    zd0,
    g: float,
    z_final: float,
    *,
    allow_pulling: bool = False,
    settings: SolverSettings = SolverSettings(),
    iterations: int = 40,
) -> list[dict]:
    """The simulated boundary ``xd0*`` of every ray of the grid ``x0 x z0 x zd0`` beside
    the closed-form one (``vhip-roa threshold``).

    Returns one dict per ray: ``x0``, ``z0``, ``zd0``, ``xd0_simulated`` (None where the
    bracket failed, ``no_bracket`` then saying why, else None), ``xd0_closed_form`` and
    ``closed_form`` (None without a closed-form ratio threshold), ``relative_error`` and
    ``slope_simulated`` (``a0* / sqrt(g / z0)``, None without a bracket).
    """
    from vhip_jax.analysis.comparison import closed_form_threshold_xd0
    from vhip_jax.closed_forms import get_closed_form

    controller = as_controller(controller)
    x0, z0, zd0 = (np.ravel(v) for v in np.meshgrid(x0, z0, zd0, indexing="ij"))
    found = empirical_ratio_threshold(
        controller,
        x0,
        z0,
        zd0,
        g,
        z_final,
        allow_pulling=allow_pulling,
        settings=settings,
        iterations=iterations,
    )
    name = controller.closed_form_for(allow_pulling)
    form = get_closed_form(name) if name is not None else None
    closed = closed_form_threshold_xd0(form, x0, z0, zd0, g, z_final) if form else None
    rows = []
    for i in range(len(x0)):
        simulated = None if np.isnan(found.xd0[i]) else float(found.xd0[i])
        reference = None if closed is None else float(closed[i])
        error = None
        if simulated is not None and reference is not None:
            error = abs(simulated - reference) / abs(reference)
        rows.append(
            {
                "x0": float(x0[i]),
                "z0": float(z0[i]),
                "zd0": float(zd0[i]),
                "xd0_simulated": simulated,
                "no_bracket": bracket_problem(
                    bool(found.slow_balanced[i]),
                    bool(found.fast_balanced[i]),
                    float(found.slow_xd0[i]),
                    float(found.fast_xd0[i]),
                ),
                "xd0_closed_form": reference,
                "closed_form": form.name if closed is not None else None,
                "relative_error": error,
                "slope_simulated": (
                    None if simulated is None else float(found.ratio[i] / np.sqrt(g / z0[i]))
                ),
            }
        )
    return rows
