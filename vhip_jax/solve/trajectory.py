"""One trajectory with every accepted step kept: one ``diffrax.diffeqsolve``
(:mod:`.trajectory_program`), with JAX in float64 in the calling thread
(``jax.enable_x64``), whatever the process's setting; under digital control
(``settings.sampled``) the sweep's sampled lane program, sample by sample
(:mod:`.sampled_trajectory`). A program loaded from the executable cache needs neither
diffrax nor the traced modules: they are imported only to trace one."""

import dataclasses
import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp

from vhip_jax.controllers.plugins import as_controller
from vhip_jax.core.outcomes import Outcome
from vhip_jax.solve.executable_cache import (
    abstract,
    cache_key,
    equinox_error_mode,
    load_or_compile_jitted,
)
from vhip_jax.solve.run_time_numbers import numbers_like, program_structure, run_time_numbers
from vhip_jax.solve.settings import TRAJECTORY_SETTINGS, SolverSettings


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
        from vhip_jax.solve.sampled_trajectory import sampled_points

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


def one_state_arguments(structure, dtype) -> tuple:
    """What a program of one trajectory is lowered for: ``(state0, g, z_final, numbers)``,
    the numbers of the settings' ``structure`` (:mod:`.run_time_numbers`)."""
    scalar = jax.ShapeDtypeStruct((), dtype)
    numbers = abstract(numbers_like(structure, dtype))
    return jax.ShapeDtypeStruct((4,), dtype), scalar, scalar, numbers


#: Compiled trajectory programs kept in memory (per law and settings' structure).
TRAJECTORY_PROGRAMS_KEPT = 8


@functools.lru_cache(maxsize=TRAJECTORY_PROGRAMS_KEPT)
def _trajectory_program(controller, allow_pulling, structure, dtype):
    """The compiled :func:`~vhip_jax.solve.trajectory_program.trajectory_arrays` of a law
    and a settings' ``structure``, for ``(state0, g, z_final, numbers)``: loaded from the
    executable cache where it was kept (neither traced nor compiled, nor diffrax imported:
    about 1.5 s a law of every ``vhip-roa simulate`` and of the paper's claims), else
    compiled. It is kept only where equinox's runtime checks give NaN (``EQX_ON_ERROR=nan``,
    as the CLI sets): raising, they are host callbacks, which an executable cannot hold."""
    arguments = one_state_arguments(structure, dtype)
    devices = jax.local_devices()[:1]
    key = None
    if equinox_error_mode() != "raise":  # raising, its checks are host callbacks: not kept
        key = cache_key(
            controller, allow_pulling, structure, None, devices, arguments, "trajectory"
        )

    def build():
        from vhip_jax.solve.trajectory_program import trajectory_arrays

        return functools.partial(
            trajectory_arrays,
            controller=controller,
            allow_pulling=allow_pulling,
            structure=structure,
        )

    return load_or_compile_jitted(build, arguments, key, devices)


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
