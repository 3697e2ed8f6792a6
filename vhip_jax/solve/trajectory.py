"""One trajectory with every accepted step kept: one ``diffrax.diffeqsolve``, with JAX in
float64 in the calling thread (``jax.enable_x64``), whatever the process's setting; under
digital control (``settings.sampled``) the sweep's sampled lane program, sample by sample
(:mod:`.sampled_trajectory`)."""

import dataclasses
import functools
from typing import NamedTuple

import diffrax
import jax
import jax.numpy as jnp

from vhip_jax.controllers.plugins import as_controller
from vhip_jax.controllers import Controller
from vhip_jax.core.model import normalized_leg_force
from vhip_jax.core.outcomes import UNDECIDED, Outcome
from vhip_jax.solve.problem import (
    SOLVERS,
    augmented_state,
    error_norm,
    problem_functions,
    start_state,
    trajectory_args,
)
from vhip_jax.solve.in_step import scan_step
from vhip_jax.solve.executable_cache import cache_key, load_or_compile, named_for_key
from vhip_jax.solve.run_time_numbers import (
    numbers_like,
    program_structure,
    run_time_numbers,
    with_numbers,
)
from vhip_jax.solve.sampled_trajectory import sampled_points
from vhip_jax.solve.settings import TRAJECTORY_SETTINGS, SolverSettings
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


class Trajectory(NamedTuple):
    """Time series of one simulation (accepted step ends; under digital control the samples
    and the interior points of :mod:`.sampled_trajectory`).

    Attributes:
        t: times [s], shape ``(K,)``.
        state: ``(K, 4)`` states ``(x, z, xd, zd)`` [m, m, m/s, m/s].
        u: commanded input [1/s^2].
        leg_force: normalized leg force u |q - r| / g [-] (the leg from the CoP).
        outcome: final :class:`Outcome`.
        r: the CoP [m] (held inside the foot); 0 for a point foot or a law without a CoP.
    """

    t: jnp.ndarray
    state: jnp.ndarray
    u: jnp.ndarray
    leg_force: jnp.ndarray
    outcome: Outcome
    r: jnp.ndarray


@jax.enable_x64(True)
def simulate_trajectory(
    initial_state,
    g: float,
    z_final: float,
    *,
    controller,
    allow_pulling: bool = False,
    settings: SolverSettings = TRAJECTORY_SETTINGS,
    max_points: int = 20_000,
) -> Trajectory:
    """Simulate one initial state ``(x0, z0, xd0, zd0)`` [m, m, m/s, m/s] and keep every
    accepted step.

    Under digital control (``settings.control_rate``, ``settings.control_delay``) the law
    is sampled and held as in a sweep (``docs/digital.md``): the outcome and the last time
    are those of :func:`vhip_jax.simulate_states` for the same state and settings, and the
    series holds the samples and the exact flow at 7 points inside each interval, ``u`` and
    ``r`` as held (see :mod:`vhip_jax.solve.sampled_trajectory`). ``rtol``, ``atol`` and
    ``max_steps`` do not apply; the trajectory runs to ``t_max`` at most.

    Args:
        g: gravitational acceleration [m/s^2].
        z_final: desired final height [m].
        controller: a :class:`Controller`, a built-in name or a plug-in import path.
        allow_pulling: apply ``u < 0`` instead of stopping with PULLED.
        settings: solver settings (tighter than a sweep's by default).
        max_points: bound on the saved steps (and the step budget) of this one solve; when
            sampled, on the points kept (>= 3): past it, every 2^m-th sample only, without
            interior points, and the deciding point.
    """
    controller = as_controller(controller)
    if settings.sampled:
        points = sampled_points(
            initial_state,
            g,
            z_final,
            controller=controller,
            allow_pulling=allow_pulling,
            settings=settings,
            max_points=max_points,
        )
        return Trajectory(
            points.t, points.state, points.u, points.leg_force, Outcome(points.outcome), points.r
        )
    settings = dataclasses.replace(settings, max_steps=max_points)
    state0 = jnp.asarray(initial_state, dtype=float)
    # One program per structure (the step budget, the saved steps' buffer, stays in it).
    structure = dataclasses.replace(program_structure(settings), max_steps=max_points)
    program = _trajectory_program(controller, allow_pulling, structure, state0.dtype)
    result = program(
        state0,
        jnp.asarray(g, float),
        jnp.asarray(z_final, float),
        run_time_numbers(settings, state0.dtype),
    )
    t, ys, u, leg, r, outcome = (jax.device_get(v) for v in result)
    keep = jnp.isfinite(t)
    return Trajectory(t[keep], ys[keep, :4], u[keep], leg[keep], Outcome(int(outcome)), r[keep])


