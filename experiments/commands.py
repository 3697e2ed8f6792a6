"""The one entry point of the benchmarks: ``python -m experiments NAME [options]``.

Each benchmark is a module of this package with ``main(argv, prog) -> int``. Before it is
imported (and so before JAX starts), the XLA devices are set up as the benchmark needs:
one per core, as ``vhip-roa sweep`` runs (:func:`vhip_jax.solve.devices.
use_one_device_per_core`), or JAX's default of one CPU device.
"""

import argparse
import importlib
import sys
import textwrap
from typing import NamedTuple

from vhip_jax.solve.devices import use_one_device_per_core


class Benchmark(NamedTuple):
    """One command: its module in this package, what it measures, and whether it runs
    with one XLA device per core (else JAX's default, one CPU device)."""

    module: str
    measures: str
    one_device_per_core: bool = True


#: The benchmarks and tools, by command name.
BENCHMARKS = {
    "throughput": Benchmark(
        "throughput",
        "states/s of the sweep against a scipy solve_ivp loop, a naive diffrax vmap and "
        "the numba peer on the same states; outcome agreement, compile time, peak memory",
    ),
    "parity": Benchmark(
        "parity",
        "the full sweep (both laws, file written, warm, fixed costs subtracted) against "
        "the numba peer on a 1e6-state 4D grid: peer time / sweep time",
    ),
    "refine": Benchmark(
        "refine",
        "the boundary-adaptive sweep ([refine]) against the full sweep and the numba peer "
        "on the full grid: wall times (net of a tiny sweep and, --whole-process, as a new "
        "vhip-roa sweep process), integrated share, outcome differences",
    ),
    "refine-checks": Benchmark(
        "refine_checks",
        "the refinement's checks (closed form, mirror, lines near x0 = 0) near x0 = 0: "
        "full, bare and checked refined sweeps per law, wall times, integrated share, "
        "outcomes and balanced states off the full sweep, mirror pairs off",
    ),
    "memory": Benchmark(
        "memory",
        "one large sweep (configs/bench_10M.toml, 9.8e6 states) through the CLI: wall "
        "time, states/s and the peak resident memory of the sweep process",
    ),
    "in-step-cost": Benchmark(
        "in_step_cost",
        "what the in-step samples cost: both laws on a 4D grid at several in_step_samples "
        "(with or without the vertices), alternated, median wall times and ratios",
    ),
    "in-step-accuracy": Benchmark(
        "in_step_accuracy",
        "the largest relative error of the in-step extrema (min u, leg force, height, leg "
        "length) against the exact cubic path, by number of in-step samples",
    ),
    "step-cost": Benchmark(
        "step_cost",
        "ns per trajectory-step of the lane loop on one device, by lanes, method and "
        "in-step samples",
        one_device_per_core=False,
    ),
    "first-sweep": Benchmark(
        "first_sweep",
        "the first sweep of a config (or, --paper, vhip-roa paper) in new processes, cold "
        "(empty HOME) and warm, against the time to import the compute stack",
        one_device_per_core=False,
    ),
    "outcome-changes": Benchmark(
        "outcome_changes",
        "(a check) where the outcomes of two result files of one grid differ, and "
        "whether every other field is identical bit for bit",
        one_device_per_core=False,
    ),
    "sweep-phases": Benchmark(
        "sweep_phases",
        "where a warm refined sweep's wall time goes (default configs/fig6_fine.toml): "
        "closed forms, lattice and painting, integration by round, journal, file writes",
    ),
    "readers": Benchmark(
        "readers",
        "what reading a big result file costs (default the 4001^2 refined Fig 6): wall "
        "time and peak memory of open_result, outcome_names, info, compare and plot",
        one_device_per_core=False,
    ),
    "refine-boundaries": Benchmark(
        "refine_boundaries",
        'what [refine] boundaries = "balance" saves: the refinement replayed on full-grid '
        "outcome arrays in both modes, integrated share and wrong states",
    ),
    "sampled-cost": Benchmark(
        "sampled_cost",
        "the Fig 6 sweep sampled at control rates against the continuous one, warm, net "
        "of a tiny sweep's time: wall times, ratios, samples and balanced states",
    ),
    "digital-share": Benchmark(
        "digital_share",
        "(digital control) the share of each law's continuous region kept against the "
        "control rate, at delays 0, 1, 2; the critical velocity at x0 = -0.4 against the rate",
    ),
    "digital-checks": Benchmark(
        "digital_checks",
        "(digital control) at 20 kHz (20) and (22) against (25) and (7) for |a| <= 25, "
        "and the point-foot LIP's map at 20 Hz, 200 Hz, 2 kHz against the continuous one",
    ),
    "render-report": Benchmark(
        "render_report",
        "(a tool) a screenshot of a report page in headless Chromium",
        one_device_per_core=False,
    ),
}


def listing() -> str:
    """The benchmarks and what each measures, for ``--help``."""
    width = max(map(len, BENCHMARKS))
    lines = ["benchmarks (python -m experiments NAME --help for a benchmark's options):"]
    for name, benchmark in BENCHMARKS.items():
        text = textwrap.wrap(benchmark.measures, 96 - width)
        lines.append(f"  {name:<{width}}  {text[0]}")
        lines += [" " * (width + 4) + line for line in text[1:]]
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m experiments",
        description="Run one of the project's benchmarks (the bench extras: "
        'pip install -e ".[bench]"); records of their runs are under results/bench/.',
        epilog=listing(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("name", choices=BENCHMARKS, metavar="NAME", help="the benchmark")
    parser.add_argument("options", nargs=argparse.REMAINDER, help="the benchmark's options")
    return parser


def main(argv=None) -> int:
    """Run the benchmark ``argv[0]`` with the options that follow; its exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0].startswith("-"):
        build_parser().parse_args(argv)  # --help, or a usage error
        return 2
    args = build_parser().parse_args(argv[:1])
    benchmark = BENCHMARKS[args.name]
    if benchmark.one_device_per_core:
        use_one_device_per_core()
    module = importlib.import_module(f"experiments.{benchmark.module}")
    return module.main(argv[1:], prog=f"python -m experiments {args.name}") or 0
