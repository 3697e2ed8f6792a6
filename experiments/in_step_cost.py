"""What the in-step samples cost: sweeps of one 4D grid at several ``in_step_samples``
(with or without the vertices), alternated in one process (the machine's speed drifts
between minutes), medians.

For each variant both laws (orbital energy and clipped) are simulated on every state of a
grid with ``z0 != zf`` and ``zd0 != 0`` through :func:`vhip_jax.simulate_states` (no file),
each variant's programs compiled beforehand. It prints the median wall time per variant and
its ratio to the first::

    python -m experiments in-step-cost --samples 0 5 3v [--shape 20 10 50 25] [--rounds 3]

A variant ``N`` is ``in_step_samples = N`` with the samples alone, ``Nv`` the same with the
parabolas' vertices (``in_step_vertex``).
"""

import argparse
import statistics
import time

from experiments import builders
from vhip_jax import parse_config, simulate_states


def main(argv=None, prog=None) -> int:
    parser = argparse.ArgumentParser(
        prog=prog,
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument(
        "--samples",
        nargs="+",
        default=["0", "5", "3v"],
        help="variants: N samples alone, Nv with the vertices",
    )
    parser.add_argument("--shape", nargs=4, type=int, default=[20, 10, 50, 25])
    parser.add_argument("--rounds", type=int, default=3, help="timed runs of each variant")
    args = parser.parse_args(argv)

    config = parse_config(builders.sweep_text(builders.grid4d_axes(args.shape)))
    states = config.grid.states(0, config.grid.size)
    variants = {name: builders.in_step_variant(config.settings, name) for name in args.samples}

    def sweep(settings, rows):
        for law in builders.LAWS:
            simulate_states(rows, builders.G, builders.Z_FINAL, controller=law, settings=settings)

    for settings in variants.values():
        sweep(settings, states[:300])  # compile
    times = {n: [] for n in variants}
    for _ in range(args.rounds):
        for n, settings in variants.items():
            started = time.perf_counter()
            sweep(settings, states)
            times[n].append(time.perf_counter() - started)
    first = statistics.median(times[args.samples[0]])
    print(f"{len(states):,} states, both laws, medians of {args.rounds}")
    for n, values in times.items():
        median = statistics.median(values)
        print(
            f"in_step_samples {n}: {median:.2f} s ({median / first:.2f}x the first), "
            f"runs {', '.join(f'{v:.2f}' for v in values)}"
        )

    return 0
