"""The VHIP under a controller as a diffrax problem, and the simulation of one trajectory.

The problem (vector field, measurements, stopping rule) is shared with the sweeps, which
integrate it on refilled lanes (:mod:`vhip_jax.lane_queue`); a single trajectory with every
step kept is one ``diffrax.diffeqsolve`` here.

The integrated vector is ``(x, z, xd, zd, p)`` with ``p = ln|x|`` (``dp/dt = xd / x``) for
controllers with a foot guard (``Controller.foot_guard``), a constant otherwise.
``p`` is not used by the dynamics: it is there so that the adaptive step-size control
itself sees the approach to the foot. Without it a ballistic phase (``u = 0``, a
polynomial in time that Runge-Kutta integrates exactly, with zero error estimate) lets the
step grow until it jumps past the moment the clipped controller switches on, or past
``x = 0``, and the state is wrongly declared failed.

Each trajectory stops at the first accepted step end where
:func:`vhip_jax.outcomes.classify_state` decides its fate (a diffrax event here).
"""

import dataclasses
import functools
from typing import NamedTuple

import diffrax
import jax
import jax.numpy as jnp
import optimistix as optx

from vhip_jax.controllers import Controller, get_controller
from vhip_jax.model import ControlParameters, normalized_leg_force, vhip_acceleration
from vhip_jax.outcomes import UNDECIDED, BalanceTolerances, Outcome, classify_state
from vhip_jax.unrolled_solver import UnrolledRungeKutta

#: Methods by config name. The plain names run diffrax's tableaus with unrolled stages
#: (several times faster under vmap, see ``unrolled_solver``); ``*_diffrax`` are diffrax's
#: own solver classes, kept for comparison.
SOLVERS = {
    "tsit5": lambda: UnrolledRungeKutta(diffrax.Tsit5),
    "dopri5": lambda: UnrolledRungeKutta(diffrax.Dopri5),
    "dopri8": lambda: UnrolledRungeKutta(diffrax.Dopri8),
    "tsit5_diffrax": diffrax.Tsit5,
    "dopri5_diffrax": diffrax.Dopri5,
}
PRECISIONS = {"float64": jnp.float64, "float32": jnp.float32}


@dataclasses.dataclass(frozen=True)
class SolverSettings:
    """Integration settings (hashable: they are static arguments of the jitted batch).

    Attributes:
        solver: explicit Runge-Kutta method, a key of ``SOLVERS``.
        rtol, atol: relative and absolute tolerances of the PID step-size controller.
        t_max: horizon [s]; a state still undecided then is TIMEOUT.
        max_steps: step budget per trajectory (accepted and rejected); SOLVER_FAILED past it.
        precision: ``"float64"`` (default) or ``"float32"`` for the batched solves; float32
            is faster on GPUs but may need more steps at tight tolerances.
        tolerances: convergence and decision thresholds.
    """

    solver: str = "tsit5"
    # Chosen by measured step counts: on the Fig 6 slice rtol 1e-6 takes ~100 steps per
    # state against ~210 at 1e-8, with no state classified differently (experiments/).
    rtol: float = 1e-6
    atol: float = 1e-8
    t_max: float = 200.0
    max_steps: int = 20_000
    precision: str = "float64"
    tolerances: BalanceTolerances = BalanceTolerances()


def error_norm(foot_guard: bool):
    """RMS norm of the scaled error that reads NaN as infinity.

    diffrax maps a NaN error estimate to inf, but the PID controller divides it by a
    scale built from the (possibly infinite) candidate state, and inf / inf = NaN would
    leave a NaN step size that never recovers. An infinite norm rejects the step and
    shrinks it by the minimum factor instead. Without the foot guard the ``ln|x|``
    component is constant and left out, so the tolerances mean the same for every law.
    """
    components = 5 if foot_guard else 4

    def norm(y):
        value = optx.rms_norm(y[:components])
        return jnp.where(jnp.isnan(value), jnp.inf, value)

    return norm


#: Tighter settings for single trajectories (time series, plots, energy checks).
TRAJECTORY_SETTINGS = SolverSettings(rtol=1e-8, atol=1e-10)


