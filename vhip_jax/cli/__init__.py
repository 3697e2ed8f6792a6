"""Command-line interface: ``vhip-roa`` (also ``python -m vhip_jax``).

All argument parsing, usage errors and printing live in this package; the library
functions it calls take parsed values and return data or figures.
"""

import argparse
import gc
import os
import sys
from pathlib import Path

from vhip_jax.cli import analysis_commands, plot_commands, sweep_commands
from vhip_jax.core.errors import ResultFileBroken, VhipError
from vhip_jax.core.version import package_version
from vhip_jax.solve.devices import cpu_cores, use_one_device_per_core


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="vhip-roa",
        description=(
            "Region-of-attraction maps of the variable-height inverted pendulum "
            "(Koolen, Posa, Tedrake, Humanoids 2016), by simulating every initial state."
        ),
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {package_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    sweep_commands.add_commands(sub)
    plot_commands.add_commands(sub)
    analysis_commands.add_commands(sub)
    return parser


def use_compilation_cache() -> None:
    """Keep compiled XLA programs on disk between runs (about 2 s saved per controller and
    settings), in ``$VHIP_JAX_COMPILE_CACHE`` (``off`` to disable) or
    ``~/.cache/vhip_jax/xla``; a cache JAX was already told to use is left alone. Set
    through JAX's environment variables, so that commands that never compute do not
    import JAX."""
    choice = os.environ.get("VHIP_JAX_COMPILE_CACHE", "")
    if choice.lower() == "off" or os.environ.get("JAX_COMPILATION_CACHE_DIR"):
        return
    path = Path(choice) if choice else Path.home() / ".cache" / "vhip_jax" / "xla"
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return  # an unwritable cache only costs the compile time
    os.environ["JAX_COMPILATION_CACHE_DIR"] = str(path)
    os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0.5")


def check_errors_without_callbacks() -> None:
    """Have equinox's runtime checks give NaN rather than raise (``EQX_ON_ERROR=nan``, unless
    set): raising, each check is a host callback, and a program holding one cannot be kept
    as an executable (a trajectory's ``diffeqsolve`` checks its first step's sign). The
    programs never raise from inside (``throw=False``); a NaN there ends as SOLVER_FAILED.
    Only before equinox is imported (it reads the variable then)."""
    if "equinox" not in sys.modules:
        os.environ.setdefault("EQX_ON_ERROR", "nan")


def use_figure_worker() -> None:
    """Draw the figures of ``paper`` and ``report`` in a second process
    (:mod:`vhip_jax.workflows.figure_worker`) unless ``VHIP_JAX_FIGURE_WORKER`` says otherwise,
    where this process may use more than one core. Only for an entry point whose main module
    a spawned process may import again (the ``vhip-roa`` command, ``python -m vhip_jax``)."""
    if cpu_cores() > 1:
        os.environ.setdefault("VHIP_JAX_FIGURE_WORKER", "1")


def draw_into_files() -> None:
    """Select matplotlib's Agg backend, which draws into files only: every figure of the
    command line is a file, and none may open a window. Set through ``MPLBACKEND`` while
    matplotlib is not imported yet (so that commands that draw nothing never import it),
    else by ``matplotlib.use``. The library itself never chooses a backend."""
    matplotlib = sys.modules.get("matplotlib")
    if matplotlib is None:
        os.environ["MPLBACKEND"] = "Agg"
    else:
        matplotlib.use("Agg")


def main(argv=None) -> int:
    use_one_device_per_core()
    use_compilation_cache()
    draw_into_files()
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except ResultFileBroken as error:
        print(f"vhip-roa {args.command}: error: {error}", file=sys.stderr, flush=True)
        sys.stdout.flush()
        # The HDF5 library cannot shut down after a failed write (it retries the write and
        # may crash at exit); the journal holds every finished chunk.
        os._exit(2)
    except VhipError as error:
        print(f"vhip-roa {args.command}: error: {error}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # The reader of our output went away (``vhip-roa ... | head``): nothing to report.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


def console_main() -> int:
    """The ``vhip-roa`` command: :func:`main`, then the process ends. Figures of ``paper``
    and ``report`` are drawn in a second process (:func:`use_figure_worker`: this entry
    point's main module is safe to import again), and equinox's checks give NaN
    (:func:`check_errors_without_callbacks`: for the command's own equinox, not a caller's).
    Every object left is frozen at the end (``gc.freeze``): the interpreter's last
    collection at exit walked JAX's and the sweep's objects for nothing, about 0.1 s of every
    command."""
    use_figure_worker()
    check_errors_without_callbacks()
    code = main()
    gc.freeze()
    return code


if __name__ == "__main__":
    sys.exit(console_main())
