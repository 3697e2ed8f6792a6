"""Actuation, kinematic and friction limits: the ``[limits]`` section of a config.

The ground reaction force ``m u q`` acts along the leg ``q = (x, z)``, so

- the normalized leg force is ``f = u |q| / g`` [-] and the vertical force ``u z / g`` [-]
  (both 1 at the fixed point);
- the leg length is ``|q| = sqrt(x^2 + z^2)`` [m] (``z_final`` at the fixed point, ``z0``
  for the LIP);
- the Coulomb friction cone ``|F_x| <= mu F_z`` is ``|x| <= mu z`` wherever the leg pushes
  (``u > 0``); with ``u <= 0`` there is no force and nothing to check.

A trajectory fails at the first instant a limit is broken (``FORCE_LIMIT``,
``LEG_LENGTH_LIMIT``, ``SLIPPED``), tested inside every step as well as at its ends. The
functions here work on JAX and NumPy arrays; the module imports no array library.
"""

import math
from typing import NamedTuple

#: Relative slack on the force bounds: a force saturated at a bound (the ``saturated``
#: controller) is never reported as breaking it through round-off.
FORCE_SLACK = 1e-9


class Limits(NamedTuple):
    """Bounds a trajectory must respect; None: no bound.

    Attributes:
        leg_force_min, leg_force_max: bounds on ``f = u |q| / g`` [-], ``0 <= min <= max``.
        vertical_force_min, vertical_force_max: bounds on ``u z / g`` [-].
        leg_length_min, leg_length_max: bounds on ``|q|`` [m], ``0 <= min <= max``.
        friction: Coulomb coefficient ``mu > 0``: ``|x| <= mu z`` wherever ``u > 0``.
    """

    leg_force_min: float | None = None
    leg_force_max: float | None = None
    vertical_force_min: float | None = None
    vertical_force_max: float | None = None
    leg_length_min: float | None = None
    leg_length_max: float | None = None
    friction: float | None = None

    @property
    def any(self) -> bool:
        return any(value is not None for value in self)

    @property
    def on_force(self) -> bool:
        return any(value is not None for value in self[:4])

    @property
    def on_leg_length(self) -> bool:
        return self.leg_length_min is not None or self.leg_length_max is not None

    def describe(self) -> str:
        """E.g. ``"leg force <= 3, leg length in [0.85, 1.25] m, mu = 0.45"``; ``"none"``."""
        parts = []
        for label, low, high, unit in (
            ("leg force", self.leg_force_min, self.leg_force_max, ""),
            ("vertical force", self.vertical_force_min, self.vertical_force_max, ""),
            ("leg length", self.leg_length_min, self.leg_length_max, " m"),
        ):
            if low is not None and high is not None:
                parts.append(f"{label} in [{low:g}, {high:g}]{unit}")
            elif low is not None:
                parts.append(f"{label} >= {low:g}{unit}")
            elif high is not None:
                parts.append(f"{label} <= {high:g}{unit}")
        if self.friction is not None:
            parts.append(f"mu = {self.friction:g}")
        return ", ".join(parts) or "none"


def _outside(value, low, high, slack=0.0):
    """``value`` below ``low`` or above ``high`` (None: no bound), or False."""
    broken = False
    if low is not None:
        broken = broken | (value < low - slack * abs(low))
    if high is not None:
        broken = broken | (value > high + slack * abs(high))
    return broken


def leg_length(state):
    """``|q|`` [m]; hypot rounds alike in every compiled program (see ``model``)."""
    import jax.numpy as jnp

    return jnp.hypot(state[0], state[1])


def force_broken(limits: Limits, state, u, g):
    """Whether a leg-force or vertical-force bound is broken at ``state`` under ``u``."""
    if not limits.on_force:
        return False
    leg = u * leg_length(state) / g
    vertical = u * state[1] / g
    return _outside(leg, limits.leg_force_min, limits.leg_force_max, FORCE_SLACK) | _outside(
        vertical, limits.vertical_force_min, limits.vertical_force_max, FORCE_SLACK
    )


def leg_length_broken(limits: Limits, state):
    """Whether the leg is shorter or longer than allowed at ``state``."""
    if not limits.on_leg_length:
        return False
    return _outside(leg_length(state), limits.leg_length_min, limits.leg_length_max)


def slipping(limits: Limits, state, u):
    """Whether the force leaves the friction cone: ``u > 0`` and ``|x| > mu z``."""
    if limits.friction is None:
        return False
    # An infinite mu is no friction bound (a program with limits whose config sets none):
    # below the ground, inf * z would be -inf and "slip".
    bounded = limits.friction < math.inf
    return bounded & (u > 0) & (abs(state[0]) > limits.friction * state[1])


def friction_ratio(state, u):
    """``|x| / z`` [-] while the leg pushes (``u > 0``), 0 otherwise: the friction
    coefficient the force needs."""
    import jax.numpy as jnp

    return jnp.where(u > 0, abs(state[0]) / state[1], 0.0)


def check_fixed_point(limits: Limits, z_final: float, lip_heights=()) -> str | None:
    """Why the limits exclude every fixed point, or None. At the fixed point ``f = 1``,
    ``u z / g = 1`` and ``|q| = z_final`` (``z0`` for the LIP, ``lip_heights`` [m])."""
    for name, low, high in (
        ("leg_force", limits.leg_force_min, limits.leg_force_max),
        ("vertical_force", limits.vertical_force_min, limits.vertical_force_max),
    ):
        if (low is not None and low > 1) or (high is not None and high < 1):
            return f"[limits] {name}: the fixed point needs 1 (the weight) inside the bounds"
    low = -math.inf if limits.leg_length_min is None else limits.leg_length_min
    high = math.inf if limits.leg_length_max is None else limits.leg_length_max
    if not low <= z_final <= high:
        return (
            f"[limits] leg_length: the fixed point needs |q| = z_final = {z_final:g} m inside "
            "the bounds"
        )
    if len(lip_heights) and not any(low <= z <= high for z in lip_heights):
        return "[limits] leg_length: the LIP balances at |q| = z0, and no z0 of the grid fits"
    return None
