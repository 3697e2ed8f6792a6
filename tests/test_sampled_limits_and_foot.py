"""Digital control under ``[limits]`` and on a finite foot, against independent references.

- **Limits.** The orbital energy law (20) sampled at 20 Hz: its 50 ms intervals are long
  enough for the leg length and the leg force ``u |q| / g`` to move far under one held ``u``
  (the force too: ``u`` is held, ``|q|`` is not). A NumPy iteration of the exact held flow,
  written here (cosh and sinh of ``sqrt(u) t``; the law's ``u`` evaluated at each sample on
  the reference's own state), says when each bound is first broken: at a sample, or strictly
  inside an interval. The sweep reports the limit there, to the spacing of the points at which
  it tests an interval; states that never reach the bound end as without it; the stored
  maxima are the dense reference's, to the error that spacing allows.
- **A finite foot.** ``lip_capture`` on a +-0.1 m foot at 10 Hz, one sample late: one
  trajectory (``simulate_trajectory``) has the lane program's outcome, time and sample count,
  and its held CoP is the law's CoP of the state one sample old, saturated to the foot,
  constant over each interval.
"""

import dataclasses
import math
from typing import NamedTuple

import numpy as np
import pytest
from helpers import LANES

from vhip_jax.controllers import get_controller
from vhip_jax.core.foot import Foot
from vhip_jax.core.limits import Limits
from vhip_jax.core.model import ControlParameters
from vhip_jax.core.outcomes import Outcome
from vhip_jax.solve.dispatch import simulate_states
from vhip_jax.solve.settings import SolverSettings
from vhip_jax.solve.trajectory import simulate_trajectory

G, Z = 9.8, 1.0

# -- limits under a sampled law ----------------------------------------------------------

RATE = 20.0  # [Hz]
PERIOD = 1.0 / RATE  # [s]
SAMPLED = SolverSettings(control_rate=RATE, t_max=5.0)
#: Inside each interval the sweep tests the limits at ``in_step_samples`` evenly spaced
#: points and at the interval's end, on the exact flow: a bound first broken at ``t*`` inside
#: an interval is reported at the first of those points at or after ``t*``, so less than one
#: spacing later. With the sampled default of one interior point: the interval's middle and
#: its end, 25 ms apart.
SPACING = PERIOD / (SAMPLED.in_step_samples + 1)
#: Points per interval of the dense reference (its own spacing 25 us).
DENSE = 2000
#: Rounding of the times and of the two exact flows (the package's expm1 form, the
#: reference's cosh form), far below every effect tested.
ROUNDING = 1e-12

#: Orbital energy at 20 Hz without delay: six BALANCED without limits, one overshooting (its
#: leg stretches to 1.81 m in the first interval: DIVERGED at the first sample), one
#: SINGULAR at 0.15 s. Per state, without limits; under ``leg_length <= 1.1``; under
#: ``leg_force <= 3.11`` (where the first break lies, by the reference):
STATES = np.array(
    [
        [-0.3, 1.0, 1.6, 0.0],  # DIVERGED; 1st half of interval 0; t = 0
        [-0.35, 1.0, 1.2, 0.0],  # BALANCED; 2nd half of interval 1; t = 0
        [-0.45, 1.0, 1.4, 0.0],  # BALANCED; never (1.097 m at t = 0); never
        [-0.3, 1.0, 1.0, 0.0],  # BALANCED; never; never
        [-0.4, 1.0, 0.4, 0.0],  # SINGULAR; never; at sample 2, the jump to a new u
        [-0.25, 1.1, 0.8, 0.0],  # BALANCED; t = 0 (1.128 m); 1st half of interval 0
        [-0.35, 0.9, 1.2, 0.3],  # BALANCED; never; 2nd half of interval 0
        [-0.4, 1.0, 1.2, 0.0],  # BALANCED; never; never
    ]
)


def flow(state, u, tau):
    """The exact state ``(x, z, xd, zd)`` a time ``tau`` [s] (an array) after ``state`` under
    a held ``u > 0`` [1/s^2] about the ankle: ``x = x0 cosh(w tau) + xd0 sinh(w tau) / w``,
    ``z = g / u + (z0 - g / u) cosh(w tau) + zd0 sinh(w tau) / w``, ``w = sqrt(u)``. (The
    textbook form, independent of the package's ``expm1`` form.)"""
    x, z, xd, zd = state
    w = np.sqrt(u)
    c, s = np.cosh(w * tau), np.sinh(w * tau) / w
    h = z - G / u
    return np.stack(
        [x * c + xd * s, G / u + h * c + zd * s, x * u * s + xd * c, h * u * s + zd * c]
    )


