"""``vhip-roa sweep``, ``info``, ``simulate``, ``paper`` and ``report``."""

import sys
import dataclasses
from pathlib import Path

from vhip_jax.cli.types import (
    finite_float,
    parse_control_timing,
    parse_options,
    positive_float,
    positive_int,
)
from vhip_jax.core.defaults import G, Z_FINAL
from vhip_jax.core.errors import SweepOutputError, UsageError


def controller_from_arguments(path: str, options=None, config=None):
    """The controller a ``--controller`` argument names (built-in or plug-in path) with
    its ``--option`` values, or, when a ``--config`` names it, with the config's options,
    adapted to the config's limits."""
    from vhip_jax.controllers.plugins import parse_reference, resolve

    if config is None:
        return resolve(parse_reference(path, parse_options(options)))
    for reference in config.controllers:
        if reference.path == path and not options:
            return resolve(reference, config.settings.limits)
    return resolve(parse_reference(path, parse_options(options)), config.settings.limits)


def add_option_argument(parser) -> None:
    parser.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="an option of a plug-in controller's factory, as a TOML value (repeatable)",
    )


def cmd_sweep(args) -> int:
    from vhip_jax.sweep.config import load_config
    from vhip_jax.sweep.run import run_sweep

    if args.force and args.resume:
        raise UsageError("--force and --resume exclude each other: pick one")
    config = load_config(args.config)
    executor = None
    if args.scheduler or args.dask_workers:
        from vhip_jax.sweep.dask_executor import DaskExecutor

        executor = DaskExecutor(scheduler=args.scheduler, workers=args.dask_workers or 2)
    try:
        path = run_sweep(
            config,
            args.output,
            force=args.force,
            resume=args.resume,
            progress=not args.quiet,
            executor=executor,
        )
    except SweepOutputError as error:
        # The library names run_sweep's arguments; the command line names its flags.
        error.args = (error.worded(resume="--resume", force="--force"),)
        raise
    except KeyboardInterrupt:
        print(
            f"\ninterrupted: finished chunks are kept in {args.output}; continue with\n"
            f"  vhip-roa sweep {args.config} -o {args.output} --resume",
            file=sys.stderr,
        )
        return 130
    print(f"wrote {path}")
    return 0


def cmd_info(args) -> int:
    from vhip_jax.analysis.summary import describe
    from vhip_jax.sweep.result_reader import read_result_file

    print(describe(read_result_file(args.result)))
    return 0


def add_control_timing_arguments(parser) -> None:
    """``--rate`` and ``--delay`` of a single-trajectory command (digital control)."""
    parser.add_argument(
        "--rate",
        metavar="R",
        help="sample the law at R Hz (> 0) and hold its u and CoP between samples, on the "
        "exact held flow, as a sweep with [controllers] rate = R does (docs/digital.md); "
        "overrides --config's rate. Default: the config's, else continuous",
    )
    parser.add_argument(
        "--delay",
        metavar="D",
        help="the law reads the state of D samples before (a whole number >= 0); needs "
        "--rate or a config's rate; overrides --config's delay (default: the config's, "
        "else 0)",
    )


def trajectory_model(args, settings):
    """``(g, z_final, allow_pulling, settings, config)`` of a single-trajectory command: its
    own ``--g``, ``--z-final`` and ``--allow-pulling`` with ``settings``, or, with
    ``--config``, the config's model (its foot too), ``allow_pulling``, limits, tolerances
    and control rate and delay, keeping ``settings``' rtol, atol and t_max; ``--rate`` and
    ``--delay`` over either."""
    config = None
    g, z_final, allow_pulling = args.g, args.z_final, args.allow_pulling
    if args.config:
        from vhip_jax.sweep.config import load_config

        config = load_config(args.config)
        settings = dataclasses.replace(
            config.settings, rtol=settings.rtol, atol=settings.atol, t_max=settings.t_max
        )
        g, z_final = config.g, config.z_final
        allow_pulling = allow_pulling or config.allow_pulling
    return g, z_final, allow_pulling, _control_timing(args, settings, config), config


def _control_timing(args, settings, config):
    """``settings`` with ``--rate`` and ``--delay``. A law that the flags make sampled takes
    the sampled mode's interior points (as a config with its rate would), unless its config
    sets ``[solver] in_step_samples``."""
    if args.rate is None and args.delay is None:
        return settings
    rate, delay = parse_control_timing(
        args.rate, args.delay, settings.control_rate, settings.control_delay
    )
    in_step = settings.in_step_samples
    if not settings.sampled and not _sets_in_step_samples(config):
        in_step = None  # the sampled mode's default
    return dataclasses.replace(
        settings, control_rate=rate, control_delay=delay, in_step_samples=in_step
    )


def _sets_in_step_samples(config) -> bool:
    """Whether the sweep config (None: none) sets ``[solver] in_step_samples`` itself."""
    if config is None:
        return False
    import tomllib

    return "in_step_samples" in tomllib.loads(config.text).get("solver", {})


