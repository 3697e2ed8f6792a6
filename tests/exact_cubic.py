"""The exact path of the orbital energy controller, the reference of the limits tests.

From a state where the cubic (18) exists, the orbital energy controller keeps the state on
the cubic ``z = f(x)`` all the way to the foot (with pulling allowed, or under unilateral
contact where (25) holds). Along it ``xd^2`` follows from the orbital energy (16) and ``u``
from (10), so sampling ``x`` densely from ``x0`` to 0 gives the extrema of every measured
quantity without integrating anything.
"""

import numpy as np

from vhip_jax import cubic_height


def exact_path(states, g: float, z_final: float, samples: int = 4001) -> dict:
    """Quantities along the cubic of each state ``(x0, z0, xd0, zd0)`` (``(N, 4)``), at
    ``samples`` points from ``x0`` to the foot: arrays of shape ``(N, samples)``."""
    states = np.asarray(states, float)
    x0, z0, xd0, zd0 = states.T
    c = np.asarray(cubic_height.solve_cubic(x0, z0, xd0, zd0, g, z_final))[:, None, :]
    # Denser near the foot, where the path slows down exponentially.
    s = np.linspace(1.0, 0.0, samples) ** 2
    x = x0[:, None] * s[None, :]
    z = np.asarray(cubic_height.height(c, x))
    speed_squared = np.asarray(cubic_height.speed_squared_on_orbit(c, x, g))
    u = np.asarray(cubic_height.constraint_input(c, x, np.sqrt(np.maximum(speed_squared, 0)), g))
    u = np.array(u)
    u[:, -1] = g / z_final  # the limit at the foot (0 / 0 in the formula)
    leg = np.hypot(x, z)
    return {
        "u": u,
        "z": z,
        "leg_length": leg,
        "leg_force": u * leg / g,
        "vertical_force": u * z / g,
        "friction_ratio": np.where(u > 0, np.abs(x) / z, 0.0),
    }


def exact_extrema(states, g: float, z_final: float, samples: int = 4001) -> dict:
    """The extrema of each state's exact path, named like the result fields."""
    path = exact_path(states, g, z_final, samples)
    return {
        "min_u": path["u"].min(axis=1),
        "max_leg_force": path["leg_force"].max(axis=1),
        "min_leg_force": path["leg_force"].min(axis=1),
        "max_z": path["z"].max(axis=1),
        "min_leg_length": path["leg_length"].min(axis=1),
        "max_leg_length": path["leg_length"].max(axis=1),
        "max_friction_ratio": path["friction_ratio"].max(axis=1),
        "max_vertical_force": path["vertical_force"].max(axis=1),
        "min_vertical_force": path["vertical_force"].min(axis=1),
    }
