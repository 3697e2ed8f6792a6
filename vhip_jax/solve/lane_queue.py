"""Integrating a queue of trajectories on a fixed set of vmapped lanes, refilled as they end.

Under ``vmap``, one ``diffeqsolve`` over a batch runs until its slowest trajectory is
decided: on the Fig 6 slice half of the lane-steps of 512-state batches were idle. Here
the loop over solver steps is written at batch level. Each lane integrates one trajectory
with diffrax's own parts (the solver's ``step``, the PID controller's ``init`` and
``adapt_step_size``, the clipping of the last step to ``t_max`` as in ``diffeqsolve``;
the controller's private state goes through :mod:`vhip_jax.solve.solver_adapter`), and a
lane whose trajectory is decided takes the next state of the queue. Refills come every
``refill_every`` steps and start at most ``refill_lanes`` lanes, so that their cost (the
initial step-size heuristic and the first vector-field evaluations) stays a small fraction
of the stepping; a finished lane idles until a refill has room for it (at most
``refill_every`` steps while fewer than ``refill_lanes`` lanes end between two refills).

A trajectory's steps are those of ``diffeqsolve`` with the same solver, step-size
controller and stopping event (``tests/test_lane_queue.py`` compares the two).
"""

import functools
from typing import NamedTuple

import diffrax
import jax
import jax.numpy as jnp

from vhip_jax.core.foot import Foot
from vhip_jax.core.outcomes import IDLE_LANE, UNDECIDED, Outcome
from vhip_jax.core.result_fields import MEASURED_FIELDS, VERTEX_FIELDS
from vhip_jax.solve.problem import (
    SOLVERS,
    TrajectoryArgs,
    augmented_state,
    error_norm,
    problem_functions,
    start_state,
    trajectory_args,
)
from vhip_jax.solve.in_step import reduce_extremum, scan_step
from vhip_jax.solve.run_time_numbers import program_structure, run_time_numbers, with_numbers
from vhip_jax.solve.settings import SolverSettings
from vhip_jax.solve.solver_adapter import pid_adapt, pid_start, previous_float
from vhip_jax.solve.unrolled_runge_kutta import UnrolledRungeKutta


#: Loop iterations between refills (measured in ``experiments/refill_cost.py``).
DEFAULT_REFILL_EVERY = 8
#: Most lanes started at one refill (a refill starts only these, not every lane).
DEFAULT_REFILL_LANES = 64


class _Lane(NamedTuple):
    """One lane's trajectory between solver steps (every field has the lane axis first)."""

    slot: jnp.ndarray  # queue position of the trajectory; ``capacity`` when idle
    args: TrajectoryArgs
    y: jnp.ndarray  # (x, z, xd, zd, ln|x|)
    t: jnp.ndarray  # time reached [s]
    t_next: jnp.ndarray  # end of the next step tried [s]
    solver_state: object  # the solver's own (the FSAL stage)
    error_history: tuple  # the PID controller's two previous inverse scaled errors
    extrema: dict  # running extremum of each measured result field
    values: dict  # the VERTEX_FIELDS at y, for the in-step parabolas (empty without them)
    num_steps: jnp.ndarray  # steps tried, accepted and rejected
    outcome: jnp.ndarray  # UNDECIDED while it runs


class _Parts(NamedTuple):
    term: diffrax.ODETerm
    solver: diffrax.AbstractAdaptiveSolver
    pid: diffrax.PIDController
    measure: object
    decide: object
    sample_code: object
    observe: object
    foot: Foot
    vertex: bool  # whether the in-step parabolas refine the extrema


def _parts(controller, allow_pulling: bool, settings: SolverSettings) -> _Parts:
    problem = problem_functions(controller, allow_pulling, settings)
    vector_field, measure, decide, sample_code = problem[:4]
    pid = diffrax.PIDController(
        rtol=settings.rtol, atol=settings.atol, norm=error_norm(controller.foot_guard)
    )
    solver = SOLVERS[settings.solver]()
    term = diffrax.ODETerm(vector_field)
    vertex = settings.in_step_vertex and controller.smooth_input
    return _Parts(
        term, solver, pid, measure, decide, sample_code, problem.observe, settings.foot, vertex
    )


def _end_derivatives(parts: _Parts, lane, t1, y1, new_solver_state):
    """The vector field at both ends of a step: the FSAL stages of the unrolled method;
    evaluated anew for diffrax's own solvers, whose state is laid out otherwise."""
    if isinstance(parts.solver, UnrolledRungeKutta):
        return lane.solver_state, new_solver_state
    return parts.term.vf(lane.t, lane.y, lane.args), parts.term.vf(t1, y1, lane.args)


