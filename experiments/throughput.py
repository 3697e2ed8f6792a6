"""Throughput benchmark: the sweep against a scipy loop, a naive diffrax vmap and the peer.

For each problem and controller, on the same initial states and at the same tolerances:

1. ``sweep``: :func:`vhip_jax.run_sweep` on a TOML config (the real code path, HDF5
   output included), after a warm-up run on a tiny grid with the same chunk size and lanes
   per device that pays the compile;
2. ``scipy``: a plain loop of ``scipy.integrate.solve_ivp`` (RK45), one state at a time, on
   a random subset of the states (``experiments/baselines.py``);
3. ``naive``: one jitted ``jax.vmap`` of ``diffrax.diffeqsolve`` over all the states (Tsit5,
   default PID controller, ``dt0=None``, no ``p = ln|x|``, no chunking), compiled ahead of
   time so that compile and run are timed apart;
4. ``numba``: the numba peer (``experiments/numba_peer.py``, or ``--peer PATH``: Tsit5, PI
   step control, the sweep's stopping rule, ``prange`` over all cores) on all the states,
   its compile paid beforehand.

Problems: ``fig6`` and ``grid4d`` (``experiments/builders.py``). ``--scaling`` adds the
sweep's throughput on growing Fig 6 style slices. One XLA device per core, as ``vhip-roa
sweep`` (``XLA_FLAGS=--xla_force_host_platform_device_count=N`` chooses another count).

Example (small, about 20 s on 2 cores)::

    python -m experiments throughput --fig6-size 21 --grid4d-shape 5 2 5 2 \
        --scipy-states 30 --json /tmp/bench.json
"""

import argparse
import json
import math
import tempfile
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from experiments import builders
from experiments.baselines import PORTED_CONTROLLERS, make_naive_vmap, scipy_outcomes
from vhip_jax import Outcome, SolverSettings, parse_config, read_result_file, run_sweep
from vhip_jax.solve.settings import FLOAT32_TOLERANCES

G, Z_FINAL = builders.G, builders.Z_FINAL


# ---------------------------------------------------------------------------------------
# Command line
# ---------------------------------------------------------------------------------------


