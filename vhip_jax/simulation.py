"""Simulation of the VHIP under a controller with diffrax: one state or a vmapped batch.

The integrated vector is ``(x, z, xd, zd, p)`` with ``p = ln|x|`` (``dp/dt = xd / x``).
``p`` is not used by the dynamics: it is there so that the adaptive step-size control
itself sees the approach to the foot. Without it a ballistic phase (``u = 0``, a
polynomial in time that Runge-Kutta integrates exactly, with zero error estimate) lets the
step grow until it jumps past the moment the clipped controller switches on, or past
``x = 0``, and the state is wrongly declared failed.

Each trajectory stops at the first accepted step end where
:func:`vhip_jax.outcomes.classify_state` decides its fate (a diffrax event).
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
from vhip_jax.tracking_solver import ExtremaTrackingSolver

SOLVERS = {"tsit5": diffrax.Tsit5, "dopri5": diffrax.Dopri5, "dopri8": diffrax.Dopri8}


@dataclasses.dataclass(frozen=True)
class SolverSettings:
    """Integration settings (hashable: they are static arguments of the jitted batch).

    Attributes:
        solver: explicit Runge-Kutta method, a key of ``SOLVERS``.
        rtol, atol: relative and absolute tolerances of the PID step-size controller.
        t_max: horizon [s]; a state still undecided then is TIMEOUT.
        max_steps: step budget per trajectory (accepted and rejected); SOLVER_FAILED past it.
        tolerances: convergence and decision thresholds.
    """

    solver: str = "tsit5"
    # Chosen by measured step counts: on the Fig 6 slice rtol 1e-6 takes ~100 steps per
    # state against ~210 at 1e-8, with no state classified differently (experiments/).
    rtol: float = 1e-6
    atol: float = 1e-8
    t_max: float = 200.0
    max_steps: int = 20_000
    tolerances: BalanceTolerances = BalanceTolerances()


def _finite_rms_norm(y):
    """RMS norm that reads NaN as infinity.

    diffrax maps a NaN error estimate to inf, but the PID controller divides it by a
    scale built from the (possibly infinite) candidate state, and inf / inf = NaN would
    leave a NaN step size that never recovers. An infinite norm rejects the step and
    shrinks it by the minimum factor instead.
    """
    norm = optx.rms_norm(y)
    return jnp.where(jnp.isnan(norm), jnp.inf, norm)


#: Tighter settings for single trajectories (time series, plots, energy checks).
TRAJECTORY_SETTINGS = SolverSettings(rtol=1e-8, atol=1e-10)


class _Args(NamedTuple):
    params: ControlParameters
    x_initial: jnp.ndarray
    margin_initial: jnp.ndarray
    defined_at_foot: jnp.ndarray


def _make_args(controller: Controller, state0, g, z_final) -> _Args:
    """Per-trajectory constants: parameters and what the decision rule needs of the start."""
    params = ControlParameters(g, z_final, state0[1])
    # Whether the law is defined at x = 0 (the LIP) or singular there (20): evaluated once.
    at_foot = jnp.isfinite(controller.command(state0.at[0].set(0.0), params))
    return _Args(params, state0[0], controller.singularity_margin(state0, params), at_foot)


class BatchResult(NamedTuple):
    """Per-state results of :func:`simulate_batch` (each of shape ``(N,)``, state ``(N, 4)``).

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


def _problem(controller: Controller, allow_pulling: bool, settings: SolverSettings):
    """Vector field, step-end measurement and stopping rule for one controller."""
    pulling = _effective_pulling(controller, allow_pulling)

    def vector_field(t, y, args):
        state = y[:4]
        u = controller.command(state, args.params)
        xdd, zdd = vhip_acceleration(state, u, args.params.g)
        return jnp.stack([y[2], y[3], xdd, zdd, y[2] / y[0]])

    def measure(y, args):
        state = y[:4]
        u = controller.command(state, args.params)
        return u, normalized_leg_force(state, u, args.params.g), state[1]

    def decide(state, args):
        u = controller.command(state, args.params)
        z_target = controller.balance_height(args.params)
        margin = controller.singularity_margin(state, args.params)
        return classify_state(
            state, u, z_target, args.x_initial, margin, args.margin_initial,
            args.defined_at_foot, pulling, settings.tolerances,
        )

    return vector_field, measure, decide


