"""The VHIP under a controller as a diffrax problem: vector field, measurements, stopping rule.

Shared by the sweeps, which integrate it on refilled lanes (:mod:`.lane_queue`), and by
single trajectories (:mod:`.trajectory`).

The integrated vector is ``(x, z, xd, zd, p)`` with ``p = ln|x|`` (``dp/dt = xd / x``) for
controllers with a foot guard (``Controller.foot_guard``), a constant otherwise.
``p`` is not used by the dynamics: it is there so that the adaptive step-size control
itself sees the approach to the foot. Without it a ballistic phase (``u = 0``, a
polynomial in time that Runge-Kutta integrates exactly, with zero error estimate) lets the
step grow until it jumps past the moment the clipped controller switches on, or past
``x = 0``, and the state is wrongly declared failed.

Each trajectory stops at the first accepted step end where
:func:`vhip_jax.solve.decision.classify_state` decides its fate.
"""

from typing import NamedTuple

import diffrax
import jax.numpy as jnp
import optimistix as optx

from vhip_jax.controllers import Controller
from vhip_jax.core.foot import Foot, cop_saturation, saturated_cop
from vhip_jax.core.model import ControlParameters, lever_state, vhip_acceleration
from vhip_jax.core.result_fields import COP_SATURATION, MEASURED_FIELDS
from vhip_jax.solve.decision import classify_state, first_match, instant_events
from vhip_jax.solve.settings import SolverSettings
from vhip_jax.solve.unrolled_runge_kutta import UnrolledRungeKutta

#: Solver of each of ``vhip_jax.solve.settings.METHODS``.
SOLVERS = {
    "tsit5": lambda: UnrolledRungeKutta(diffrax.Tsit5),
    "dopri5": lambda: UnrolledRungeKutta(diffrax.Dopri5),
    "dopri8": lambda: UnrolledRungeKutta(diffrax.Dopri8),
    "tsit5_diffrax": diffrax.Tsit5,
    "dopri5_diffrax": diffrax.Dopri5,
}
DTYPES = {"float64": jnp.float64, "float32": jnp.float32}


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


def singularity_margin(controller: Controller, state, params):
    """The controller's singularity margin [-]; 1 for a law defined everywhere."""
    if controller.singularity_margin is None:
        return jnp.ones_like(state[0])
    return controller.singularity_margin(state, params)


class TrajectoryArgs(NamedTuple):
    """Per-trajectory constants of the vector field and the stopping rule.

    Attributes:
        params: g, z_final, the initial state and the foot, for the controller.
        x_initial: initial x [m], to tell DIVERGED from PASSED_FOOT.
        margin_initial: the controller's singularity margin at the start [-].
        defined_at_foot: whether the controller's input is finite at x = 0 (at x = r, the
            CoP, on a finite foot).
        cop_initial: the CoP at the start [m], None for a law without a CoP (the ankle).
    """

    params: ControlParameters
    x_initial: jnp.ndarray
    margin_initial: jnp.ndarray
    defined_at_foot: jnp.ndarray
    cop_initial: jnp.ndarray | None = None


def cop_at(controller: Controller, state, params, foot: Foot):
    """The CoP ``r`` [m] the controller holds at ``state``, saturated to the foot; None for
    a law without one (its CoP is the ankle, and the point-foot arithmetic is unchanged)."""
    if controller.cop is None:
        return None
    return saturated_cop(foot, controller.cop(state, params))


def start_state(state0):
    """``state0`` with a zero ``x0`` given the sign of the side it approaches from.

    The model is symmetric under ``(x, xd) -> (-x, -xd)``, but IEEE zeros are signed, and a
    law that reads ``a = xd / x`` gets ``+inf`` or ``-inf`` at ``x = +0`` depending on the
    sign of ``xd`` alone. Taking ``x0 = 0`` as ``-0`` when ``xd0 > 0`` and ``+0`` when
    ``xd0 < 0`` (the limit of starts with ``x0 xd0 < 0``) makes every computation of a
    mirrored pair of starts mirrored, bit for bit.
    """
    x0 = state0[0]
    return state0.at[0].set(jnp.where(x0 == 0, jnp.copysign(jnp.zeros_like(x0), -state0[2]), x0))


def control_parameters(state0, g, z_final, foot: Foot) -> ControlParameters:
    """What the controller may read besides the state, for the start ``state0``."""
    if foot.is_point:
        return ControlParameters(g, z_final, state0[1], state0[0], state0[2])
    return ControlParameters(g, z_final, state0[1], state0[0], state0[2], foot.heel, foot.toe)