def _start_lane(state0, g, z_final, controller, parts: _Parts, settings) -> _Lane:
    """A lane at ``t = 0`` of ``state0`` (a state not decided there), as ``diffeqsolve``
    starts: the PID controller's initial step on the bare term, the solver's first stage."""
    term, solver = parts.term, parts.solver
    state0 = start_state(state0)
    args = trajectory_args(controller, state0, g, z_final, settings.foot)
    y0 = augmented_state(state0, args.cop_initial)
    t0 = jnp.zeros_like(state0[0])
    t_next, error_history = pid_start(parts.pid, term, t0, settings.t_max, y0, args, solver)
    t_next = jnp.minimum(t_next, jnp.asarray(settings.t_max, t0.dtype))  # as diffeqsolve
    measured = parts.measure(y0, args)[1]
    return _Lane(
        slot=jnp.int32(0),
        args=args,
        y=y0,
        t=t0,
        t_next=t_next,
        solver_state=solver.init(term, t0, t_next, y0, args),
        error_history=error_history,
        extrema=measured,
        values=_vertex_values(measured) if parts.vertex else {},
        num_steps=jnp.int32(0),
        outcome=jnp.int8(UNDECIDED),
    )


def _vertex_values(measured: dict) -> dict:
    return {field.name: measured[field.name] for field in VERTEX_FIELDS}


def _clip_floor(t_max, dtype):
    """``t_max`` less 100 ULP: a next step ending past it is clipped to ``t_max``."""
    floor = jnp.asarray(t_max, dtype)
    for _ in range(100):
        floor = previous_float(floor)
    return floor


def _step_lane(lane: _Lane, parts: _Parts, settings: SolverSettings, t_floor) -> _Lane:
    """One solver step of a running lane: the body of ``diffeqsolve``'s loop."""
    term, solver = parts.term, parts.solver
    y1, y_error, _, solver_state, _ = solver.step(
        term, lane.t, lane.t_next, lane.y, lane.args, lane.solver_state, False
    )
    y_error = jnp.where(jnp.isnan(y_error), jnp.inf, y_error)
    keep, t, t_next, error_history = pid_adapt(
        parts.pid,
        lane.t,
        lane.t_next,
        lane.y,
        y1,
        lane.args,
        y_error,
        solver.error_order(term),
        lane.error_history,
    )
    t_max = jnp.asarray(settings.t_max, t.dtype)
    t = jnp.minimum(t, t_max)
    clipped = jnp.where(keep, t_max, t + 0.5 * (t_max - t))
    t_next = jnp.where(t_next > t_floor, clipped, t_next)

    y = jnp.where(keep, y1, lane.y)
    # Measured at the kept state: equal to y1 where the extrema change.
    u, measured = parts.measure(y, lane.args)
    extrema = lane.extrema
    inside_failed = jnp.bool_(False)
    if settings.in_step_samples:
        f0, f1 = _end_derivatives(parts, lane, lane.t_next, y1, solver_state)
        inside = scan_step(
            lane.y,
            f0,
            y1,
            f1,
            lane.t_next - lane.t,
            lane.args,
            observe=parts.observe,
            sample_code=parts.sample_code,
            num_samples=settings.in_step_samples,
            # Where the step is kept, ``measured`` is at y1.
            ends=(lane.values, measured) if parts.vertex else None,
        )
        inside_failed = keep & (inside.code != UNDECIDED)
        extrema = {
            field.name: jnp.where(
                keep,
                reduce_extremum(field, extrema[field.name], inside.extrema[field.name]),
                extrema[field.name],
            )
            for field in MEASURED_FIELDS
        }
    # The step's end counts unless the trajectory failed inside the step.
    counted = keep & ~inside_failed
    extrema = {
        field.name: jnp.where(
            counted,
            reduce_extremum(field, extrema[field.name], measured[field.name]),
            extrema[field.name],
        )
        for field in MEASURED_FIELDS
    }
    num_steps = lane.num_steps + 1
    decided = parts.decide(y[:4], lane.args, u)
    # As ``diffeqsolve`` ends: the event first, then the horizon, then the step budget.
    stopped = jnp.where(
        t >= t_max,
        Outcome.TIMEOUT,
        jnp.where(num_steps >= settings.max_steps, Outcome.SOLVER_FAILED, UNDECIDED),
    )
    outcome = jnp.where(decided != UNDECIDED, decided, stopped)
    if settings.in_step_samples:
        # The earliest instant decides: a failure inside the step comes before its end.
        outcome = jnp.where(inside_failed, inside.code, outcome)
        t = jnp.where(inside_failed, lane.t + inside.fraction * (lane.t_next - lane.t), t)
        y = jnp.where(inside_failed, inside.y, y)
    return lane._replace(
        y=y,
        t=t,
        t_next=t_next,
        solver_state=jax.tree.map(
            lambda new, old: jnp.where(keep, new, old), solver_state, lane.solver_state
        ),
        error_history=error_history,
        extrema=extrema,
        values=_vertex_values(measured) if parts.vertex else {},
        num_steps=num_steps,
        outcome=outcome.astype(jnp.int8),
    )