def _solve(state0, g, z_final, controller, allow_pulling, settings, saveat):
    """One diffrax solve from ``state0``; returns the solution and the initial decision."""
    vector_field, measure, decide = _problem(controller, allow_pulling, settings)
    args = _make_args(controller, state0, g, z_final)
    params = args.params

    # States decided before any step (at the foot, below ground, undefined input, ...) are
    # replaced by a benign converged state so that they cannot stall the batch.
    initial = decide(state0, args)
    tol = settings.tolerances
    omega = jnp.sqrt(g / jnp.abs(controller.balance_height(params)))
    benign = jnp.stack(
        [-0.1 * tol.position, controller.balance_height(params), 0.1 * tol.position * omega, 0.0]
    )
    start = jnp.where(initial == UNDECIDED, state0, benign)
    y0 = jnp.concatenate([start, jnp.log(jnp.abs(start[:1]))])

    term = diffrax.ODETerm(vector_field)
    solver = ExtremaTrackingSolver(SOLVERS[settings.solver](), measure)
    controller_pid = diffrax.PIDController(
        rtol=settings.rtol, atol=settings.atol, norm=_finite_rms_norm
    )
    # The initial step from diffrax's own heuristic, computed here on the bare ODETerm:
    # inside diffeqsolve the term is wrapped and the heuristic falls back to dt0 = 0.01,
    # which at large |a| overflows and leaves a NaN step size that never recovers.
    dt0, _ = controller_pid.init(
        term, 0.0, settings.t_max, y0, None, args, solver.func, solver.error_order(term)
    )
    event = diffrax.Event(lambda t, y, args, **kwargs: decide(y[:4], args) != UNDECIDED)
    sol = diffrax.diffeqsolve(
        term,
        solver,
        t0=0.0,
        t1=settings.t_max,
        dt0=dt0,
        y0=y0,
        args=args,
        saveat=saveat,
        stepsize_controller=controller_pid,
        event=event,
        max_steps=settings.max_steps,
        throw=False,
    )
    return sol, initial, decide, args


def _final_outcome(sol, initial, final_state, decide, args):
    decided = decide(final_state, args)
    max_steps = sol.result == diffrax.RESULTS.max_steps_reached
    timed_out = (sol.result == diffrax.RESULTS.successful) | (
        (sol.result == diffrax.RESULTS.event_occurred) & (decided == UNDECIDED)
    )
    outcome = jnp.where(
        decided != UNDECIDED,
        decided,
        jnp.where(max_steps, Outcome.SOLVER_FAILED, jnp.where(timed_out, Outcome.TIMEOUT, Outcome.SOLVER_FAILED)),
    ).astype(jnp.int8)
    return jnp.where(initial == UNDECIDED, outcome, initial).astype(jnp.int8)


def _simulate_one(state0, g, z_final, controller, allow_pulling, settings):
    saveat = diffrax.SaveAt(t1=True, solver_state=True)
    sol, initial, decide, args = _solve(state0, g, z_final, controller, allow_pulling, settings, saveat)
    final_state = sol.ys[-1, :4]
    extrema = sol.solver_state[1]
    started = initial == UNDECIDED
    _, measure, _ = _problem(controller, allow_pulling, settings)
    u0, leg0, _ = measure(state0, args)
    pick = lambda run, at_start: jnp.where(started, run, at_start)  # noqa: E731
    return BatchResult(
        outcome=_final_outcome(sol, initial, final_state, decide, args),
        min_u=pick(extrema.min_input, u0),
        max_leg_force=pick(extrema.max_leg_force, leg0),
        max_z=pick(extrema.max_height, state0[1]),
        t_end=pick(sol.ts[-1], 0.0),
        num_steps=pick(sol.stats["num_steps"], 0).astype(jnp.int32),
        final_state=pick(final_state, state0),
    )


