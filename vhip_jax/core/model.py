"""The 2D variable-height inverted pendulum (VHIP), equation (3) of Koolen et al. 2016.

State ``s = (x, z, xd, zd)``: centre-of-mass (CoM) position relative to the ankle (the
point foot) [m] and its velocity [m/s]. The input ``u`` [1/s^2] scales the leg force
``m q u``, so ``xdd = x u`` and ``zdd = -g + z u``; on a finite foot the force acts from the
centre of pressure ``r``, so ``xdd = (x - r) u``. The functions work on JAX arrays (and NumPy ones);
this module itself imports no array library, so that configs can name its types without
starting JAX.
"""

from typing import Any, NamedTuple

STATE_NAMES = ("x", "z", "xd", "zd")
STATE_UNITS = ("m", "m", "m/s", "m/s")


class ControlParameters(NamedTuple):
    """What every controller may depend on besides the state.

    Attributes:
        g: gravitational acceleration [m/s^2], > 0.
        z_final: desired final CoM height [m], > 0.
        z_initial: CoM height of the initial state [m] (the LIP keeps it).
        x_initial: horizontal CoM position of the initial state [m].
        xd_initial: horizontal CoM velocity of the initial state [m/s].
        heel, toe: the foot ``[-heel, toe]`` [m] the CoP may move in (0, 0: a point foot;
            :mod:`vhip_jax.core.foot`).
    """

    g: Any
    z_final: Any
    z_initial: Any
    x_initial: Any = 0.0
    xd_initial: Any = 0.0
    heel: Any = 0.0
    toe: Any = 0.0


def vhip_acceleration(state, u, g, cop=None):
    """Equation (3): CoM acceleration ``(xdd, zdd)`` [m/s^2] under input ``u`` [1/s^2]; with
    a centre of pressure ``cop`` [m] (a finite foot) the force acts along ``q - (cop, 0)``:
    ``xdd = (x - cop) u``. None is the point foot."""
    x, z = state[0], state[1]
    lever = x if cop is None else x - cop
    return lever * u, -g + z * u


def lever_state(state, cop):
    """``(x - cop, z, xd, zd)``: the state seen from the centre of pressure ``cop`` [m], where
    every quantity of the leg (its length, force and friction need) is measured; ``state``
    itself for a point foot (``cop`` None)."""
    if cop is None:
        return state
    return state.at[0].add(-cop)


def normalized_leg_force(state, u, g):
    """Leg force divided by the weight, ``u |q| / g`` [-] (Figs 3 and 4 of the paper)."""
    import jax.numpy as jnp

    # hypot, not sqrt(x * x + z * z): XLA may contract the latter into a fused
    # multiply-add in one compiled program and not in another, which changed the last bit
    # between runs on one and two devices.
    return u * jnp.hypot(state[0], state[1]) / g
