"""Cost of one trajectory-step of the lane loop against the number of lanes, the method and
the in-step samples.

Integrates random states moving toward the foot (clipped controller by default), 16 per
lane, with :func:`vhip_jax.solve.lane_queue.integrate_queue` on one device and prints
nanoseconds per trajectory-step (wall time / steps taken by all trajectories) and states
per second.

    python -m experiments step-cost [--lanes 64 128 256 512 1024] [--method tsit5_diffrax]
        [--in-step-samples 0 3 7] [--controller orbital_energy]
"""

import argparse
import time

import jax
import jax.numpy as jnp
import numpy as np

from vhip_jax import SolverSettings, get_controller
from vhip_jax.solve.lane_queue import (
    DEFAULT_REFILL_EVERY,
    DEFAULT_REFILL_LANES,
    integrate_queue,
)


def main(argv=None, prog=None) -> int:
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument("--lanes", type=int, nargs="+", default=[64, 128, 256, 512, 1024])
    parser.add_argument("--method", default="tsit5", help="[solver] method, e.g. tsit5_diffrax")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per size (best kept)")
    parser.add_argument(
        "--in-step-samples",
        type=int,
        nargs="+",
        default=[SolverSettings().in_step_samples],
        help="interior samples per step for the extrema and instant failures (0: ends only)",
    )
    parser.add_argument("--controller", default="clipped", help="built-in controller (clipped)")
    args = parser.parse_args(argv)
    with jax.enable_x64(True):  # the lane loop in float64, as a sweep runs it
        report(args)
    return 0


def report(args) -> None:
    """Print the cost of a trajectory-step for each setting of ``args``."""
    controller = get_controller(args.controller)
    g, zf = jnp.asarray(9.8), jnp.asarray(1.0)
    for samples, lanes in ((k, n) for k in args.in_step_samples for n in args.lanes):
        rng = np.random.default_rng(0)  # the same states for every setting
        settings = SolverSettings(solver=args.method, in_step_samples=samples)
        size = 16 * lanes
        x0 = rng.uniform(-0.5, -0.05, size)
        xd0 = -x0 * rng.uniform(0.5, 3.0, size) * np.sqrt(9.8)
        states = jnp.asarray(np.stack([x0, np.ones(size), xd0, np.zeros(size)], 1))

        def run():
            return jax.block_until_ready(
                integrate_queue(
                    states,
                    jnp.int32(size),
                    g,
                    zf,
                    controller=controller,
                    allow_pulling=False,
                    settings=settings,
                    lanes=lanes,
                    refill_every=DEFAULT_REFILL_EVERY,
                    refill_lanes=DEFAULT_REFILL_LANES,
                )
            )

        out = run()
        seconds = min(_timed(run) for _ in range(args.repeats))
        steps = int(np.sum(out["num_steps"]))
        print(
            f"{args.controller} {args.method} in-step samples {samples} lanes {lanes:5d}: "
            f"{seconds / steps * 1e9:5.0f} ns per "
            f"trajectory-step, {size / seconds:7.0f} states/s, steps per state mean "
            f"{steps / size:.0f} max {int(np.max(out['num_steps']))}"
        )


def _timed(function) -> float:
    started = time.perf_counter()
    function()
    return time.perf_counter() - started
