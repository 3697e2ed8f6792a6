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
from vhip_jax.model import lever_state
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


def cubic_fields(controller) -> frozenset:
    """Names of the measured fields whose in-step extremum comes from their cubic through
    the step's ends (:func:`scan_step`): every field with a ``rate`` where the law's CoP
    is the ankle or held still, only those that do not depend on the CoP (the height)
    where it moves."""
    fixed = controller.cop is None or controller.constant_cop
    return frozenset(
        field.name
        for field in MEASURED_FIELDS
        if field.rate is not None and (fixed or field.name == "max_z")
    )


def cubic_stationary_points(v0, m0, v1, m1):
    """The two fractions ``s`` where the cubic Hermite polynomial with end values ``v0``,
    ``v1`` and end slopes ``m0``, ``m1`` (per unit fraction) is stationary, NaN where
    there is none in ``(0, 1)``."""
    d = v0 - v1
    a = 6.0 * d + 3.0 * (m0 + m1)
    b = -6.0 * d - 4.0 * m0 - 2.0 * m1
    disc = b * b - 4.0 * a * m0
    root = jnp.sqrt(jnp.where(disc >= 0, disc, jnp.nan))
    # The pair of roots without cancellation; a = 0 is the linear case.
    q = -0.5 * (b + jnp.where(b >= 0, root, -root))
    s1 = jnp.where(a != 0, q / a, -m0 / b)
    s2 = m0 / q
    return tuple(jnp.where((s > 0) & (s < 1), s, jnp.nan) for s in (s1, s2))


def _cubic_extremum(field, v0, m0, v1, m1, until):
    """The field's extremum at the interior stationary points of its cubic up to fraction
    ``until`` (the neutral value where there is none)."""
    neutral = -jnp.inf if field.reduction == MAX else jnp.inf
    best = jnp.full_like(v0, neutral)
    for s in cubic_stationary_points(v0, m0, v1, m1):
        on = ~jnp.isnan(s) & (s <= until)
        w00, w10, w01, w11 = hermite_weights(jnp.where(on, s, 0.5))
        value = w00 * v0 + w10 * m0 + w01 * v1 + w11 * m1
        best = jnp.where(on, reduce_extremum(field, best, value), best)
    return best


def scan_step(
    y0,
    f0,
    y1,
    f1,
    h,
    args,
    *,
    observe,
    sample_code,
    num_samples: int,
    from_cubic: frozenset = frozenset(),
) -> InStep:
    """The samples inside one step (one lane; ``num_samples >= 1``, static), in time order.

    The samples are unrolled in Python, with the weights as constants: every operation is
    then elementwise over the lanes, like the Runge-Kutta stages, so that a trajectory's
    numbers do not depend on the lane it runs in (a vectorized reduction over the samples
    rounded differently from one compiled loop position to another).

    The fields named in ``from_cubic`` (:func:`cubic_fields`: the height and the leg's
    length, functions of the state alone) are not reduced at the samples: their extremum
    is that of their own cubic Hermite through the step's ends (values and rates there),
    found where its derivative vanishes. That is the extremum between the samples too,
    and it costs no sample: the samples' reductions, not their command evaluations, were
    most of their cost (``results/bench/parity_2026-12-15.txt``).

    Args:
        y0, y1: the augmented vector at the step's ends.
        f0, f1: its derivative there [per s].
        h: step length [s].
        args: the trajectory's :class:`vhip_jax.solve.problem.TrajectoryArgs`.
        observe: ``(state, args) -> (u, r, lever)``: the input, the CoP and the state seen
            from it (:func:`vhip_jax.solve.problem.problem_functions`).
        sample_code: ``(state, u, args) -> code``, the instant failures' first match.
        from_cubic: names of the fields whose extremum comes from their cubic.
    """
    failed = jnp.bool_(False)
    code = jnp.int8(UNDECIDED)
    fraction = jnp.ones_like(h)
    y_failed = y1
    sampled = [f for f in MEASURED_FIELDS if f.in_steps and f.name not in from_cubic]
    neutral = {
        field.name: -jnp.inf if field.reduction == MAX else jnp.inf for field in MEASURED_FIELDS
    }
    extrema = {field.name: neutral[field.name] for field in sampled}
    for k in range(num_samples):
        at = (k + 1) / (num_samples + 1)
        w00, w10, w01, w11 = hermite_weights(at)
        y = w00 * y0 + w10 * h * f0 + w01 * y1 + w11 * h * f1
        state = y[:4]
        u, _, lever = observe(state, args)
        counted = ~failed  # samples after the first failure are not on the path
        for field in sampled:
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
    # The ends seen from the CoP held still (cubic_fields: only then is a lever field here).
    levers = [lever_state(y[:4], args.cop_initial) for y in (y0, y1)]
    for field in MEASURED_FIELDS:
        if field.name in from_cubic:
            (v0, v1), (r0, r1) = (
                [field.measure(lever, 0.0, args.params.g) for lever in levers],
                [field.rate(lever) for lever in levers],
            )
            extrema[field.name] = _cubic_extremum(field, v0, h * r0, v1, h * r1, fraction)
        elif not field.in_steps:
            extrema[field.name] = jnp.full_like(h, neutral[field.name])
    return InStep(code=code.astype(jnp.int8), fraction=fraction, y=y_failed, extrema=extrema)
