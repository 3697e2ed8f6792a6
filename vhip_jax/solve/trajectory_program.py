"""The traced code of one trajectory with every accepted step kept: one
``diffrax.diffeqsolve`` until the state is decided (:mod:`.trajectory` compiles it, or loads
it from the executable cache without importing this module or diffrax)."""

import dataclasses

import diffrax
import jax
import jax.numpy as jnp

from vhip_jax.controllers import Controller
from vhip_jax.core.model import normalized_leg_force
from vhip_jax.core.outcomes import UNDECIDED, Outcome
from vhip_jax.solve.in_step import scan_step
from vhip_jax.solve.problem import (
    SOLVERS,
    augmented_state,
    error_norm,
    problem_functions,
    start_state,
    trajectory_args,
)
from vhip_jax.solve.run_time_numbers import with_numbers
from vhip_jax.solve.solver_adapter import pid_start


def benign_state(controller: Controller, params, tolerances):
    """A converged state: what a trajectory decided at t = 0 integrates instead, so that its
    solve stops at once."""
    z = controller.balance_height(params)
    omega = jnp.sqrt(params.g / jnp.abs(z))
    return jnp.stack([-0.1 * tolerances.position, z, 0.1 * tolerances.position * omega, 0.0 * z])


def solve_trajectory(y0, args, controller, allow_pulling, settings, saveat):
    """One diffrax solve of the augmented vector ``y0`` from ``t = 0`` until decided."""
    vector_field, _, decide = problem_functions(controller, allow_pulling, settings)[:3]
    term = diffrax.ODETerm(vector_field)
    solver = SOLVERS[settings.solver]()
    controller_pid = diffrax.PIDController(
        rtol=settings.rtol, atol=settings.atol, norm=error_norm(controller.foot_guard)
    )
    # The initial step from diffrax's own heuristic, computed here on the bare ODETerm:
    # inside diffeqsolve the term is wrapped and the heuristic falls back to dt0 = 0.01,
    # which at large |a| overflows and leaves a NaN step size that never recovers.
    t0 = jnp.zeros_like(y0[0])
    first_step_end, _ = pid_start(controller_pid, term, t0, settings.t_max, y0, args, solver)
    event = diffrax.Event(lambda t, y, args, **kwargs: decide(y[:4], args) != UNDECIDED)
    return diffrax.diffeqsolve(
        term,
        solver,
        t0=t0,
        t1=settings.t_max,
        dt0=first_step_end - t0,
        y0=y0,
        args=args,
        saveat=saveat,
        stepsize_controller=controller_pid,
        event=event,
        max_steps=settings.max_steps,
        throw=False,
    )


def solve_outcome(sol, decided):
    """Outcome after a solve: decided by the event, or why it stopped."""
    timed_out = sol.result == diffrax.RESULTS.successful  # reached t_max, no event
    stopped = jnp.where(timed_out, Outcome.TIMEOUT, Outcome.SOLVER_FAILED)
    return jnp.where(decided != UNDECIDED, decided, stopped).astype(jnp.int8)


def trajectory_arrays(state0, g, z_final, numbers, *, controller, allow_pulling, structure):
    settings = dataclasses.replace(with_numbers(structure, numbers), max_steps=structure.max_steps)
    problem = problem_functions(controller, allow_pulling, settings)
    vector_field, _, decide, sample_code, observe = problem
    state0 = start_state(state0)
    args = trajectory_args(controller, state0, g, z_final, settings.foot)
    initial = decide(state0, args)
    started = initial == UNDECIDED
    benign = benign_state(controller, args.params, settings.tolerances)
    y0 = augmented_state(jnp.where(started, state0, benign), args.cop_initial)
    saveat = diffrax.SaveAt(t0=True, steps=True)
    sol = solve_trajectory(y0, args, controller, allow_pulling, settings, saveat)
    finite = jnp.isfinite(sol.ts)
    last = jnp.max(jnp.where(finite, jnp.arange(sol.ts.shape[0]), 0))
    final = sol.ys[last]
    outcome = solve_outcome(sol, decide(final[:4], args))
    outcome = jnp.where(started, outcome, initial)
    # A state decided at the start keeps only its initial point.
    ts = jnp.where(started | (jnp.arange(sol.ts.shape[0]) == 0), sol.ts, jnp.inf)
    ys = sol.ys.at[0, :4].set(state0)
    if settings.in_step_samples:
        ts, ys, outcome = _first_failure_inside_steps(
            ts, ys, outcome, args, vector_field, observe, sample_code, settings
        )

    def input_force_and_cop(y):
        u, cop, lever = observe(y[:4], args)
        r = jnp.zeros_like(u) if cop is None else cop
        return u, normalized_leg_force(lever, u, args.params.g), r

    u, leg, r = jax.vmap(input_force_and_cop)(ys)
    return ts, ys, u, leg, r, outcome


def _first_failure_inside_steps(
    ts, ys, outcome, args, vector_field, observe, sample_code, settings
):
    """As the sweeps do: the earliest failure inside an accepted step (u < 0, a limit)
    decides, and the trajectory ends at that sample."""
    derivatives = jax.vmap(lambda t, y: vector_field(t, y, args))(ts, ys)
    steps = jnp.isfinite(ts[1:])

    def inside(y0, f0, y1, f1, h):
        return scan_step(
            y0,
            f0,
            y1,
            f1,
            h,
            args,
            observe=observe,
            sample_code=sample_code,
            num_samples=settings.in_step_samples,
        )

    scans = jax.vmap(inside)(ys[:-1], derivatives[:-1], ys[1:], derivatives[1:], ts[1:] - ts[:-1])
    fails = steps & (scans.code != UNDECIDED)
    failed, step = jnp.any(fails), jnp.argmax(fails)
    index = jnp.arange(ts.shape[0])
    t_fail = ts[step] + scans.fraction[step] * (ts[step + 1] - ts[step])
    ts = jnp.where(failed & (index > step + 1), jnp.inf, ts)
    ts = jnp.where(failed & (index == step + 1), t_fail, ts)
    ys = jnp.where(failed & (index == step + 1)[:, None], scans.y[step], ys)
    return ts, ys, jnp.where(failed, scans.code[step], outcome).astype(jnp.int8)
