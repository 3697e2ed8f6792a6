"""The decision rule: a simulated state's outcome, from the state and the input there.

Classification looks only at the simulated state and the commanded input, never at the
closed-form conditions the map is compared with.
"""

from vhip_jax import float64  # noqa: F401  (before any array is made)

import jax.numpy as jnp

from vhip_jax.outcomes import UNDECIDED, Outcome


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
