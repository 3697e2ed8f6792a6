"""One trajectory under digital control (``simulate_trajectory`` with a control rate, and
``vhip-roa simulate --rate``): the sweep's lane program's outcome and time, the exact flow
between samples, the CLI's flags and words.

Two sampled structures: orbital energy one sample late (the structure of
``tests/test_sampled_control.py``'s 200 Hz check, so its lane program is shared) and the
point-foot LIP without delay.
"""

import h5py
import numpy as np
import pytest
from helpers import LANES, config_text, keep_drawn

from vhip_jax.cli import main
from vhip_jax.controllers import get_controller
from vhip_jax.core.outcomes import Outcome
from vhip_jax.solve.dispatch import simulate_states
from vhip_jax.solve.settings import TRAJECTORY_SETTINGS, SolverSettings
from vhip_jax.solve.trajectory import simulate_trajectory

G, Z = 9.8, 1.0
RATE = 100.0
SAMPLED = SolverSettings(control_rate=RATE, control_delay=1)

#: Orbital energy (20) at 100 Hz, one sample late: four balanced starts, four that fail
#: along the way (DIVERGED at 0.47 s and at 0.02 s, SINGULAR, PULLED at 0.04 s) and two
#: decided at t = 0 (PULLED, moving away).
STATES = np.array(
    [
        [-0.45, 1.0, 1.4, 0.0],
        [-0.3, 1.1, 1.0, 0.2],
        [0.3, 0.9, -1.0, 0.0],
        [-0.45, 0.9, 1.4, 0.2],
        [-0.3, 0.9, 1.4, 0.0],
        [-0.3, 1.0, 1.4, 0.0],
        [-0.4, 1.0, 0.4, 0.0],
        [-0.2, 1.0, 0.8, 0.0],
        [-0.4, 1.0, 0.8, 0.0],
        [0.2, 1.0, 0.3, 0.0],
    ]
)


@pytest.fixture(scope="module")
def lane_results():
    return simulate_states(
        STATES, G, Z, controller="orbital_energy", settings=SAMPLED, lanes_per_device=LANES
    )


def test_outcome_and_time_are_the_lane_programs(lane_results):
    outcomes = set()
    for i, state in enumerate(STATES):
        trajectory = simulate_trajectory(state, G, Z, controller="orbital_energy", settings=SAMPLED)
        assert trajectory.outcome == lane_results["outcome"][i], state
        assert trajectory.t[-1] == lane_results["t_end"][i], state
        # To the last bits: a vmapped lane may round an operation otherwise.
        np.testing.assert_allclose(
            trajectory.state[-1], lane_results["final_state"][i], rtol=1e-13, atol=1e-15
        )
        outcomes.add(trajectory.outcome)
    assert {Outcome.BALANCED, Outcome.DIVERGED, Outcome.SINGULAR, Outcome.PULLED} <= outcomes


def test_what_the_series_keeps(lane_results):
    state = STATES[0]
    trajectory = simulate_trajectory(state, G, Z, controller="orbital_energy", settings=SAMPLED)
    t, u = np.asarray(trajectory.t), np.asarray(trajectory.u)
    assert trajectory.outcome == Outcome.BALANCED
    # Every sample and 7 interior points at t_k + j T / 8, in time order; the last interval
    # up to the point that decided (at a sample, or inside the interval).
    intervals = int(t[-1] * RATE)  # those passed whole
    assert intervals > 100 and np.all(np.diff(t) > 0)
    assert intervals + 1 == lane_results["num_steps"][0] or t[-1] * RATE == intervals
    np.testing.assert_allclose(t[: 8 * intervals + 1 : 8], np.arange(intervals + 1) / RATE)
    assert len(t) - 8 * intervals <= 8 and t[-1] == lane_results["t_end"][0]
    np.testing.assert_array_equal(trajectory.state[0], state)
    # u held: constant over each interval; the leg force of each point under it.
    held = u[: 8 * intervals].reshape(intervals, 8)
    assert np.all(held == held[:, :1]) and np.any(np.diff(held[:, 0]) != 0)
    assert np.all(u[8 * intervals :] == u[8 * intervals])
    np.testing.assert_allclose(
        trajectory.leg_force,
        u * np.hypot(trajectory.state[:, 0], trajectory.state[:, 1]) / G,
        rtol=1e-12,
    )
    # At most max_points: every 2^m-th sample and the deciding point.
    short = simulate_trajectory(
        state, G, Z, controller="orbital_energy", settings=SAMPLED, max_points=64
    )
    assert len(short.t) <= 64 and short.outcome == Outcome.BALANCED
    assert short.t[-1] == t[-1]
    np.testing.assert_array_equal(short.state[-1], trajectory.state[-1])
    steps = np.diff(short.t[:-1]) * RATE
    assert np.allclose(steps, steps[0]) and round(steps[0]) in (2, 4, 8, 16)


