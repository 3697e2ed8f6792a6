"""Digital control on refilled lanes: the law evaluated at a control rate, its outputs held,
the state carried between samples by the exact held flow.

Samples fall at ``t_k = k / rate``. At ``t_k`` the law reads the state of sample
``k - delay`` (the initial state while ``k < delay``: the robot has held its first
command) and commands ``u`` and, on a foot, the CoP ``r``; both are held until ``t_{k+1}``,
while the state follows :func:`vhip_jax.solve.held_flow.held_flow`. The input held is ``u``,
so the force stays along the leg as the CoM moves.

The decision rule (:func:`vhip_jax.solve.decision.classify_state`) is applied at every
sample with the new command, and inside every interval at ``in_step_samples`` evenly spaced
points and at its end with the held one, on the exact flow; the earliest point decides.
Crossing ``x = r`` between two points of an interval (their levers differ in sign) is
reaching the foot: SINGULAR for a law undefined there, PASSED_FOOT for a law defined there
with the CoP held still (nothing for a moving CoP, as in the continuous rule). For
``u >= 0`` the interval's ends decide FELL and the crossing exactly (see
:mod:`.held_flow`); the limits, the tolerance box and the extrema are taken at the points,
the extrema refined by the vertex of the parabola through each three neighbouring points
(every field is smooth inside an interval, whatever the law). A trajectory costs one law
evaluation per sample and runs until it is decided or ``t_max`` (TIMEOUT): ``max_steps``
does not cap it, and ``num_steps`` counts samples.
"""

from typing import NamedTuple

import jax
import jax.numpy as jnp

from vhip_jax.core.foot import cop_saturation
from vhip_jax.core.model import lever_state
from vhip_jax.core.outcomes import UNDECIDED, Outcome
from vhip_jax.core.result_fields import COP_SATURATION, MAX, MEASURED_FIELDS
from vhip_jax.core.limits import friction_ratio, leg_length
from vhip_jax.solve.decision import classify_state, first_match, limit_events
from vhip_jax.solve.held_flow import flow_functions, flow_state
from vhip_jax.solve.in_step import parabola_vertex, reduce_extremum
from vhip_jax.solve.lane_loop import initial_results, run_lanes
from vhip_jax.solve.problem import (
    TrajectoryArgs,
    cop_at,
    effective_pulling,
    problem_functions,
    singularity_margin,
    start_state,
    trajectory_args,
)
from vhip_jax.solve.settings import SolverSettings


class _SampledLane(NamedTuple):
    """One lane's trajectory at a sample (every field has the lane axis first)."""

    slot: jnp.ndarray  # queue position of the trajectory; ``capacity`` when idle
    args: TrajectoryArgs
    state: jnp.ndarray  # (x, z, xd, zd) at the sample, or where the outcome was decided
    history: jnp.ndarray  # (delay, 4): the states of samples k - delay .. k - 1
    k: jnp.ndarray  # the sample reached (int32)
    t: jnp.ndarray  # its time [s], or the time of the deciding point
    extrema: dict  # running extremum of each measured result field
    outcome: jnp.ndarray  # UNDECIDED while it runs


class _Law(NamedTuple):
    """What the sampled lanes need of one controller under one sweep's settings."""

    controller: object
    settings: SolverSettings
    pulling: bool


def _command(law: _Law, observed, args):
    """``(u, r, saturation, margin)`` the law commands on reading ``observed``: the input
    [1/s^2], the CoP held inside the foot [m] (None: the ankle), how far its own CoP lay
    outside the foot [m] and its singularity margin [-]."""
    controller, foot = law.controller, law.settings.foot
    u = controller.command(observed, args.params)
    r = cop_at(controller, observed, args.params, foot)
    saturation = (
        jnp.zeros_like(u)
        if controller.cop is None
        else cop_saturation(foot, controller.cop(observed, args.params))
    )
    return u, r, saturation, singularity_margin(controller, observed, args.params)


def _classify(law: _Law, state, u, r, margin, args):
    """The decision rule at ``state`` under the held ``u`` and ``r``, the law's margin
    ``margin`` at the state it read."""
    controller, settings = law.controller, law.settings
    return classify_state(
        state,
        u,
        controller.balance_height(args.params),
        args.x_initial,
        margin,
        args.margin_initial,
        args.defined_at_foot,
        law.pulling,
        settings.tolerances,
        args.params.g,
        settings.limits,
        cop=r,
        cop_initial=args.cop_initial,
        foot=settings.foot,
        constant_cop=controller.constant_cop,
    )


