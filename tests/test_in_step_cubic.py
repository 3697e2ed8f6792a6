"""The in-step extremum of a field of the state alone: where its cubic Hermite is stationary."""

import jax.numpy as jnp
import numpy as np

from vhip_jax.result_fields import FIELDS_BY_NAME
from vhip_jax.solve.in_step import _cubic_extremum, cubic_stationary_points, hermite_weights


def _dense(v0, m0, v1, m1, until=1.0):
    s = np.linspace(0.0, until, 200001)
    w00, w10, w01, w11 = hermite_weights(s)
    return w00 * v0 + w10 * m0 + w01 * v1 + w11 * m1


def test_the_stationary_points_give_the_interior_extrema_of_random_cubics():
    rng = np.random.default_rng(3)
    v0, m0, v1, m1 = rng.standard_normal((4, 400))
    for name, pick in (("max_z", np.max), ("min_leg_length", np.min)):
        field = FIELDS_BY_NAME[name]
        found = np.asarray(_cubic_extremum(field, v0, m0, v1, m1, jnp.ones(400)))
        for i in range(400):
            dense = _dense(v0[i], m0[i], v1[i], m1[i])
            interior = pick(dense[1:-1])
            if np.isfinite(found[i]):  # a stationary point inside: the extremum there
                np.testing.assert_allclose(
                    pick([found[i], dense[0], dense[-1]]), pick(dense), atol=1e-9
                )
            else:  # none: the extremum is at an end
                assert pick([dense[0], dense[-1]]) == pick([interior, dense[0], dense[-1]])


def test_degenerate_cubics_and_a_failure_inside_the_step():
    # A straight line (no stationary point), a parabola (a = 0) and a flat start (m0 = 0).
    s1, s2 = cubic_stationary_points(*map(jnp.float64, (0.0, 1.0, 1.0, 1.0)))
    assert np.isnan(s1) and np.isnan(s2)
    parabola = [float(s) for s in cubic_stationary_points(*map(jnp.float64, (0.0, 1.0, 0.0, -1.0)))]
    assert 0.5 in parabola
    field = FIELDS_BY_NAME["max_z"]
    peak = float(_cubic_extremum(field, *map(jnp.float64, (0.0, 1.0, 0.0, -1.0)), jnp.float64(1.0)))
    np.testing.assert_allclose(peak, _dense(0.0, 1.0, 0.0, -1.0).max(), rtol=1e-12)
    # A failure at 0.3 of the step: the peak at 0.5 is not on the path.
    assert (
        float(_cubic_extremum(field, *map(jnp.float64, (0.0, 1.0, 0.0, -1.0)), jnp.float64(0.3)))
        == -np.inf
    )
