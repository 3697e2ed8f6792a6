"""``vhip-roa compare`` and ``vhip-roa threshold``."""

import json
from pathlib import Path

import numpy as np

from vhip_jax.cli.sweep_commands import add_option_argument, controller_from_arguments
from vhip_jax.cli.types import float_list, positive_float, positive_int
from vhip_jax.core.defaults import G, Z_FINAL
from vhip_jax.core.errors import UsageError


def cmd_compare(args) -> int:
    from vhip_jax.analysis import file_comparison
    from vhip_jax.analysis.comparison import compare_result, comparison_markdown
    from vhip_jax.sweep.result_reader import read_result_file

    if len(args.result) > 2:
        raise UsageError(f"compare takes one or two result files, got {len(args.result)}")
    if args.controllers is not None:
        if len(args.result) != 1:
            raise UsageError(
                "--controllers compares two controllers of one result file: give one file, "
                f"not {len(args.result)}"
            )
        if len(args.controllers) != 2:
            raise UsageError(
                f"--controllers takes two controller names, got {len(args.controllers)}"
                + (f" ({', '.join(args.controllers)})" if args.controllers else "")
            )
    if args.mirror:
        if len(args.result) != 1 or args.controllers is not None:
            raise UsageError(
                "--mirror counts the mirror pairs of one result file: give one file, without "
                "--controllers"
            )
        from vhip_jax.analysis.mirror_pairs import mirror_report, mirror_text

        report = mirror_report(read_result_file(args.result[0]))
        print(json.dumps(report, indent=2) if args.json else mirror_text(report))
        return 0
    results = [read_result_file(path) for path in args.result]
    if args.controllers is not None:
        report = file_comparison.compare_controllers(results[0], *args.controllers)
        markdown = file_comparison.controller_comparison_markdown
    elif len(results) == 2:
        report = file_comparison.compare_files(*results)
        markdown = file_comparison.file_comparison_markdown
    else:
        report = compare_result(results[0])
        markdown = comparison_markdown
    print(json.dumps(report, indent=2) if args.json else markdown(report))
    return 0


def cmd_threshold(args) -> int:
    from vhip_jax.analysis.thresholds import threshold_table
    from vhip_jax.solve.settings import SolverSettings

    x0, z0, zd0 = (np.array(float_list(v)) for v in (args.x0, args.z0, args.zd0))
    if np.any(x0 == 0) or np.any(z0 <= 0):
        raise UsageError("rays need x0 != 0 and z0 > 0")
    controller = controller_from_arguments(args.controller, args.option)
    rows = threshold_table(
        controller,
        x0,
        z0,
        zd0,
        args.g,
        args.z_final,
        allow_pulling=args.allow_pulling,
        settings=SolverSettings(rtol=args.rtol, atol=args.atol),
        iterations=args.iterations,
    )
    if args.json:
        print(json.dumps({"controller": controller.name, "rays": rows}, indent=2))
        return 0
    print(f"{controller.name}: boundary xd0* on each xd0 ray (bisection on simulated outcomes)")
    print(
        f"{'x0 [m]':>9} {'z0 [m]':>8} {'zd0 [m/s]':>10} {'simulated':>12} {'closed form':>12} "
        f"{'rel. error':>11} {'a0*/sqrt(g/z0)':>15}"
    )
    unbracketed = []
    for r in rows:
        sim = "no bracket" if r["xd0_simulated"] is None else f"{r['xd0_simulated']:.6f}"
        ref = "-" if r["xd0_closed_form"] is None else f"{r['xd0_closed_form']:.6f}"
        err = "-" if r["relative_error"] is None else f"{r['relative_error']:.2e}"
        slope = "-" if r["xd0_simulated"] is None else f"{r['slope_simulated']:.6f}"
        print(
            f"{r['x0']:9.4f} {r['z0']:8.4f} {r['zd0']:10.4f} {sim:>12} {ref:>12} {err:>11} "
            f"{slope:>15}"
        )
        if r["no_bracket"]:
            unbracketed.append(r)
    for r in unbracketed:
        print(
            f"no bracket at x0 = {r['x0']:g}, z0 = {r['z0']:g}, zd0 = {r['zd0']:g}: "
            f"{r['no_bracket']}"
        )
    return 0


