"""Outcome codes of a simulated initial state, and how a state is classified.

Classification looks only at the simulated state and the commanded input, never at the
closed-form conditions the map is compared with.
"""

import enum
from typing import NamedTuple

import jax.numpy as jnp


class Outcome(enum.IntEnum):
    """Fate of one simulated initial state (stored as int8)."""

    BALANCED = 0
    PULLED = 1
    DIVERGED = 2
    PASSED_FOOT = 3
    FELL = 4
    SINGULAR = 5
    TIMEOUT = 6
    SOLVER_FAILED = 7

    @property
    def meaning(self) -> str:
        return OUTCOME_MEANINGS[self]


#: Internal marker for "not decided yet" (never stored).
UNDECIDED = -1

OUTCOME_MEANINGS = {
    Outcome.BALANCED: (
        "converged to the controller's fixed point: |x| and |z - z_target| within the "
        "position tolerance, |xd| and |zd| within the velocity tolerance, with u >= 0 all "
        "along (unless pulling is allowed); z_target is z_final, or z0 for the LIP"
    ),
    Outcome.PULLED: (
        "the controller commanded u < 0: it needs to pull on the ground, a failure under "
        "unilateral contact (4); never used when pulling is allowed"
    ),
    Outcome.DIVERGED: (
        "x xd >= 0 with x != 0 on the side of the foot it started on: the CoM stopped or "
        "turned away from the foot and, with u >= 0, can never come back; when pulling is "
        "allowed, only once |x| also exceeds the escape distance"
    ),
    Outcome.PASSED_FOOT: (
        "x xd >= 0 with x != 0 after crossing to the other side of the foot: it overshot "
        "and, with u >= 0, can never come back; also a state reaching x = 0 unconverged "
        "under a controller defined there (the LIP), which then crosses"
    ),
    Outcome.FELL: "z <= 0: the CoM reached the ground",
    Outcome.SINGULAR: (
        "the controller is undefined (x = 0 or b = zd - z xd / x = 0, a non-finite input), "
        "or x = 0 was reached other than by converging"
    ),
    Outcome.TIMEOUT: "t_max was reached with the fate still undecided",
    Outcome.SOLVER_FAILED: "max_steps reached, or the integrated state became non-finite",
}


class BalanceTolerances(NamedTuple):
    """How close to the fixed point counts as converged, and other decision thresholds.

    Attributes:
        position: bound on |x| and |z - z_target| [m].
        velocity: bound on |xd| and |zd| [m/s].
        foot_distance: |x| [m] below which a state that has not converged is SINGULAR.
        escape_distance: |x| [m] beyond which a state moving away from the foot is
            DIVERGED when pulling is allowed.
        singularity: bound on the controller's relative singularity margin [-] below which
            the state is SINGULAR.
    """

    position: float = 1e-4
    velocity: float = 1e-3
    foot_distance: float = 1e-12
    escape_distance: float = 10.0
    singularity: float = 1e-6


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
):
    """Outcome code of a state, or UNDECIDED, from the state and the input ``u`` there.

    Args:
        state: ``(x, z, xd, zd)`` [m, m, m/s, m/s].
        u: input commanded at that state [1/s^2].
        z_target: height of the controller's fixed point [m].
        x_initial: initial horizontal position [m], to tell DIVERGED from PASSED_FOOT.
        margin, margin_initial: the controller's singularity margin [-] at the state and
            at the initial state.
        defined_at_foot: whether the controller's input is finite at ``x = 0`` here (then
            reaching the foot unconverged is passing over it, not a singularity).
        allow_pulling: whether ``u < 0`` is applied rather than a failure (static).
        tolerances: :class:`BalanceTolerances`.
    """
    x, z, xd, zd = state[0], state[1], state[2], state[3]
    moving_away = (x * xd >= 0) & (x != 0)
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
        (converged & jnp.isfinite(u), Outcome.BALANCED),
        (z <= 0, Outcome.FELL),
        (~jnp.isfinite(u), Outcome.SINGULAR),
        (
            (jnp.abs(margin) <= tolerances.singularity) | (margin * margin_initial < 0),
            Outcome.SINGULAR,
        ),
        (
            jnp.abs(x) <= tolerances.foot_distance,
            jnp.where(defined_at_foot, Outcome.PASSED_FOOT, Outcome.SINGULAR),
        ),
        # Moving away is a fact about the state, whatever the law: it comes before PULLED
        # so that outcome counts compare across controllers.
        (moving_away & (x * x_initial < 0), Outcome.PASSED_FOOT),
        (moving_away, Outcome.DIVERGED),
        (jnp.bool_(not allow_pulling) & (u < 0), Outcome.PULLED),
    ]
    code = jnp.int8(UNDECIDED)
    for condition, outcome in reversed(conditions):
        code = jnp.where(condition, jnp.int8(outcome), code)
    return code