class TrajectoryArgs(NamedTuple):
    """Per-trajectory constants of the vector field and the stopping rule.

    Attributes:
        params: g, z_final, z0 of the controller.
        x_initial: initial x [m], to tell DIVERGED from PASSED_FOOT.
        margin_initial: the controller's singularity margin at the start [-].
        defined_at_foot: whether the controller's input is finite at x = 0.
    """

    params: ControlParameters
    x_initial: jnp.ndarray
    margin_initial: jnp.ndarray
    defined_at_foot: jnp.ndarray


def trajectory_args(controller: Controller, state0, g, z_final) -> TrajectoryArgs:
    """Per-trajectory constants: parameters and what the decision rule needs of the start."""
    params = ControlParameters(g, z_final, state0[1])
    # Whether the law is defined at x = 0 (the LIP) or singular there (20): evaluated once.
    at_foot = jnp.isfinite(controller.command(state0.at[0].set(0.0), params))
    return TrajectoryArgs(params, state0[0], controller.singularity_margin(state0, params), at_foot)


class BatchResult(NamedTuple):
    """Per-state results of :func:`vhip_jax.batch_runner.simulate_states`, each of shape
    ``(N,)`` (``final_state``: ``(N, 4)``).

    Attributes:
        outcome: :class:`vhip_jax.outcomes.Outcome` code (int8).
        min_u: smallest input commanded [1/s^2].
        max_leg_force: largest normalized leg force u |q| / g [-].
        max_z: largest CoM height [m].
        t_end: time at which the fate was decided (or the solve stopped) [s].
        num_steps: solver steps taken, accepted and rejected.
        final_state: ``(x, z, xd, zd)`` at ``t_end``.
    """

    outcome: jnp.ndarray
    min_u: jnp.ndarray
    max_leg_force: jnp.ndarray
    max_z: jnp.ndarray
    t_end: jnp.ndarray
    num_steps: jnp.ndarray
    final_state: jnp.ndarray


def _effective_pulling(controller: Controller, allow_pulling: bool) -> bool:
    # Pulling only changes anything for a law that can command u < 0.
    return allow_pulling and controller.may_pull


def problem_functions(controller: Controller, allow_pulling: bool, settings: SolverSettings):
    """``(vector_field, measure, decide)`` of one controller.

    ``vector_field(t, y, args)``: derivative of the augmented vector ``y``;
    ``measure(y, args)``: ``(u, leg force, z)`` for the running extrema;
    ``decide(state, args, u=None)``: an :class:`Outcome` code or ``UNDECIDED``.
    """
    pulling = _effective_pulling(controller, allow_pulling)

    def vector_field(t, y, args):
        state = y[:4]
        u = controller.command(state, args.params)
        xdd, zdd = vhip_acceleration(state, u, args.params.g)
        log_distance_rate = y[2] / y[0] if controller.foot_guard else jnp.zeros_like(y[4])
        return jnp.stack([y[2], y[3], xdd, zdd, log_distance_rate])

    def measure(y, args):
        state = y[:4]
        u = controller.command(state, args.params)
        return u, normalized_leg_force(state, u, args.params.g), state[1]

    def decide(state, args, u=None):
        # ``u``: the input at ``state`` when the caller has it already.
        u = controller.command(state, args.params) if u is None else u
        z_target = controller.balance_height(args.params)
        margin = controller.singularity_margin(state, args.params)
        return classify_state(
            state, u, z_target, args.x_initial, margin, args.margin_initial,
            args.defined_at_foot, pulling, settings.tolerances,
        )

    return vector_field, measure, decide


def _benign_state(controller, params, tolerances):
    """A converged state: what a trajectory decided at t = 0 integrates instead, so that its
    solve stops at once."""
    z = controller.balance_height(params)
    omega = jnp.sqrt(params.g / jnp.abs(z))
    return jnp.stack(
        [-0.1 * tolerances.position, z, 0.1 * tolerances.position * omega, 0.0 * z]
    )


def augmented_state(state):
    """``(x, z, xd, zd, ln|x|)``: the integrated vector of ``state``."""
    return jnp.concatenate([state, jnp.log(jnp.abs(state[:1]))])


