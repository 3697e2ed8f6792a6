"""Digital control on refilled lanes: the law evaluated at a control rate, its outputs held,
the state carried between samples by the exact held flow.

Samples fall at ``t_k = k / rate``. At ``t_k`` the law reads the state of sample
``k - delay`` (the initial state while ``k < delay``: the robot has held its first
command) and commands ``u`` and, on a foot, the CoP ``r``; both are held until ``t_{k+1}``,
while the state follows :func:`vhip_jax.solve.held_flow.held_flow`. The input held is ``u``,
so the force stays along the leg as the CoM moves.

The decision rule (:func:`vhip_jax.solve.decision.classify_state`) is applied at every
sample with the new command. Inside every interval, at ``in_step_samples`` evenly spaced
points and at its end, on the exact flow with the held command, what can happen between
samples is tested: a limit broken, the tolerance box (BALANCED), the ground, and crossing
``x = r`` between two points (their levers differ in sign), which is reaching the foot:
SINGULAR for a law undefined there, PASSED_FOOT for a law defined there with the CoP held
still (nothing for a moving CoP, as in the continuous rule). The earliest point decides; the
rest of the rule (moving away, the singularity margin, ``u < 0``) needs a new command and
waits for the next sample. For ``u >= 0`` the interval's ends decide FELL and the crossing
exactly (see :mod:`.held_flow`); the limits, the tolerance box and the extrema are taken at
the points,
the extrema refined by the vertex of the parabola through each three neighbouring points
(every field is smooth inside an interval, whatever the law). A trajectory costs one law
evaluation per sample and runs until it is decided or ``t_max`` (TIMEOUT): ``max_steps``
does not cap it, and ``num_steps`` counts samples.
"""

from typing import NamedTuple

import jax
import jax.numpy as jnp

from vhip_jax.core.foot import cop_saturation
from vhip_jax.core.outcomes import UNDECIDED, Outcome
from vhip_jax.core.result_fields import COP_SATURATION, MAX, MEASURED_FIELDS
from vhip_jax.solve.decision import classify_state, first_match, in_balance_box, limit_events
from vhip_jax.solve.held_flow import flow_functions
from vhip_jax.solve.in_step import parabola_vertex, reduce_extremum
from vhip_jax.solve.lane_loop import initial_result, initial_results, run_lanes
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
    outcome: jnp.ndarray  # UNDECIDED while it runs
    run: "_Run"


class _Run(NamedTuple):
    """What changes from sample to sample."""

    state: jnp.ndarray  # (x, z, xd, zd) at the sample, or where the outcome was decided
    history: tuple  # the states of samples k - delay .. k - 1, oldest first
    k: jnp.ndarray  # the sample reached (int32)
    t: jnp.ndarray  # its time [s], or the time of the deciding point
    extrema: dict  # running extremum of each measured result field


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


#: The measured fields a held command keeps constant inside an interval: taken at samples.
_HELD = ("min_u", COP_SATURATION)
#: The others change with the state inside an interval.
_MOVING = tuple(field.name for field in MEASURED_FIELDS if field.name not in _HELD)


def _measured(state, u, r, saturation, g, names=None) -> dict:
    """The measured fields ``names`` (default: all) at ``state`` (a sequence of its four
    components) under the held ``u`` [1/s^2] and CoP ``r`` [m], seen from the CoP; the law's
    own CoP saturation [m] as given."""
    lever = state[0] if r is None else state[0] - r
    seen = (lever, state[1], state[2], state[3])
    measured = {
        field.name: field.measure(seen, u, g)
        for field in MEASURED_FIELDS
        if names is None or field.name in names
    }
    if COP_SATURATION in measured:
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
        outcome=jnp.int8(UNDECIDED),
        run=_Run(
            state=state0,
            history=(state0,) * settings.control_delay,
            k=jnp.int32(0),
            t=jnp.zeros_like(state0[0]),
            extrema=_measured(state0, u, r, saturation, g),
        ),
    )


def _inside_code(law: _Law, lever, z, xd, zd, u, z_target, g):
    """What decides at a point inside an interval, or UNDECIDED: a limit broken under the
    held input, convergence (the tolerance box), the ground. The rest is exact at the
    interval's ends and left to the next sample (see :mod:`.held_flow`)."""
    settings = law.settings
    converged = in_balance_box(lever, z, xd, zd, z_target, settings.tolerances)
    events = [(converged, Outcome.BALANCED), (z <= 0, Outcome.FELL)]
    if settings.limits.any:
        point = jnp.stack([lever, z, xd, zd])
        events = limit_events(point, u, g, settings.limits, law.pulling) + events
    return first_match(events)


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


#: Samples per step of the lane loop: a sample is cheap, and the loop's own cost per step
#: (its selects and the check for ended lanes) is shared by several. They run in an inner
#: loop, not unrolled: unrolled, the program compiled in twice the time and ran 1.5x as long
#: (orbital energy, clipped and the LIP at 1 kHz; results/bench/sampled_inner_loop_2026-12-22.txt).
SAMPLES_PER_STEP = 4


def _step_lane(lane: _SampledLane, law: _Law) -> _SampledLane:
    """:data:`SAMPLES_PER_STEP` samples of one lane, each where the trajectory still runs."""

    def one_sample(_, carry):
        run, outcome = carry
        running = outcome == UNDECIDED
        return jax.tree.map(
            lambda new, old: jnp.where(running, new, old), _sample(run, lane.args, law), carry
        )

    run, outcome = jax.lax.fori_loop(0, SAMPLES_PER_STEP, one_sample, (lane.run, lane.outcome))
    return lane._replace(run=run, outcome=outcome)


