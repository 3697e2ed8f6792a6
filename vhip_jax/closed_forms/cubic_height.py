"""The cubic CoM height trajectory ``z = f(x)`` behind the orbital energy controller.

``f(x) = c0 + c1 x + c2 x^2 + c3 x^3`` [m] is fixed by four linear constraints:
``f(0) = zf``, (9a) ``f(x0) = z0``, (9b) ``f'(x0) = zd0 / xd0`` and the orbital energy
constraint (18) ``3 g sum_i c_i x0^(i+2) / (i+2) = k`` with
``k = 1/2 (xd0 z0 - zd0 x0)^2 + g x0^2 z0``. The matrix has determinant ``g x0^7 / 100``,
so the system is solvable for ``x0 != 0`` (but ill-conditioned as ``x0 -> 0``).

All functions broadcast over leading axes and work on NumPy or JAX arrays, in float64
(``jax.enable_x64`` in the calling thread; the process's ``jax_enable_x64`` is left alone).
"""

import jax
import jax.numpy as jnp
import numpy as np


@jax.enable_x64(True)
def solve_cubic(x0, z0, xd0, zd0, g, z_final):
    """Coefficients ``(c0, c1, c2, c3)`` of the cubic through the state, shape ``(..., 4)``.

    Args:
        x0, z0: CoM position [m]; ``x0 != 0``.
        xd0, zd0: CoM velocity [m/s]; ``xd0 != 0``.
        g: gravitational acceleration [m/s^2].
        z_final: height of the cubic at the foot, ``f(0)`` [m].
    """
    x0, z0, xd0, zd0, g, z_final = jnp.broadcast_arrays(
        *(jnp.asarray(v, dtype=float) for v in (x0, z0, xd0, zd0, g, z_final))
    )
    one, zero = jnp.ones_like(x0), jnp.zeros_like(x0)
    k = 0.5 * (xd0 * z0 - zd0 * x0) ** 2 + g * x0**2 * z0
    rows = [
        [one, zero, zero, zero],
        [one, x0, x0**2, x0**3],
        [zero, one, 2 * x0, 3 * x0**2],
        [3 * g * x0**2 / 2, g * x0**3, 3 * g * x0**4 / 4, 3 * g * x0**5 / 5],
    ]
    matrix = jnp.stack([jnp.stack(r, axis=-1) for r in rows], axis=-2)
    rhs = jnp.stack([z_final, z0, zd0 / xd0, k], axis=-1)
    return jnp.linalg.solve(matrix, rhs[..., None])[..., 0]


@jax.enable_x64(True)
def height(c, x):
    """``f(x)`` [m]."""
    return c[..., 0] + c[..., 1] * x + c[..., 2] * x**2 + c[..., 3] * x**3


@jax.enable_x64(True)
def slope(c, x):
    """``f'(x)`` [-]."""
    return c[..., 1] + 2 * c[..., 2] * x + 3 * c[..., 3] * x**2


@jax.enable_x64(True)
def curvature(c, x):
    """``f''(x)`` [1/m]."""
    return 2 * c[..., 2] + 6 * c[..., 3] * x


@jax.enable_x64(True)
def height_intercept(c, x):
    """(11) ``fbar(x) = f(x) - f'(x) x`` [m]: where the tangent at ``x`` meets ``x = 0``."""
    return height(c, x) - slope(c, x) * x


@jax.enable_x64(True)
def first_moment(c, x):
    """``integral_0^x f(xi) xi dxi`` [m^3]."""
    return sum(c[..., i] * x ** (i + 2) / (i + 2) for i in range(4))


@jax.enable_x64(True)
def orbital_energy(c, x, xd, g):
    """(16) orbital energy of the motion along ``z = f(x)`` [m^4/s^2].

    ``E_f = 1/2 xd^2 fbar(x)^2 + g x^2 f(x) - 3 g integral_0^x f(xi) xi dxi``; conserved
    along (12) under the input (10), and zero for the cubic solved by :func:`solve_cubic`.
    """
    return (
        0.5 * xd**2 * height_intercept(c, x) ** 2
        + g * x**2 * height(c, x)
        - 3 * g * first_moment(c, x)
    )


@jax.enable_x64(True)
def speed_squared_on_orbit(c, x, g, energy=0.0):
    """``xd^2`` [m^2/s^2] at ``x`` on the orbit of orbital energy ``energy`` (16)."""
    return (
        2
        * (energy + 3 * g * first_moment(c, x) - g * x**2 * height(c, x))
        / height_intercept(c, x) ** 2
    )


@jax.enable_x64(True)
def constraint_input(c, x, xd, g):
    """(10) input that enforces ``z = f(x)``: ``u = (g + f''(x) xd^2) / fbar(x)`` [1/s^2]."""
    return (g + curvature(c, x) * xd**2) / height_intercept(c, x)


@jax.enable_x64(True)
def input_along_cubic(x, x0, z0, xd0, zd0, g, z_final):
    """(19) ``U(x, x0)`` [1/s^2]: the input (10) at ``x`` on the zero-energy cubic through
    the initial state. At ``x = x0`` it equals the orbital energy controller (20)."""
    c = solve_cubic(x0, z0, xd0, zd0, g, z_final)
    return constraint_input(c, x, jnp.sqrt(speed_squared_on_orbit(c, x, g)), g)


@jax.enable_x64(True)
def path_along_cubic(states, g: float, z_final: float, samples: int = 4001) -> dict:
    """Quantities along the cubic of each state ``(x0, z0, xd0, zd0)`` [m, m, m/s, m/s]
    (``(N, 4)``), at ``samples`` points from ``x0`` to the foot: NumPy arrays of shape
    ``(N, samples)`` (``u`` [1/s^2], ``z``, ``leg_length`` [m], ``leg_force``,
    ``vertical_force``, ``friction_ratio`` [-]).

    From a state where the cubic exists, the orbital energy controller keeps the state on
    it all the way to the foot (with pulling allowed, or under unilateral contact where
    (25) holds), so this is the exact path of (20), computed without integrating: the
    reference of the in-step extrema and of the limits.
    """
    states = np.asarray(states, float)
    x0, z0, xd0, zd0 = states.T
    c = np.asarray(solve_cubic(x0, z0, xd0, zd0, g, z_final))[:, None, :]
    # Denser near the foot, where the path slows down exponentially.
    s = np.linspace(1.0, 0.0, samples) ** 2
    x = x0[:, None] * s[None, :]
    z = np.asarray(height(c, x))
    speed_squared = np.asarray(speed_squared_on_orbit(c, x, g))
    u = np.asarray(constraint_input(c, x, np.sqrt(np.maximum(speed_squared, 0)), g))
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


@jax.enable_x64(True)
def extrema_along_cubic(states, g: float, z_final: float, samples: int = 4001) -> dict:
    """The extrema of each state's path along its cubic, named like the result fields."""
    path = path_along_cubic(states, g, z_final, samples)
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