def build_parser(prog=None) -> argparse.ArgumentParser:
    defaults = SolverSettings()
    p = argparse.ArgumentParser(
        prog=prog,
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument(
        "--problems",
        nargs="+",
        choices=("fig6", "grid4d"),
        default=["fig6", "grid4d"],
        help="problems to run",
    )
    p.add_argument(
        "--controllers",
        nargs="+",
        choices=PORTED_CONTROLLERS,
        default=list(PORTED_CONTROLLERS),
        help="controllers to run",
    )
    p.add_argument(
        "--fig6-size", type=int, default=101, help="points per axis of the Fig 6 slice (x0 and xd0)"
    )
    p.add_argument(
        "--grid4d-shape",
        type=int,
        nargs=4,
        default=[25, 5, 25, 5],
        metavar=("NX0", "NZ0", "NXD0", "NZD0"),
        help="points per axis of the 4D grid: x0 in [-0.5, 0.5] m, z0 in "
        "[0.8, 1.2] m, xd0 in [-1.5, 1.5] m/s, zd0 in [-0.3, 0.3] m/s",
    )
    p.add_argument(
        "--scipy-states", type=int, default=200, help="random states per problem for the scipy loop"
    )
    p.add_argument(
        "--scipy-max-seconds",
        type=float,
        default=10.0,
        help="wall-clock budget per scipy state [s] (then SOLVER_FAILED)",
    )
    p.add_argument(
        "--scipy-max-evaluations",
        type=int,
        default=6 * defaults.max_steps,
        help="vector-field evaluations allowed per scipy state",
    )
    p.add_argument("--no-naive", action="store_true", help="skip the naive diffrax vmap")
    p.add_argument("--no-numba", action="store_true", help="skip the numba peer")
    builders.add_peer_option(p)
    p.add_argument(
        "--sweep-repeats",
        type=int,
        default=1,
        help="timed sweep runs per problem; states/s is from the first, the "
        "best is reported beside it (the first also pays per-grid-shape "
        "compiles outside the lane loop)",
    )
    p.add_argument(
        "--rtol",
        type=float,
        default=None,
        help=f"relative tolerance (default: the config's for the precision, "
        f"{defaults.rtol:g} in float64, {FLOAT32_TOLERANCES[0]:g} in float32)",
    )
    p.add_argument(
        "--atol",
        type=float,
        default=None,
        help=f"absolute tolerance (default: {defaults.atol:g} in float64, "
        f"{FLOAT32_TOLERANCES[1]:g} in float32)",
    )
    p.add_argument("--t-max", type=float, default=defaults.t_max, help="horizon [s]")
    p.add_argument(
        "--scipy-max-step",
        type=float,
        default=math.inf,
        help="largest RK45 step [s] (inf: scipy's default; the ballistic phases "
        "of the clipped controller then grow the step past the switch)",
    )
    p.add_argument(
        "--precision",
        choices=("float64", "float32"),
        default="float64",
        help="precision of the project's sweep (the baselines stay float64)",
    )
    p.add_argument(
        "--chunk-size",
        type=int,
        default=None,
        help="sweep [solver] chunk_size (default: the config's default)",
    )
    p.add_argument(
        "--lanes-per-device",
        type=int,
        default=None,
        help="sweep [solver] lanes_per_device, vmapped lanes per device (default: the "
        "config's default)",
    )
    p.add_argument(
        "--in-step-samples",
        type=int,
        default=None,
        help="sweep [solver] in_step_samples (default: the config's); 0 tests step ends "
        "only, as the numba peer does",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the scipy subset")
    p.add_argument(
        "--scaling",
        action="store_true",
        help="also report the sweep's throughput on growing Fig 6 style slices",
    )
    p.add_argument(
        "--scaling-sizes",
        type=float,
        nargs="+",
        default=[1e3, 1e4, 1e5],
        help="approximate numbers of states of the scaling slices",
    )
    p.add_argument(
        "--scaling-controller",
        choices=PORTED_CONTROLLERS,
        default="clipped",
        help="controller of the scaling runs",
    )
    p.add_argument(
        "--json",
        type=Path,
        default=None,
        metavar="PATH",
        help="write every figure to this JSON file",
    )
    return p


# ---------------------------------------------------------------------------------------
# Problems and configs
# ---------------------------------------------------------------------------------------


def config_text(axes: dict, controller: str, args) -> str:
    """TOML text of a one-controller sweep over ``axes`` with the benchmark's settings."""
    solver = {"rtol": args.rtol, "atol": args.atol, "t_max": args.t_max, **solver_sizes(args)}
    return builders.sweep_text(axes, [controller], allow_pulling=False, solver=solver)


def solver_sizes(args) -> dict:
    """The sweep's [solver] keys that were given on the command line."""
    sizes = {
        "chunk_size": args.chunk_size,
        "lanes_per_device": args.lanes_per_device,
        "in_step_samples": args.in_step_samples,
    }
    keys = {key: value for key, value in sizes.items() if value is not None}
    keys["precision"] = args.precision
    return keys


def problem_axes(name: str, args) -> dict:
    return builders.problem_axes(name, fig6_size=args.fig6_size, grid4d_shape=args.grid4d_shape)


# ---------------------------------------------------------------------------------------
# The methods
# ---------------------------------------------------------------------------------------


def method_figures(states: int, seconds: float, mean_steps: float, outcome, **extra) -> dict:
    """What every method reports: states, run time [s], states/s, mean steps per state and
    the outcome codes, with ``extra`` figures."""
    return {
        "states": states,
        "run_s": seconds,
        "states_per_s": states / seconds,
        "mean_steps": float(mean_steps),
        "outcome": outcome,
        **extra,
    }


def timed_sweep(axes: dict, controller: str, args, workdir: Path, tag: str) -> dict:
    """Run the project's sweep once (compile assumed done); outcomes in grid C order."""
    config = parse_config(config_text(axes, controller, args))
    path = workdir / f"{tag}_{controller}.h5"
    started = time.perf_counter()
    run_sweep(config, path, force=True, progress=False)
    seconds = time.perf_counter() - started
    result = read_result_file(path).controllers[controller]
    # Fields are read on first access: before the file goes.
    num_steps, outcome = result["num_steps"], result["outcome"].reshape(-1)
    path.unlink()
    return method_figures(config.grid.size, seconds, np.mean(num_steps), outcome, config=config)


def sweep_warmup(controller: str, args, workdir: Path) -> float:
    """Seconds of a sweep over a tiny grid (the same compiled lane program as any grid):
    the compile."""
    return timed_sweep(builders.WARMUP_AXES, controller, args, workdir, "warmup")["run_s"]


def timed_scipy(states: np.ndarray, controller: str, settings, args) -> dict:
    """The scipy ``solve_ivp`` loop on ``states`` (N, 4)."""
    started = time.perf_counter()
    outcome, nfev, exceeded = scipy_outcomes(
        states,
        controller,
        G,
        Z_FINAL,
        settings,
        max_evaluations=args.scipy_max_evaluations,
        max_seconds=args.scipy_max_seconds,
        max_step=args.scipy_max_step,
    )
    seconds = time.perf_counter() - started
    # RK45: 6 evaluations per step
    return method_figures(
        len(states), seconds, np.mean(nfev) / 6.0, outcome, budget_exceeded=int(exceeded)
    )


def timed_naive(states: np.ndarray, controller: str, settings) -> dict:
    """The naive single vmap on all ``states`` (N, 4), in float64: compile and run timed
    apart."""
    with jax.enable_x64(True):
        return _timed_naive(states, controller, settings)


def _timed_naive(states: np.ndarray, controller: str, settings) -> dict:
    run = make_naive_vmap(controller, settings)
    batch = jnp.asarray(states)
    g, zf = jnp.asarray(G), jnp.asarray(Z_FINAL)
    started = time.perf_counter()
    compiled = run.lower(batch, g, zf).compile()
    compile_s = time.perf_counter() - started
    started = time.perf_counter()
    outcome, steps = jax.block_until_ready(compiled(batch, g, zf))
    seconds = time.perf_counter() - started
    return method_figures(
        len(states),
        seconds,
        np.mean(steps),
        np.asarray(outcome),
        compile_s=compile_s,
        max_steps_taken=int(np.max(steps)),
    )


def timed_numba(peer, states: np.ndarray, controller: str, settings) -> dict:
    """The numba peer on all ``states``, on every core; its compile is paid beforehand
    (:func:`experiments.builders.compile_peer`)."""
    seconds, (outcome, steps) = builders.timed(
        builders.run_peer, peer, states, controller, settings
    )
    return method_figures(len(states), seconds, np.mean(steps), outcome)


# ---------------------------------------------------------------------------------------
# Comparison
# ---------------------------------------------------------------------------------------


def agreement(*outcomes) -> dict:
    """Fractions of states where all given outcome arrays agree: BALANCED or not, and code."""
    first = outcomes[0]
    balanced = np.ones(len(first), bool)
    exact = np.ones(len(first), bool)
    for other in outcomes[1:]:
        balanced &= (first == Outcome.BALANCED) == (other == Outcome.BALANCED)
        exact &= first == other
    n = max(len(first), 1)
    return {"states": len(first), "balanced": balanced.sum() / n, "exact": exact.sum() / n}


def outcome_counts(outcome: np.ndarray) -> dict:
    return {o.name: int(np.sum(outcome == o)) for o in Outcome if np.any(outcome == o)}


def compare(sweep: dict, scipy_run: dict, naive: dict | None, subset: np.ndarray) -> dict:
    """Agreement figures between the methods on their common states."""
    s1, s2 = sweep["outcome"][subset], scipy_run["outcome"]
    figures = {"sweep_vs_scipy": agreement(s1, s2)}
    if naive is not None:
        s3 = naive["outcome"][subset]
        figures["sweep_vs_naive_subset"] = agreement(s1, s3)
        figures["scipy_vs_naive"] = agreement(s2, s3)
        figures["all_three"] = agreement(s1, s2, s3)
        figures["sweep_vs_naive_all"] = agreement(sweep["outcome"], naive["outcome"])
    return figures


# ---------------------------------------------------------------------------------------
# Driver
# ---------------------------------------------------------------------------------------


def bench_one(problem: str, controller: str, args, workdir: Path, warmups: dict) -> dict:
    """All methods on one problem for one controller."""
    axes = problem_axes(problem, args)
    if controller not in warmups:
        warmups[controller] = sweep_warmup(controller, args, workdir)
    sweep = timed_sweep(axes, controller, args, workdir, problem)
    reruns = [
        timed_sweep(axes, controller, args, workdir, problem)["run_s"]
        for _ in range(args.sweep_repeats - 1)
    ]
    sweep["best_run_s"] = min([sweep["run_s"], *reruns])
    sweep["best_states_per_s"] = sweep["states"] / sweep["best_run_s"]
    sweep["compile_s"] = warmups[controller]
    sweep["memory"] = builders.memory_mib()
    config = sweep.pop("config")
    states = config.grid.states(0, config.grid.size)
    rng = np.random.default_rng(args.seed)
    subset = np.sort(
        rng.choice(len(states), size=min(args.scipy_states, len(states)), replace=False)
    )
    scipy_run = timed_scipy(states[subset], controller, config.settings, args)
    scipy_run["memory"] = builders.memory_mib()
    naive = None
    if not args.no_naive:
        naive = timed_naive(states, controller, config.settings)
        naive["memory"] = builders.memory_mib()
    numba = None
    if not args.no_numba and controller in builders.LAWS:
        if "numba" not in warmups:
            warmups["numba"] = builders.compile_peer(args.peer_module)
        numba = timed_numba(args.peer_module, states, controller, config.settings)
        numba["compile_s"] = warmups["numba"]
        numba["memory"] = builders.memory_mib()
    ratios = {"sweep_over_scipy": sweep["states_per_s"] / scipy_run["states_per_s"]}
    if naive is not None:
        ratios["sweep_over_naive"] = sweep["states_per_s"] / naive["states_per_s"]
    if numba is not None:
        ratios["sweep_over_numba"] = sweep["best_states_per_s"] / numba["states_per_s"]
    result = {
        "problem": problem,
        "controller": controller,
        "grid_shape": list(config.grid.shape),
        "sweep_sizes": {k: getattr(config, k) for k in ("chunk_size", "lanes_per_device")},
        "states": len(states),
        "methods": {"sweep": sweep, "scipy": scipy_run, "naive": naive, "numba": numba},
        "ratios": ratios,
        "agreement": compare(sweep, scipy_run, naive, subset),
    }
    if numba is not None:
        result["agreement"]["sweep_vs_numba_all"] = agreement(sweep["outcome"], numba["outcome"])
    print_result(result)
    return result


def bench_scaling(args, workdir: Path, warmups: dict) -> list:
    """The sweep's throughput on Fig 6 style slices of about each requested size."""
    controller = args.scaling_controller
    if controller not in warmups:
        warmups[controller] = sweep_warmup(controller, args, workdir)
    rows = []
    print(f"\n== scaling: sweep, {controller}, Fig 6 style slices ==")
    print(
        f"{'states':>9} {'grid':>11} {'run [s]':>9} {'states/s':>10} {'steps/state':>12}"
        f" {'peak RSS [MiB]':>15}"
    )
    for target in args.scaling_sizes:
        side = max(2, math.ceil(math.sqrt(target)))
        axes = builders.fig6_axes(side)
        run = timed_sweep(axes, controller, args, workdir, f"scaling{side}")
        run.pop("config")
        run.pop("outcome")
        run.update(side=side, memory=builders.memory_mib(), compile_s=warmups[controller])
        rows.append(run)
        print(
            f"{run['states']:>9} {f'{side}x{side}':>11} {run['run_s']:>9.2f}"
            f" {run['states_per_s']:>10.0f} {run['mean_steps']:>12.0f}"
            f" {run['memory']['peak_rss_mib']:>15.0f}",
            flush=True,
        )
    return rows


def _fmt(value, spec):
    """``value`` formatted with ``spec``, or a right-aligned dash of the same width."""
    if value is None:
        width = "".join(c for c in spec.split(".")[0] if c.isdigit())
        return "-".rjust(int(width or 1))
    return format(value, spec)


def print_header(header: dict, args) -> None:
    v = header["versions"]
    print(f"# python -m experiments throughput, {header['date']}")
    print(f"# machine: {header['platform']}, {header['cpu_count']} CPUs, {header['cpu_model']}")
    print(
        f"# python {header['python']}, jax {v['jax']} ({header['jax_backend']}, "
        f"{header['jax_devices']} device(s)), jaxlib {v['jaxlib']}, diffrax {v['diffrax']}, "
        f"numpy {v['numpy']}, scipy {v['scipy']}, numba {v['numba']}, vhip_jax {v['vhip_jax']}"
    )
    print(
        f"# XLA_FLAGS {header['xla_flags']!r}; "
        f"numba peer {args.peer or 'experiments/numba_peer.py'}"
    )
    sizes = ", ".join(f"{k} {v}" for k, v in solver_sizes(args).items()) or "config defaults"
    print(
        f"# rtol {args.rtol:g}, atol {args.atol:g}, t_max {args.t_max:g} s, sweep sizes: "
        f"{sizes}; scipy subset {args.scipy_states} states (seed {args.seed}), "
        f"max_step {args.scipy_max_step:g} s"
    )
    print("# peak RSS is the process high-water mark (ru_maxrss) after each method", flush=True)


def print_result(r: dict) -> None:
    shape = " x ".join(str(n) for n in r["grid_shape"])
    print(f"\n== {r['problem']} ({shape} = {r['states']} states), controller {r['controller']} ==")
    print(
        f"{'method':<14} {'states':>7} {'compile [s]':>12} {'run [s]':>9} {'states/s':>10}"
        f" {'steps/state':>12} {'peak RSS [MiB]':>15} {'RSS [MiB]':>10}"
    )
    labels = {
        "sweep": "1 sweep",
        "scipy": "2 scipy RK45",
        "naive": "3 naive vmap",
        "numba": "4 numba peer",
    }
    for key, label in labels.items():
        m = r["methods"][key]
        if m is None:
            continue
        mem = m["memory"]
        print(
            f"{label:<14} {m['states']:>7} {_fmt(m.get('compile_s'), '12.2f')}"
            f" {m['run_s']:>9.2f} {m['states_per_s']:>10.0f} {m['mean_steps']:>12.0f}"
            f" {mem['peak_rss_mib']:>15.0f} {_fmt(mem.get('rss_mib'), '10.0f')}"
        )
    sweep = r["methods"]["sweep"]
    if sweep["best_run_s"] < sweep["run_s"]:
        print(
            f"sweep best of repeats: {sweep['best_run_s']:.2f} s, "
            f"{sweep['best_states_per_s']:.0f} states/s"
        )
    ratios = r["ratios"]
    line = f"ratios: sweep/scipy {ratios['sweep_over_scipy']:.1f}x"
    if "sweep_over_naive" in ratios:
        line += f", sweep/naive {ratios['sweep_over_naive']:.2f}x"
    if "sweep_over_numba" in ratios:
        line += f", sweep (best)/numba {ratios['sweep_over_numba']:.2f}x"
    print(line)
    exceeded = r["methods"]["scipy"]["budget_exceeded"]
    if exceeded:
        print(f"scipy: {exceeded} state(s) ran out of their budget (counted SOLVER_FAILED)")
    print(f"{'agreement':<24} {'states':>7} {'balanced':>9} {'exact code':>11}")
    for key, a in r["agreement"].items():
        print(f"{key:<24} {a['states']:>7} {a['balanced']:>9.4f} {a['exact']:>11.4f}")
    for key in labels:
        m = r["methods"][key]
        if m is not None:
            print(f"outcomes {key}: {outcome_counts(m['outcome'])}")
    print(end="", flush=True)


def to_json(value):
    """JSON-ready copy of the figures (arrays become outcome counts)."""
    if isinstance(value, dict):
        return {k: to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json(v) for v in value]
    if isinstance(value, np.ndarray):
        return outcome_counts(value)
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value


def parse_args(argv=None, prog=None) -> argparse.Namespace:
    """Command-line options, with the tolerances the config would give the precision."""
    args = build_parser(prog).parse_args(argv)
    defaults = SolverSettings()
    rtol, atol = (
        FLOAT32_TOLERANCES if args.precision == "float32" else (defaults.rtol, defaults.atol)
    )
    args.rtol = rtol if args.rtol is None else args.rtol
    args.atol = atol if args.atol is None else args.atol
    return args


def main(argv=None, prog=None) -> int:
    """Run the benchmark and print its report."""
    run(argv, prog)
    return 0


def run(argv=None, prog=None) -> dict:
    """Run the benchmark; prints a report and returns every figure (JSON-ready)."""
    args = parse_args(argv, prog)
    header = builders.machine_header()
    print_header(header, args)
    args.peer_module = None if args.no_numba else builders.load_peer(args.peer)
    warmups = {}
    results = []
    with tempfile.TemporaryDirectory(prefix="vhip_bench_") as tmp:
        workdir = Path(tmp)
        for problem in args.problems:
            for controller in args.controllers:
                results.append(bench_one(problem, controller, args, workdir, warmups))
        scaling = bench_scaling(args, workdir, warmups) if args.scaling else None
    report = to_json(
        {
            "header": header,
            "arguments": {
                k: (str(v) if isinstance(v, Path) else v)
                for k, v in vars(args).items()
                if k != "peer_module"
            },
            "sweep_warmup_s": warmups,
            "results": results,
            "scaling": scaling,
            "final_memory": builders.memory_mib(),
        }
    )
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(report, indent=2))
        print(f"\nwrote {args.json}")
    return report