def _observed(run: _Run, settings: SolverSettings):
    """The state the law reads at the sample ``run.k``: that of sample ``k - delay``."""
    return run.history[0] if settings.control_delay else run.state


def _sample(run: _Run, args, law: _Law) -> tuple:
    """``(run, outcome)`` after one sample and the interval after it (one lane)."""
    settings = law.settings
    g = args.params.g
    period = 1.0 / settings.control_rate
    u, r, saturation, margin = _command(law, _observed(run, settings), args)
    at_sample = _classify(law, run.state, u, r, margin, args)
    start_values = _measured(run.state, u, r, saturation, g)
    z_target = law.controller.balance_height(args.params)

    # The interval: its points in time order, the last one its end.
    x, z, xd, zd = run.state[0], run.state[1], run.state[2], run.state[3]
    lever0 = x if r is None else x - r
    num_points = settings.in_step_samples + 1
    fractions = tuple(j / num_points for j in range(1, num_points + 1))
    functions = flow_functions(u, period, fractions, law.pulling)
    crossing = _crossing_outcome(law, args)
    code = jnp.int8(UNDECIDED)
    decided_at = jnp.ones_like(period)  # fraction of the interval
    decided_point = (lever0, z, xd, zd)
    decided = jnp.bool_(False)
    lever_before = lever0
    values = {name: [start_values[name]] for name in _MOVING}
    counted = []
    for fraction, (c, s, d) in zip(fractions, functions):
        tau = fraction * period
        ts = tau * s
        point = (
            lever0 * c + xd * ts,
            z * c + zd * ts - g * tau * tau * d,
            lever0 * u * ts + xd * c,
            z * u * ts + zd * c - g * ts,
        )
        lever = point[0]
        # Crossing x = r comes first: it happened before the point.
        point_code = jnp.where(
            lever_before * lever < 0, crossing, _inside_code(law, *point, u, z_target, g)
        )
        counts = ~decided  # points after the deciding one are not on the path
        fails = counts & (point_code != UNDECIDED)
        code = jnp.where(fails, point_code, code)
        decided_at = jnp.where(fails, fraction, decided_at)
        decided_point = tuple(jnp.where(fails, a, b) for a, b in zip(point, decided_point))
        decided = decided | fails
        counted.append(counts)
        for name, value in _measured(point, u, None, saturation, g, _MOVING).items():
            values[name].append(value)
        lever_before = lever
        end = point

    sample_decides = at_sample != UNDECIDED
    extrema = {}
    for field in MEASURED_FIELDS:
        running = reduce_extremum(field, run.extrema[field.name], start_values[field.name])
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

    k = run.k + 1
    t_next = (k / settings.control_rate).astype(run.t.dtype)
    at_end = jnp.where(t_next >= settings.t_max, Outcome.TIMEOUT, UNDECIDED)
    outcome = jnp.where(sample_decides, at_sample, jnp.where(decided, code, at_end))
    t = jnp.where(sample_decides, run.t, jnp.where(decided, run.t + decided_at * period, t_next))
    moved = tuple(jnp.where(decided, a, b) for a, b in zip(decided_point, end))
    moved = jnp.stack([moved[0] if r is None else moved[0] + r, *moved[1:]])
    return _Run(
        state=jnp.where(sample_decides, run.state, moved),
        history=(*run.history[1:], run.state) if settings.control_delay else (),
        k=jnp.where(sample_decides, run.k, k),
        t=t,
        extrema=extrema,
    ), outcome.astype(jnp.int8)


def _lane_result(lane: _SampledLane) -> dict:
    run = lane.run
    return {
        "outcome": lane.outcome,
        **run.extrema,
        "t_end": run.t,
        "num_steps": run.k,
        "final_state": run.state,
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


# -- One trajectory (:mod:`vhip_jax.solve.sampled_trajectory`): the lane program's own
# functions, for one lane, sample by sample. Nothing above calls these.


def sampled_law(controller, settings: SolverSettings, allow_pulling: bool) -> _Law:
    """What the functions below need of ``controller`` under ``settings`` (sampled, with
    the run-time numbers of a program or plain ones)."""
    return _Law(controller, settings, effective_pulling(controller, allow_pulling))


def initial_sampled_result(state0, g, z_final, controller, allow_pulling, settings) -> dict:
    """The lane program's result at ``t = 0`` of one start (its ``outcome`` UNDECIDED for a
    start that takes a lane), as :func:`integrate_sampled` computes it."""
    problem = problem_functions(controller, allow_pulling, settings)
    parts = _InitialParts(problem.measure, problem.decide, settings.foot)
    return initial_result(state0, g, z_final, parts, controller)


def start_sampled_lane(state0, g, z_final, law: _Law) -> _SampledLane:
    """One lane at ``t = 0`` of ``state0`` (its ``args``, and its ``run`` at sample 0)."""
    return _start_lane(state0, g, z_final, law)


def next_sample(run: _Run, args, law: _Law) -> tuple:
    """``(run, outcome)`` after the sample ``run.k`` and the interval after it: the lane
    program's one step of one trajectory."""
    return _sample(run, args, law)


def held_command(run: _Run, args, law: _Law) -> tuple:
    """``(u, r)``: the input [1/s^2] and the CoP [m] (None: the ankle) the law commands at
    the sample ``run.k``, held to the next one (read from the state :func:`next_sample`
    reads: that of sample ``k - delay``)."""
    return _command(law, _observed(run, law.settings), args)[:2]
