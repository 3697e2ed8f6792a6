"""The ``dcm_height`` law (issue 17): the CoP steers the DCM and the height law pushes where
the CoP saturates. Its equations (the DCM decays exactly, the poles at rest), a small sweep
against the LIP's capture band, and its equilibria."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import vhip_jax
from helpers import LANES, config_text
from vhip_jax import Outcome
from vhip_jax.closed_forms import capture_point_offset
from vhip_jax.core.foot import Foot, saturated_cop
from vhip_jax.core.model import ControlParameters, vhip_acceleration

G, ZF = 9.8, 1.0
FOOT = Foot(0.1, 0.1)
LAW = vhip_jax.get_controller("dcm_height")


def closed_loop(controller, params, foot=FOOT):
    """The vector field ``(xd, zd, xdd, zdd)`` of the law with its CoP held in the foot."""

    def field(state):
        u = controller.command(state, params)
        xdd, zdd = vhip_acceleration(
            state, u, params.g, saturated_cop(foot, controller.cop(state, params))
        )
        return jnp.stack([state[2], state[3], xdd, zdd])

    return field


@jax.enable_x64(True)  # arrays of its own in float64
def test_the_dcm_decays_at_k_w_wherever_the_cop_or_the_push_can_hold_it(rng):
    params = ControlParameters(G, ZF, ZF, heel=FOOT.heel, toe=FOOT.toe)
    field = closed_loop(LAW, params)

    def dcm(state):
        return state[0] + state[2] / jnp.sqrt(G / state[1])

    states = np.column_stack(
        [
            rng.uniform(-0.3, 0.3, 400),
            rng.uniform(0.8, 1.2, 400),
            rng.uniform(-1.0, 1.0, 400),
            rng.uniform(-0.3, 0.3, 400),
        ]
    )

    def one(state):
        rate = jax.jvp(dcm, (state,), (field(state),))[1]
        decay = -jnp.sqrt(G / state[1]) * dcm(state)
        return LAW.command(state, params), LAW.cop(state, params), rate, decay

    # Every state at once (one compile, not hundreds of small dispatches), checked one by one.
    u, r, rate, decay = (np.asarray(a) for a in jax.jit(jax.vmap(one))(jnp.asarray(states)))
    held = 0
    for i in range(len(states)):
        # Held: the CoP command in the foot (r is the edge itself when the push holds it).
        if not -FOOT.heel - 1e-12 <= r[i] <= FOOT.toe + 1e-12 or u[i] <= 0:
            continue
        held += 1
        assert rate[i] == pytest.approx(decay[i], rel=1e-9, abs=1e-12), states[i]
    assert held > 100


@jax.enable_x64(True)  # arrays of its own in float64
def test_at_rest_the_poles_are_those_of_the_docstring():
    params = ControlParameters(G, ZF, ZF, heel=FOOT.heel, toe=FOOT.toe)
    rest = jnp.array([0.0, ZF, 0.0, 0.0])
    jacobian = jax.jacfwd(closed_loop(LAW, params))(rest)
    poles = np.sort(np.linalg.eigvals(np.asarray(jacobian)).real)
    wf = np.sqrt(G / ZF)
    # Height: double pole at -p wf (p = 2); the DCM at -k wf (k = 1); the CoM at -wf.
    np.testing.assert_allclose(poles, np.sort([-2 * wf, -2 * wf, -wf, -wf]), rtol=1e-6)


def foot_config(controllers, grid):
    text = config_text(controllers, grid=grid, g=G, z_final=ZF)
    return vhip_jax.parse_config(
        text.replace(
            f"z_final = {ZF!r}\n",
            f"z_final = {ZF!r}\nfoot = {{ heel = {FOOT.heel!r}, toe = {FOOT.toe!r} }}\n",
        )
    )


def test_a_small_sweep_balances_the_band_interior_and_states_beyond_it(tmp_path):
    grid = {"x0": (-0.4, 0.4, 17), "z0": ZF, "xd0": (-1.5, 1.5, 31), "zd0": 0.0}
    config = foot_config(["dcm_height", "lip_capture"], grid)
    result = vhip_jax.read_result_file(
        vhip_jax.run_sweep(config, tmp_path / "cop.h5", progress=False)
    )
    x0, z0, xd0, _ = np.meshgrid(*result.grid.axes.values(), indexing="ij")
    xi0 = capture_point_offset(x0, z0, xd0, G)
    interior = (xi0 > -FOOT.heel + 1e-3) & (xi0 < FOOT.toe - 1e-3)
    balanced = {
        name: np.asarray(c.fields["outcome"]).reshape(x0.shape) == Outcome.BALANCED
        for name, c in result.controllers.items()
    }
    assert interior.sum() > 40 and balanced["dcm_height"][interior].all()
    assert not (balanced["lip_capture"] & ~balanced["dcm_height"]).any()
    beyond = balanced["dcm_height"] & ((xi0 > FOOT.toe + 1e-3) | (xi0 < -FOOT.heel - 1e-3))
    assert beyond.sum() >= 4
    # What the sweep may end in: only the outcomes of a law defined everywhere that never pulls.
    outcome = np.asarray(result.controller("dcm_height").fields["outcome"])
    assert set(np.unique(outcome)) <= {Outcome.BALANCED, Outcome.DIVERGED, Outcome.PASSED_FOOT}
    # The height stays in the law's band [0.75, 1.25] zf.
    max_z = np.asarray(result.controller("dcm_height").fields["max_z"])
    assert max_z.max() <= 1.25 * ZF + 1e-6
    assert (
        "capture_band" in result.closed_form and result.controller("dcm_height").closed_form is None
    )


def test_beyond_the_band_it_pushes_with_the_cop_on_the_toe():
    state = [-0.2, ZF, 1.0, 0.0]  # capture point 0.119 m, beyond the toe (0.1 m)
    settings = vhip_jax.SolverSettings(foot=FOOT)
    out = vhip_jax.simulate_trajectory(state, G, ZF, controller="dcm_height", settings=settings)
    lip = vhip_jax.simulate_trajectory(state, G, ZF, controller="lip_capture", settings=settings)
    assert out.outcome == Outcome.BALANCED and lip.outcome != Outcome.BALANCED
    assert out.u.max() > 1.3 * G / ZF  # it pushed harder than its weight (1.46 g)
    assert out.state[:, 1].max() > 1.05 * ZF  # and rose
    np.testing.assert_allclose(out.state[-1], [0.0, ZF, 0.0, 0.0], atol=2e-3)


def test_a_state_at_rest_above_the_cop_is_balanced_at_once():
    # Above the ankle (r = 0) and above either edge (r = 2 x saturates to the edge).
    states = np.array([[0.0, ZF, 0.0, 0.0], [0.1, ZF, 0.0, 0.0], [-0.1, ZF, 0.0, 0.0]])
    settings = vhip_jax.SolverSettings(foot=FOOT)
    out = vhip_jax.simulate_states(
        states, G, ZF, controller="dcm_height", settings=settings, lanes_per_device=LANES
    )
    assert (out["outcome"] == Outcome.BALANCED).all()
    assert (out["num_steps"] == 0).all() and (out["t_end"] == 0).all()
    # At rest above a point of the foot that is not its CoP (r = 2 x): it moves to the ankle.
    inside = vhip_jax.simulate_states(
        np.array([[0.04, ZF, 0.0, 0.0]]),
        G,
        ZF,
        controller="dcm_height",
        settings=settings,
        lanes_per_device=LANES,
    )
    assert inside["outcome"][0] == Outcome.BALANCED and inside["num_steps"][0] > 0


def test_its_options_are_checked_and_reach_the_law():
    factory = "vhip_jax.controllers:dcm_height_controller"
    with pytest.raises(vhip_jax.ConfigError, match="dcm_height: gain = 0"):
        vhip_jax.controllers.dcm_height_controller(gain=0)
    with pytest.raises(vhip_jax.ConfigError, match="dip = 1"):
        vhip_jax.controllers.dcm_height_controller(dip=1)
    from vhip_jax.controllers.plugins import parse_reference, resolve

    low = resolve(parse_reference(factory, {"rise": 0.05}))
    assert low.name == "dcm_height" and "z in [0.75, 1.05] zf" in low.description
    assert not LAW.may_pull and LAW.cop is not None and not LAW.constant_cop
    assert LAW.balance_height(ControlParameters(G, ZF, 0.8)) == ZF


def test_a_symmetric_foot_keeps_the_mirror_symmetry(rng):
    x0 = np.sort(rng.uniform(0.01, 0.4, 5))
    xd0 = np.sort(rng.uniform(0.05, 1.5, 5))
    axes = np.meshgrid(np.r_[-x0[::-1], x0], [ZF], np.r_[-xd0[::-1], xd0], [0.0], indexing="ij")
    grid = np.stack(axes, axis=-1)
    settings = vhip_jax.SolverSettings(foot=FOOT)
    out = vhip_jax.simulate_states(
        grid.reshape(-1, 4), G, ZF, controller=LAW, settings=settings, lanes_per_device=LANES
    )
    outcome = out["outcome"].reshape(grid.shape[:-1])
    np.testing.assert_array_equal(outcome, outcome[::-1, :, ::-1, :])
    steps = out["num_steps"].reshape(grid.shape[:-1])
    np.testing.assert_array_equal(steps, steps[::-1, :, ::-1, :])
