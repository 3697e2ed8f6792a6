"""How figures look: colours, labels, output files.

The figures are :class:`matplotlib.figure.Figure` objects made without pyplot: drawing one
needs no backend and leaves the user's choice of backend alone (the ``vhip-roa`` command
selects Agg for itself, :func:`vhip_jax.cli.draw_into_files`).
"""

from pathlib import Path

from vhip_jax.core.errors import UsageError
from vhip_jax.core.grid import AXIS_SYMBOLS, AXIS_UNITS  # noqa: F401  (re-exported)
from vhip_jax.core.output_paths import writing_to
from vhip_jax.plotting.outcome_colors import OUTCOME_COLORS  # noqa: F401  (re-exported)

OUTPUT_SUFFIXES = (".png", ".pdf")
DPI = 150
#: Fill colours of simulated regions, taken in the order of a file's controllers.
REGION_COLORS = ("#fd8d3c", "#9ecae1", "tab:green", "#bcbddc", "#fdd0a2", "#c7e9c0", "#d9d9d9")
#: Line and marker colours, in the same order.
LINE_COLORS = ("tab:orange", "tab:blue", "tab:green", "tab:purple", "tab:brown", "tab:olive")
#: Opacity of a filled simulated region.
FILL_ALPHA = 0.55


def cycled(colors, index: int) -> str:
    """The colour of the ``index``-th item of a cycle."""
    return colors[index % len(colors)]


def check_output_path(path) -> Path:
    """The output path, refused unless it ends in ``.png`` or ``.pdf``."""
    path = Path(path)
    if path.suffix.lower() not in OUTPUT_SUFFIXES:
        raise UsageError(f"output {str(path)!r} must end in {' or '.join(OUTPUT_SUFFIXES)}")
    return path


def save_figure(fig, output) -> Path:
    """Write ``fig`` (a :class:`matplotlib.figure.Figure`, which pyplot does not hold, so
    nothing is left to close) to ``output`` (``.png`` or ``.pdf``, parent folders created)."""
    output = check_output_path(output)
    with writing_to(output):  # a full disk or a lost permission: one OutputPathError
        output.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(output, dpi=DPI)
    return output


def axis_label(name: str) -> str:
    """E.g. ``"$x_0$ [m]"``."""
    return f"{AXIS_SYMBOLS[name]} [{AXIS_UNITS[name]}]"


def states_text(count: int) -> str:
    """``"1 state"``, ``"12 states"``."""
    return f"{count} state" if count == 1 else f"{count} states"