def _measured(state, u, r, saturation, g) -> dict:
    lever = lever_state(state, r)
    measured = {field.name: field.measure(lever, u, g) for field in MEASURED_FIELDS}
    measured[COP_SATURATION] = saturation
    return measured


def _crossing_outcome(law: _Law, args):
    """The outcome of crossing ``x = r`` between two points, or UNDECIDED: the continuous
    rule's "reached the foot"."""
    controller = law.controller
    if controller.cop is None or controller.constant_cop:
        return jnp.where(args.defined_at_foot, Outcome.PASSED_FOOT, Outcome.SINGULAR)
    return jnp.where(args.defined_at_foot, UNDECIDED, Outcome.SINGULAR)


def _start_lane(state0, g, z_final, law: _Law) -> _SampledLane:
    settings = law.settings
    state0 = start_state(state0)
    args = trajectory_args(law.controller, state0, g, z_final, settings.foot)
    u, r, saturation, _ = _command(law, state0, args)
    return _SampledLane(
        slot=jnp.int32(0),
        args=args,
        state=state0,
        history=jnp.tile(state0, (settings.control_delay, 1)),
        k=jnp.int32(0),
        t=jnp.zeros_like(state0[0]),
        extrema=_measured(state0, u, r, saturation, g),
        outcome=jnp.int8(UNDECIDED),
    )


#: The fields that change inside an interval (``u`` and the CoP are held).
_MOVING = (
    "max_leg_force",
    "min_leg_force",
    "min_leg_length",
    "max_leg_length",
    "max_friction_ratio",
    "max_z",
)


def _inside_code(law: _Law, point, u, r, z_target, args):
    """What decides at a point inside an interval, or UNDECIDED: a limit broken under the
    held input, convergence (the tolerance box), the ground. The rest is exact at the
    interval's ends and left to the next sample (see :mod:`.held_flow`)."""
    settings = law.settings
    tolerances = settings.tolerances
    lever = lever_state(point, r)
    converged = (
        (jnp.abs(lever[0]) <= tolerances.position)
        & (jnp.abs(point[1] - z_target) <= tolerances.position)
        & (jnp.abs(point[2]) <= tolerances.velocity)
        & (jnp.abs(point[3]) <= tolerances.velocity)
    )
    return first_match(
        [
            *limit_events(lever, u, args.params.g, settings.limits, law.pulling),
            (converged, Outcome.BALANCED),
            (point[1] <= 0, Outcome.FELL),
        ]
    )


def _bracketed_vertex(field, before, at, after):
    """:func:`~vhip_jax.solve.in_step.parabola_vertex`, counted only where the middle value
    is the extreme of the three: inside an interval a field may grow like ``e^(sqrt(u) t)``,
    and a parabola through such values dips far past them (a leg length of -4.8e6 m)."""
    vertex, counts = parabola_vertex(field, before, at, after)
    if field.reduction == MAX:
        middle = (at >= before) & (at >= after)
    else:
        middle = (at <= before) & (at <= after)
    return vertex, counts & middle


