"""``vhip-roa plot`` and ``vhip-roa plot-trajectory`` (registered on the main parser)."""

import re
from pathlib import Path

from vhip_jax.cli_types import positive_float
from vhip_jax.errors import UsageError

#: A comma-separated list of numbers whose first one is negative, e.g. ``-0.3,1,0.8,0``:
#: read as a value, not as an option (argparse only knows plain negative numbers).
_NEGATIVE_VALUES = re.compile(r"^-\d*\.?\d+(e[-+]?\d+)?(,[-+]?\d*\.?\d*(e[-+]?\d+)?)*$", re.I)

FIGURE_HELP = (
    "fig6: the (x0, xd0) plane at zd0 = 0, z0 = z_final with the LIP line (15), the closed "
    "forms (25) and (7) and every simulated controller; fig5: 3D slice at zd0 = 0 (axes x0, "
    "xd0, z0) of one controller; slice: outcome codes of one controller on any 2D slice"
)


def cmd_plot(args) -> int:
    """Draw one figure of a result file."""
    from vhip_jax.plotting import plot_result

    path = plot_result(
        args.result, args.figure, args.output,
        controller=args.controller, fix=args.fix, axes=args.axes,
    )
    print(f"wrote {path}")
    return 0


def cmd_plot_trajectory(args) -> int:
    """Simulate and draw every combination of --state and --controller."""
    from vhip_jax.plotting import check_output_path, parse_state, plot_trajectories

    check_output_path(args.output)
    states = [parse_state(text) for text in args.state]
    if any(state[1] <= 0 for state in states):
        raise UsageError("--state: z0 must be > 0 (the CoM starts above the ground)")
    path = plot_trajectories(
        states, args.controller, args.output,
        g=args.g, z_final=args.z_final, allow_pulling=args.allow_pulling,
    )
    print(f"wrote {path}")
    return 0


def _add_plot(subparsers) -> None:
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
    plot.add_argument("result", type=Path, help="result .h5 file from 'vhip-roa sweep'")
    plot.add_argument(
        "--figure", required=True, choices=("fig6", "fig5", "slice"), help=FIGURE_HELP
    )
    plot.add_argument("-o", "--output", type=Path, required=True, help="output .png or .pdf file")
    plot.add_argument(
        "--controller",
        help="fig6: draw only this controller (default: all in the file); fig5 and slice: "
        "the controller to draw (default: clipped if present, else the first)",
    )
    plot.add_argument(
        "--fix", action="append", default=[], metavar="AXIS=VALUE",
        help="value of an axis not shown, e.g. --fix z0=1.0 --fix zd0=0.0 (repeatable; "
        "nearest grid value; defaults z0 = z_final and zd0 = 0)",
    )
    plot.add_argument(
        "--axes", metavar="H,V",
        help="slice only: horizontal and vertical axes, out of x0, z0, xd0, zd0 (default x0,xd0)",
    )
    plot.set_defaults(run=cmd_plot)


def _add_plot_trajectory(subparsers) -> None:
    traj = subparsers.add_parser(
        "plot-trajectory",
        help="simulate initial states and draw xd, z and leg force against x (Figs 3, 4)",
        description=(
            "Simulate every combination of --state and --controller and draw one row per "
            "trajectory: xd vs x, z vs x and the normalized leg force u |q| / g vs x, like "
            "the paper's Figs 3 and 4. Each row's title gives the simulated outcome."
        ),
    )
    traj._negative_number_matcher = _NEGATIVE_VALUES
    traj.add_argument(
        "--state", action="append", required=True, metavar="X0,Z0,XD0,ZD0",
        help="initial state [m, m, m/s, m/s], e.g. --state -0.3,1,0.8,0 (repeatable)",
    )
    traj.add_argument(
        "--controller", action="append", required=True, metavar="NAME",
        help="orbital_energy, clipped or lip (repeatable)",
    )
    traj.add_argument(
        "--allow-pulling", action="store_true",
        help="apply u < 0 as if pulling on the ground were possible (Fig 3, xd0 = 0.8)",
    )
    traj.add_argument("--g", type=positive_float, default=9.8, help="gravity [m/s^2] (9.8)")
    traj.add_argument(
        "--z-final", type=positive_float, default=1.0, help="desired final height [m] (1.0)"
    )
    traj.add_argument("-o", "--output", type=Path, required=True, help="output .png or .pdf file")
    traj.set_defaults(run=cmd_plot_trajectory)


def add_plot_commands(subparsers) -> None:
    """Add the plotting subcommands to the ``vhip-roa`` subparsers."""
    _add_plot(subparsers)
    _add_plot_trajectory(subparsers)