def leg_length(u, points):
    return np.hypot(points[0], points[1])


def leg_force(u, points):
    """``u |q| / g``: it moves with ``|q|`` inside an interval, under the held ``u``."""
    return u * np.hypot(points[0], points[1]) / G


class Interval(NamedTuple):
    """One interval of the reference's path."""

    t0: float  # its sample [s]
    u: float  # the command held over it [1/s^2]
    state: np.ndarray  # the state at its sample
    tau: np.ndarray  # dense times after t0 [s], from 0 to its end
    points: np.ndarray  # (4, len(tau)): the exact flow there


def reference_path(state, t_end) -> list[Interval]:
    """The path of (20) sampled at RATE without delay, interval by interval, up to ``t_end``
    [s] (the sweep's own, without limits): at each sample the law's command on the
    reference's state, held over the exact flow; where ``t_end`` is a sample, its command
    too (a zero-length interval), which the sweep also measures and tests at that sample."""
    law = get_controller("orbital_energy")
    params = ControlParameters(G, Z, state[1], state[0], state[2])
    current = np.asarray(state, float)
    path = []
    entered = math.ceil(t_end * RATE - 1e-6)  # intervals begun before t_end
    for k in range(entered):
        t0 = k / RATE
        u = float(law.command(current, params))
        assert np.isfinite(u) and u > 0, (state, k, u)  # the hyperbolic flow applies
        tau = np.linspace(0.0, min(PERIOD, t_end - t0), DENSE + 1)
        path.append(Interval(t0, u, current, tau, flow(current, u, tau)))
        current = flow(current, u, np.array(PERIOD))
    if abs(t_end * RATE - entered) < 1e-6:
        u = float(law.command(current, params))
        if np.isfinite(u):
            path.append(Interval(t_end, u, current, np.zeros(1), current[:, None]))
    return path


class Break(NamedTuple):
    """Where a bound is first broken along a reference path."""

    t: float  # [s]
    interval: int  # the index of the interval it lies in
    inside: bool  # strictly inside the interval (a crossing), not at its sample (a jump)


def first_break(path, field, bound) -> Break | None:
    """When ``field`` first exceeds ``bound``: at a sample (the start, or the jump to a new
    command), or inside an interval, found to the last bits by bisection on the exact flow;
    None if never."""
    for k, interval in enumerate(path):
        above = field(interval.u, interval.points) > bound
        if above[0]:
            return Break(interval.t0, k, False)
        if above.any():
            j = int(np.argmax(above))
            low, high = interval.tau[j - 1], interval.tau[j]
            for _ in range(100):
                mid = 0.5 * (low + high)
                if field(interval.u, flow(interval.state, interval.u, mid)) > bound:
                    high = mid
                else:
                    low = mid
            return Break(interval.t0 + high, k, True)
    return None


LIMITS = [
    pytest.param(Limits(leg_length_max=1.1), leg_length, 1.1, Outcome.LEG_LENGTH_LIMIT, id="leg"),
    pytest.param(Limits(leg_force_max=3.11), leg_force, 3.11, Outcome.FORCE_LIMIT, id="force"),
]


def sweep(limits=Limits()):
    settings = dataclasses.replace(SAMPLED, limits=limits)
    return simulate_states(
        STATES, G, Z, controller="orbital_energy", settings=settings, lanes_per_device=LANES
    )


@pytest.fixture(scope="module")
def free():
    """The sweep without limits, and the reference path of each state up to its end."""
    result = sweep()
    paths = [reference_path(state, t) for state, t in zip(STATES, result["t_end"])]
    return result, paths


def test_the_reference_is_the_sweeps_path(free):
    """What the tests below rest on: the reference follows the sweep's trajectory (its end
    state is the sweep's final state), so its crossings are the sweep's."""
    result, paths = free
    for i, path in enumerate(paths):
        last = path[-1]
        np.testing.assert_allclose(last.points[:, -1], result["final_state"][i], atol=1e-12)


