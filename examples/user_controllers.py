"""Controllers defined outside vhip_jax, loaded as plug-ins by import path.

With this folder on the Python path (``PYTHONPATH=examples``), a config names
them as ``"user_controllers:pd_height"`` (a factory taking the gains from
``[controllers.options."user_controllers:pd_height"]``) and
``"user_controllers:orbital_energy_copy"`` (a ``Controller``) and
``"user_controllers:capture_point"`` (a factory). See the README, "Your own
controller", and ``configs/pd_height.toml``.
"""

import jax.numpy as jnp

import vhip_jax


def pd_height(stiffness: float = 40.0, damping: float = 12.0) -> vhip_jax.Controller:
    """A PD controller of the CoM height: ``u = max(g + kp (zf - z) - kd zd, 0) / z``
    [1/s^2], so that ``zdd = kp (zf - z) - kd zd`` while the leg pushes.

    It holds the height and leaves the horizontal motion to the inverted pendulum, so it
    balances near the capture-point line of a LIP at ``z_final``; a baseline beside the
    orbital energy controller, which uses the height to absorb the horizontal energy.

    Args:
        stiffness: ``kp`` [1/s^2], > 0.
        damping: ``kd`` [1/s], > 0.
    """
    if stiffness <= 0 or damping <= 0:
        raise ValueError(f"stiffness and damping must be > 0, got {stiffness}, {damping}")

    def command(state, params):
        z, zd = state[1], state[3]
        vertical = params.g + stiffness * (params.z_final - z) - damping * zd
        return jnp.maximum(vertical, 0.0) / z

    return vhip_jax.Controller(
        name="pd_height",
        command=command,
        description=f"PD height controller, kp = {stiffness:g} 1/s^2, kd = {damping:g} 1/s",
        may_pull=False,
        mirror_symmetric=True,  # reads z and zd only
    )


def _orbital_energy(state, params):
    # Equation (20), written out again: u = -7 a^2 + (3 zf a^3 - g a) / b - 10 a^3 b / g.
    x, z, xd, zd = state[0], state[1], state[2], state[3]
    a = xd / x
    b = zd - a * z
    g, zf = params.g, params.z_final
    return -7.0 * a**2 + (3.0 * zf * a**3 - g * a) / b - 10.0 * a**3 * b / g


#: The orbital energy controller (20) as a user would write it, without a singularity
#: margin: it balances where the built-in ``orbital_energy`` does (its failures near
#: ``b = 0`` may end DIVERGED or SINGULAR instead).
orbital_energy_copy = vhip_jax.Controller(
    name="orbital_energy_copy",
    command=_orbital_energy,
    description="the orbital energy controller (20), a user's copy without singularity margin",
    closed_form="orbital_energy_25",
    mirror_symmetric=True,  # reads x and xd through a = xd / x only
)


def capture_point(pole: float = 4.0) -> vhip_jax.Controller:
    """Capture-point feedback with height regulation:
    ``u = max(w^2 - ka (a + w) - kz (z - zf) - kd zd, 0)`` [1/s^2], ``a = xd / x`` [1/s],
    ``w = sqrt(g / zf)`` [1/s].

    ``a = -w`` is the capture-point line of a LIP at ``z_final``; the gains put the
    linearization in ``(a, z, zd)`` about ``(-w, zf, 0)`` at a triple pole ``-pole``. Like
    (20) it reads ``a = xd / x``, so it is not defined at ``x = 0`` (the command there is
    ``max(-inf, 0) = 0`` or ``+inf`` depending on the signs of ``xd`` and of the zero), and
    its ballistic phases (``u = 0``) need the foot guard. It is symmetric under
    ``(x, xd) -> (-x, -xd)``.

    Args:
        pole: ``p`` [1/s] > 0, the closed loop's triple pole is at ``-p``.
    """
    if not pole > 0:
        raise ValueError(f"pole must be > 0, got {pole}")

    def command(state, params):
        x, z, xd, zd = state[0], state[1], state[2], state[3]
        zf = params.z_final
        w = jnp.sqrt(params.g / zf)
        # det(sI - A) = (s + pole)^3 for the linearization A in (a, z, zd).
        ka = (pole + 2.0 * w) ** 3 / (3.0 * w**2)
        kd = (3.0 * pole + 2.0 * w - ka) / zf
        kz = (3.0 * pole**2 + w**2 + 2.0 * w * zf * kd) / zf
        a = xd / x
        return jnp.maximum(w**2 - ka * (a + w) - kz * (z - zf) - kd * zd, 0.0)

    return vhip_jax.Controller(
        name="capture_point",
        command=command,
        description=f"capture-point feedback with height regulation, triple pole at -{pole:g} 1/s",
        may_pull=False,
        mirror_symmetric=True,  # reads x and xd through a = xd / x only
    )