#: The LIP from the capture line's both sides, on both sides of the foot, at two heights.
LIP_STATES = ((-0.3, 1.0, 0.8, 0.0), (-0.3, 1.0, 1.1, 0.0), (0.2, 1.2, -0.5, 0.0))


@pytest.mark.parametrize("state", LIP_STATES)
def test_the_point_foot_lip_follows_its_exact_flow(state):
    """The LIP holds ``u = g / z0``: sampled or not, the same law, whose trajectory is
    ``x = x0 cosh(w t) + xd0 / w sinh(w t)`` at the constant height ``z0``."""
    lip = get_controller("lip")
    sampled = simulate_trajectory(
        state, G, Z, controller=lip, settings=SolverSettings(control_rate=50.0)
    )
    continuous = simulate_trajectory(state, G, Z, controller=lip, settings=TRAJECTORY_SETTINGS)
    assert sampled.outcome == continuous.outcome
    assert sampled.outcome in (Outcome.DIVERGED, Outcome.PASSED_FOOT)
    x0, z0, xd0, _ = state
    w = np.sqrt(G / z0)
    t = np.asarray(sampled.t)
    x = x0 * np.cosh(w * t) + xd0 / w * np.sinh(w * t)
    xd = x0 * w * np.sinh(w * t) + xd0 * np.cosh(w * t)
    np.testing.assert_allclose(sampled.state[:, 0], x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sampled.state[:, 2], xd, rtol=0, atol=1e-11)
    np.testing.assert_allclose(sampled.state[:, 1], z0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sampled.u, G / z0, rtol=1e-15)


def simulate_argv(*flags):
    return ["simulate", "--x0", "-0.45", "--z0", "1", "--xd0", "1.4", *flags]


def test_plot_trajectory_says_the_law_was_sampled(tmp_path, monkeypatch):
    from vhip_jax.plotting import trajectory_figures

    drawn = keep_drawn(monkeypatch, trajectory_figures)
    argv = ["plot-trajectory", "--state", "-0.45,1,1.4,0", "--controller", "orbital_energy"]
    assert main([*argv, "--rate", "100", "--delay", "1", "-o", str(tmp_path / "t.png")]) == 0
    (fig,) = drawn
    assert "law sampled at 100 Hz (10 ms), delay 1 sample (10 ms)" in fig.get_suptitle()


def test_simulate_with_a_rate(tmp_path, capsys):
    out = tmp_path / "traj.h5"
    assert main(simulate_argv("--rate", "100", "--delay", "1", "-o", str(out))) == 0
    text = capsys.readouterr().out
    assert "orbital_energy from" in text and ": BALANCED" in text
    assert "control: sampled at 100 Hz (10 ms), delay 1 sample (10 ms)" in text
    with h5py.File(out) as f:
        assert f.attrs["control_rate"] == 100.0 and f.attrs["control_delay"] == 1
        assert f.attrs["outcome"] == "BALANCED" and f["x"][0] == -0.45
    # A config's rate and delay, the flag overriding the delay: the same trajectory.
    config = tmp_path / "sampled.toml"
    text = config_text(["orbital_energy"])
    config.write_text(text.replace("[controllers]\n", "[controllers]\nrate = 100\ndelay = 3\n"))
    assert main(simulate_argv("--config", str(config), "--delay", "1")) == 0
    assert "sampled at 100 Hz (10 ms), delay 1 sample (10 ms)" in capsys.readouterr().out


@pytest.mark.parametrize(
    "flags, words",
    [
        (("--rate", "0"), "--rate = 0: must be > 0"),
        (("--rate", "fast"), "--rate 'fast': not a number"),
        (("--rate", "100", "--delay", "0.5"), "--delay = 0.5: must be a whole number"),
        (("--delay", "1"), "--delay 1 without --rate"),
    ],
)
def test_bad_rate_or_delay_is_one_line(capsys, flags, words):
    assert main(simulate_argv(*flags)) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert err.startswith("vhip-roa simulate: error: ") and words in err


def test_help_explains_both_flags(capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--rate R sample the law at R Hz" in text and "--delay D the law reads" in text
