"""Regions of attraction under leg-force, leg-length and friction limits, against the exact
path of the orbital energy controller, and the in-step extrema against the exact cubic."""

import dataclasses
import re

import numpy as np
import pytest

import vhip_jax
from vhip_jax.closed_forms.cubic_height import extrema_along_cubic as exact_extrema
from helpers import LANES, config_text, states_toward_the_foot
from vhip_jax import closed_forms
from vhip_jax.core.limits import Limits

G, Z_FINAL = 9.81, 0.95  # [m/s^2, m]: the setting, away from the paper's
OUTCOME = vhip_jax.Outcome


def simulate(states, controller="orbital_energy", limits=Limits(), **options):
    settings = dataclasses.replace(vhip_jax.SolverSettings(), limits=limits)
    return vhip_jax.simulate_states(
        states,
        G,
        Z_FINAL,
        controller=controller,
        settings=settings,
        lanes_per_device=LANES,
        **options,
    )


def in_25(states):
    return closed_forms.orbital_energy_condition(*states.T, G, Z_FINAL)


def test_in_step_extrema_match_the_exact_cubic(rng):
    states = states_toward_the_foot(rng, 300)
    result = simulate(states, allow_pulling=True)
    balanced = result["outcome"] == OUTCOME.BALANCED
    assert balanced.sum() > 150  # with pulling allowed they follow the cubic to the foot
    exact = exact_extrema(states[balanced], G, Z_FINAL, samples=20001)
    scale = {"min_u": np.abs(exact["min_u"]) + G / Z_FINAL}
    for name in (
        "min_u",
        "max_leg_force",
        "min_leg_force",
        "max_z",
        "min_leg_length",
        "max_leg_length",
    ):
        # (max_friction_ratio, counted while u > 0, jumps where u changes sign on these
        # pulling paths; test_friction_ratio_along_25... checks it where u > 0 all along.)
        reference = exact[name]
        error = np.abs(result[name][balanced] - reference) / scale.get(name, np.abs(reference))
        assert error.max() < 1e-3, (name, error.max())


def test_step_ends_alone_miss_the_extrema(rng):
    """The check above can fail: without in-step samples min_u is off by more than 1e-3."""
    states = states_toward_the_foot(rng, 300)
    settings = dataclasses.replace(vhip_jax.SolverSettings(), in_step_samples=0)
    result = vhip_jax.simulate_states(
        states,
        G,
        Z_FINAL,
        controller="orbital_energy",
        settings=settings,
        allow_pulling=True,
        lanes_per_device=LANES,
    )
    balanced = result["outcome"] == OUTCOME.BALANCED
    exact = exact_extrema(states[balanced], G, Z_FINAL, samples=20001)
    error = np.abs(result["min_u"][balanced] - exact["min_u"]) / (
        np.abs(exact["min_u"]) + G / Z_FINAL
    )
    assert error.max() > 1e-3


def expected_balance(states, limits: Limits):
    """(25) and every limit along the exact path."""
    inside = in_25(states)
    exact = exact_extrema(states, G, Z_FINAL)
    ok = inside.copy()
    for low, high, name_low, name_high in (
        (limits.leg_force_min, limits.leg_force_max, "min_leg_force", "max_leg_force"),
        (
            limits.vertical_force_min,
            limits.vertical_force_max,
            "min_vertical_force",
            "max_vertical_force",
        ),
        (limits.leg_length_min, limits.leg_length_max, "min_leg_length", "max_leg_length"),
    ):
        if low is not None:
            ok &= exact[name_low] >= low
        if high is not None:
            ok &= exact[name_high] <= high
    if limits.friction is not None:
        ok &= exact["max_friction_ratio"] <= limits.friction
    return ok


LIMITS = Limits(
    leg_force_min=0.15,
    leg_force_max=3.0,
    leg_length_min=0.7,
    leg_length_max=1.25,
    friction=0.45,
)


def test_orbital_energy_balances_where_25_and_the_limits_say_so(rng):
    states = states_toward_the_foot(rng, 1500)
    result = simulate(states, limits=LIMITS)
    expected = expected_balance(states, LIMITS)
    # Away from the limited region's boundary: a 1 % band in xd0.
    slower, faster = states.copy(), states.copy()
    slower[:, 2] *= 0.99
    faster[:, 2] *= 1.01
    clear = (expected_balance(slower, LIMITS) == expected) & (
        expected_balance(faster, LIMITS) == expected
    )
    balanced = result["outcome"] == OUTCOME.BALANCED
    assert clear.sum() > 1300 and expected[clear].sum() > 50
    np.testing.assert_array_equal(balanced[clear], expected[clear])
    # Every state that (25) balances but does not balance failed a limit.
    lost = in_25(states) & ~balanced
    assert set(np.unique(result["outcome"][lost])) <= {int(o) for o in OUTCOME if o >= 8}