def trajectory_args(
    controller: Controller, state0, g, z_final, foot: Foot = Foot()
) -> TrajectoryArgs:
    """Per-trajectory constants: parameters and what the decision rule needs of the start
    (``state0`` as :func:`start_state` gives it)."""
    params = control_parameters(state0, g, z_final, foot)
    cop = cop_at(controller, state0, params, foot)
    # Whether the law is defined at x = 0 (the LIP) or singular there (20): evaluated once,
    # at the zero of the side the state starts on (a = xd / x is +-inf there, by that sign).
    # On a finite foot: at x = r, the CoP at the start.
    zero = jnp.copysign(jnp.zeros_like(state0[0]), state0[0])
    at = zero if cop is None else cop + zero
    at_foot = jnp.isfinite(controller.command(state0.at[0].set(at), params))
    margin = singularity_margin(controller, state0, params)
    return TrajectoryArgs(params, state0[0], margin, at_foot, cop)


def effective_pulling(controller: Controller, allow_pulling: bool) -> bool:
    """Whether ``u < 0`` is applied: pulling only changes anything for a law that can
    command it."""
    return allow_pulling and controller.may_pull


def problem_functions(controller: Controller, allow_pulling: bool, settings: SolverSettings):
    """``(vector_field, measure, decide, sample_code, observe)`` of one controller.

    ``vector_field(t, y, args)``: derivative of the augmented vector ``y``;
    ``measure(y, args)``: ``(u, measured)``, the input and a dict of the values of the
    measured result fields (``vhip_jax.core.result_fields.MEASURED_FIELDS``) at ``y``;
    ``decide(state, args, u=None)``: an :class:`Outcome` code or ``UNDECIDED``;
    ``sample_code(state, u, args)``: the failures possible at any instant (limits, u < 0),
    tested inside steps; ``observe(state, args)``: ``(u, r, lever)``, the input, the CoP
    and the state seen from it.
    """
    pulling = effective_pulling(controller, allow_pulling)
    foot = settings.foot

    def observe(state, args):
        """``(u, r, lever)``: the input, the CoP (None: the ankle) and the state seen from
        the CoP, where the leg's length, force and friction need are measured."""
        u = controller.command(state, args.params)
        cop = cop_at(controller, state, args.params, foot)
        return u, cop, lever_state(state, cop)

    def vector_field(t, y, args):
        state = y[:4]
        u, cop, lever = observe(state, args)
        xdd, zdd = vhip_acceleration(state, u, args.params.g, cop)
        # x = 0 exactly only on a start at the foot with xd0 = 0, which stays there. With a
        # CoP, d ln|x - r| / dt with the CoP frozen at each instant (exact for a CoP held
        # still): it still grows without bound as the CoM nears the CoP.
        log_distance_rate = (
            jnp.where(lever[0] == 0, 0.0, y[2] / lever[0])
            if controller.foot_guard
            else jnp.zeros_like(y[4])
        )
        return jnp.stack([y[2], y[3], xdd, zdd, log_distance_rate])

    def measure(y, args):
        u, cop, lever = observe(y[:4], args)
        measured = {f.name: f.measure(lever, u, args.params.g) for f in MEASURED_FIELDS}
        if COP_SATURATION in measured:
            measured[COP_SATURATION] = (
                jnp.zeros_like(u)
                if controller.cop is None
                else cop_saturation(foot, controller.cop(y[:4], args.params))
            )
        return u, measured

    def decide(state, args, u=None):
        # ``u``: the input at ``state`` when the caller has it already.
        u = controller.command(state, args.params) if u is None else u
        cop = cop_at(controller, state, args.params, foot)
        z_target = controller.balance_height(args.params)
        margin = singularity_margin(controller, state, args.params)
        return classify_state(
            state,
            u,
            z_target,
            args.x_initial,
            margin,
            args.margin_initial,
            args.defined_at_foot,
            pulling,
            settings.tolerances,
            args.params.g,
            settings.limits,
            cop=cop,
            cop_initial=args.cop_initial,
            foot=foot,
            constant_cop=controller.constant_cop,
        )

    def sample_code(state, u, args):
        lever = lever_state(state, cop_at(controller, state, args.params, foot))
        return first_match(instant_events(lever, u, args.params.g, settings.limits, pulling))

    return Problem(vector_field, measure, decide, sample_code, observe)


class Problem(NamedTuple):
    """The functions of one controller's problem (see :func:`problem_functions`)."""

    vector_field: object
    measure: object
    decide: object
    sample_code: object
    observe: object


def augmented_state(state, cop=None):
    """``(x, z, xd, zd, ln|x - r|)``: the integrated vector of ``state`` with the CoP ``r``
    [m] (None: the ankle; ``ln|x|``); 0 at ``x = r``: only its rate matters to the step-size
    control."""
    distance = jnp.abs(lever_state(state, cop)[:1])
    return jnp.concatenate([state, jnp.log(jnp.where(distance == 0, 1.0, distance))])
