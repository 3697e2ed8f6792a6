"""``vhip-roa plot`` and ``vhip-roa plot-trajectory``."""

from pathlib import Path

from vhip_jax.cli.sweep_commands import (
    add_control_timing_arguments,
    add_option_argument,
    controller_from_arguments,
    trajectory_model,
)
from vhip_jax.cli.types import (
    NEGATIVE_RANGE,
    NEGATIVE_VALUES,
    parse_axes,
    parse_dpi,
    parse_fix,
    parse_limits,
    parse_size,
    parse_state,
    positive_float,
)
from vhip_jax.core.defaults import G, Z_FINAL
from vhip_jax.core.grid import AXIS_UNITS
from vhip_jax.core.errors import UsageError
from vhip_jax.core.grid_slice import FixedShownAxisError, UnfixedAxisError
from vhip_jax.plotting.roa_figures import FIGURES, figures_taking
from vhip_jax.plotting.style import DPI

#: The flag that gives each option of a figure (``vhip_jax.plotting.roa_figures.OPTIONS``).
OPTION_FLAGS = {
    "controller": "--controller",
    "fixed": "--fix",
    "axes": "--axes",
    "show_simulated": "--show-simulated",
    "xlim": "--xlim",
    "ylim": "--ylim",
    "size": "--size",
    "dpi": "--dpi",
}


def names_text(names, last: str = "or") -> str:
    """``["a", "b", "c"]`` -> ``"a, b or c"``."""
    names = list(names)
    return names[0] if len(names) == 1 else f"{', '.join(names[:-1])} {last} {names[-1]}"


def figure_help() -> str:
    """What each figure draws, from the registry."""
    return "; ".join(f"{kind.name}: {kind.description}" for kind in FIGURES.values())


def option_refusal(option: str, figure: str) -> str:
    """Why the flag of ``option`` was refused for ``--figure figure``."""
    flag, takers = OPTION_FLAGS[option], figures_taking(option)
    if len(takers) == 1:
        return f"{flag} applies to --figure {takers[0]} only, not {figure}"
    return f"{flag} does not apply to --figure {figure} (only to {names_text(takers)})"


def check_figure_arguments(figure: str, options: dict, count: int) -> None:
    """Refuse an option given that ``figure`` does not take, or a count of result files it
    does not draw."""
    kind = FIGURES[figure]
    for option, value in options.items():
        if value and not kind.takes(option):
            raise UsageError(option_refusal(option, figure))
    if kind.family is None and count != 1:
        raise UsageError(f"--figure {figure} draws one result file, got {count}")
    if kind.family is not None and count < 2:
        raise UsageError(
            f"--figure {figure} needs two or more result files ({kind.family}), got {count}"
        )


def cmd_plot(args) -> int:
    """Draw one figure of one result file or of a family of them."""
    from vhip_jax.plotting.roa_figures import draw_figure
    from vhip_jax.core.output_paths import check_writable_file
    from vhip_jax.plotting.style import check_output_path
    from vhip_jax.plotting.view import WindowOutsideGridError
    from vhip_jax.sweep.result_reader import read_result_file

    output = check_writable_file(check_output_path(args.output))
    options = {
        "controller": args.controller,
        "fixed": parse_fix(args.fix),
        "axes": parse_axes(args.axes) if args.axes else None,
        "show_simulated": args.show_simulated,
        "xlim": parse_limits(args.xlim, "--xlim") if args.xlim else None,
        "ylim": parse_limits(args.ylim, "--ylim") if args.ylim else None,
        "size": parse_size(args.size) if args.size else None,
        "dpi": parse_dpi(args.dpi) if args.dpi else None,
    }
    check_figure_arguments(args.figure, options, len(args.result))
    results = [read_result_file(path) for path in args.result]
    taken = {k: v for k, v in options.items() if FIGURES[args.figure].takes(k)}
    try:
        path = draw_figure(args.figure, results, output, **taken)
    except UnfixedAxisError as error:
        raise UsageError(
            f"{error.axis} has {error.count} values in {str(error.path)!r}: "
            f"choose one with --fix {error.axis}=VALUE"
        ) from None
    except FixedShownAxisError as error:
        raise UsageError(
            f"--fix {error.axis}: {error.axis} is an axis of this figure, it cannot be fixed"
        ) from None
    except WindowOutsideGridError as error:
        (low, high), (first, last) = error.limits, error.span
        unit = AXIS_UNITS[error.axis]
        raise UsageError(
            f"--{error.option} {low:g}:{high:g}: outside the {error.axis} grid "
            f"[{first:g}, {last:g}] {unit} of the file; choose a window that holds part of it"
        ) from None
    print(f"wrote {path}")
    return 0