def _peak_state(rng):
    """A state (25) balances, with its exact extrema."""
    states = states_toward_the_foot(rng, 400)
    states = states[in_25(states)]
    extrema = exact_extrema(states, G, Z_FINAL)
    return states, extrema


def _median_bound(peak, limit: str) -> float:
    """One bound (one compile): the median peak, above the fixed point's value."""
    floor = {"leg_force_max": 1.0, "vertical_force_max": 1.0, "leg_length_max": Z_FINAL}
    return float(max(np.median(peak), 1.05 * floor.get(limit, 0.0)))


@pytest.mark.parametrize(
    "limit, outcome",
    [
        ("leg_force_max", OUTCOME.FORCE_LIMIT),
        ("vertical_force_max", OUTCOME.FORCE_LIMIT),
        ("leg_length_max", OUTCOME.LEG_LENGTH_LIMIT),
        ("friction", OUTCOME.SLIPPED),
    ],
)
def test_a_state_that_breaks_one_limit_carries_its_code(rng, limit, outcome):
    states, extrema = _peak_state(rng)
    peak = {
        "leg_force_max": extrema["max_leg_force"],
        "vertical_force_max": extrema["max_vertical_force"],
        "leg_length_max": extrema["max_leg_length"],
        "friction": extrema["max_friction_ratio"],
    }[limit]
    bound = _median_bound(peak, limit)
    breaks, keeps = peak > 1.02 * bound, peak < 0.98 * bound
    assert breaks.sum() >= 10 and keeps.sum() >= 10
    result = simulate(states, limits=Limits(**{limit: bound}))
    assert np.all(result["outcome"][breaks] == outcome), limit
    assert np.all(result["outcome"][keeps] == OUTCOME.BALANCED), limit


def test_friction_ratio_along_25_is_largest_at_the_start(rng):
    """Section VII: along (25)'s states the friction need is largest at t = 0."""
    states = states_toward_the_foot(rng, 300)
    result = simulate(states)
    balanced = result["outcome"] == OUTCOME.BALANCED
    assert balanced.sum() > 30
    start = np.abs(states[balanced, 0]) / states[balanced, 1]
    np.testing.assert_allclose(result["max_friction_ratio"][balanced], start, rtol=1e-12)


def test_saturated_without_force_limits_is_clipped(rng):
    states = np.concatenate(
        [states_toward_the_foot(rng, 300), rng.uniform(-1, 1, (300, 4)) + [0, 1, 0, 0]]
    )
    for limits in (Limits(), Limits(leg_length_max=1.3, friction=0.6)):
        clipped = simulate(states, controller="clipped", limits=limits)
        saturated = vhip_jax.parse_config(
            config_text(["saturated"], limits=_limits_toml(limits))
        ).resolve_controllers()[0]
        got = simulate(states, controller=saturated, limits=limits)
        np.testing.assert_array_equal(got["outcome"], clipped["outcome"])


def _limits_toml(limits: Limits) -> str:
    lines = []
    if limits.leg_length_max is not None:
        lines.append(f"leg_length = {{ max = {limits.leg_length_max} }}")
    if limits.friction is not None:
        lines.append(f"friction = {limits.friction}")
    return "\n".join(lines)


def test_saturated_never_breaks_the_force_bound_it_saturates_to(rng):
    states = states_toward_the_foot(rng, 600)
    text = config_text(["saturated"], limits="leg_force = { min = 0.2, max = 2.5 }")
    config = vhip_jax.parse_config(text)
    saturated = config.resolve_controllers()[0]
    assert "f >= 0.2, f <= 2.5" in saturated.description
    result = simulate(states, controller=saturated, limits=config.settings.limits)
    assert not np.any(result["outcome"] == OUTCOME.FORCE_LIMIT)
    assert np.nanmax(result["max_leg_force"]) <= 2.5 * (1 + 1e-9)
    assert np.sum(result["outcome"] == OUTCOME.BALANCED) > 20