def add_commands(subparsers) -> None:
    """Add compare and threshold to the ``vhip-roa`` subparsers."""
    compare = subparsers.add_parser(
        "compare",
        help="compare simulated maps with the closed-form regions",
        description=(
            "For each controller against its closed form ((25) for the orbital energy "
            "controller under unilateral contact, (5)+(7) for the clipped controller, none "
            "or a line for others): confusion counts, agreement, IoU, outcome counts and the "
            "relative xd0 distance of the disagreeing states to the closed-form boundary. "
            "--json keys are stable (see vhip_jax.compare_result). Two files of one grid, or "
            "two controllers of one file (--controllers A B), are compared with each other "
            "state by state instead."
        ),
    )
    compare.add_argument(
        "result",
        type=Path,
        nargs="+",
        metavar="RESULT",
        help="result .h5 file from 'vhip-roa sweep'; with two files of one grid, they are "
        "compared with each other state by state (changed outcomes, transition matrix, "
        "balanced counts and IoU; --json keys in vhip_jax.analysis.file_comparison)",
    )
    compare.add_argument(
        "--controllers",
        nargs="*",
        metavar="NAME",
        help="two controllers A B of the one result file, compared with each other state by "
        "state as two files are (changed outcomes, transition matrix, balanced counts and "
        "IoU; --json keys in vhip_jax.analysis.file_comparison.compare_controllers)",
    )
    compare.add_argument(
        "--mirror",
        action="store_true",
        help="count the mirror pairs (x0, z0, xd0, zd0) -> (-x0, z0, -xd0, zd0) whose "
        "outcomes differ, per controller (full and refined files; a grid symmetric in x0 and "
        "xd0, a foot with heel == toe and a law marked mirror-symmetric): pairs, pairs off by "
        "outcome transition, those with an inferred side, those balanced on one side only "
        "(--json keys in vhip_jax.analysis.mirror_pairs.mirror_report)",
    )
    output = compare.add_mutually_exclusive_group()
    output.add_argument("--json", action="store_true", help="one JSON object")
    output.add_argument("--markdown", action="store_true", help="Markdown tables (the default)")
    compare.set_defaults(run=cmd_compare)

    threshold = subparsers.add_parser(
        "threshold",
        help="find the RoA boundary xd0* on xd0 rays by bisection on simulations",
        description=(
            "By the dilation property the balanced set on each xd0 ray (fixed x0, z0, zd0) "
            "is one interval; bisect its end by simulating, for all rays at once, and print "
            "it beside the closed-form threshold with the relative error."
        ),
    )
    threshold.add_argument(
        "-c",
        "--controller",
        default="clipped",
        help="built-in name or plug-in 'package.module:attribute' (clipped)",
    )
    add_option_argument(threshold)
    threshold.add_argument("--x0", default="-0.4", help="comma-separated x0 values [m] (-0.4)")
    threshold.add_argument("--z0", default="1.0", help="comma-separated z0 values [m] (1.0)")
    threshold.add_argument("--zd0", default="0.0", help="comma-separated zd0 values [m/s] (0.0)")
    threshold.add_argument("--g", type=positive_float, default=G, help=f"gravity [m/s^2] ({G})")
    threshold.add_argument(
        "--z-final", type=positive_float, default=Z_FINAL, help=f"final height [m] ({Z_FINAL})"
    )
    threshold.add_argument("--allow-pulling", action="store_true", help="apply u < 0")
    threshold.add_argument(
        "--iterations", type=positive_int, default=40, help="bisection steps (40)"
    )
    threshold.add_argument("--rtol", type=positive_float, default=1e-8, help="relative tolerance")
    threshold.add_argument("--atol", type=positive_float, default=1e-10, help="absolute tolerance")
    threshold.add_argument("--json", action="store_true", help="one JSON object")
    threshold.set_defaults(run=cmd_threshold)
