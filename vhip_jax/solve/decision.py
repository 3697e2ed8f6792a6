"""The decision rule: a simulated state's outcome, from the state and the input there.

Classification looks only at the simulated state and the commanded input, never at the
closed-form conditions the map is compared with.
"""

import jax.numpy as jnp

from vhip_jax.core.foot import Foot
from vhip_jax.core.limits import Limits, force_broken, leg_length_broken, slipping
from vhip_jax.core.model import lever_state
from vhip_jax.core.outcomes import UNDECIDED, Outcome


def instant_events(state, u, g, limits: Limits, allow_pulling: bool) -> list:
    """``(condition, outcome)`` of the failures that can happen at any instant, also inside
    a step, in their order (:data:`vhip_jax.core.outcomes.DECISION_ORDER`): the limits, then
    ``u < 0`` under unilateral contact."""
    return limit_events(state, u, g, limits, allow_pulling) + pull_events(u, allow_pulling)


def pull_events(u, allow_pulling: bool) -> list:
    """``u < 0`` under unilateral contact: PULLED."""
    return [] if allow_pulling else [(u < 0, Outcome.PULLED)]


def limit_events(state, u, g, limits: Limits, allow_pulling: bool) -> list:
    """The [limits] bounds broken at ``state`` under ``u``, in the order FORCE_LIMIT,
    LEG_LENGTH_LIMIT, SLIPPED. A non-finite input is left to SINGULAR."""
    finite = jnp.isfinite(u)
    events = []
    if limits.on_force:
        # With pulling allowed u < 0 is applied, and then it breaks a force minimum.
        pushing = (u >= 0) | jnp.bool_(allow_pulling)
        events.append((finite & pushing & force_broken(limits, state, u, g), Outcome.FORCE_LIMIT))
    if limits.on_leg_length:
        events.append((leg_length_broken(limits, state), Outcome.LEG_LENGTH_LIMIT))
    if limits.friction is not None:
        events.append((finite & slipping(limits, state, u), Outcome.SLIPPED))
    return events


def in_balance_box(lever, z, xd, zd, z_target, tolerances):
    """Whether a state is within the tolerances of the fixed point: the lever ``x - r`` and
    ``z - z_target`` [m] within ``tolerances.position``, ``xd`` and ``zd`` [m/s] within
    ``tolerances.velocity``."""
    return (
        (jnp.abs(lever) <= tolerances.position)
        & (jnp.abs(z - z_target) <= tolerances.position)
        & (jnp.abs(xd) <= tolerances.velocity)
        & (jnp.abs(zd) <= tolerances.velocity)
    )


def first_match(conditions) -> jnp.ndarray:
    """The outcome of the first condition that holds, or UNDECIDED (int8)."""
    code = jnp.int8(UNDECIDED)
    for condition, outcome in reversed(conditions):
        code = jnp.where(condition, jnp.int8(outcome), code)
    return code


def classify_state(
    state,
    u,
    z_target,
    x_initial,
    margin,
    margin_initial,
    defined_at_foot,
    allow_pulling: bool,
    tolerances,
    g=None,
    limits: Limits = Limits(),
    *,
    cop=None,
    cop_initial=None,
    foot: Foot = Foot(),
    constant_cop: bool = False,
):
    """Outcome code of a state, or UNDECIDED, from the state and the input ``u`` there.

    Args:
        state: ``(x, z, xd, zd)`` [m, m, m/s, m/s].
        u: input commanded at that state [1/s^2].
        z_target: height of the controller's fixed point [m].
        x_initial: initial horizontal position [m], to tell DIVERGED from PASSED_FOOT
            and a start at the foot (``x0 = 0``) from reaching it.
        margin, margin_initial: the controller's singularity margin [-] at the state and
            at the initial state.
        defined_at_foot: whether the controller's input is finite at ``x = 0`` here (then
            reaching the foot unconverged is passing over it, not a singularity); at
            ``x = r`` on a finite foot.
        allow_pulling: whether ``u < 0`` is applied rather than a failure (static).
        tolerances: :class:`BalanceTolerances`.
        g: gravitational acceleration [m/s^2] (for the force limits).
        limits: the :class:`vhip_jax.core.limits.Limits` (static).
        cop, cop_initial: the CoP ``r`` [m] at the state and at the start (inside the
            foot), None for a law without one (the ankle).
        foot: the :class:`vhip_jax.core.foot.Foot` (static).
        constant_cop: whether the law holds its CoP still (static).

    With the ankle or a CoP held still, the point-foot rules hold in ``x - r``. With a CoP
    that moves, only rules true for any CoP inside the foot decide early: a CoM ahead of
    the toe (``x > toe``) that does not move back (``xd >= 0``) has ``x - r > 0`` for every
    ``r`` in the foot, so with ``u >= 0`` it accelerates away and never returns above the
    foot (DIVERGED, or PASSED_FOOT if it started behind the heel), and alike behind the
    heel; reaching ``x = r`` unconverged is SINGULAR for a law undefined there and nothing
    for one defined there (a moving CoP may pass under the CoM).
    """
    x, z, xd, zd = state[0], state[1], state[2], state[3]
    lever = x if cop is None else x - cop
    if cop is None or constant_cop:
        lever_initial = x_initial if cop_initial is None else x_initial - cop_initial
        # A start at the foot (x0 = 0) is not "reaching" it: it moves off the foot, or, at
        # xd0 = 0, stays above it while the law moves the height.
        on_starting_foot = (lever == 0) & (lever_initial == 0)
        moving_away = (lever * xd >= 0) & ((lever != 0) | (on_starting_foot & (xd != 0)))
        crossed = lever * lever_initial < 0
        reached_foot = (jnp.abs(lever) <= tolerances.foot_distance) & ~on_starting_foot
        at_foot_outcome = jnp.where(defined_at_foot, Outcome.PASSED_FOOT, Outcome.SINGULAR)
    else:
        ahead, behind = x > foot.toe, x < -foot.heel
        moving_away = (ahead & (xd >= 0)) | (behind & (xd <= 0))
        crossed = (ahead & (x_initial < -foot.heel)) | (behind & (x_initial > foot.toe))
        lever_initial = x_initial - cop_initial
        on_starting_foot = (lever == 0) & (lever_initial == 0)
        reached_foot = (
            (jnp.abs(lever) <= tolerances.foot_distance) & ~defined_at_foot & ~on_starting_foot
        )
        at_foot_outcome = Outcome.SINGULAR
    if allow_pulling:
        moving_away = moving_away & (jnp.abs(lever) > tolerances.escape_distance)
    converged = in_balance_box(lever, z, xd, zd, z_target, tolerances)
    # First match wins: order from "the numbers are broken" to "the state is decided".
    conditions = [
        (~jnp.all(jnp.isfinite(state)), Outcome.SOLVER_FAILED),
        *limit_events(lever_state(state, cop), u, g, limits, allow_pulling),
        (converged & jnp.isfinite(u), Outcome.BALANCED),
        (z <= 0, Outcome.FELL),
        (~jnp.isfinite(u), Outcome.SINGULAR),
        (
            (jnp.abs(margin) <= tolerances.singularity) | (margin * margin_initial < 0),
            Outcome.SINGULAR,
        ),
        (reached_foot, at_foot_outcome),
        # Moving away is a fact about the state, whatever the law: it comes before PULLED
        # so that outcome counts compare across controllers.
        (moving_away & crossed, Outcome.PASSED_FOOT),
        (moving_away, Outcome.DIVERGED),
        *pull_events(u, allow_pulling),
    ]
    return first_match(conditions)