@pytest.mark.parametrize(
    "limits, message",
    [
        ("leg_force = { max = -1.0 }", "leg_force.max = -1.0: must be >= 0"),
        ("leg_force = { min = 2.0, max = 1.5 }", "min = 2 > max = 1.5"),
        ("leg_length = { max = nan }", "must be finite"),
        ("friction = 0", "friction = 0: must be > 0"),
        ("friction = true", "must be a number"),
        ("leg_force = { most = 2.0 }", "unknown key [limits.leg_force] most"),
        ("grip = 2.0", "unknown key [limits] grip"),
        ("leg_force = 3.0", "must be { min = a, max = b }"),
        ("leg_force = { max = 0.9 }", "the fixed point needs 1"),
        ("vertical_force = { min = 1.2 }", "the fixed point needs 1"),
        ("leg_length = { max = 0.9 }", "needs |q| = z_final = 0.95 m"),
    ],
)
def test_bad_limits_are_refused_with_the_key(limits, message):
    text = config_text(["orbital_energy"], z_final=0.95, limits=limits)
    with pytest.raises(vhip_jax.ConfigError, match=re.escape(message)):
        vhip_jax.parse_config(text)


def test_limits_enter_the_fingerprint_and_the_file(tmp_path):
    plain = vhip_jax.parse_config(config_text(["orbital_energy"]))
    # LIMITS, whose program the test above compiled.
    text = "leg_force = { min = 0.15, max = 3.0 }\nleg_length = { min = 0.7, max = 1.25 }\n"
    limited = vhip_jax.parse_config(
        config_text(["orbital_energy"], limits=text + "friction = 0.45")
    )
    assert limited.settings.limits == LIMITS
    assert plain.fingerprint() != limited.fingerprint()
    path = vhip_jax.run_sweep(limited, tmp_path / "limited.h5", progress=False)
    result = vhip_jax.read_result_file(path)
    description = "leg force in [0.15, 3], leg length in [0.7, 1.25] m, mu = 0.45"
    assert result.attrs["limits_description"] == description
    report = vhip_jax.compare_result(result)
    assert report["limits"] == description and report["limits_active"]


def test_one_trajectory_fails_where_the_sweep_does(rng):
    """simulate_trajectory locates failures inside its steps like the sweeps."""
    states, extrema = _peak_state(rng)
    peak = extrema["max_leg_length"]
    # The bound of the leg_length_max case above (its compiled program); 6 states whose
    # exact path goes past it and 6 whose path stays inside it.
    limits = Limits(leg_length_max=_median_bound(peak, "leg_length_max"))
    past = np.flatnonzero(peak > 1.02 * limits.leg_length_max)[:6]
    inside = np.flatnonzero(peak < 0.98 * limits.leg_length_max)[:6]
    assert len(past) == len(inside) == 6
    states = states[np.concatenate([past, inside])]
    swept = simulate(states, limits=limits)
    settings = dataclasses.replace(vhip_jax.SolverSettings(), limits=limits)
    for i, state in enumerate(states):
        one = vhip_jax.simulate_trajectory(
            state, G, Z_FINAL, controller="orbital_energy", settings=settings
        )
        assert int(one.outcome) == swept["outcome"][i]
        if one.outcome == OUTCOME.LEG_LENGTH_LIMIT:
            # It ends at the first failing sample inside a step: past the bound, where the
            # step's start was still inside.
            reach = np.hypot(one.state[:, 0], one.state[:, 1])
            assert reach[-1] > limits.leg_length_max > reach[-2]
            np.testing.assert_allclose(one.t[-1], swept["t_end"][i], rtol=0.05)
    assert np.any(swept["outcome"] == OUTCOME.LEG_LENGTH_LIMIT)


def test_simulate_takes_the_limits_of_a_config(tmp_path, capsys):
    from vhip_jax.cli import main

    config = tmp_path / "limited.toml"
    config.write_text(config_text(["saturated"], limits="leg_force = { max = 2.0 }"))
    state = ["--x0=-0.3", "--z0", "1.0", "--xd0", "1.0"]
    assert main(["simulate", "-c", "saturated", *state]) == 0
    assert "BALANCED" in capsys.readouterr().out
    assert main(["simulate", "--config", str(config), "-c", "orbital_energy", *state]) == 0
    assert "FORCE_LIMIT" in capsys.readouterr().out