def cmd_plot_trajectory(args) -> int:
    """Simulate and draw every combination of --state and --controller."""
    from vhip_jax.core.control_timing import ControlTiming
    from vhip_jax.core.output_paths import check_writable_file
    from vhip_jax.plotting.style import check_output_path

    check_writable_file(check_output_path(args.output))  # before importing JAX, simulating
    from vhip_jax.plotting.trajectory_figures import plot_trajectories
    from vhip_jax.solve.settings import TRAJECTORY_SETTINGS
    from vhip_jax.solve.trajectory import simulate_runs

    states = [parse_state(text) for text in args.state]
    if any(state[1] <= 0 for state in states):
        raise UsageError("--state: z0 must be > 0 (the CoM starts above the ground)")
    g, z_final, allow_pulling, settings, config = trajectory_model(args, TRAJECTORY_SETTINGS)
    controllers = [controller_from_arguments(name, args.option, config) for name in args.controller]
    runs = simulate_runs(states, controllers, g, z_final, allow_pulling, settings)
    control = ControlTiming(settings.control_rate, settings.control_delay)
    path = plot_trajectories(
        runs, args.output, g=g, z_final=z_final, allow_pulling=allow_pulling, control=control
    )
    print(f"wrote {path}")
    return 0


def add_commands(subparsers) -> None:
    """Add plot and plot-trajectory to the ``vhip-roa`` subparsers."""
    families = [kind.name for kind in FIGURES.values() if kind.family is not None]
    every = [kind.name for kind in FIGURES.values() if kind.every_controller]
    one = [kind.name for kind in FIGURES.values() if not kind.every_controller]
    plot = subparsers.add_parser(
        "plot",
        help="draw a figure (fig6, fig5, any 2D slice, or a family's) of result files",
        description=(
            "Draw a region-of-attraction figure of a result file from 'vhip-roa sweep', or "
            "of a family of them: "
            + figure_help()
            + ". Axes not shown sit at the grid value nearest the requested one, stated in "
            "the title. Simulated maps are drawn as stored; closed forms are outlines beside "
            "them, and x markers show where the two disagree."
        ),
    )
    plot._negative_number_matcher = NEGATIVE_RANGE  # --xlim -0.1:0.1 is a value
    plot.add_argument(
        "result",
        type=Path,
        nargs="+",
        help="result .h5 file from 'vhip-roa sweep' (several for --figure "
        f"{names_text(families, 'and')})",
    )
    plot.add_argument("--figure", required=True, choices=list(FIGURES), help=figure_help())
    plot.add_argument("-o", "--output", type=Path, required=True, help="output .png or .pdf file")
    plot.add_argument(
        "--controller",
        help=f"{names_text(every, 'and')}: draw only this controller (default: all in the "
        f"file, or in every file); {names_text(one, 'and')}: the controller to draw "
        "(default: orbital_energy if present, else the first)",
    )
    plot.add_argument(
        "--fix",
        action="append",
        default=[],
        metavar="AXIS=VALUE",
        help=f"{names_text(figures_taking('fixed'))}: value of an axis not shown, e.g. --fix "
        "z0=1.0 --fix zd0=0.0 (repeatable; nearest grid value; defaults z0 = z_final and "
        "zd0 = 0)",
    )
    plot.add_argument(
        "--axes",
        metavar="H,V",
        help=f"{names_text(figures_taking('axes'))} only: horizontal and vertical axes, out "
        "of x0, z0, xd0, zd0 (default x0,xd0)",
    )
    plot.add_argument(
        "--show-simulated",
        action="store_true",
        help=f"{names_text(figures_taking('show_simulated'))} only: mark the integrated "
        "states with small dots (a boundary-adaptive sweep, [refine], infers the others' "
        "outcomes, drawn like the integrated ones); where the grid is too fine on screen "
        "for dots to stay apart, the share of integrated states per bin of a few pixels, "
        "shaded white, with a colour bar (the legend says which)",
    )
    planes = names_text(figures_taking("xlim"), "and")
    plot.add_argument(
        "--xlim",
        metavar="A:B",
        help=f"{planes} (the plane panel of limits and foot): zoom the plane's horizontal "
        "axis to [A, B] in its unit, e.g. --xlim -0.1:0.1 (x0 [m], or slice's first --axes); "
        "only the states in the window are drawn and the legend counts them; A < B, and "
        "the window must hold part of the grid",
    )
    plot.add_argument(
        "--ylim",
        metavar="A:B",
        help="as --xlim, for the vertical axis (xd0 [m/s], or slice's second --axes), e.g. "
        "--ylim -0.3:0.3",
    )
    plot.add_argument(
        "--size",
        metavar="W:H",
        help="the figure's width and height [in], e.g. --size 4:3 (default: each figure's "
        "own, e.g. 8.6:6.6 for fig6, 7.5:6.2 for slice); long titles wrap or shrink to fit",
    )
    plot.add_argument(
        "--dpi",
        metavar="N",
        help=f"resolution [dots per inch] of a .png, and of a .pdf's cells (default {DPI})",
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
        help="take g, z_final, the foot, allow_pulling, [limits], the [balance] tolerances, "
        "the control rate and delay and the plug-ins' options from this sweep config (to "
        "look at states of a sweep)",
    )
    add_control_timing_arguments(traj)
    traj.add_argument("-o", "--output", type=Path, required=True, help="output .png or .pdf file")
    traj.set_defaults(run=cmd_plot_trajectory)
