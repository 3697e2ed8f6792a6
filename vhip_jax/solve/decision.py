"""The decision rule: a simulated state's outcome, from the state and the input there.

Classification looks only at the simulated state and the commanded input, never at the
closed-form conditions the map is compared with.
"""

from vhip_jax import float64  # noqa: F401  (before any array is made)

import jax.numpy as jnp

from vhip_jax.limits import Limits, force_broken, leg_length_broken, slipping
from vhip_jax.outcomes import UNDECIDED, Outcome


def instant_events(state, u, g, limits: Limits, allow_pulling: bool) -> list:
    """``(condition, outcome)`` of the failures that can happen at any instant, also inside
    a step, in their order (:data:`vhip_jax.outcomes.DECISION_ORDER`): the limits, then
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
            reaching the foot unconverged is passing over it, not a singularity).
        allow_pulling: whether ``u < 0`` is applied rather than a failure (static).
        tolerances: :class:`BalanceTolerances`.
        g: gravitational acceleration [m/s^2] (for the force limits).
        limits: the :class:`vhip_jax.limits.Limits` (static).
    """
    x, z, xd, zd = state[0], state[1], state[2], state[3]
    # A start at the foot (x0 = 0) is not "reaching" it: it moves off the foot, or, at
    # xd0 = 0, stays above it while the law moves the height.
    on_starting_foot = (x == 0) & (x_initial == 0)
    moving_away = (x * xd >= 0) & ((x != 0) | (on_starting_foot & (xd != 0)))
    if allow_pulling:
        moving_away = moving_away & (jnp.abs(x) > tolerances.escape_distance)
    converged = (
        (jnp.abs(x) <= tolerances.position)
        & (jnp.abs(z - z_target) <= tolerances.position)
        & (jnp.abs(xd) <= tolerances.velocity)
        & (jnp.abs(zd) <= tolerances.velocity)
    )
    # First match wins: order from "the numbers are broken" to "the state is decided".
    conditions = [
        (~jnp.all(jnp.isfinite(state)), Outcome.SOLVER_FAILED),
        *limit_events(state, u, g, limits, allow_pulling),
        (converged & jnp.isfinite(u), Outcome.BALANCED),
        (z <= 0, Outcome.FELL),
        (~jnp.isfinite(u), Outcome.SINGULAR),
        (
            (jnp.abs(margin) <= tolerances.singularity) | (margin * margin_initial < 0),
            Outcome.SINGULAR,
        ),
        (
            (jnp.abs(x) <= tolerances.foot_distance) & ~on_starting_foot,
            jnp.where(defined_at_foot, Outcome.PASSED_FOOT, Outcome.SINGULAR),
        ),
        # Moving away is a fact about the state, whatever the law: it comes before PULLED
        # so that outcome counts compare across controllers.
        (moving_away & (x * x_initial < 0), Outcome.PASSED_FOOT),
        (moving_away, Outcome.DIVERGED),
        *pull_events(u, allow_pulling),
    ]
    return first_match(conditions)
