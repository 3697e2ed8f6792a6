"""Outcome codes of a simulated initial state, the markers beside them, and the
thresholds of the decision rule (:mod:`vhip_jax.solve.decision`).

Codes 0 and up are outcomes (stored as int8 and never renumbered); negative numbers are
markers: ``NOT_COMPUTED`` (-1, what a result file holds before a sweep computes the state)
and, inside the solver only, ``UNDECIDED`` and ``IDLE_LANE``.
"""

import enum
from typing import NamedTuple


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
    FORCE_LIMIT = 8
    LEG_LENGTH_LIMIT = 9
    SLIPPED = 10

    @property
    def meaning(self) -> str:
        return OUTCOME_MEANINGS[self]


#: Stored outcome of a state that no sweep has computed yet (the HDF5 fill value).
NOT_COMPUTED = -1
#: A trajectory still being integrated (inside the solver only, never stored).
UNDECIDED = -2
#: A lane of the integration loop that holds no trajectory (inside the solver only).
IDLE_LANE = -3
#: The name under which NOT_COMPUTED states are counted.
NOT_COMPUTED_NAME = "NOT_COMPUTED"

OUTCOME_MEANINGS = {
    Outcome.BALANCED: (
        "converged to the controller's fixed point: |x - r| (r the CoP, 0 on a point foot) "
        "and |z - z_target| within the position tolerance, |xd| and |zd| within the "
        "velocity tolerance, with u >= 0 all along (unless pulling is allowed); z_target is "
        "z_final, or z0 for the LIP"
    ),
    Outcome.PULLED: (
        "the controller commanded u < 0: it needs to pull on the ground, a failure under "
        "unilateral contact (4); never used when pulling is allowed"
    ),
    Outcome.DIVERGED: (
        "x xd >= 0 with x != 0 on the side of the foot it started on: the CoM stopped or "
        "turned away from the foot and, with u >= 0, can never come back; also a start at "
        "the foot (x0 = 0) moving off it (xd0 != 0) under a law defined there; in x - r for "
        "a CoP held still; for a moving CoP, the CoM beyond the toe (heel) not moving back; "
        "when pulling is allowed, only once |x| also exceeds the escape distance"
    ),
    Outcome.PASSED_FOOT: (
        "x xd >= 0 with x != 0 after crossing to the other side of the foot: it overshot "
        "and, with u >= 0, can never come back; also a state started off the foot reaching "
        "x = 0 unconverged under a controller defined there (the LIP), which then crosses"
    ),
    Outcome.FELL: "z <= 0: the CoM reached the ground",
    Outcome.SINGULAR: (
        "the controller is undefined (x = 0 or b = zd - z xd / x = 0, a non-finite input; "
        "a start at x0 = 0 included), or x = 0 was reached other than by converging"
    ),
    Outcome.TIMEOUT: "t_max was reached with the fate still undecided",
    Outcome.SOLVER_FAILED: "max_steps reached, or the integrated state became non-finite",
    Outcome.FORCE_LIMIT: (
        "a bound of [limits] leg_force (u |q| / g) or vertical_force (u z / g) was broken "
        "while u >= 0 (u < 0 stays PULLED under unilateral contact)"
    ),
    Outcome.LEG_LENGTH_LIMIT: "the leg |q| = sqrt(x^2 + z^2) left [limits] leg_length",
    Outcome.SLIPPED: "the force left the friction cone: |x| > mu z while u > 0",
}

#: When several outcomes hold at one instant (t = 0 included), the first of this order
#: decides; along a trajectory the earliest instant decides, located inside each step for
#: u < 0 and the limits. From "the numbers are broken" to "the state is decided". So a start
#: at x0 = 0 moving off the foot under a law undefined there, (20) among them, is SINGULAR,
#: not DIVERGED: the law cannot be evaluated, so there is no trajectory to judge.
DECISION_ORDER = (
    Outcome.SOLVER_FAILED,
    Outcome.FORCE_LIMIT,
    Outcome.LEG_LENGTH_LIMIT,
    Outcome.SLIPPED,
    Outcome.BALANCED,
    Outcome.FELL,
    Outcome.SINGULAR,
    Outcome.PASSED_FOOT,
    Outcome.DIVERGED,
    Outcome.PULLED,
)
#: Version of the decision rule, recorded in sweep fingerprints: a resume never mixes
#: outcomes decided by two versions. 2: a start at the foot (x0 = 0) is decided as a start
#: (moving off the foot, or staying above it), not as a state that reached the foot.
DECISION_RULE = 2

#: Outcomes that break a [limits] bound.
LIMIT_OUTCOMES = (Outcome.FORCE_LIMIT, Outcome.LEG_LENGTH_LIMIT, Outcome.SLIPPED)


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
