"""``vhip-roa plot`` and ``vhip-roa plot-trajectory``."""

from pathlib import Path

from vhip_jax.cli.sweep_commands import (
    add_option_argument,
    controller_from_arguments,
    trajectory_model,
)
from vhip_jax.cli.types import (
    NEGATIVE_VALUES,
    parse_axes,
    parse_fix,
    parse_state,
    positive_float,
)
from vhip_jax.core.defaults import G, Z_FINAL
from vhip_jax.core.errors import UsageError

FIGURE_HELP = (
    "fig6: the (x0, xd0) plane at zd0 = 0, z0 = z_final with every closed form (the LIP line "
    "(15), (25), (7)) and every simulated controller; fig5: 3D slice at zd0 = 0 (axes x0, "
    "xd0, z0) of one controller (the orbital energy one by default, as in the paper); "
    "slice: outcome codes of one controller on any 2D slice; limits: several files of one "
    "limit family (configs/limits/), their nested balanced regions and the share of the "
    "closed-form region each keeps; foot: several files of one foot family (configs/foot/), "
    "the balanced share of the plane against foot length (heel + toe) and what height "
    "variation adds to the LIP's capture band (a file with a foot gets the band, (25) shifted "
    "and the foot in its fig6)"
)
FIGURES = ("fig6", "fig5", "slice", "limits", "foot")


def cmd_plot(args) -> int:
    """Draw one figure of a result file."""
    from vhip_jax.plotting.roa_figures import plot_result
    from vhip_jax.plotting.style import check_output_path
    from vhip_jax.sweep.result_file import read_result_file

    output = check_output_path(args.output)
    fixed = parse_fix(args.fix)
    axes = parse_axes(args.axes) if args.axes else None
    for flag, given in (("--axes", axes is not None), ("--show-simulated", args.show_simulated)):
        if given and args.figure != "slice":
            raise UsageError(f"{flag} applies to --figure slice only, not {args.figure}")
    if args.figure == "limits":
        from vhip_jax.plotting.limits_figure import plot_limits

        if fixed:
            raise UsageError("--fix does not apply to --figure limits")
        results = [read_result_file(path) for path in args.result]
        path = plot_limits(results, output, controller=args.controller or "orbital_energy")
        print(f"wrote {path}")
        return 0
    if args.figure == "foot":
        from vhip_jax.plotting.foot_figure import plot_foot_family

        if fixed:
            raise UsageError("--fix does not apply to --figure foot")
        results = [read_result_file(path) for path in args.result]
        path = plot_foot_family(results, output, controllers=args.controller)
        print(f"wrote {path}")
        return 0
    if len(args.result) != 1:
        raise UsageError(f"--figure {args.figure} draws one result file, got {len(args.result)}")
    result = read_result_file(args.result[0])
    path = plot_result(
        result,
        args.figure,
        output,
        controller=args.controller,
        fixed=fixed,
        axes=axes,
        show_simulated=args.show_simulated,
    )
    print(f"wrote {path}")
    return 0


def cmd_plot_trajectory(args) -> int:
    """Simulate and draw every combination of --state and --controller."""
    from vhip_jax.plotting.style import check_output_path
    from vhip_jax.plotting.trajectory_figures import plot_trajectories
    from vhip_jax.solve.settings import TRAJECTORY_SETTINGS
    from vhip_jax.solve.trajectory import simulate_runs

    check_output_path(args.output)
    states = [parse_state(text) for text in args.state]
    if any(state[1] <= 0 for state in states):
        raise UsageError("--state: z0 must be > 0 (the CoM starts above the ground)")
    g, z_final, allow_pulling, settings, config = trajectory_model(args, TRAJECTORY_SETTINGS)
    controllers = [controller_from_arguments(name, args.option, config) for name in args.controller]
    runs = simulate_runs(states, controllers, g, z_final, allow_pulling, settings)
    path = plot_trajectories(runs, args.output, g=g, z_final=z_final, allow_pulling=allow_pulling)
    print(f"wrote {path}")
    return 0