@functools.partial(jax.jit, static_argnames=("controller_name", "allow_pulling", "settings"))
def simulate_batch(
    initial_states,
    g,
    z_final,
    *,
    controller_name: str,
    allow_pulling: bool = False,
    settings: SolverSettings = SolverSettings(),
) -> BatchResult:
    """Simulate every initial state of a batch (vmapped, one compile per batch shape).

    Args:
        initial_states: ``(N, 4)`` array of ``(x0, z0, xd0, zd0)`` [m, m, m/s, m/s].
        g: gravitational acceleration [m/s^2].
        z_final: desired final height [m].
        controller_name: a key of ``vhip_jax.controllers.CONTROLLERS``.
        allow_pulling: apply ``u < 0`` instead of stopping with PULLED.
        settings: :class:`SolverSettings`.
    """
    controller = get_controller(controller_name)
    one = functools.partial(
        _simulate_one,
        controller=controller,
        allow_pulling=allow_pulling,
        settings=settings,
    )
    return jax.vmap(one, in_axes=(0, None, None))(initial_states, g, z_final)


def _initial_outcome_one(state0, g, z_final, controller, allow_pulling, settings):
    _, _, decide = _problem(controller, allow_pulling, settings)
    return decide(state0, _make_args(controller, state0, g, z_final))


@functools.partial(jax.jit, static_argnames=("controller_name", "allow_pulling", "settings"))
def initial_outcomes(
    initial_states,
    g,
    z_final,
    *,
    controller_name: str,
    allow_pulling: bool = False,
    settings: SolverSettings = SolverSettings(),
):
    """Outcome codes already decided at ``t = 0`` (int8, ``UNDECIDED`` = -1 elsewhere).

    The same rule :func:`simulate_batch` applies before its first step, so a sweep can
    leave these states out of the (costly) vmapped solves and fill them in directly.
    """
    controller = get_controller(controller_name)
    one = functools.partial(
        _initial_outcome_one, controller=controller, allow_pulling=allow_pulling,
        settings=settings,
    )
    return jax.vmap(one, in_axes=(0, None, None))(initial_states, g, z_final)


def decided_at_start(initial_states, g, z_final, controller_name: str, codes) -> BatchResult:
    """The :class:`BatchResult` of states decided at ``t = 0`` (NumPy, no solve needed)."""
    import numpy as np

    controller = get_controller(controller_name)
    states = np.asarray(initial_states)
    columns = jnp.asarray(states.T)
    params = ControlParameters(g, z_final, columns[1])
    u = np.asarray(controller.command(columns, params))
    return BatchResult(
        outcome=np.asarray(codes, np.int8),
        min_u=u,
        max_leg_force=np.asarray(normalized_leg_force(columns, jnp.asarray(u), g)),
        max_z=states[:, 1].copy(),
        t_end=np.zeros(len(states)),
        num_steps=np.zeros(len(states), np.int32),
        final_state=states.copy(),
    )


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
    saveat = diffrax.SaveAt(t0=True, steps=True)
    sol, initial, decide, args = _solve(state0, g, z_final, controller, allow_pulling, settings, saveat)
    _, measure, _ = _problem(controller, allow_pulling, settings)
    finite = jnp.isfinite(sol.ts)
    last = jnp.max(jnp.where(finite, jnp.arange(sol.ts.shape[0]), 0))
    outcome = _final_outcome(sol, initial, sol.ys[last, :4], decide, args)
    started = initial == UNDECIDED
    # A state decided at the start keeps only its initial point.
    ts = jnp.where(started | (jnp.arange(sol.ts.shape[0]) == 0), sol.ts, jnp.inf)
    ys = sol.ys.at[0, :4].set(state0)
    u, leg, _ = jax.vmap(measure, in_axes=(0, None))(ys, args)
    return ts, ys, u, leg, outcome