@pytest.mark.parametrize(("limits", "field", "bound", "outcome"), LIMITS)
def test_a_limit_is_reported_where_the_exact_flow_first_breaks_it(
    free, limits, field, bound, outcome
):
    free_result, paths = free
    limited = sweep(limits)
    between_samples = at_sample = never = kept_balance = 0
    for i, path in enumerate(paths):
        state, t_end = STATES[i], limited["t_end"][i]
        found = first_break(path, field, bound)
        if found is None:
            # Never reached before the trajectory ends: the limit changes nothing.
            assert limited["outcome"][i] == free_result["outcome"][i], state
            assert t_end == free_result["t_end"][i], state
            assert limited["num_steps"][i] == free_result["num_steps"][i], state
            for name in ("final_state", "max_leg_length", "max_leg_force"):
                np.testing.assert_allclose(
                    limited[name][i], free_result[name][i], rtol=1e-12, err_msg=name
                )
            never += 1
            kept_balance += free_result["outcome"][i] == Outcome.BALANCED
            continue
        assert limited["outcome"][i] == outcome, state
        if not found.inside:
            # At a sample (the start, or the jump to a new u): reported at that sample.
            assert abs(t_end - found.t) <= ROUNDING, (state, t_end, found)
            at_sample += 1
            continue
        # Inside an interval: at the first of the sweep's points at or after the crossing,
        # less than one SPACING later, and not past the interval's end.
        interval = path[found.interval]
        next_point = interval.t0 + SPACING * math.ceil((found.t - interval.t0) / SPACING)
        # (Well posed: the reference is still above the bound at that point, so the
        # crossing does not turn back between the sweep's points.)
        there = flow(interval.state, interval.u, next_point - interval.t0)
        assert field(interval.u, there) > bound, (state, found)
        assert found.t - ROUNDING <= t_end < found.t + SPACING, (state, t_end, found)
        assert t_end <= interval.t0 + PERIOD + ROUNDING, (state, t_end, found)
        if t_end < interval.t0 + PERIOD - ROUNDING:
            between_samples += 1
    # Not vacuous: a crossing between two samples reported between them, a break at a
    # sample, and states that the limit leaves as they were, balanced ones among them.
    assert between_samples >= 1 and at_sample >= 1
    assert never >= 3 and kept_balance >= 1


def extremum_band(path, field) -> tuple[float, float, float, bool]:
    """``(maximum, low, high, inside)`` of ``field`` along a reference path: its dense
    maximum, the band the sweep's stored maximum must lie in, and whether the maximum lies
    strictly inside an interval (where the sweep approximates it).

    The sweep takes the field at its points, at most SPACING apart in each interval (the
    sample and the interval's end, with the held ``u``, among them), and at the vertex of the
    parabola through three neighbouring points of an interval where the middle one is the
    highest. Take an interval whose field has ``|f''| <= c`` and the maximum ``m``:

    - at one of its ends, ``m`` is one of the sweep's points;
    - inside it, the nearest point lies within SPACING / 2 of it, below ``m`` by at most
      ``c (SPACING / 2)^2 / 2`` (Taylor at the maximum, where ``f' = 0``);
    - a counted vertex lies above its middle point, itself at most ``m``, by at most half
      the parabola's second difference: ``c SPACING^2 / 2``. Where the field is monotone on
      the interval the middle point is never the highest and no vertex counts.

    ``c`` is the interval's largest second difference of the dense reference, whose own
    maximum misses the true one by ``DENSE^2`` times less."""
    maximum, low, high, inside = -np.inf, -np.inf, -np.inf, False
    for interval in path:
        values = field(interval.u, interval.points)
        peak, at = values.max(), int(np.argmax(values))
        if len(values) > 2:
            step = interval.tau[1] - interval.tau[0]
            c = np.abs(np.diff(values, 2)).max() / step**2
            steps = np.diff(values)
            monotone = np.all(steps >= 0) or np.all(steps <= 0)
            end = at in (0, len(values) - 1)
            low = max(low, peak if end else peak - c * (SPACING / 2) ** 2 / 2)
            true_peak = peak if end else peak + c * (step / 2) ** 2 / 2
            high = max(high, true_peak if monotone else true_peak + c * SPACING**2 / 2)
        else:  # the deciding sample's own command
            low, high = max(low, peak), max(high, peak)
            end = True
        if peak > maximum:
            maximum, inside = peak, not end
    return maximum, low - ROUNDING, high + ROUNDING, inside


def test_the_stored_maxima_are_those_of_the_exact_flow(free):
    result, paths = free
    inside = 0
    for name, field in (("max_leg_length", leg_length), ("max_leg_force", leg_force)):
        for i, path in enumerate(paths):
            maximum, low, high, peak_inside = extremum_band(path, field)
            assert low <= result[name][i] <= high, (name, STATES[i], result[name][i], maximum)
            inside += peak_inside
    # Not only maxima at the sweep's points, where nothing is approximated.
    assert inside >= 3


# -- one sampled trajectory on a finite foot ---------------------------------------------

FOOT = Foot(0.1, 0.1)
FOOT_RATE = 10.0  # [Hz]: E = e^(w T) = 1.37 < 3/2, the unsaturated recursion is stable
ON_FOOT = SolverSettings(foot=FOOT, control_rate=FOOT_RATE, control_delay=1, t_max=20.0)

