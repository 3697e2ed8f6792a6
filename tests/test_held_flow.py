"""The exact flow under a held input against an independent solution of the same linear
system: the matrix exponential of (3) with ``u`` and ``r`` held (Taylor series with scaling
and squaring, NumPy)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from vhip_jax.solve.held_flow import flow_functions, flow_state, held_flow

G = 9.8


def expm(matrix: np.ndarray) -> np.ndarray:
    """``e^matrix`` by a Taylor series after scaling by a power of two, then squaring."""
    norm = np.abs(matrix).sum(axis=1).max()
    squarings = max(0, int(np.ceil(np.log2(max(norm, 1e-300)))) + 1)
    scaled = matrix / 2.0**squarings
    term = np.eye(len(matrix))
    total = term.copy()
    for n in range(1, 30):
        term = term @ scaled / n
        total += term
    for _ in range(squarings):
        total = total @ total
    return total


def reference(state, u, r, tau):
    """The state after ``tau`` of ``(x, z, xd, zd, 1)' = A (x, z, xd, zd, 1)``."""
    a = np.zeros((5, 5))
    a[0, 2] = a[1, 3] = 1.0
    a[2, 0], a[2, 4] = u, -u * r
    a[3, 1], a[3, 4] = u, -G
    return (expm(a * tau) @ np.append(state, 1.0))[:4]


CASES = [
    # (state, u [1/s^2], r [m], tau [s])
    ((-0.3, 1.0, 0.9, 0.1), 9.8, 0.0, 0.005),
    ((-0.3, 1.0, 0.9, 0.1), 9.8, 0.0, 0.5),  # sqrt(u) tau > 1
    ((0.05, 0.95, -0.4, -0.2), 2.5e4, 0.0, 0.001),  # a large input (20) asks near x = 0
    ((0.2, 1.1, -0.3, 0.4), 12.0, 0.07, 0.02),  # a CoP off the ankle
    ((-0.1, 1.0, 0.5, 0.0), 0.0, 0.0, 0.05),  # ballistic
    ((-0.1, 1.0, 0.5, 0.3), 1e-9, 0.0, 0.05),  # nearly ballistic: no g / u cancellation
    ((0.1, 1.0, -0.2, 0.1), -4.0, 0.0, 0.05),  # a pull (trigonometric)
]


@pytest.mark.parametrize(("state", "u", "r", "tau"), CASES)
def test_held_flow_is_the_exact_solution(state, u, r, tau):
    with jax.enable_x64(True):
        got = np.asarray(held_flow(jnp.asarray(state), u, r or None, G, tau))
    want = reference(np.asarray(state), u, r, tau)
    np.testing.assert_allclose(got, want, rtol=1e-11, atol=1e-12)


def test_interior_fractions_equal_their_own_flows():
    """The fractions of one interval, built from one expm1, agree with each fraction's own
    flow to rounding."""
    state = jnp.asarray([-0.2, 1.0, 0.7, 0.05])
    with jax.enable_x64(True):
        for u in (0.0, 3.0, 9.8, 4e4):
            fractions = (0.25, 0.5, 0.75, 1.0)
            together = flow_functions(jnp.asarray(u), 0.004, fractions, False)
            for f, functions in zip(fractions, together):
                alone = held_flow(state, u, None, G, f * 0.004, oscillating=False)
                np.testing.assert_allclose(
                    np.asarray(flow_state(state, u, None, G, f * 0.004, functions)),
                    np.asarray(alone),
                    rtol=1e-13,
                    atol=1e-15,
                )


def test_a_negative_input_without_pulling_is_not_applied():
    """Without pulling ``u < 0`` ends the trajectory (PULLED at its sample); the flow
    functions clip it to the ballistic flow rather than oscillate."""
    with jax.enable_x64(True):
        ((c, s, d),) = flow_functions(jnp.asarray(-5.0), 0.1, (1.0,), False)
    assert (float(c), float(s), float(d)) == (1.0, 1.0, 0.5)


def test_fractions_must_share_one_spacing():
    with pytest.raises(ValueError, match="multiples"):
        flow_functions(jnp.asarray(1.0), 0.1, (0.3, 1.0), False)