def add_commands(subparsers) -> None:
    """Add plot and plot-trajectory to the ``vhip-roa`` subparsers."""
    plot = subparsers.add_parser(
        "plot",
        help="draw a figure (fig6, fig5 or any 2D slice) of a result file",
        description=(
            "Draw a region-of-attraction figure of a result file from 'vhip-roa sweep': "
            + FIGURE_HELP
            + ". Axes not shown sit at the grid value nearest the requested one, stated in "
            "the title. Simulated maps are drawn as stored; closed forms are outlines beside "
            "them, and x markers show where the two disagree."
        ),
    )
    plot.add_argument(
        "result",
        type=Path,
        nargs="+",
        help="result .h5 file from 'vhip-roa sweep' (several for --figure limits and foot)",
    )
    plot.add_argument("--figure", required=True, choices=FIGURES, help=FIGURE_HELP)
    plot.add_argument("-o", "--output", type=Path, required=True, help="output .png or .pdf file")
    plot.add_argument(
        "--controller",
        help="fig6 and foot: draw only this controller (default: all in the file, or in "
        "every file); fig5, slice and limits: the controller to draw (default: "
        "orbital_energy if present, else the first)",
    )
    plot.add_argument(
        "--fix",
        action="append",
        default=[],
        metavar="AXIS=VALUE",
        help="value of an axis not shown, e.g. --fix z0=1.0 --fix zd0=0.0 (repeatable; "
        "nearest grid value; defaults z0 = z_final and zd0 = 0)",
    )
    plot.add_argument(
        "--axes",
        metavar="H,V",
        help="slice only: horizontal and vertical axes, out of x0, z0, xd0, zd0 (default x0,xd0)",
    )
    plot.add_argument(
        "--show-simulated",
        action="store_true",
        help="slice only: mark the integrated states with small dots (a boundary-adaptive "
        "sweep, [refine], infers the others' outcomes, drawn like the integrated ones)",
    )
    plot.set_defaults(run=cmd_plot)

    traj = subparsers.add_parser(
        "plot-trajectory",
        help="simulate initial states and draw xd, z and leg force against x (Figs 3, 4)",
        description=(
            "Simulate every combination of --state and --controller and draw one row per "
            "trajectory: xd vs x, z vs x and the normalized leg force u |q| / g vs x, like "
            "the paper's Figs 3 and 4. Each row's title gives the simulated outcome."
        ),
    )
    traj._negative_number_matcher = NEGATIVE_VALUES
    traj.add_argument(
        "--state",
        action="append",
        required=True,
        metavar="X0,Z0,XD0,ZD0",
        help="initial state [m, m, m/s, m/s], e.g. --state -0.3,1,0.8,0 (repeatable)",
    )
    traj.add_argument(
        "--controller",
        action="append",
        required=True,
        metavar="NAME",
        help="orbital_energy, clipped, lip or a plug-in 'package.module:attribute' (repeatable)",
    )
    add_option_argument(traj)
    traj.add_argument(
        "--allow-pulling",
        action="store_true",
        help="apply u < 0 as if pulling on the ground were possible (Fig 3, xd0 = 0.8)",
    )
    traj.add_argument("--g", type=positive_float, default=G, help=f"gravity [m/s^2] ({G})")
    traj.add_argument(
        "--z-final",
        type=positive_float,
        default=Z_FINAL,
        help=f"desired final height [m] ({Z_FINAL})",
    )
    traj.add_argument(
        "--config",
        type=Path,
        help="take g, z_final, the foot, allow_pulling, [limits], the [balance] tolerances "
        "and the plug-ins' options from this sweep config (to look at states of a sweep)",
    )
    traj.add_argument("-o", "--output", type=Path, required=True, help="output .png or .pdf file")
    traj.set_defaults(run=cmd_plot_trajectory)
