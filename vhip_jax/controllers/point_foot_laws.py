"""The paper's laws on a point foot: the orbital energy controller (20), its clipped
version (22), the constant-height LIP, and (20) saturated to the leg-force limits.

The commands import ``jax.numpy`` where they run, so that reading a config, which looks
names up in the registry, does not start JAX.
"""

from vhip_jax.controllers.controller import Controller
from vhip_jax.core.limits import Limits
from vhip_jax.core.model import ControlParameters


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
    import jax.numpy as jnp

    x, z, xd, zd = state[0], state[1], state[2], state[3]
    a = xd / x
    return (zd - a * z) / (jnp.abs(zd) + jnp.abs(a * z))


def clipped_orbital_energy_input(state, params: ControlParameters):
    """Clipped orbital energy controller (22): ``u = max(U(x, x), 0)`` [1/s^2].

    ``u = 0`` is a ballistic phase (6). NaN (at ``x = 0`` or ``b = 0``) stays NaN, and
    ``-inf`` becomes 0 like any negative value.
    """
    import jax.numpy as jnp

    return jnp.maximum(orbital_energy_input(state, params), 0.0)


def lip_input(state, params: ControlParameters):
    """Linear inverted pendulum with a fixed point foot: ``u = g / z0`` [1/s^2].

    It keeps the CoM height at its initial value ``z0`` when ``zd0 = 0``, so for this
    controller balance means convergence to ``x = 0`` at ``z = z0`` (not ``z_final``). It
    balances only on the capture-point line (15), a set of measure zero: on a grid, the
    states near that line that reach the convergence tolerance count as balanced.
    """
    return params.g / params.z_initial + 0.0 * state[0]


def saturated_controller(limits: Limits = Limits()) -> "Controller":
    """The orbital energy law (20) saturated to the leg-force limits, generalizing (22):
    ``u = clip(U(x, x), f_min g / |q|, f_max g / |q|)`` [1/s^2], an absent minimum meaning 0
    (unilateral contact) and an absent maximum none. Without force limits it is exactly the
    clipped controller."""
    low, high = limits.leg_force_min, limits.leg_force_max

    def command(state, params):
        import jax.numpy as jnp

        u = orbital_energy_input(state, params)
        leg = jnp.hypot(state[0], state[1])
        # jnp.maximum keeps NaN (undefined input) as NaN, like the clipped law.
        u = jnp.maximum(u, 0.0) if not low else jnp.maximum(u, low * params.g / leg)
        return u if high is None else jnp.minimum(u, high * params.g / leg)

    bounds = "u >= 0" if not low else f"f >= {low:g}"
    if high is not None:
        bounds += f", f <= {high:g}"
    return Controller(
        name="saturated",
        display_name="saturated orbital energy",
        description=f"orbital energy controller (20) saturated to the leg force ({bounds})",
        command=command,
        closed_form="necessary_7",
        may_pull=False,
        singularity_margin=orbital_energy_singularity_margin,
        for_limits=saturated_controller,
        mirror_symmetric=True,  # (20) and |q| read x only through a = xd / x and x^2
    )