def _lane_result(lane: _Lane) -> dict:
    return {
        "outcome": lane.outcome,
        **lane.extrema,
        "t_end": lane.t,
        "num_steps": lane.num_steps,
        "final_state": lane.y[..., :4],
    }


def _select(mask, new, old):
    """Per-lane choice between two pytrees whose leaves have the lane axis first."""

    def one(a, b):
        return jnp.where(mask.reshape(mask.shape + (1,) * (a.ndim - 1)), a, b)

    return jax.tree.map(one, new, old)


_STATIC = ("controller", "allow_pulling", "structure", "lanes", "refill_every", "refill_lanes")


def _initial_result(state0, g, z_final, parts: _Parts, controller) -> dict:
    """Result at ``t = 0``: decided there (moving away, at the foot, below ground, undefined
    input), or ``UNDECIDED``."""
    state0 = start_state(state0)
    args = trajectory_args(controller, state0, g, z_final, parts.foot)
    u, measured = parts.measure(augmented_state(state0, args.cop_initial), args)
    return {
        "outcome": parts.decide(state0, args, u),
        **measured,
        "t_end": jnp.zeros_like(state0[0]),
        "num_steps": jnp.int32(0),
        "final_state": state0,
    }


def _initial_results(queue, count, g, z_final, parts, controller, block) -> dict:
    """:func:`_initial_result` of the first ``count`` rows, ``block`` rows at a time (so a
    short queue costs little); rows past the last block are left zero."""

    def one_block(rows):
        return jax.vmap(lambda state0: _initial_result(state0, g, z_final, parts, controller))(rows)

    def fill(i, results):
        start = i * block
        values = one_block(jax.lax.dynamic_slice_in_dim(queue, start, block))
        return jax.tree.map(
            lambda out, v: jax.lax.dynamic_update_slice_in_dim(out, v, start, 0), results, values
        )

    shapes = jax.eval_shape(one_block, queue[:block])
    empty = jax.tree.map(lambda a: jnp.zeros((queue.shape[0],) + a.shape[1:], a.dtype), shapes)
    return jax.lax.fori_loop(0, (count + block - 1) // block, fill, empty)


def integrate_queue(
    queue,
    count,
    g,
    z_final,
    *,
    controller,
    allow_pulling,
    settings,
    lanes,
    refill_every,
    refill_lanes,
) -> dict:
    """Simulate the first ``count`` states of ``queue`` on ``lanes`` vmapped lanes: the
    compiled :func:`integrate_queue_with` of ``settings``' structure, given its numbers
    (:mod:`vhip_jax.solve.run_time_numbers`), so that settings differing only in numbers
    share one compile. Arguments and results as for :func:`integrate_queue_with`, with
    ``settings`` the whole :class:`SolverSettings`."""
    return integrate_queue_with(
        queue,
        count,
        g,
        z_final,
        run_time_numbers(settings, queue.dtype),
        controller=controller,
        allow_pulling=allow_pulling,
        structure=program_structure(settings),
        lanes=lanes,
        refill_every=refill_every,
        refill_lanes=refill_lanes,
    )


@functools.partial(jax.jit, static_argnames=_STATIC)
def integrate_queue_with(
    queue,
    count,
    g,
    z_final,
    numbers,
    *,
    controller,
    allow_pulling,
    structure,
    lanes,
    refill_every,
    refill_lanes,
) -> dict:
    """Simulate the first ``count`` states of ``queue`` on ``lanes`` vmapped lanes.

    States decided at ``t = 0`` take no lane; the others are integrated in queue order.

    Args:
        queue: ``(capacity, 4)`` initial states ``(x0, z0, xd0, zd0)`` [m, m, m/s, m/s]
            (rows from ``count`` on are ignored).
        count: number of states to simulate (dynamic: one compile per capacity).
        g: gravitational acceleration [m/s^2].
        z_final: desired final height [m].
        numbers: the settings' numbers (:func:`~vhip_jax.solve.run_time_numbers.
            run_time_numbers`), given at run time.
        controller: the :class:`vhip_jax.Controller` (static).
        allow_pulling: as for :func:`vhip_jax.solve.dispatch.simulate_states`.
        structure: the settings' structure (:func:`~vhip_jax.solve.run_time_numbers.
            program_structure`, static).
        lanes: trajectories integrated side by side.
        refill_every: loop iterations between refills of finished lanes.
        refill_lanes: most lanes refilled at once (the others wait for the next refill).

    Returns:
        Per-state results keyed by the solver's result fields
        (``vhip_jax.core.result_fields.SOLVER_FIELDS``) and ``final_state``, each of shape
        ``(capacity,)`` (``(capacity, 4)``); rows from ``count`` on are undefined.
    """
    if queue.shape[0] % lanes:
        raise ValueError(f"queue capacity {queue.shape[0]} is not a multiple of lanes {lanes}")
    if min(lanes, refill_every, refill_lanes) < 1:
        raise ValueError(
            f"lanes, refill_every and refill_lanes must be >= 1, got {lanes}, {refill_every}, "
            f"{refill_lanes}"
        )
    settings = with_numbers(structure, numbers)
    parts = _parts(controller, allow_pulling, settings)
    capacity = queue.shape[0]
    refill_width = min(refill_lanes, lanes)
    t_floor = _clip_floor(settings.t_max, queue.dtype)
    start = jax.vmap(_start_lane, in_axes=(0, None, None, None, None, None))
    step = jax.vmap(_step_lane, in_axes=(0, None, None, None))

    initial = _initial_results(queue, count, g, z_final, parts, controller, lanes)
    to_solve = (jnp.arange(capacity) < count) & (initial["outcome"] == UNDECIDED)
    # The rows to integrate, in queue order, then ``capacity`` (no row).
    (order,) = jnp.nonzero(to_solve, size=capacity, fill_value=capacity)
    num_to_solve = jnp.sum(to_solve, dtype=jnp.int32)

    def started(position, gets):
        """Lanes at the start of row ``order[position]`` where ``gets``, idle elsewhere."""
        slot = jnp.where(gets, order[jnp.minimum(position, capacity - 1)], capacity).astype(
            jnp.int32
        )
        fresh = start(
            queue[jnp.minimum(slot, capacity - 1)], g, z_final, controller, parts, settings
        )
        return fresh._replace(
            slot=slot, outcome=jnp.where(gets, fresh.outcome, jnp.int8(IDLE_LANE))
        )

    def write(lane, results):
        """Store the results of the lanes whose trajectory ended; they become idle."""
        ended = (lane.outcome != UNDECIDED) & (lane.slot < capacity)
        # Other lanes write out of bounds, which drops the write.
        index = jnp.where(ended, lane.slot, capacity)
        results = jax.tree.map(
            lambda out, value: out.at[index].set(value, mode="drop"), results, _lane_result(lane)
        )
        idle = lane._replace(
            slot=jnp.where(ended, capacity, lane.slot),
            outcome=jnp.where(ended, jnp.int8(IDLE_LANE), lane.outcome),
        )
        return idle, results

    def refill(lane, taken):
        """Up to ``refill_width`` idle lanes take the next states; the others wait for the next
        refill. Starting only those keeps a refill's cost a fraction of a step's."""
        (lane_index,) = jnp.nonzero(lane.outcome != UNDECIDED, size=refill_width, fill_value=lanes)
        position = taken + jnp.arange(refill_width, dtype=jnp.int32)
        gets = (lane_index < lanes) & (position < num_to_solve)
        # A lane index of ``lanes`` (fewer idle lanes than ``refill_width``) is dropped.
        lane = jax.tree.map(
            lambda a, b: a.at[lane_index].set(b, mode="drop"), lane, started(position, gets)
        )
        return lane, taken + jnp.sum(gets, dtype=jnp.int32)

    def running(lane):
        return lane.outcome == UNDECIDED

    def steps(lane):
        return jax.lax.fori_loop(
            0,
            refill_every,
            lambda _, lane: _select(running(lane), step(lane, parts, settings, t_floor), lane),
            lane,
        )

    def cond(carry):
        lane, taken, _ = carry
        return jnp.any(running(lane)) | (taken < num_to_solve)

    def body(carry):
        # The results live outside the ``cond``: carried through one, they were copied
        # at each refill (a cost that grew with the queue's capacity).
        lane, taken, results = carry
        lane, results = write(steps(lane), results)
        lane, taken = jax.lax.cond(taken < num_to_solve, refill, lambda *c: c, lane, taken)
        return lane, taken, results

    # Every lane starts idle (zeros, never stepped or written) and is filled by refills, so
    # that every trajectory starts from the same compiled code (a start at another
    # width rounds differently).
    shapes = jax.eval_shape(
        lambda rows: start(rows, g, z_final, controller, parts, settings), queue[:lanes]
    )
    lane = jax.tree.map(lambda a: jnp.zeros(a.shape, a.dtype), shapes)._replace(
        slot=jnp.full(lanes, capacity, jnp.int32),
        outcome=jnp.full(lanes, IDLE_LANE, jnp.int8),
    )
    lane, taken = jax.lax.fori_loop(
        0, -(-lanes // refill_width), lambda _, c: refill(*c), (lane, jnp.int32(0))
    )
    _, _, results = jax.lax.while_loop(cond, body, (lane, taken, initial))
    return results
