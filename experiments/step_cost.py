"""Cost of one trajectory-step of the vmapped diffrax solve against the batch size.

Simulates random states moving toward the foot (clipped controller) in one batch of each
size and prints nanoseconds per lane-step (wall time / (batch size x most steps in it)).

    python experiments/step_cost.py [--sizes 64 128 256 512 1024 2048] [--method tsit5_diffrax]
"""

import argparse
import time

import jax.numpy as jnp
import numpy as np

from vhip_jax.simulation import SolverSettings, advance_batch, start_batch


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[64, 128, 256, 512, 1024, 2048])
    parser.add_argument("--method", default="tsit5", help="[solver] method, e.g. tsit5_diffrax")
    args = parser.parse_args(argv)
    settings = SolverSettings(solver=args.method)
    static = dict(controller_name="clipped", allow_pulling=False, settings=settings)
    rng = np.random.default_rng(0)
    g, zf = jnp.asarray(9.8), jnp.asarray(1.0)
    for size in args.sizes:
        x0 = rng.uniform(-0.5, -0.05, size)
        xd0 = -x0 * rng.uniform(0.5, 3.0, size) * np.sqrt(9.8)
        states = jnp.asarray(np.stack([x0, np.ones(size), xd0, np.zeros(size)], 1))
        progress = start_batch(states, g, zf, **static)

        def run():
            out = advance_batch(states, progress, g, zf, **static)
            out.outcome.block_until_ready()
            return out

        run()
        repeats = max(1, 2048 // size)
        started = time.perf_counter()
        for _ in range(repeats):
            out = run()
        seconds = (time.perf_counter() - started) / repeats
        most = int(np.max(out.num_steps))
        print(f"{args.method} batch {size:5d}: {seconds / (size * most) * 1e9:5.0f} ns per lane-step, "
              f"{size / seconds:7.0f} states/s, steps mean {np.mean(out.num_steps):.0f} max {most}")


if __name__ == "__main__":
    main()
