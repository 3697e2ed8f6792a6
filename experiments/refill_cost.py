"""How often to refill finished lanes, and how many at once, in the lane loop.

Runs :func:`vhip_jax.solve.lane_queue.integrate_queue` on one device over the undecided states of
a Fig 6 style slice for each ``(refill_every, refill_lanes)`` pair, the pairs interleaved
round after round so that the machine's noise falls on all of them alike, and prints the
median time and the nanoseconds per trajectory-step.

    python experiments/refill_cost.py [--controller clipped] [--size 101] [--lanes 256]
"""

import argparse
import itertools
import time

import vhip_jax.float64  # noqa: F401  (before any JAX array is made)

import jax
import jax.numpy as jnp
import numpy as np

from vhip_jax import SolverSettings, get_controller
from vhip_jax.solve.lane_queue import integrate_queue
from vhip_jax.core.grid import Grid


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--controller", default="clipped")
    parser.add_argument("--size", type=int, default=101, help="points per axis (x0, xd0)")
    parser.add_argument("--lanes", type=int, default=256)
    parser.add_argument("--every", type=int, nargs="+", default=[2, 4, 8, 16, 32])
    parser.add_argument("--refill-lanes", type=int, nargs="+", default=[16, 64, 256])
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args(argv)
    grid = Grid(
        {
            "x0": np.linspace(-0.5, 0.5, args.size),
            "z0": np.array([1.0]),
            "xd0": np.linspace(-1.5, 1.5, args.size),
            "zd0": np.array([0.0]),
        }
    )
    states = grid.states(0, grid.size)
    capacity = -(-len(states) // args.lanes) * args.lanes
    queue = jnp.asarray(
        np.concatenate([states, np.repeat(states[:1], capacity - len(states), axis=0)])
    )
    settings = SolverSettings()
    controller = get_controller(args.controller)
    pairs = list(itertools.product(args.every, args.refill_lanes))

    def run(every, refill_lanes):
        return jax.block_until_ready(
            integrate_queue(
                queue,
                jnp.int32(len(states)),
                9.8,
                1.0,
                controller=controller,
                allow_pulling=False,
                settings=settings,
                lanes=args.lanes,
                refill_every=every,
                refill_lanes=refill_lanes,
            )
        )

    steps = {pair: int(np.sum(run(*pair)["num_steps"][: len(states)])) for pair in pairs}
    seconds = {pair: [] for pair in pairs}
    for _ in range(args.rounds):
        for pair in pairs:
            started = time.perf_counter()
            run(*pair)
            seconds[pair].append(time.perf_counter() - started)
    print(f"{args.controller}, {len(states)} states, {args.lanes} lanes, one device")
    print("refill_every  refill_lanes  median [ms]  ns/trajectory-step")
    for pair in pairs:
        median = float(np.median(seconds[pair]))
        print(
            f"{pair[0]:12d}  {pair[1]:12d}  {median * 1e3:11.1f}  "
            f"{median / steps[pair] * 1e9:18.0f}"
        )


if __name__ == "__main__":
    main()