#: lip_capture one sample late (tests/test_sampled_control.py's 10 Hz structure): two
#: BALANCED (one from beyond the toe, at another height), one whose CoP saturates at the toe
#: (DIVERGED at the first sample), one PASSED_FOOT after its CoP saturates, one moving away
#: ahead of the toe (decided at t = 0).
FOOT_STATES = np.array(
    [
        [0.05, 1.0, 0.1, 0.0],
        [0.12, 1.1, -0.2, 0.0],
        [0.1, 1.0, 0.5, 0.0],
        [-0.15, 1.0, 0.9, 0.0],
        [0.3, 1.0, 0.1, 0.0],
    ]
)


@pytest.fixture(scope="module")
def on_foot():
    lanes = simulate_states(
        FOOT_STATES, G, Z, controller="lip_capture", settings=ON_FOOT, lanes_per_device=LANES
    )
    trajectories = [
        simulate_trajectory(state, G, Z, controller="lip_capture", settings=ON_FOOT)
        for state in FOOT_STATES
    ]
    return lanes, trajectories


def on_samples(t):
    """Which times [s] are samples ``k / FOOT_RATE``."""
    k = np.round(t * FOOT_RATE)
    return np.abs(t * FOOT_RATE - k) < 1e-9


def test_one_sampled_trajectory_on_a_foot_is_the_lane_programs(on_foot):
    lanes, trajectories = on_foot
    outcomes = set()
    for i, trajectory in enumerate(trajectories):
        state, t = FOOT_STATES[i], np.asarray(trajectory.t)
        assert trajectory.outcome == lanes["outcome"][i], state
        assert t[-1] == lanes["t_end"][i], state
        # The series holds every sample, each of which before the deciding point began an
        # interval: the lane program's count (K when sample K decides, K + 1 when a point
        # of the interval after sample K does, 0 when t = 0 does).
        assert np.sum(on_samples(t) & (t < t[-1])) == lanes["num_steps"][i], state
        # To the last bits: a vmapped lane may round an operation otherwise.
        np.testing.assert_allclose(
            trajectory.state[-1], lanes["final_state"][i], rtol=1e-13, atol=1e-15
        )
        outcomes.add(trajectory.outcome)
    assert {Outcome.BALANCED, Outcome.DIVERGED, Outcome.PASSED_FOOT} <= outcomes


def test_the_held_cop_is_the_laws_one_sample_late_inside_the_foot(on_foot):
    """``r_k = clip(2 xi_{k-1}, -heel, toe)`` of the capture point ``xi = x + xd / w0``
    read one sample late (the initial state at k = 0), held until the next sample; under it
    and ``u = g / z0`` the lever grows as cosh and sinh of ``w0 tau`` at the height z0."""
    _, trajectories = on_foot
    saturated = unsaturated = 0
    for state, trajectory in zip(FOOT_STATES, trajectories):
        t, r, x = np.asarray(trajectory.t), np.asarray(trajectory.r), trajectory.state
        assert np.all((-FOOT.heel <= r) & (r <= FOOT.toe)), state
        # Piecewise constant: one value from each sample to the next (the deciding point
        # carries the last command).
        interval = np.floor(t * FOOT_RATE + 1e-9).astype(int)
        for k in np.unique(interval):
            assert np.all(r[interval == k] == r[interval == k][0]), (state, k)
        # The law's CoP of the state one sample old, saturated to the foot.
        w0 = np.sqrt(G / state[1])
        samples = np.flatnonzero(on_samples(t) & (t < t[-1]))
        seen = np.vstack([state, x[samples]])[: len(samples)]  # what sample k - 1 carried
        want = np.clip(2.0 * (seen[:, 0] + seen[:, 2] / w0), -FOOT.heel, FOOT.toe)
        np.testing.assert_allclose(r[samples], want, rtol=0, atol=1e-15)
        saturated += np.sum(np.abs(want) == FOOT.toe)
        unsaturated += np.sum(np.abs(want) < FOOT.toe)
        # Between samples the exact flow about the held CoP.
        for j, start in enumerate(samples):
            end = samples[j + 1] if j + 1 < len(samples) else len(t)
            tau = t[start:end] - t[start]
            lever = x[start, 0] - r[start]
            want_x = r[start] + lever * np.cosh(w0 * tau) + x[start, 2] / w0 * np.sinh(w0 * tau)
            np.testing.assert_allclose(x[start:end, 0], want_x, rtol=0, atol=1e-12)
            # (z0 to the rounding the samples accumulate)
            np.testing.assert_allclose(x[start:end, 1], state[1], rtol=1e-11)
    assert saturated > 0 and unsaturated > 0
