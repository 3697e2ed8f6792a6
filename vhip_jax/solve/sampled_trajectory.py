"""One trajectory of a sampled law (digital control, ``docs/digital.md``): the sweep's lane
program, one lane, one sample at a time, with what a plot needs kept.

Each sample is the lane program's own step (:func:`vhip_jax.solve.sampled_lanes.next_sample`:
the law read ``delay`` samples late, its ``u`` and CoP ``r`` held, the exact held flow, the
decision rule at the sample and at the interval's points), started as the lane program starts
(:func:`~vhip_jax.solve.sampled_lanes.initial_sampled_result`, decided at ``t = 0`` or not,
and :func:`~vhip_jax.solve.sampled_lanes.start_sampled_lane`): the outcome, ``t_end`` and
the sample count are those of :func:`vhip_jax.simulate_states` for the same start and
settings (``tests/test_sampled_trajectory.py``). No decision is taken here.

What is kept (at most ``max_points`` points, in time order):

- every sample ``t_k = k / rate`` reached, with the state the lane program carries there and
  the command ``(u, r)`` of that sample;
- inside each interval, the exact held flow (:func:`vhip_jax.solve.held_flow.held_flow`) at
  ``t_k + j T / n``, ``j = 1 .. n - 1``, ``T = 1 / rate``: ``n =``
  :data:`POINTS_PER_INTERVAL` (8) evenly spaced fractions, fewer (down to none) where
  ``max_points`` does not hold 8 points per interval;
- the point where the outcome was decided: inside the last interval, or its end (TIMEOUT,
  at the first sample past ``t_max``); a sample that decides is the last point itself.

Where more samples were taken than ``max_points - 1`` (200,000 at 1 kHz over 200 s), only
every ``2^m``-th sample is kept, for the least such ``m``, without interior points (they
belong to one interval each); the last point is still the deciding one.

``u`` and ``r`` are as held: each point carries the command of the interval it lies in (a
sample its own command, the deciding point the last one), so they are piecewise constant;
the leg force ``u |q - r| / g`` is that of the point under the held ``u``.
"""

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from vhip_jax.solve.executable_cache import cache_key, load_or_compile_jitted
from vhip_jax.solve.run_time_numbers import program_structure, run_time_numbers
from vhip_jax.solve.settings import SolverSettings
from vhip_jax.solve.trajectory import one_state_arguments

#: Points drawn per control interval where ``max_points`` allows: the sample and 7 interior
#: points of the exact flow, at ``t_k + j T / 8``.
POINTS_PER_INTERVAL = 8
#: The least ``max_points`` of a sampled trajectory: the start, one sample, the last point.
MIN_POINTS = 3


class SampledPoints(NamedTuple):
    """What :func:`sampled_points` keeps of one sampled trajectory (NumPy arrays).

    Attributes:
        t: times [s], ``(K,)``.
        state: ``(K, 4)`` states ``(x, z, xd, zd)`` [m, m, m/s, m/s].
        u: the held input [1/s^2].
        r: the held CoP [m]; 0 for a law without a CoP.
        leg_force: ``u |q - r| / g`` [-] at each point under the held ``u``.
        outcome: the outcome code.
        t_end: when the outcome was decided [s] (the lane program's ``t_end``).
        num_samples: samples taken (the lane program's ``num_steps``).
        stride: every ``stride``-th sample kept (1: every sample, with interior points).
    """

    t: np.ndarray
    state: np.ndarray
    u: np.ndarray
    r: np.ndarray
    leg_force: np.ndarray
    outcome: int
    t_end: float
    num_samples: int
    stride: int


@jax.enable_x64(True)
def sampled_points(
    initial_state,
    g: float,
    z_final: float,
    *,
    controller,
    allow_pulling: bool,
    settings: SolverSettings,
    max_points: int,
) -> SampledPoints:
    """One trajectory of ``controller`` sampled as ``settings`` say (``settings.sampled``)
    from ``initial_state`` ``(x0, z0, xd0, zd0)`` [m, m, m/s, m/s], ``g`` [m/s^2],
    ``z_final`` [m], in the settings' precision; at most ``max_points`` points kept (see the
    module's docstring).

    Raises:
        ValueError: settings that are not sampled, or ``max_points`` < :data:`MIN_POINTS`.
    """
    if not settings.sampled:
        raise ValueError("sampled_points needs settings with a control_rate")
    if max_points < MIN_POINTS:
        raise ValueError(f"max_points = {max_points}: a sampled trajectory keeps >= {MIN_POINTS}")
    dtype = np.dtype(settings.precision)
    state0 = jnp.asarray(initial_state, dtype=dtype)
    program = _sampled_program(
        controller, allow_pulling, program_structure(settings), int(max_points), state0.dtype
    )
    out = program(
        state0,
        jnp.asarray(g, dtype),
        jnp.asarray(z_final, dtype),
        run_time_numbers(settings, dtype),
    )
    out = jax.tree.map(np.asarray, jax.device_get(out))
    return _assembled(out)


def _assembled(out: dict) -> SampledPoints:
    """The points in time order: each kept sample, then its interval's interior points; the
    deciding point last unless it is the last sample kept."""
    kept, inner, final = out["kept"], out["inner"], out["final"]
    count = int(np.sum(np.isfinite(kept["t"])))
    # Rows of (sample, its interior points), flattened in time order.
    fields = ("t", "state", "u", "r", "leg_force")
    rows = {
        name: np.concatenate([kept[name][:count, None], inner[name][:count]], axis=1)
        for name in fields
    }
    mask = np.concatenate([np.ones((count, 1), bool), inner["valid"][:count]], axis=1)
    points = {name: rows[name][mask] for name in fields}
    t_end = final["t"][()]
    if count == 0 or kept["t"][count - 1] != t_end:
        points = {name: np.concatenate([points[name], final[name][None]]) for name in fields}
    return SampledPoints(
        **points,
        outcome=int(out["outcome"]),
        t_end=float(t_end),
        num_samples=int(out["num_samples"]),
        stride=int(out["stride"]),
    )


#: Compiled sampled trajectory programs kept in memory.
SAMPLED_PROGRAMS_KEPT = 8


@functools.lru_cache(maxsize=SAMPLED_PROGRAMS_KEPT)
def _sampled_program(controller, allow_pulling, structure, max_points: int, dtype):
    """The compiled :func:`~vhip_jax.solve.sampled_trajectory_program.sampled_arrays` of a
    law, a settings' ``structure`` and ``max_points``, for ``(state0, g, z_final,
    numbers)``: loaded from the executable cache where it was kept (neither traced nor
    compiled, nor the lane program's modules and diffrax imported), else compiled."""
    arguments = one_state_arguments(structure, dtype)
    devices = jax.local_devices()[:1]
    kind = f"sampled trajectory of {max_points} points"
    key = cache_key(controller, allow_pulling, structure, None, devices, arguments, kind)

    def build():
        from vhip_jax.solve.sampled_trajectory_program import sampled_arrays

        return functools.partial(
            sampled_arrays,
            controller=controller,
            allow_pulling=allow_pulling,
            structure=structure,
            max_points=max_points,
        )

    return load_or_compile_jitted(build, arguments, key, devices)
