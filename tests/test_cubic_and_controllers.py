"""The cubic height trajectory (18), the controllers (20) and the orbital energy (16)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import vhip_jax
from helpers import G, Z_FINAL
from vhip_jax.closed_forms import cubic_height as cubic
from vhip_jax.controllers import orbital_energy_input


def random_states(rng, n):
    """States moving toward the foot with moderate |x0| (the 4x4 system is well posed)."""
    x0 = rng.uniform(0.05, 0.5, n) * rng.choice([-1, 1], n)
    xd0 = -np.sign(x0) * rng.uniform(0.2, 2.0, n)
    z0 = rng.uniform(0.5, 1.5, n)
    zd0 = rng.uniform(-0.5, 0.5, n)
    return x0, z0, xd0, zd0


@jax.enable_x64(True)  # arrays of its own in float64
def test_controller_20_equals_U_at_x0(rng):
    x0, z0, xd0, zd0 = random_states(rng, 500)
    g = rng.uniform(1.0, 20.0, 500)
    zf = rng.uniform(0.5, 1.5, 500)
    from_cubic = np.asarray(cubic.input_along_cubic(x0, x0, z0, xd0, zd0, g, zf))
    params = vhip_jax.ControlParameters(g, zf, z0)
    closed = np.asarray(orbital_energy_input(jnp.stack([x0, z0, xd0, zd0]), params))
    np.testing.assert_allclose(closed, from_cubic, rtol=1e-9)


@jax.enable_x64(True)  # computes with the JAX arrays returned
def test_cubic_meets_its_four_constraints(rng):
    x0, z0, xd0, zd0 = random_states(rng, 200)
    c = cubic.solve_cubic(x0, z0, xd0, zd0, G, Z_FINAL)
    np.testing.assert_allclose(cubic.height(c, 0.0), Z_FINAL, rtol=1e-12)
    np.testing.assert_allclose(cubic.height(c, x0), z0, rtol=1e-10)
    np.testing.assert_allclose(cubic.slope(c, x0), zd0 / xd0, rtol=1e-8, atol=1e-10)
    k = 0.5 * (xd0 * z0 - zd0 * x0) ** 2 + G * x0**2 * z0
    np.testing.assert_allclose(3 * G * cubic.first_moment(c, x0), k, rtol=1e-10)
    # (18) is the statement that the orbital energy (16) of the initial state is zero.
    np.testing.assert_allclose(cubic.orbital_energy(c, x0, xd0, G), 0.0, atol=1e-10)


def test_orbital_energy_is_conserved_along_a_simulated_trajectory():
    state0 = (-0.3, 1.0, 1.0, 0.0)
    trajectory = vhip_jax.simulate_trajectory(state0, G, Z_FINAL, controller="orbital_energy")
    c = cubic.solve_cubic(*state0, G, Z_FINAL)
    x, z, xd = trajectory.state[:, 0], trajectory.state[:, 1], trajectory.state[:, 2]
    energy = np.asarray(cubic.orbital_energy(c, x, xd, G))
    scale = 0.5 * (1.0 * 1.0) ** 2  # kinetic part of (16) at the start [m^4/s^2]
    assert np.max(np.abs(energy)) < 1e-6 * scale
    # Without disturbances it keeps the state on the cubic through the initial state.
    np.testing.assert_allclose(z, np.asarray(cubic.height(c, x)), atol=1e-6)
    assert len(trajectory.t) > 20


@jax.enable_x64(True)  # arrays of its own in float64
def test_on_the_capture_point_line_the_controller_is_the_lip(rng):
    z0 = rng.uniform(0.6, 1.4, 100)
    x0 = rng.uniform(-0.5, 0.5, 100)
    xd0 = -x0 * np.sqrt(G / z0)  # (15)
    params = vhip_jax.ControlParameters(G, z0, z0)  # z0 = zf: the LIP's constant height is a cubic
    u = np.asarray(orbital_energy_input(jnp.stack([x0, z0, xd0, 0 * x0]), params))
    np.testing.assert_allclose(u, G / z0, rtol=1e-10)


@jax.enable_x64(True)  # arrays of its own in float64
def test_clipped_never_pulls_and_keeps_nan():
    params = vhip_jax.ControlParameters(G, Z_FINAL, 1.0)
    clipped = vhip_jax.get_controller("clipped").command
    assert float(clipped(jnp.array([-0.3, 1.0, 0.8, 0.0]), params)) == 0.0
    assert np.isnan(float(clipped(jnp.array([0.0, 1.0, 0.0, 0.0]), params)))


def test_unknown_controller_lists_known_ones():
    with pytest.raises(vhip_jax.UnknownNameError, match="orbital_energy, clipped, lip") as error:
        vhip_jax.get_controller("pid")
    assert isinstance(error.value, vhip_jax.VhipError)
    assert set(vhip_jax.CONTROLLERS) == {
        "orbital_energy",
        "clipped",
        "lip",
        "saturated",
        "lip_capture",
        "orbital_energy_cop",
        "dcm_height",
    }
    for name, controller in vhip_jax.CONTROLLERS.items():
        assert vhip_jax.get_controller(name) is controller and controller.name == name


def test_controllers_are_keyword_only_records_paired_with_their_closed_forms():
    with pytest.raises(TypeError):
        vhip_jax.Controller("mine", orbital_energy_input)  # keyword arguments only
    mine = vhip_jax.Controller(name="mine", command=orbital_energy_input)
    assert mine.closed_form is None and mine.may_pull
    pairing = {
        name: (c.closed_form_for(False), c.closed_form_for(True))
        for name, c in vhip_jax.CONTROLLERS.items()
    }
    assert pairing == {
        "orbital_energy": ("orbital_energy_25", None),  # (25) holds under unilateral contact
        "clipped": ("necessary_7", "necessary_7"),  # it never pulls
        "lip": ("capture_point_offset", "capture_point_offset"),
        "saturated": ("necessary_7", "necessary_7"),  # (22) clipped to force bounds
        "lip_capture": ("capture_band", "capture_band"),  # it never pulls
        "orbital_energy_cop": ("orbital_energy_25_cop", None),
        "dcm_height": (None, None),  # no closed form
    }
    assert vhip_jax.CLOSED_FORMS["capture_point_offset"].kind == "line"