#: Compiled trajectory programs kept in memory (per law and settings' structure).
TRAJECTORY_PROGRAMS_KEPT = 8


@functools.lru_cache(maxsize=TRAJECTORY_PROGRAMS_KEPT)
def _trajectory_program(controller, allow_pulling, structure, dtype):
    """The compiled :func:`_trajectory_arrays` of a law and a settings' ``structure``, for
    ``(state0, g, z_final, numbers)``: loaded from the executable cache where it was kept
    (neither traced nor compiled: about 1 s a law of every ``vhip-roa simulate`` and of the
    paper's claims), else compiled. It is kept only where equinox's runtime checks give NaN
    (``EQX_ON_ERROR=nan``, as the CLI sets): raising, they are host callbacks, which an
    executable cannot hold."""
    scalar = jax.ShapeDtypeStruct((), dtype)
    numbers = jax.tree.map(
        lambda a: jax.ShapeDtypeStruct(a.shape, a.dtype), numbers_like(structure, dtype)
    )
    arguments = (jax.ShapeDtypeStruct((4,), dtype), scalar, scalar, numbers)
    devices = jax.local_devices()[:1]
    key = cache_key(controller, allow_pulling, structure, None, devices, arguments, "trajectory")
    spec = (controller, allow_pulling, structure, key)
    renamed = _TrajectoryWhenLowered(spec, "_fresh")
    return load_or_compile(_TrajectoryWhenLowered(spec), arguments, key, renamed=renamed)


class _TrajectoryWhenLowered:
    """:func:`_trajectory_arrays` of ``spec`` jitted under its cache key's name (with
    ``suffix``), built when lowered."""

    def __init__(self, spec: tuple, suffix: str = ""):
        self.spec, self.suffix = spec, suffix

    def lower(self, *arguments):
        controller, allow_pulling, structure, key = self.spec
        function = functools.partial(
            _trajectory_arrays,
            controller=controller,
            allow_pulling=allow_pulling,
            structure=structure,
        )
        program = jax.jit(function) if key is None else named_for_key(function, key, self.suffix)
        return program.lower(*arguments)


def _trajectory_arrays(state0, g, z_final, numbers, *, controller, allow_pulling, structure):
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


@dataclasses.dataclass(frozen=True)
class TrajectoryRun:
    """One simulated trajectory and what it was simulated from.

    Attributes:
        controller: controller name.
        initial_state: ``(x0, z0, xd0, zd0)`` [m, m, m/s, m/s].
        trajectory: the :class:`Trajectory`.
    """

    controller: str
    initial_state: tuple
    trajectory: Trajectory


def simulate_runs(
    states,
    controllers,
    g: float,
    z_final: float,
    allow_pulling: bool,
    settings: SolverSettings = TRAJECTORY_SETTINGS,
) -> list:
    """Simulate every combination of ``states`` [m, m, m/s, m/s] and ``controllers``
    (controllers or names), controller by controller; ``g`` [m/s^2], ``z_final`` [m];
    ``settings`` as for :func:`simulate_trajectory` (a config's foot and limits, say)."""
    resolved = [as_controller(c) for c in controllers]
    return [
        TrajectoryRun(
            controller.name,
            tuple(float(v) for v in state),
            simulate_trajectory(
                state,
                g,
                z_final,
                controller=controller,
                allow_pulling=allow_pulling,
                settings=settings,
            ),
        )
        for controller in resolved
        for state in states
    ]
