"""Who is right where the sweep and the scipy loop of the benchmark disagree on balance.

Takes the benchmark's random subset of a problem (same seed and size), simulates it with the
sweep's code path and with the scipy RK45 loop at scipy's default step bound, and re-judges
every state where the two disagree on BALANCED with (a) the scipy loop at a bounded step
and (b) one tight single-trajectory solve (rtol 1e-8), printing the relative distance of
the state to the closed-form boundary (7) beside them.

    python experiments/scipy_disagreements.py [--problem fig6] [--controller clipped]
"""

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_throughput as bench  # noqa: E402
from baselines import scipy_outcomes  # noqa: E402
from vhip_jax import (  # noqa: E402
    CLOSED_FORMS,
    Outcome,
    parse_config,
    simulate_states,
    simulate_trajectory,
)
from vhip_jax.analysis.comparison import relative_boundary_distance  # noqa: E402


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problem", choices=("fig6", "grid4d"), default="fig6")
    parser.add_argument("--controller", choices=("orbital_energy", "clipped"), default="clipped")
    parser.add_argument("--states", type=int, default=200, help="size of the random subset")
    parser.add_argument("--seed", type=int, default=0, help="seed of the subset")
    parser.add_argument(
        "--max-step",
        type=float,
        default=0.01,
        help="RK45 step bound of the re-judging scipy run [s]",
    )
    args = parser.parse_args(argv)
    bench_args = bench.parse_args([])
    axes = bench.problem_axes(args.problem, bench_args)
    config = parse_config(bench.config_text(axes, args.controller, bench_args))
    states = config.grid.states(0, config.grid.size)
    rng = np.random.default_rng(args.seed)
    subset = np.sort(rng.choice(len(states), size=min(args.states, len(states)), replace=False))
    states = states[subset]
    g, zf = config.g, config.z_final

    sweep = simulate_states(
        states,
        g,
        zf,
        controller=args.controller,
        settings=config.settings,
        lanes_per_device=config.lanes_per_device,
    )["outcome"]
    scipy_default, _, _ = scipy_outcomes(states, args.controller, g, zf, config.settings)
    scipy_bounded, _, _ = scipy_outcomes(
        states, args.controller, g, zf, config.settings, max_step=args.max_step
    )
    differ = np.flatnonzero((sweep == Outcome.BALANCED) != (scipy_default == Outcome.BALANCED))
    print(
        f"{args.problem}, {args.controller}: {len(differ)} of {len(states)} states disagree "
        "on balance between the sweep and scipy (default step bound)"
    )
    print(
        "  x0 [m]   z0 [m]  xd0 [m/s] zd0 [m/s]  sweep        scipy        "
        f"scipy max_step {args.max_step:g}  tight solve  rel. dist. to (7)"
    )
    tight_agrees = 0
    for i in differ:
        tight = simulate_trajectory(states[i], g, zf, controller=args.controller).outcome
        tight_agrees += (tight == Outcome.BALANCED) == (sweep[i] == Outcome.BALANCED)
        distance = float(relative_boundary_distance(CLOSED_FORMS["necessary_7"], *states[i], g, zf))
        print(
            "  "
            + " ".join(f"{v:8.3f}" for v in states[i])
            + f"  {Outcome(sweep[i]).name:12s} {Outcome(scipy_default[i]).name:12s} "
            f"{Outcome(scipy_bounded[i]).name:22s} {tight.name:12s} {distance:.3f}"
        )
    agree = np.mean((sweep == Outcome.BALANCED) == (scipy_bounded == Outcome.BALANCED))
    exact = np.mean(sweep == scipy_bounded)
    print(
        f"sweep vs scipy with max_step {args.max_step:g}: balance agreement {agree:.4f}, "
        f"exact outcome code {exact:.4f} (default step bound: "
        f"{np.mean(sweep == scipy_default):.4f}); the tight solve sides with the sweep on "
        f"{tight_agrees} of {len(differ)}"
    )
    for i in np.flatnonzero(sweep != scipy_bounded):
        print(
            "  code differs: "
            + " ".join(f"{v:8.3f}" for v in states[i])
            + f"  sweep {Outcome(sweep[i]).name}, scipy {Outcome(scipy_bounded[i]).name}"
        )


if __name__ == "__main__":
    main()
