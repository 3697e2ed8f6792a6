"""Balance controllers: pure functions ``u = command(state, params)`` [1/s^2].

To add a controller, write its command function and register it in ``CONTROLLERS``. A
controller also says at which height it balances (the fixed point it converges to), since
the LIP keeps its initial height while the VHIP controllers aim for ``z_final``.
"""

import dataclasses
from collections.abc import Callable

import jax.numpy as jnp

from vhip_jax.model import ControlParameters


def orbital_energy_input(state, params: ControlParameters):
    """Orbital energy controller (20): ``u = U(x, x)`` [1/s^2].

    With ``a = xd / x`` [1/s] and ``b = zd - a z`` [m/s] (21),
    ``u = -7 a^2 + (3 zf a^3 - g a) / b - 10 a^3 b / g``. It re-solves the cubic height
    trajectory through the current state at every instant (explicit MPC). Singular at
    ``x = 0`` and ``b = 0``, where it returns a non-finite value on purpose: the simulation
    turns that into the SINGULAR outcome instead of hiding it behind a "safe" value.
    """
    x, z, xd, zd = state[0], state[1], state[2], state[3]
    g, zf = params.g, params.z_final
    a = xd / x
    b = zd - a * z
    return -7.0 * a**2 + (3.0 * zf * a**3 - g * a) / b - 10.0 * a**3 * b / g


def orbital_energy_singularity_margin(state, params: ControlParameters):
    """Relative distance to the singular surface ``b = 0`` of (20) [-], in ``[-1, 1]``.

    ``b / (|zd| + |a z|)``: zero where the velocity points along ``q`` (radially). Near
    ``b = 0`` the input of (20) is unbounded; the simulation stops there as SINGULAR.
    """
    x, z, xd, zd = state[0], state[1], state[2], state[3]
    a = xd / x
    return (zd - a * z) / (jnp.abs(zd) + jnp.abs(a * z))


def no_singularity(state, params: ControlParameters):
    """For a law that is defined everywhere: a margin that never vanishes."""
    return jnp.ones_like(state[0])


def clipped_orbital_energy_input(state, params: ControlParameters):
    """Clipped orbital energy controller (22): ``u = max(U(x, x), 0)`` [1/s^2].

    ``u = 0`` is a ballistic phase (6). NaN (at ``x = 0`` or ``b = 0``) stays NaN, and
    ``-inf`` becomes 0 like any negative value.
    """
    return jnp.maximum(orbital_energy_input(state, params), 0.0)


def lip_input(state, params: ControlParameters):
    """Linear inverted pendulum with a fixed point foot: ``u = g / z0`` [1/s^2].

    It keeps the CoM height at its initial value ``z0`` when ``zd0 = 0``, so for this
    controller balance means convergence to ``x = 0`` at ``z = z0`` (not ``z_final``). It
    balances only on the capture-point line (15), a set of measure zero: on a grid, the
    states near that line that reach the convergence tolerance count as balanced.
    """
    return params.g / params.z_initial + 0.0 * state[0]


@dataclasses.dataclass(frozen=True)
class Controller:
    """A registered balance controller.

    Attributes:
        name: registry key, used in configs and as the HDF5 group name.
        description: one line for help texts and plots.
        command: ``u = command(state, params)`` [1/s^2].
        balance_height: height [m] of the fixed point this controller converges to.
        closed_form: name of the closed-form region the simulated map is compared with
            (a key of ``vhip_jax.closed_forms.REGION_DESCRIPTIONS``), or None.
        may_pull: whether the law can command ``u < 0`` at all; only then does
            ``allow_pulling`` change anything.
        singularity_margin: ``(state, params) -> m`` [-], a relative distance to where the
            law is undefined; the state is SINGULAR where ``|m|`` falls below the
            tolerance or ``m`` changes sign.
        foot_guard: integrate ``ln|x|`` beside the state so that step-size control sees
            the approach to the foot. Needed where a ballistic phase (a polynomial, zero
            error estimate) could let a step jump past a switch or past ``x = 0`` (the
            clipped law); the LIP passes over the foot and takes ~14x fewer steps without.
    """

    name: str
    description: str
    command: Callable
    balance_height: Callable[[ControlParameters], jnp.ndarray]
    closed_form: str | None
    may_pull: bool
    singularity_margin: Callable = no_singularity
    foot_guard: bool = True


def _final_height(params):
    return params.z_final


def _initial_height(params):
    return params.z_initial


CONTROLLERS: dict[str, Controller] = {
    c.name: c
    for c in (
        Controller(
            "orbital_energy",
            "orbital energy controller (20), fails as soon as it needs u < 0",
            orbital_energy_input,
            _final_height,
            "orbital_energy_25",
            True,
            orbital_energy_singularity_margin,
        ),
        Controller(
            "clipped",
            "clipped orbital energy controller (22), u = max(U, 0)",
            clipped_orbital_energy_input,
            _final_height,
            "necessary_7",
            False,
            orbital_energy_singularity_margin,
        ),
        Controller(
            "lip",
            "constant-height LIP with a fixed point foot, u = g / z0",
            lip_input,
            _initial_height,
            None,
            False,
            no_singularity,
            foot_guard=False,
        ),
    )
}


def get_controller(name: str) -> Controller:
    """The registered controller called ``name``; raises KeyError listing the known names."""
    try:
        return CONTROLLERS[name]
    except KeyError:
        raise KeyError(
            f"unknown controller {name!r}; known controllers: {', '.join(CONTROLLERS)}"
        ) from None