def _step_lane(lane: _SampledLane, law: _Law) -> _SampledLane:
    """One sample and the interval after it (one lane)."""
    settings, args = law.settings, lane.args
    g = args.params.g
    period = 1.0 / settings.control_rate
    observed = lane.history[0] if settings.control_delay else lane.state
    u, r, saturation, margin = _command(law, observed, args)
    at_sample = _classify(law, lane.state, u, r, margin, args)
    start_values = _measured(lane.state, u, r, saturation, g)
    z_target = law.controller.balance_height(args.params)

    # The interval: its points in time order, the last one its end.
    num_points = settings.in_step_samples + 1
    fractions = tuple(j / num_points for j in range(1, num_points + 1))
    functions = flow_functions(u, period, fractions, law.pulling)
    crossing = _crossing_outcome(law, args)
    code = jnp.int8(UNDECIDED)
    decided_at = jnp.ones_like(period)  # fraction of the interval
    decided_state = lane.state
    decided = jnp.bool_(False)
    lever_before = lever_state(lane.state, r)[0]
    values = {name: [start_values[name]] for name in _MOVING}
    counted = []
    for fraction, at in zip(fractions, functions):
        point = flow_state(lane.state, u, r, g, fraction * period, at)
        lever = lever_state(point, r)
        # Crossing x = r comes first: it happened before the point.
        point_code = jnp.where(
            lever_before * lever[0] < 0, crossing, _inside_code(law, point, u, r, z_target, args)
        )
        counts = ~decided  # points after the deciding one are not on the path
        fails = counts & (point_code != UNDECIDED)
        code = jnp.where(fails, point_code, code)
        decided_at = jnp.where(fails, fraction, decided_at)
        decided_state = jnp.where(fails, point, decided_state)
        decided = decided | fails
        counted.append(counts)
        length = leg_length(lever)
        values["max_leg_force"].append(u * length / g)
        values["min_leg_force"].append(values["max_leg_force"][-1])
        values["min_leg_length"].append(length)
        values["max_leg_length"].append(length)
        values["max_friction_ratio"].append(friction_ratio(lever, u))
        values["max_z"].append(point[1])
        lever_before = lever[0]
        end = point

    sample_decides = at_sample != UNDECIDED
    extrema = {}
    for field in MEASURED_FIELDS:
        running = reduce_extremum(field, lane.extrema[field.name], start_values[field.name])
        if field.name in values:
            series = values[field.name]
            inside = running
            for j in range(1, num_points + 1):
                inside = jnp.where(
                    counted[j - 1], reduce_extremum(field, inside, series[j]), inside
                )
            for j in range(1, num_points):
                vertex, counts = _bracketed_vertex(field, *series[j - 1 : j + 2])
                # A vertex counts where the last of its three points does.
                inside = jnp.where(
                    counts & counted[j], reduce_extremum(field, inside, vertex), inside
                )
            running = jnp.where(sample_decides, running, inside)
        extrema[field.name] = running

    k = lane.k + 1
    t_next = (k / settings.control_rate).astype(lane.t.dtype)
    at_end = jnp.where(t_next >= settings.t_max, Outcome.TIMEOUT, UNDECIDED)
    outcome = jnp.where(sample_decides, at_sample, jnp.where(decided, code, at_end))
    t = jnp.where(sample_decides, lane.t, jnp.where(decided, lane.t + decided_at * period, t_next))
    state = jnp.where(sample_decides, lane.state, jnp.where(decided, decided_state, end))
    history = (
        jnp.concatenate([lane.history[1:], lane.state[None]])
        if settings.control_delay
        else lane.history
    )
    return lane._replace(
        state=state,
        history=history,
        k=jnp.where(sample_decides, lane.k, k),
        t=t,
        extrema=extrema,
        outcome=outcome.astype(jnp.int8),
    )


def _lane_result(lane: _SampledLane) -> dict:
    return {
        "outcome": lane.outcome,
        **lane.extrema,
        "t_end": lane.t,
        "num_steps": lane.k,
        "final_state": lane.state,
    }


class _InitialParts(NamedTuple):
    """What :func:`vhip_jax.solve.lane_queue._initial_results` reads of a problem."""

    measure: object
    decide: object
    foot: object


def integrate_sampled(
    queue,
    count,
    g,
    z_final,
    settings,
    *,
    controller,
    allow_pulling,
    lanes,
    refill_every,
    refill_lanes,
) -> dict:
    """The lane program of a sampled law (traced inside
    :func:`vhip_jax.solve.lane_queue.integrate_queue_with`, with ``settings`` holding their
    run-time numbers); arguments and results as there."""
    pulling = effective_pulling(controller, allow_pulling)
    law = _Law(controller, settings, pulling)
    problem = problem_functions(controller, allow_pulling, settings)
    parts = _InitialParts(problem.measure, problem.decide, settings.foot)
    initial = initial_results(queue, count, g, z_final, parts, controller, lanes)
    start = jax.vmap(_start_lane, in_axes=(0, None, None, None))
    step = jax.vmap(_step_lane, in_axes=(0, None))
    return run_lanes(
        queue,
        count,
        initial,
        start=lambda rows: start(rows, g, z_final, law),
        step=lambda lane: step(lane, law),
        result=_lane_result,
        lanes=lanes,
        refill_every=refill_every,
        refill_lanes=refill_lanes,
    )