def cmd_simulate(args) -> int:
    from vhip_jax.core.control_timing import ControlTiming
    from vhip_jax.solve.trajectory_file import (
        check_trajectory_output,
        control_metadata,
        write_trajectory,
    )

    if args.z0 <= 0:
        raise UsageError(f"--z0 {args.z0:g}: must be > 0 (the CoM starts above the ground)")
    if args.output:
        check_trajectory_output(args.output)  # before importing JAX and simulating
    from vhip_jax.solve.settings import SolverSettings
    from vhip_jax.solve.trajectory import simulate_trajectory

    g, z_final, allow_pulling, settings, config = trajectory_model(
        args, SolverSettings(rtol=args.rtol, atol=args.atol, t_max=args.t_max)
    )
    controller = controller_from_arguments(args.controller, args.option, config)
    state = (args.x0, args.z0, args.xd0, args.zd0)
    trajectory = simulate_trajectory(
        state,
        g,
        z_final,
        controller=controller,
        allow_pulling=allow_pulling,
        settings=settings,
        max_points=args.max_points,
    )
    final = trajectory.state[-1]
    t_end = trajectory.t[-1]
    if settings.sampled:
        timing = ControlTiming(settings.control_rate, settings.control_delay)
        steps = (
            f"({t_end * settings.control_rate:.6g} control periods, "
            f"{len(trajectory.t)} points kept)"
        )
    else:
        steps = f"after {len(trajectory.t) - 1} accepted steps"
    print(
        f"{controller.name} from (x0, z0, xd0, zd0) = {state}: {trajectory.outcome.name}\n"
        f"  {trajectory.outcome.meaning}\n"
        + (f"  control: {timing.describe()}, u held between samples\n" if settings.sampled else "")
        + f"  t_end = {t_end:.4g} s {steps}; "
        f"final state = ({', '.join(f'{v:.4g}' for v in final)})\n"
        f"  min u = {trajectory.u.min():.4g} 1/s^2, max leg force = "
        f"{trajectory.leg_force.max():.4g} g, max z = {trajectory.state[:, 1].max():.4g} m"
    )
    foot = settings.foot
    if not foot.is_point:
        print(
            f"  {foot.describe()}: CoP r in [{trajectory.r.min():.4g}, {trajectory.r.max():.4g}] m"
        )
    if args.output:
        metadata = {
            "controller": args.controller,
            "x0": args.x0,
            "z0": args.z0,
            "xd0": args.xd0,
            "zd0": args.zd0,
            "g": g,
            "z_final": z_final,
            "allow_pulling": allow_pulling,
            "limits": settings.limits.describe(),
            "outcome": trajectory.outcome.name,
        }
        if not foot.is_point:  # a point foot's file keeps the keys it always had
            metadata.update(heel=foot.heel, toe=foot.toe)
        metadata.update(control_metadata(settings))  # none when continuous
        print(f"wrote {write_trajectory(args.output, trajectory, metadata)}")
    return 0


def cmd_paper(args) -> int:
    from vhip_jax.core.output_paths import check_writable_folder

    check_writable_folder(args.output)  # before importing JAX and the figures
    from vhip_jax.workflows.paper import reproduce_paper

    reproduce_paper(
        args.output,
        fig6_config=args.fig6_config,
        fig5_config=args.fig5_config,
        limits_config=args.limits_config,
        dilation_rays=args.dilation_rays,
        quiet=args.quiet,
    )
    return 0


def cmd_report(args) -> int:
    from vhip_jax.core.output_paths import check_writable_folder

    check_writable_folder(args.output)  # before importing JAX and the figures
    from vhip_jax.workflows.report import write_report

    print(f"wrote {write_report(args.inputs, args.output, quiet=args.quiet)}")
    return 0


