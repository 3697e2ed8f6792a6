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
from vhip_jax.core.outcomes import UNDECIDED, Outcome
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
from vhip_jax.solve.lane_loop import initial_results, run_lanes
from vhip_jax.solve.sampled_lanes import integrate_sampled
from vhip_jax.solve.run_time_numbers import program_structure, run_time_numbers, with_numbers
from vhip_jax.solve.settings import SolverSettings
from vhip_jax.solve.solver_adapter import pid_adapt, pid_start, previous_float
from vhip_jax.solve.unrolled_runge_kutta import UnrolledRungeKutta


#: Loop iterations between refills (measured by a one-off study, since removed:
#: ``results/bench/lanes_2026-12-13.txt``).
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


_STATIC = ("controller", "allow_pulling", "structure", "lanes", "refill_every", "refill_lanes")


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
    if settings.sampled:
        return integrate_sampled(
            queue,
            count,
            g,
            z_final,
            settings,
            controller=controller,
            allow_pulling=allow_pulling,
            lanes=lanes,
            refill_every=refill_every,
            refill_lanes=refill_lanes,
        )
    parts = _parts(controller, allow_pulling, settings)
    t_floor = _clip_floor(settings.t_max, queue.dtype)
    start = jax.vmap(_start_lane, in_axes=(0, None, None, None, None, None))
    step = jax.vmap(_step_lane, in_axes=(0, None, None, None))
    initial = initial_results(queue, count, g, z_final, parts, controller, lanes)
    return run_lanes(
        queue,
        count,
        initial,
        start=lambda rows: start(rows, g, z_final, controller, parts, settings),
        step=lambda lane: step(lane, parts, settings, t_floor),
        result=_lane_result,
        lanes=lanes,
        refill_every=refill_every,
        refill_lanes=refill_lanes,
    )
