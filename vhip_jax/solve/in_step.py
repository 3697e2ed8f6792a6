"""What happens inside an accepted step: extrema and the first failure, not only at its ends.

An accepted step from ``(t0, y0)`` to ``(t1, y1)`` is interpolated by the cubic Hermite
polynomial through both ends and their derivatives (the vector field at both ends, which an
FSAL Runge-Kutta method has already computed: no extra vector-field call). At
``in_step_samples`` interior points the input ``u`` is commanded again, the measured result
fields are reduced, and the failures that can happen at any instant (a limit broken, ``u < 0``
under unilateral contact) are tested; the earliest sample that fails decides the outcome and
the time. The Runge-Kutta stage states are no substitute: near the singular surface they lie
far off the trajectory.
"""

from typing import NamedTuple

from vhip_jax import float64  # noqa: F401  (before any array is made)

import jax.numpy as jnp

from vhip_jax.outcomes import UNDECIDED
from vhip_jax.result_fields import MAX, MEASURED_FIELDS


class InStep(NamedTuple):
    """What the interior of one step holds.

    Attributes:
        code: outcome of the earliest failing sample, or UNDECIDED.
        fraction: where in the step that sample lies, in ``(0, 1)`` (1 without a failure).
        y: the interpolated augmented vector there (``y1`` without a failure).
        extrema: per measured field, its extremum over the samples up to and including the
            failing one (all samples without a failure).
    """

    code: jnp.ndarray
    fraction: jnp.ndarray
    y: jnp.ndarray
    extrema: dict


def reduce_extremum(field, running, value):
    """The running extremum of a measured result field after one more value."""
    return jnp.maximum(running, value) if field.reduction == MAX else jnp.minimum(running, value)


def hermite_weights(fraction: float) -> tuple[float, float, float, float]:
    """Weights of ``y0``, ``h f0``, ``y1`` and ``h f1`` in the cubic Hermite interpolant at
    ``fraction`` of a step."""
    s = fraction
    return 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2


def scan_step(y0, f0, y1, f1, h, args, *, observe, sample_code, num_samples: int) -> InStep:
    """The samples inside one step (one lane; ``num_samples >= 1``, static), in time order.

    The samples are unrolled in Python, with the weights as constants: every operation is
    then elementwise over the lanes, like the Runge-Kutta stages, so that a trajectory's
    numbers do not depend on the lane it runs in (a vectorized reduction over the samples
    rounded differently from one compiled loop position to another).

    Args:
        y0, y1: the augmented vector at the step's ends.
        f0, f1: its derivative there [per s].
        h: step length [s].
        args: the trajectory's :class:`vhip_jax.solve.problem.TrajectoryArgs`.
        observe: ``(state, args) -> (u, r, lever)``: the input, the CoP and the state seen
            from it (:func:`vhip_jax.solve.problem.problem_functions`).
        sample_code: ``(state, u, args) -> code``, the instant failures' first match.
    """
    failed = jnp.bool_(False)
    code = jnp.int8(UNDECIDED)
    fraction = jnp.ones_like(h)
    y_failed = y1
    extrema = {
        field.name: -jnp.inf if field.reduction == MAX else jnp.inf for field in MEASURED_FIELDS
    }
    for k in range(num_samples):
        at = (k + 1) / (num_samples + 1)
        w00, w10, w01, w11 = hermite_weights(at)
        y = w00 * y0 + w10 * h * f0 + w01 * y1 + w11 * h * f1
        state = y[:4]
        u, _, lever = observe(state, args)
        counted = ~failed  # samples after the first failure are not on the path
        for field in MEASURED_FIELDS:
            value = field.measure(lever, u, args.params.g)
            running = extrema[field.name]
            extrema[field.name] = jnp.where(
                counted, reduce_extremum(field, running, value), running
            )
        sample = sample_code(state, u, args)
        fails = counted & (sample != UNDECIDED)
        code = jnp.where(fails, sample, code)
        fraction = jnp.where(fails, at, fraction)
        y_failed = jnp.where(fails, y, y_failed)
        failed = failed | fails
    return InStep(code=code.astype(jnp.int8), fraction=fraction, y=y_failed, extrema=extrema)
