"""What happens inside an accepted step: extrema and the first failure, not only at its ends.

An accepted step from ``(t0, y0)`` to ``(t1, y1)`` is interpolated by the cubic Hermite
polynomial through both ends and their derivatives (the vector field at both ends, which an
FSAL Runge-Kutta method has already computed: no extra vector-field call). At
``in_step_samples`` interior points the input ``u`` is commanded again, the measured result
fields are reduced, and the failures that can happen at any instant (a limit broken, ``u < 0``
under unilateral contact) are tested; the earliest sample that fails decides the outcome and
the time. The Runge-Kutta stage states are no substitute: near the singular surface they lie
far off the trajectory.

The samples alone miss the extremum between them by an error that falls only as the
square of their spacing. For the fields of ``u`` (``ResultField.vertex``), which vary
fastest, each sample with its two neighbours (samples or the step's ends) also gives the
vertex of the parabola through the three, counted where it lies between the outer two:
with 3 samples the largest error of ``min_u`` against the exact path falls from 2.1e-3 to
8.1e-4, below the 1.3e-3 of 4 plain samples (``experiments/in_step_accuracy.py``). Tsit5's
own dense output in place of the Hermite cubic changed none of these errors: they come
from the spacing, not the interpolant.
"""

from typing import NamedTuple

import jax.numpy as jnp

from vhip_jax.core.outcomes import UNDECIDED
from vhip_jax.core.result_fields import MAX, MEASURED_FIELDS, VERTEX_FIELDS


class InStep(NamedTuple):
    """What the interior of one step holds.

    Attributes:
        code: outcome of the earliest failing sample, or UNDECIDED.
        fraction: where in the step that sample lies, in ``(0, 1)`` (1 without a failure).
        y: the interpolated augmented vector there (``y1`` without a failure).
        extrema: per measured field, its extremum over the samples up to and including the
            failing one (all samples without a failure), and over the vertices counted.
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


def parabola_vertex(field, before, at, after):
    """The extremum of ``field`` at the vertex of the parabola through three equally spaced
    values, and whether it counts: the parabola opens the way of the field's reduction
    (a minimum for ``MIN``) and its vertex lies between ``before`` and ``after``."""
    sign = -1.0 if field.reduction == MAX else 1.0
    curvature = sign * (before - 2 * at + after)
    slope = 0.5 * sign * (after - before)
    counts = (curvature > 0) & (jnp.abs(slope) <= curvature)
    return at - sign * slope * slope / (2 * jnp.where(counts, curvature, 1.0)), counts


def scan_step(
    y0, f0, y1, f1, h, args, *, observe, sample_code, num_samples: int, ends=None
) -> InStep:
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
        ends: ``(values0, values1)``, the values of the ``VERTEX_FIELDS`` at both ends (dicts
            by name), for the parabolas' vertices; None: the samples alone. A vertex counts
            where the last of its three points does (up to the failing sample, or the end
            without a failure).
    """
    failed = jnp.bool_(False)
    code = jnp.int8(UNDECIDED)
    fraction = jnp.ones_like(h)
    y_failed = y1
    extrema = {
        field.name: -jnp.inf if field.reduction == MAX else jnp.inf for field in MEASURED_FIELDS
    }
    samples = {field.name: [] for field in VERTEX_FIELDS}
    sample_counted = []
    for k in range(num_samples):
        at = (k + 1) / (num_samples + 1)
        w00, w10, w01, w11 = hermite_weights(at)
        y = w00 * y0 + w10 * h * f0 + w01 * y1 + w11 * h * f1
        state = y[:4]
        u, _, lever = observe(state, args)
        counted = ~failed  # samples after the first failure are not on the path
        for field in MEASURED_FIELDS:
            value = field.measure(lever, u, args.params.g)
            if field.name in samples:
                samples[field.name].append(value)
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
        sample_counted.append(counted)
    if ends is not None:
        # The last point of the parabola about sample k: sample k + 1, or the end.
        last_counted = [*sample_counted[1:], ~failed]
        for field in VERTEX_FIELDS:
            values = [ends[0][field.name], *samples[field.name], ends[1][field.name]]
            running = extrema[field.name]
            for k in range(num_samples):
                vertex, counts = parabola_vertex(field, *values[k : k + 3])
                running = jnp.where(
                    counts & last_counted[k], reduce_extremum(field, running, vertex), running
                )
            extrema[field.name] = running
    return InStep(code=code.astype(jnp.int8), fraction=fraction, y=y_failed, extrema=extrema)
