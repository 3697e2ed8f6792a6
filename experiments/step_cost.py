"""Cost of one trajectory-step of the lane loop against the number of lanes and the method.

Integrates random states moving toward the foot (clipped controller), 16 per lane, with
:func:`vhip_jax.solve.lane_queue.integrate_queue` on one device and prints nanoseconds per
trajectory-step (wall time / steps taken by all trajectories) and states per second.

    python experiments/step_cost.py [--lanes 64 128 256 512 1024] [--method tsit5_diffrax]
"""

import argparse
import time

import vhip_jax.float64  # noqa: F401  (before any JAX array is made)

import jax
import jax.numpy as jnp
import numpy as np

from vhip_jax import SolverSettings, get_controller
from vhip_jax.solve.lane_queue import (
    DEFAULT_REFILL_EVERY,
    DEFAULT_REFILL_LANES,
    integrate_queue,
)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lanes", type=int, nargs="+", default=[64, 128, 256, 512, 1024])
    parser.add_argument("--method", default="tsit5", help="[solver] method, e.g. tsit5_diffrax")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per size (best kept)")
    args = parser.parse_args(argv)
    settings = SolverSettings(solver=args.method)
    controller = get_controller("clipped")
    rng = np.random.default_rng(0)
    g, zf = jnp.asarray(9.8), jnp.asarray(1.0)
    for lanes in args.lanes:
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
            f"{args.method} lanes {lanes:5d}: {seconds / steps * 1e9:5.0f} ns per "
            f"trajectory-step, {size / seconds:7.0f} states/s, steps per state mean "
            f"{steps / size:.0f} max {int(np.max(out['num_steps']))}"
        )


def _timed(function) -> float:
    started = time.perf_counter()
    function()
    return time.perf_counter() - started


if __name__ == "__main__":
    main()
