"""Empirical RoA boundaries: bisection on simulated outcomes along xd0 rays.

By the dilation property the balanced set on the ray ``xd0 = a0 x0`` (``a0 < 0``, fixed
``x0, z0, zd0``) is one interval ``a0 <= a0*``, so ``a0*`` can be found by bisection on
the outcome of simulations, vectorized over many rays at once (one batch per iteration).

Under sampled control (``[controllers] rate``) the dilation argument fails at the fast end:
the law's input grows without bound along a ray and a held input loses those states, so a
ray's balanced set is an interval with two ends (``a_fast <= a0 <= a0*``) and the bracket of
the continuous case (balanced at ``fast``) fails (on every ray, for the shipped laws at 50 Hz
to 5 kHz: they balance up to ``-a0 ~ 1.2 .. 5.6 sqrt(g / z0)``). :func:`scan_rays` then finds, per
ray, a scanned speed inside the balanced set and the unbalanced one before it, and
``empirical_ratio_threshold(..., scan=N)`` bisects the lower end (the one the closed forms
predict) from there.
"""

from typing import NamedTuple

import numpy as np

from vhip_jax.core.defaults import LANES_PER_DEVICE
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
        scan: the :class:`RayScan` the bracket came from (``scan=N``), else None.
    """

    ratio: np.ndarray
    xd0: np.ndarray
    width: np.ndarray
    bracket_ok: np.ndarray
    slow_balanced: np.ndarray
    fast_balanced: np.ndarray
    slow_xd0: np.ndarray
    fast_xd0: np.ndarray
    scan: "RayScan | None" = None


class RayScan(NamedTuple):
    """Result of :func:`scan_rays` (per-ray arrays in the rays' shape).

    Attributes:
        speeds: the scanned ``-a0`` in units of ``sqrt(g / z0)``, ascending (1-D).
        balanced: the outcome at each ray and speed was BALANCED (rays' shape + speeds).
        slow, fast: the bracket of the lower end of the ray's slowest balanced run: the
            scanned speed before its first balanced one, and that one (units of
            ``sqrt(g / z0)``; NaN where there is none).
        found: the ray has that bracket (a balanced speed, and not the slowest scanned).
        fastest: the fastest balanced scanned speed (NaN where none balanced): the fast end
            of the balanced set to the scan's resolution.
    """

    speeds: np.ndarray
    balanced: np.ndarray
    slow: np.ndarray
    fast: np.ndarray
    found: np.ndarray
    fastest: np.ndarray


def scan_problem(scan: RayScan, index) -> str | None:
    """Why ray ``index`` of ``scan`` gives no bracket, in words (None where it does)."""
    balanced = scan.balanced[index]
    if not balanced.any():
        return "balanced at no scanned speed"
    if balanced[0]:
        return "balanced already at the slowest scanned speed (the lower end is slower)"
    return None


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


def _balanced(controller, x0, z0, a0, zd0, g, z_final, allow_pulling, settings, lanes):
    states = np.stack([x0, z0, a0 * x0, zd0], axis=1)
    result = simulate_states(
        states,
        g,
        z_final,
        controller=controller,
        allow_pulling=allow_pulling,
        settings=settings,
        lanes_per_device=lanes,
    )
    return result["outcome"] == Outcome.BALANCED


def _flat_rays(x0, z0, zd0):
    """``(shape, (x0, z0, zd0))``: the rays broadcast together, their shape, and each
    flattened (float)."""
    x0, z0, zd0 = (np.asarray(v, float) for v in np.broadcast_arrays(x0, z0, zd0))
    return x0.shape, (x0.ravel(), z0.ravel(), zd0.ravel())


def scan_rays(
    controller,
    x0,
    z0,
    zd0,
    g: float,
    z_final: float,
    *,
    allow_pulling: bool = False,
    settings: SolverSettings = SolverSettings(),
    slow: float = 0.05,
    fast: float = 50.0,
    points: int = 64,
    lanes_per_device: int = LANES_PER_DEVICE,
) -> RayScan:
    """Simulate every ray ``(x0, z0, zd0)`` at ``points`` speeds ``-a0`` spaced evenly in
    ``log(-a0)`` from ``slow`` to ``fast`` (units of ``sqrt(g / z0)``, ends included), in one
    batch, and bracket the lower end of each ray's slowest balanced run.

    A balanced run narrower than the spacing (``log(fast / slow) / (points - 1)``) can be
    missed; the bracket found is then that of a faster run, or none. ``lanes_per_device``:
    the lane program's (a sweep's, to share its compiled program).
    """
    controller = as_controller(controller)
    shape, (x0, z0, zd0) = _flat_rays(x0, z0, zd0)
    speeds = np.geomspace(slow, fast, points)
    rays, count = len(x0), len(speeds)
    a0 = -np.outer(np.sqrt(g / z0), speeds).ravel()
    balanced = _balanced(
        controller,
        np.repeat(x0, count),
        np.repeat(z0, count),
        a0,
        np.repeat(zd0, count),
        g,
        z_final,
        allow_pulling,
        settings,
        lanes_per_device,
    ).reshape(rays, count)
    first = np.argmax(balanced, axis=1)
    any_balanced = balanced.any(axis=1)
    found = any_balanced & (first > 0)
    slow_end = np.where(found, speeds[np.maximum(first - 1, 0)], np.nan)
    fast_end = np.where(found, speeds[first], np.nan)
    last = count - 1 - np.argmax(balanced[:, ::-1], axis=1)
    fastest = np.where(any_balanced, speeds[last], np.nan)
    return RayScan(
        speeds,
        balanced.reshape(shape + (count,)),
        slow_end.reshape(shape),
        fast_end.reshape(shape),
        found.reshape(shape),
        fastest.reshape(shape),
    )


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
    scan: int = 0,
    lanes_per_device: int = LANES_PER_DEVICE,
) -> RayThresholds:
    """Bisect ``a0*`` on every ray ``(x0, z0, zd0)`` by simulating ``controller``.

    Args:
        controller: a :class:`vhip_jax.Controller`, built-in name or plug-in path.
        x0, z0, zd0: ray definitions [m, m, m/s], broadcast together (``x0 != 0``).
        g, z_final: model [m/s^2, m].
        iterations: bisection steps in ``log(-a0)``; 40 gives ~1e-11 relative width.
        slow, fast: bracket ``-a0`` in units of ``sqrt(g / z0)``.
        scan: when > 0, the bracket is not ``(slow, fast)`` but, per ray, the one
            :func:`scan_rays` finds with ``scan`` points over it (for a balanced set with two
            ends, sampled control): the bisection gives the lower end. Its ends' outcomes
            are the scan's (not simulated again).
        lanes_per_device: the lane program's (a sweep's, to share its compiled program).

    Only the rays whose bracket holds are bisected (none: no bisection runs).
    """
    controller = as_controller(controller)
    shape, (x0, z0, zd0) = _flat_rays(x0, z0, zd0)
    scale = np.sqrt(g / z0)
    options = dict(
        allow_pulling=allow_pulling, settings=settings, lanes_per_device=lanes_per_device
    )
    scanned = None
    if scan > 0:
        scanned = scan_rays(
            controller, x0, z0, zd0, g, z_final, slow=slow, fast=fast, points=scan, **options
        )
        found = scanned.found
        ends = scanned.speeds[[0, -1]]
        low = np.log(np.where(found, scanned.slow, ends[0]) * scale)
        high = np.log(np.where(found, scanned.fast, ends[1]) * scale)
        slow_balanced = np.where(found, False, scanned.balanced[:, 0])
        fast_balanced = np.where(found, True, scanned.balanced[:, -1])
    else:
        low = np.log(slow * scale)  # log(-a0), not balanced
        high = np.log(fast * scale)  # balanced

    def balanced(log_speed, rays=slice(None)):
        return _balanced(
            controller,
            x0[rays],
            z0[rays],
            -np.exp(log_speed),
            zd0[rays],
            g,
            z_final,
            allow_pulling,
            settings,
            lanes_per_device,
        )

    if scanned is None:
        slow_balanced, fast_balanced = balanced(low), balanced(high)
    bracket_ok = ~slow_balanced & fast_balanced
    slow_xd0, fast_xd0 = -np.exp(low) * x0, -np.exp(high) * x0
    rays = slice(None) if bracket_ok.all() else np.flatnonzero(bracket_ok)
    for _ in range(iterations if bracket_ok.any() else 0):
        mid = 0.5 * (low[rays] + high[rays])
        inside = balanced(mid, rays)
        high[rays] = np.where(inside, mid, high[rays])
        low[rays] = np.where(inside, low[rays], mid)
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
        None if scanned is None else _reshaped(scanned, shape),
    )


def _reshaped(scan: RayScan, shape) -> RayScan:
    """``scan`` of flat rays with its per-ray arrays in the rays' ``shape``."""
    per_ray = {f: getattr(scan, f).reshape(shape) for f in ("slow", "fast", "found", "fastest")}
    return scan._replace(balanced=scan.balanced.reshape(shape + scan.speeds.shape), **per_ray)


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
