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

import jax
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


def hermite(y0, f0, y1, f1, h, fractions):
    """Cubic Hermite interpolant of ``y`` at ``fractions`` of a step of length ``h`` [s]:
    shape ``fractions.shape + y0.shape``."""
    s = fractions[:, None]
    h00 = 2 * s**3 - 3 * s**2 + 1
    h10 = s**3 - 2 * s**2 + s
    h01 = -2 * s**3 + 3 * s**2
    h11 = s**3 - s**2
    return h00 * y0 + h10 * h * f0 + h01 * y1 + h11 * h * f1


def scan_step(y0, f0, y1, f1, h, args, *, command, sample_code, num_samples: int) -> InStep:
    """The samples inside one step (one lane; ``num_samples >= 1``, static).

    Args:
        y0, y1: the augmented vector at the step's ends.
        f0, f1: its derivative there [per s].
        h: step length [s].
        args: the trajectory's :class:`vhip_jax.solve.problem.TrajectoryArgs`.
        command: ``(state, params) -> u``.
        sample_code: ``(state, u, args) -> code``, the instant failures' first match.
    """
    fractions = jnp.arange(1, num_samples + 1, dtype=y0.dtype) / (num_samples + 1)
    ys = hermite(y0, f0, y1, f1, h, fractions)

    def at_sample(y):
        state = y[:4]
        u = command(state, args.params)
        measured = {f.name: f.measure(state, u, args.params.g) for f in MEASURED_FIELDS}
        return sample_code(state, u, args), measured

    codes, measured = jax.vmap(at_sample)(ys)
    failing = codes != UNDECIDED
    first = jnp.argmax(failing)
    failed = jnp.any(failing)
    counted = jnp.where(failed, jnp.arange(num_samples) <= first, True)
    extrema = {}
    for field in MEASURED_FIELDS:
        values = measured[field.name]
        if field.reduction == MAX:
            extrema[field.name] = jnp.max(jnp.where(counted, values, -jnp.inf))
        else:
            extrema[field.name] = jnp.min(jnp.where(counted, values, jnp.inf))
    return InStep(
        code=jnp.where(failed, codes[first], jnp.int8(UNDECIDED)).astype(jnp.int8),
        fraction=jnp.where(failed, fractions[first], 1.0),
        y=jnp.where(failed, ys[first], y1),
        extrema=extrema,
    )
