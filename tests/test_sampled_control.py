"""Digital control against exact references: the sampled maps equal independent iterations
of the exact held flow, outside a band of states whose reference answer changes when
``xd0`` is scaled by ``1 -/+ 0.02``."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import LANES

from vhip_jax import parse_config
from vhip_jax.controllers import get_controller
from vhip_jax.core.errors import ConfigError
from vhip_jax.core.foot import Foot
from vhip_jax.core.model import ControlParameters
from vhip_jax.core.outcomes import Outcome
from vhip_jax.solve.dispatch import simulate_states
from vhip_jax.solve.settings import SolverSettings
from vhip_jax.sweep import config_writer

G, Z = 9.8, 1.0
BAND = 0.02


def plane(x0, xd0):
    """States ``(x0, Z, xd0, 0)`` of the outer product of ``x0`` and ``xd0``."""
    x, xd = np.meshgrid(x0, xd0, indexing="ij")
    return np.stack([x.ravel(), np.full(x.size, Z), xd.ravel(), np.zeros(x.size)], axis=1)


def outside_band(reference, states) -> np.ndarray:
    """The states whose reference answer is the same with ``xd0`` scaled by ``1 -/+ BAND``."""
    answer = reference(states)
    kept = np.ones(len(states), bool)
    for scale in (1 - BAND, 1 + BAND):
        scaled = states.copy()
        scaled[:, 2] *= scale
        kept &= reference(scaled) == answer
    return kept


def sweep(states, controller, **settings):
    result = simulate_states(
        states,
        G,
        Z,
        controller=controller,
        settings=SolverSettings(**settings),
        lanes_per_device=LANES,
    )
    return result["outcome"]


# -- lip_capture on a foot: the capture point's linear recursion -------------------------

FOOT = Foot(0.1, 0.1)


def capture_reference(rate, delay, gain=1.0, samples=400):
    """Balanced by the LIP on a foot with its CoP ``r = clip((1 + k) xi, -heel, toe)`` of
    the capture point ``xi = x + xd / w`` read ``delay`` samples late, iterated exactly
    (``x - r`` grows as ``cosh``, ``sinh`` of ``w t`` under the held CoP): the box
    ``|x - r| <= 1e-4`` m, ``|xd| <= 1e-3`` m/s reached at a sample. Its capture point
    follows ``xi_{k+1} = E xi_k - (E - 1) r_{k - delay}``, ``E = e^(w / rate)``."""

    def balanced(states):
        w = np.sqrt(G / states[:, 1])
        c, s = np.cosh(w / rate), np.sinh(w / rate)
        x, xd = states[:, 0].copy(), states[:, 2].copy()
        history = [(x, xd)] * delay
        done = np.zeros(len(states), bool)
        for _ in range(samples):
            seen_x, seen_xd = history[0] if delay else (x, xd)
            r = np.clip((1 + gain) * (seen_x + seen_xd / w), -FOOT.heel, FOOT.toe)
            done |= (np.abs(x - r) <= 1e-4) & (np.abs(xd) <= 1e-3)
            history = [*history[1:], (x, xd)] if delay else history
            lever = x - r
            x, xd = r + lever * c + xd / w * s, lever * w * s + xd * c
        return done

    return balanced


@pytest.mark.parametrize(("rate", "delay"), [(10.0, 1), (5.0, 1)])
def test_lip_capture_on_a_foot_follows_its_recursion(rate, delay):
    """At 10 Hz with one sample of delay ``E = 1.37 < 3/2``: the unsaturated recursion is
    stable and saturation bounds the basin; at 5 Hz ``E = 1.87 > 3/2`` and almost nothing
    balances (the characteristic polynomial ``L^2 - E L + 2 (E - 1)``)."""
    states = plane(np.linspace(-0.15, 0.15, 25), np.linspace(-0.6, 0.6, 25))
    reference = capture_reference(rate, delay)
    kept = outside_band(reference, states)
    outcome = sweep(
        states, "lip_capture", foot=FOOT, control_rate=rate, control_delay=delay, t_max=60.0
    )
    balanced = outcome == Outcome.BALANCED
    want = reference(states)
    assert kept.sum() > 0.8 * len(states)
    np.testing.assert_array_equal(balanced[kept], want[kept])
    if rate == 10.0:
        assert want.sum() > 20
    else:  # only the starts at rest above a CoP: the ankle and the foot's two edges
        assert want.sum() == 3 and np.all(states[want, 2] == 0)
    # The mirror x -> -x of a symmetric plane on a symmetric foot keeps every outcome.
    grid = outcome.reshape(25, 25)
    np.testing.assert_array_equal(grid, grid[::-1, ::-1])


# -- orbital energy (20) at 200 Hz, one sample late: an exact-flow iteration -------------


def held_step(states, u, period):
    """The exact flow over ``period`` [s] under a held ``u >= 0`` about the ankle, in the
    ``g / u`` form (independent of the package's ``expm1`` form)."""
    x, z, xd, zd = states.T
    with np.errstate(all="ignore"):  # the ballistic states' hyperbolic forms are not used
        return _held_step(x, z, xd, zd, u, period)


def _held_step(x, z, xd, zd, u, period):
    w = np.sqrt(np.maximum(u, 1e-300))
    c, s = np.cosh(w * period), np.sinh(w * period) / w
    h = z - G / np.maximum(u, 1e-300)
    flying = u < 1e-6  # ballistic
    x1 = np.where(flying, x + xd * period, x * c + xd * s)
    xd1 = np.where(flying, xd, x * u * s + xd * c)
    z1 = np.where(flying, z + zd * period - 0.5 * G * period**2, G / u + h * c + zd * s)
    zd1 = np.where(flying, zd - G * period, h * u * s + zd * c)
    return np.stack([x1, z1, xd1, zd1], axis=1)


def orbital_energy_reference(rate, delay, t_max=30.0):
    """Balanced by (20) sampled at ``rate`` with ``delay``: every command ``u >= 0`` and
    finite, the CoM never moving away from the foot nor crossing it, and the state inside
    the balance box at a sample before ``t_max``."""
    law = get_controller("orbital_energy")

    def balanced(states):
        states = states.copy()
        x0 = states[:, 0]
        with jax.enable_x64(True):
            params = ControlParameters(G, Z, states[:, 1], states[:, 0], states[:, 2])
            command = jax.jit(lambda s: law.command(s.T, params))
            history = [states] * delay
            alive = np.ones(len(states), bool)
            done = np.zeros(len(states), bool)
            for _ in range(int(t_max * rate)):
                observed = history[0] if delay else states
                u = np.asarray(command(jnp.asarray(observed)))
                x, z, xd, zd = states.T
                inside = (np.abs(x) <= 1e-4) & (np.abs(z - Z) <= 1e-4)
                inside &= (np.abs(xd) <= 1e-3) & (np.abs(zd) <= 1e-3)
                done |= alive & inside & np.isfinite(u)
                alive &= ~done & np.isfinite(u) & (u >= 0) & (x * xd < 0)
                if not alive.any():
                    break
                history = [*history[1:], states] if delay else history
                nxt = held_step(states, np.where(alive, u, 0.0), 1.0 / rate)
                alive &= (np.sign(nxt[:, 0]) == np.sign(x0)) & (nxt[:, 1] > 0)
                states = np.where(alive[:, None], nxt, states)
        return done

    return balanced


def test_orbital_energy_at_200_hz_one_sample_late_follows_the_exact_flow():
    states = plane(np.linspace(-0.45, -0.05, 13), np.linspace(0.1, 1.5, 15))
    reference = orbital_energy_reference(200.0, 1)
    kept = outside_band(reference, states)
    outcome = sweep(states, "orbital_energy", control_rate=200.0, control_delay=1, t_max=30.0)
    want = reference(states)
    assert kept.sum() > 0.7 * len(states)
    assert 10 < want[kept].sum() < kept.sum() - 10  # both answers occur
    np.testing.assert_array_equal((outcome == Outcome.BALANCED)[kept], want[kept])


# -- the point-foot LIP: a constant input is held exactly --------------------------------


def test_point_foot_lip_is_the_same_at_every_rate():
    """``u = g / z0`` does not change, so holding it changes nothing: the map equals the
    continuous one at any rate and delay, outside a 1 % band around (15)."""
    x0, xd0 = np.linspace(-0.4, 0.4, 9), np.linspace(-1.2, 1.2, 11)
    states = plane(x0, xd0)
    a = states[:, 2] / np.where(states[:, 0] == 0, np.nan, states[:, 0])
    w = np.sqrt(G / Z)
    kept = ~(np.abs(a + w) <= 0.01 * w)
    continuous = sweep(states, "lip")
    for rate, delay in ((20.0, 2), (500.0, 2)):  # one program: the rate is a run-time number
        sampled = sweep(states, "lip", control_rate=rate, control_delay=delay)
        np.testing.assert_array_equal(sampled[kept], continuous[kept])


# -- configuration -----------------------------------------------------------------------


def config(**controllers) -> str:
    return config_writer.config_text(
        {
            "model": {"g": G, "z_final": Z},
            "controllers": {"names": ["lip"], **controllers},
            "grid": {
                "x0": {"value": 0.1},
                "z0": {"value": 1.0},
                "xd0": {"value": 0.0},
                "zd0": {"value": 0.0},
            },
        }
    )


@pytest.mark.parametrize(
    ("controllers", "words"),
    [
        ({"rate": 0}, "rate = 0: must be > 0"),
        ({"rate": -100.0}, "must be > 0"),
        ({"rate": "fast"}, "must be a number"),
        ({"rate": 100, "delay": 1.5}, "whole number of samples"),
        ({"rate": 100, "delay": -1}, "whole number of samples"),
        ({"rate": 100, "delay": True}, "whole number of samples"),
        ({"delay": 1}, "without [controllers] rate"),
    ],
)
def test_bad_rate_or_delay_is_one_line(controllers, words):
    with pytest.raises(ConfigError) as error:
        parse_config(config(**controllers))
    message = str(error.value)
    assert words in message and "\n" not in message


def test_rate_and_delay_are_settings_of_the_sweep():
    continuous = parse_config(config())
    sampled = parse_config(config(rate=1000, delay=2))
    assert continuous.settings.control_rate is None
    assert (sampled.settings.control_rate, sampled.settings.control_delay) == (1000.0, 2)
    # A continuous sweep's fingerprint is as it always was; the sampled one names both.
    assert "control_rate" not in continuous.fingerprint()
    assert "control_delay" not in continuous.fingerprint()
    assert '"control_rate": 1000.0' in sampled.fingerprint()
    assert '"control_delay": 2' in sampled.fingerprint()
    # One interior point of each interval by default: the outputs are held.
    assert sampled.settings.in_step_samples == 1
    assert continuous.settings.in_step_samples == 3
    # The library's settings take the same defaults as the config.
    assert SolverSettings(control_rate=1000.0).in_step_samples == 1
    assert SolverSettings().in_step_samples == 3
    assert SolverSettings(control_rate=1000.0, in_step_samples=4).in_step_samples == 4
