"""``vhip-roa compare`` and ``vhip-roa threshold`` (registered on the main parser)."""

import json
import math

import numpy as np

from vhip_jax.cli_types import positive_float, positive_int
from vhip_jax.errors import UsageError


def cmd_compare(args) -> int:
    from vhip_jax.comparison import compare_result, comparison_markdown
    from vhip_jax.results_file import read_result_file

    report = compare_result(read_result_file(args.result))
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(comparison_markdown(report))
    return 0


def _float_list(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise UsageError(f"{text!r}: expected comma-separated numbers, e.g. -0.4,-0.2") from None
    if not all(math.isfinite(v) for v in values):
        raise UsageError(f"{text!r}: values must be finite")
    return values


def cmd_threshold(args) -> int:
    from vhip_jax.closed_forms import RATIO_THRESHOLDS
    from vhip_jax.comparison import closed_form_name
    from vhip_jax.controllers import get_controller
    from vhip_jax.simulation import SolverSettings
    from vhip_jax.thresholds import empirical_ratio_threshold

    try:
        get_controller(args.controller)
    except KeyError as error:
        raise UsageError(error.args[0]) from None
    x0, z0, zd0 = (np.array(_float_list(v)) for v in (args.x0, args.z0, args.zd0))
    x0, z0, zd0 = np.meshgrid(x0, z0, zd0, indexing="ij")
    x0, z0, zd0 = x0.ravel(), z0.ravel(), zd0.ravel()
    if np.any(x0 == 0) or np.any(z0 <= 0):
        raise UsageError("rays need x0 != 0 and z0 > 0")
    settings = SolverSettings(rtol=args.rtol, atol=args.atol)
    found = empirical_ratio_threshold(
        args.controller, x0, z0, zd0, args.g, args.z_final,
        allow_pulling=args.allow_pulling, settings=settings, iterations=args.iterations,
    )
    region = closed_form_name(args.controller, args.allow_pulling)
    closed = (
        RATIO_THRESHOLDS[region](z0, zd0, args.g, args.z_final) * x0 if region else np.full_like(x0, np.nan)
    )
    rows = []
    for i in range(len(x0)):
        rel = abs(found.xd0[i] - closed[i]) / abs(closed[i]) if region else None
        rows.append({
            "x0": x0[i], "z0": z0[i], "zd0": zd0[i],
            "xd0_simulated": None if np.isnan(found.xd0[i]) else float(found.xd0[i]),
            "xd0_closed_form": None if region is None else float(closed[i]),
            "closed_form": region,
            "relative_error": None if rel is None or np.isnan(rel) else float(rel),
            "slope_simulated": float(found.ratio[i] / np.sqrt(args.g / z0[i])),
        })
    if args.json:
        print(json.dumps({"controller": args.controller, "rays": rows}, indent=2))
        return 0
    print(f"{args.controller}: boundary xd0* on each xd0 ray (bisection on simulated outcomes)")
    print(f"{'x0 [m]':>9} {'z0 [m]':>8} {'zd0 [m/s]':>10} {'simulated':>12} {'closed form':>12} {'rel. error':>11} {'a0*/sqrt(g/z0)':>15}")
    for r in rows:
        sim = "bracket?" if r["xd0_simulated"] is None else f"{r['xd0_simulated']:.6f}"
        ref = "-" if r["xd0_closed_form"] is None else f"{r['xd0_closed_form']:.6f}"
        err = "-" if r["relative_error"] is None else f"{r['relative_error']:.2e}"
        print(f"{r['x0']:9.4f} {r['z0']:8.4f} {r['zd0']:10.4f} {sim:>12} {ref:>12} {err:>11} {r['slope_simulated']:15.6f}")
    return 0


def add_analysis_commands(subparsers) -> None:
    """Add the analysis subcommands to the ``vhip-roa`` subparsers."""
    from pathlib import Path

    compare = subparsers.add_parser(
        "compare",
        help="compare simulated maps with the closed-form regions",
        description=(
            "For each controller against its closed form ((25) for the orbital energy "
            "controller under unilateral contact, (5)+(7) for the clipped controller): "
            "confusion counts, agreement, IoU, outcome counts and the relative xd0 distance "
            "of the disagreeing states to the closed-form boundary. --json keys are stable "
            "(see vhip_jax.comparison.compare_result)."
        ),
    )
    compare.add_argument("result", type=Path, help="result .h5 file from 'vhip-roa sweep'")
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
    threshold.add_argument("-c", "--controller", default="clipped", help="controller (clipped)")
    threshold.add_argument("--x0", default="-0.4", help="comma-separated x0 values [m] (-0.4)")
    threshold.add_argument("--z0", default="1.0", help="comma-separated z0 values [m] (1.0)")
    threshold.add_argument("--zd0", default="0.0", help="comma-separated zd0 values [m/s] (0.0)")
    threshold.add_argument("--g", type=positive_float, default=9.8, help="gravity [m/s^2] (9.8)")
    threshold.add_argument("--z-final", type=positive_float, default=1.0, help="final height [m] (1.0)")
    threshold.add_argument("--allow-pulling", action="store_true", help="apply u < 0")
    threshold.add_argument("--iterations", type=positive_int, default=40, help="bisection steps (40)")
    threshold.add_argument("--rtol", type=positive_float, default=1e-8, help="relative tolerance")
    threshold.add_argument("--atol", type=positive_float, default=1e-10, help="absolute tolerance")
    threshold.add_argument("--json", action="store_true", help="one JSON object")
    threshold.set_defaults(run=cmd_threshold)
