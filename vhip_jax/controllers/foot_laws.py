"""Laws on a finite foot that hold the height or follow (20) about a CoP: the LIP with its
CoP on the capture point, and (20) about the constant CoP ``r*``."""

from vhip_jax.controllers.controller import Controller, initial_height
from vhip_jax.controllers.point_foot_laws import (
    lip_input,
    orbital_energy_input,
    orbital_energy_singularity_margin,
)
from vhip_jax.core.errors import ConfigError
from vhip_jax.core.model import ControlParameters


def capture_point(state, params: ControlParameters):
    """The LIP's instantaneous capture point ``xi = x + xd / w0`` [m], ``w0 = sqrt(g / z0)``."""
    import jax.numpy as jnp

    return state[0] + state[2] / jnp.sqrt(params.g / params.z_initial)


def lip_capture_controller(gain: float = 1.0) -> "Controller":
    """The constant-height LIP, ``u = g / z0``, with its CoP on the capture point's far side:
    ``r = xi + gain xi`` [m] (saturated to the foot by the simulation). Unsaturated,
    ``xi' = w0 (xi - r) = -gain w0 xi``; saturated at the toe, ``xi' = w0 (xi - toe)``, which
    is negative iff ``xi < toe``. So it balances exactly from the capture band
    ``-heel < xi0 < toe`` at ``zd0 = 0``: 0-step capturability (Koolen et al., IJRR 2012).

    Args:
        gain: ``k`` [-] > 0.
    """
    if not gain > 0:
        raise ConfigError(f"lip_capture: gain = {gain!r}: must be > 0")

    def cop(state, params):
        return (1.0 + gain) * capture_point(state, params)

    return Controller(
        name="lip_capture",
        display_name="capture-point LIP",
        description=f"constant-height LIP with its CoP on the capture point, k = {gain:g}",
        command=lip_input,
        balance_height=initial_height,
        closed_form="capture_band",
        may_pull=False,
        foot_guard=False,
        cop=cop,
        mirror_symmetric=True,  # r = (1 + k) xi is odd in (x, xd), u reads neither
    )


def orbital_energy_cop_point(params: ControlParameters):
    """``r* = clip(x0 + sqrt(z0 / g) xd0, -heel, toe)`` [m]: the CoP ``orbital_energy_cop``
    chooses at ``t = 0`` and holds (the capture point, where it lies in the foot)."""
    import jax.numpy as jnp

    xi0 = params.x_initial + params.xd_initial * jnp.sqrt(params.z_initial / params.g)
    return jnp.clip(xi0, -params.heel, params.toe)


def orbital_energy_cop_input(state, params: ControlParameters):
    """(20) about the constant CoP ``r*`` (:func:`orbital_energy_cop_point`): the orbital
    energy law of the state seen from ``r*``, ``(x - r*, z, xd, zd)`` [1/s^2]; ``g / z`` at
    rest above ``r*`` (``x = r*``, ``xd = 0``), where (20) is 0 / 0."""
    import jax.numpy as jnp

    lever = state.at[0].add(-orbital_energy_cop_point(params))
    at_rest = (lever[0] == 0) & (state[2] == 0)
    return jnp.where(at_rest, params.g / state[1], orbital_energy_input(lever, params))


def orbital_energy_cop_margin(state, params: ControlParameters):
    """The singularity margin of (20) about ``r*`` [-]."""
    lever = state.at[0].add(-orbital_energy_cop_point(params))
    return orbital_energy_singularity_margin(lever, params)