def _solve(y0, args, controller, allow_pulling, settings, saveat):
    """One diffrax solve of the augmented vector ``y0`` from ``t = 0`` until decided."""
    vector_field, _, decide = problem_functions(controller, allow_pulling, settings)
    term = diffrax.ODETerm(vector_field)
    solver = SOLVERS[settings.solver]()
    controller_pid = diffrax.PIDController(
        rtol=settings.rtol, atol=settings.atol, norm=error_norm(controller.foot_guard)
    )
    # The initial step from diffrax's own heuristic, computed here on the bare ODETerm:
    # inside diffeqsolve the term is wrapped and the heuristic falls back to dt0 = 0.01,
    # which at large |a| overflows and leaves a NaN step size that never recovers.
    t0 = jnp.zeros_like(y0[0])
    first_step_end, _ = controller_pid.init(
        term, t0, settings.t_max, y0, None, args, solver.func, solver.error_order(term)
    )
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


def _solve_outcome(sol, decided):
    """Outcome after a solve: decided by the event, or why it stopped."""
    timed_out = sol.result == diffrax.RESULTS.successful  # reached t_max, no event
    stopped = jnp.where(timed_out, Outcome.TIMEOUT, Outcome.SOLVER_FAILED)
    return jnp.where(decided != UNDECIDED, decided, stopped).astype(jnp.int8)


class Trajectory(NamedTuple):
    """Time series of one simulation (accepted step ends).

    Attributes:
        t: times [s], shape ``(K,)``.
        state: ``(K, 4)`` states ``(x, z, xd, zd)`` [m, m, m/s, m/s].
        u: commanded input [1/s^2].
        leg_force: normalized leg force u |q| / g [-].
        outcome: final :class:`Outcome`.
    """

    t: jnp.ndarray
    state: jnp.ndarray
    u: jnp.ndarray
    leg_force: jnp.ndarray
    outcome: Outcome


def simulate_trajectory(
    initial_state,
    g: float,
    z_final: float,
    *,
    controller_name: str,
    allow_pulling: bool = False,
    settings: SolverSettings = TRAJECTORY_SETTINGS,
    max_points: int = 20_000,
) -> Trajectory:
    """Simulate one initial state ``(x0, z0, xd0, zd0)`` and keep every accepted step.

    ``max_points`` bounds the saved steps (and the step budget) of this one solve.
    """
    settings = dataclasses.replace(settings, max_steps=max_points)
    get_controller(controller_name)  # a clear KeyError before tracing
    state0 = jnp.asarray(initial_state, dtype=float)
    result = _trajectory_arrays(
        state0, jnp.asarray(g, float), jnp.asarray(z_final, float),
        controller_name, allow_pulling, settings,
    )
    t, ys, u, leg, outcome = (jax.device_get(v) for v in result)
    keep = jnp.isfinite(t)
    return Trajectory(t[keep], ys[keep, :4], u[keep], leg[keep], Outcome(int(outcome)))


@functools.partial(jax.jit, static_argnums=(3, 4, 5))
def _trajectory_arrays(state0, g, z_final, controller_name, allow_pulling, settings):
    controller = get_controller(controller_name)
    _, measure, decide = problem_functions(controller, allow_pulling, settings)
    args = trajectory_args(controller, state0, g, z_final)
    initial = decide(state0, args)
    started = initial == UNDECIDED
    benign = _benign_state(controller, args.params, settings.tolerances)
    y0 = augmented_state(jnp.where(started, state0, benign))
    saveat = diffrax.SaveAt(t0=True, steps=True)
    sol = _solve(y0, args, controller, allow_pulling, settings, saveat)
    finite = jnp.isfinite(sol.ts)
    last = jnp.max(jnp.where(finite, jnp.arange(sol.ts.shape[0]), 0))
    final = sol.ys[last]
    outcome = _solve_outcome(sol, decide(final[:4], args))
    outcome = jnp.where(started, outcome, initial)
    # A state decided at the start keeps only its initial point.
    ts = jnp.where(started | (jnp.arange(sol.ts.shape[0]) == 0), sol.ts, jnp.inf)
    ys = sol.ys.at[0, :4].set(state0)
    u, leg, _ = jax.vmap(measure, in_axes=(0, None))(ys, args)
    return ts, ys, u, leg, outcome