def add_commands(sub) -> None:
    """Add sweep, info, simulate, paper and report to the ``vhip-roa`` subparsers."""
    sweep = sub.add_parser(
        "sweep",
        help="simulate every state of a grid for each controller into one HDF5 file",
        description=(
            "Simulate each controller of CONFIG from every initial state of its grid and "
            "write outcomes, extrema and the closed-form conditions to one HDF5 file. "
            "Chunks are written as they finish; an interrupted sweep (Ctrl-C, a crash, a "
            "full disk) is continued with --resume."
        ),
    )
    sweep.add_argument("config", type=Path, help="TOML sweep configuration (see configs/)")
    sweep.add_argument("-o", "--output", type=Path, required=True, help="output .h5 file")
    sweep.add_argument("--force", action="store_true", help="overwrite an existing output file")
    sweep.add_argument(
        "--resume", action="store_true", help="continue an interrupted sweep of the same config"
    )
    sweep.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    cluster = sweep.add_mutually_exclusive_group()
    cluster.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="run chunks on a Dask distributed cluster with this scheduler",
    )
    cluster.add_argument(
        "--dask-workers",
        type=positive_int,
        metavar="N",
        help="run chunks on a local Dask cluster of N worker processes",
    )
    sweep.set_defaults(run=cmd_sweep)

    info = sub.add_parser(
        "info",
        help="summarize a result file",
        description=(
            "Grid, settings, chunks done, outcome counts, ranges of the result fields and "
            "agreement with the closed forms, per controller."
        ),
    )
    info.add_argument("result", type=Path, help="result .h5 file from 'vhip-roa sweep'")
    info.set_defaults(run=cmd_info)

    sim = sub.add_parser(
        "simulate",
        help="simulate one initial state and print its outcome",
        description=(
            "Simulate one initial state under one controller, print the outcome and "
            "optionally write the time series (t, x, z, xd, zd, u, leg force, CoP r)."
        ),
    )
    sim.add_argument("--x0", type=finite_float, required=True, help="initial x [m]")
    sim.add_argument("--z0", type=finite_float, required=True, help="initial z [m] (> 0)")
    sim.add_argument("--xd0", type=finite_float, required=True, help="initial xd [m/s]")
    sim.add_argument("--zd0", type=finite_float, default=0.0, help="initial zd [m/s] (0)")
    sim.add_argument(
        "-c",
        "--controller",
        default="orbital_energy",
        help="orbital_energy (default), clipped, lip, or a plug-in 'package.module:attribute'",
    )
    add_option_argument(sim)
    sim.add_argument("--g", type=positive_float, default=G, help=f"gravity [m/s^2] ({G})")
    sim.add_argument(
        "--z-final",
        type=positive_float,
        default=Z_FINAL,
        help=f"desired final height [m] ({Z_FINAL})",
    )
    sim.add_argument(
        "--allow-pulling", action="store_true", help="apply u < 0 instead of failing (PULLED)"
    )
    sim.add_argument("--rtol", type=positive_float, default=1e-8, help="relative tolerance")
    sim.add_argument("--atol", type=positive_float, default=1e-10, help="absolute tolerance")
    sim.add_argument("--t-max", type=positive_float, default=200.0, help="horizon [s] (200)")
    sim.add_argument(
        "--max-points",
        type=positive_int,
        default=20_000,
        help="most accepted steps kept (20000); when sampled, most points kept (>= 3): "
        "every sample and 7 points inside each interval while they fit, else every 2^m-th "
        "sample",
    )
    sim.add_argument(
        "--config",
        type=Path,
        help="take g, z_final, the foot, allow_pulling, [limits], the [balance] tolerances, "
        "the control rate and delay and a plug-in's options from this sweep config (to look "
        "at one state of a sweep)",
    )
    add_control_timing_arguments(sim)
    sim.add_argument("-o", "--output", type=Path, help="write the time series (.h5 or .csv)")
    sim.set_defaults(run=cmd_simulate)

    paper = sub.add_parser(
        "paper",
        help="reproduce the paper: sweeps, Figs 3-6 and the claims table",
        description=(
            "Run (or reuse) the Fig 6 and Fig 5 sweeps, render Figs 3, 4, 5 and 6, and write "
            "claims.md and claims.json: each quantitative claim of the paper with the "
            "closed-form value and the value measured by simulation. 50-99 s cold on 2 cores, "
            "12-18 s when its sweeps are reused."
        ),
    )
    paper.add_argument(
        "-o",
        "--output",
        type=Path,
        default=Path("results/paper"),
        help="output folder (results/paper)",
    )
    paper.add_argument("--fig6-config", default="configs/fig6.toml", help="Fig 6 sweep config")
    paper.add_argument("--fig5-config", default="configs/fig5.toml", help="Fig 5 sweep config")
    paper.add_argument(
        "--limits-config",
        default="configs/limits/realistic.toml",
        help="the Fig 5 grid under limits, for the 'Beyond the paper' section",
    )
    paper.add_argument(
        "--dilation-rays",
        type=positive_int,
        default=2048,
        help="random rays for the dilation and double-cone checks (2048)",
    )
    paper.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    paper.set_defaults(run=cmd_paper)

    report = sub.add_parser(
        "report",
        help="run or reuse several sweeps and write one comparison page",
        description=(
            "For each TOML config (swept into OUTPUT/data/, reused when complete) or HDF5 "
            "result: agreement, IoU, boundary error, time and states per second per "
            "controller, with a slice figure beside it, in OUTPUT/index.md and index.html."
        ),
    )
    report.add_argument("inputs", nargs="+", help="TOML configs and/or .h5 result files")
    report.add_argument("-o", "--output", type=Path, required=True, help="output folder")
    report.add_argument("-q", "--quiet", action="store_true", help="no progress bars")
    report.set_defaults(run=cmd_report)
