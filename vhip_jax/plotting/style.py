"""How figures look: colours, labels, output files.

The figures are :class:`matplotlib.figure.Figure` objects made without pyplot: drawing one
needs no backend and leaves the user's choice of backend alone (the ``vhip-roa`` command
selects Agg for itself, :func:`vhip_jax.cli.draw_into_files`).
"""

import warnings
from pathlib import Path

from vhip_jax.core.errors import UsageError
from vhip_jax.core.grid import AXIS_SYMBOLS, AXIS_UNITS  # noqa: F401  (re-exported)
from vhip_jax.core.output_paths import writing_to
from vhip_jax.plotting.outcome_colors import OUTCOME_COLORS  # noqa: F401  (re-exported)

OUTPUT_SUFFIXES = (".png", ".pdf")
#: Resolution of a saved figure unless its view says otherwise [dots per inch].
DPI = 150
#: The smallest font a title too wide for its figure is shrunk to [pt].
MIN_TITLE_FONTSIZE = 6.0
#: The smallest font a legend too wide for its figure is shrunk to [pt].
MIN_LEGEND_FONTSIZE = 4.5
#: The largest share of a figure's height a legend keeps its fonts for [-].
LEGEND_HEIGHT_SHARE = 0.6
#: Room kept between a fitted title and the figure's edge, or its neighbour's [pt].
TITLE_MARGIN = 3.0
#: Line and marker colours, taken in the order of a file's controllers (the fills of
#: region classes: :mod:`vhip_jax.plotting.class_colors`).
LINE_COLORS = ("tab:orange", "tab:blue", "tab:green", "tab:purple", "tab:brown", "tab:olive")
#: Colour of the disagreements explained by their own trajectories
#: (:mod:`vhip_jax.analysis.disagreement_reasons`), the same in every figure: small, light
#: dots, so that a numerical edge does not read as a wall of crosses.
EXPLAINED_COLOR = "#7f7f7f"
#: Marker size of an explained disagreement [pt].
EXPLAINED_MARKERSIZE = 2.0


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
    nothing is left to close) to ``output`` (``.png`` or ``.pdf``, parent folders created)
    at the figure's own resolution, its titles fitted first (:func:`fit_titles`)."""
    output = check_output_path(output)
    fit_titles(fig)
    with writing_to(output):  # a full disk or a lost permission: one OutputPathError
        output.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(output, dpi="figure")
    return output


def fit_titles(fig) -> None:
    """Wrap, then shrink, every title of ``fig`` that is wider than its room, so that none
    is cut off at the figure's edge or runs into a neighbouring panel's title or a legend;
    shrink the fonts of a legend wider than the figure (:func:`_fit_legend`).

    The titles are each axes' title and the figure's texts (its suptitle among them). A
    title's room is the figure's width about its anchor (a centred title has as much on
    either side) and, for an axes title, up to the titled axes beside it. Constrained
    layout leaves a title's width out of the layout, so a long one is otherwise cut off.
    A line is broken after a comma, colon or semicolon first, then at a space, never inside
    mathtext (``$...$``) or brackets; a line that still does not fit shrinks the title's
    font, down to :data:`MIN_TITLE_FONTSIZE`.
    """
    engine = fig.get_layout_engine()
    for _ in range(3):  # a wrapped title is taller: the layout moves, check again
        if engine is not None:
            with warnings.catch_warnings():  # collapsed axes: what fitting may cure
                warnings.filterwarnings("ignore", "constrained_layout not applied")
                engine.execute(fig)
        margin = TITLE_MARGIN * fig.dpi / 72.0  # [px]
        changed = [_fit_text(text, low, high, margin) for text, low, high in _titles(fig)]
        changed += [_fit_legend(legend, fig.bbox, margin) for legend in _legends(fig)]
        if not any(changed):
            return


def _legends(fig) -> list:
    """Every legend of ``fig``: the figure's and its axes'."""
    return [*fig.legends, *(ax.get_legend() for ax in fig.axes if ax.get_legend() is not None)]


def _fit_legend(legend, box, margin: float) -> bool:
    """Shrink the fonts of ``legend`` so that it fits the figure's width (``box`` [px]) and
    takes at most :data:`LEGEND_HEIGHT_SHARE` of its height, down to
    :data:`MIN_LEGEND_FONTSIZE`; whether it changed. A legend that overflows one side
    keeps its other, anchored side."""
    extent = legend.get_window_extent()
    tall = extent.height > LEGEND_HEIGHT_SHARE * box.height
    if extent.x0 >= box.x0 - 0.5 and extent.x1 <= box.x1 + 0.5 and not tall:
        return False
    if extent.x0 >= box.x0 - 0.5 and extent.x1 <= box.x1 + 0.5:
        room = extent.width
    elif extent.x0 >= box.x0:
        room = box.x1 - margin - extent.x0
    elif extent.x1 <= box.x1:
        room = extent.x1 - margin - box.x0
    else:
        room = box.width - 2 * margin
    scale = min(max(room, 1.0) / extent.width, LEGEND_HEIGHT_SHARE * box.height / extent.height)
    texts = [*legend.get_texts(), legend.get_title()]
    largest = max(t.get_fontsize() for t in texts)
    if largest <= MIN_LEGEND_FONTSIZE:
        return False
    for text in texts:
        text.set_fontsize(max(MIN_LEGEND_FONTSIZE, 0.98 * scale * text.get_fontsize()))
    return True


def _titles(fig) -> list:
    """``(text, low, high)``: every non-empty title of ``fig`` with the horizontal span
    [px] it may fill: the figure's, less for an axes title the titled axes and the legends
    beside it."""
    box = fig.bbox
    titled = [ax for ax in fig.axes if ax.title.get_text() and ax.title.get_visible()]
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    legend_boxes = [legend.get_window_extent() for legend in [*legends, *fig.legends]]
    found = []
    for ax in titled:
        own, rows = ax.get_window_extent(), ax.title.get_window_extent()
        middle = 0.5 * (own.x0 + own.x1)
        low, high = box.x0, box.x1
        beside = [(o.get_window_extent(), own) for o in titled if o is not ax]
        beside += [(legend, rows) for legend in legend_boxes]
        for theirs, span in beside:
            if theirs.y1 < span.y0 or theirs.y0 > span.y1:
                continue  # above or below it
            if theirs.x1 <= middle:
                low = max(low, theirs.x1)
            elif theirs.x0 >= middle:
                high = min(high, theirs.x0)
        found.append((ax.title, low, high))
    found += [(t, box.x0, box.x1) for t in fig.texts if t.get_text() and t.get_visible()]
    return found


def _fit_text(text, low: float, high: float, margin: float) -> bool:
    """Wrap, then shrink, ``text`` to the span ``[low, high]`` [px] less ``margin`` at each
    end; whether it changed."""
    extent = text.get_window_extent()
    if extent.x0 >= low - 0.5 and extent.x1 <= high + 0.5:
        return False
    align = text.get_horizontalalignment()
    if align == "center":
        middle = 0.5 * (extent.x0 + extent.x1)
        room = 2 * (min(middle - low, high - middle) - margin)
    elif align == "left":
        room = high - margin - extent.x0
    else:
        room = extent.x1 - low - margin
    room = max(room, 1.0)

    def fits(line: str) -> bool:
        text.set_text(line)
        return text.get_window_extent().width <= room

    original = text.get_text()
    lines = []
    for line in original.split("\n"):
        if fits(line):
            lines.append(line)
            continue
        strong, weak = _break_points(line)
        for part in _wrap(line, strong, fits):
            lines += [part] if fits(part) else _wrap(part, _break_points(part)[1], fits)
    text.set_text("\n".join(lines))
    width = text.get_window_extent().width
    if width > room and text.get_fontsize() > MIN_TITLE_FONTSIZE:
        text.set_fontsize(max(MIN_TITLE_FONTSIZE, text.get_fontsize() * room / width))
    return text.get_text() != original or width > room


def _break_points(line: str) -> tuple:
    """Positions of the spaces where ``line`` may break, outside mathtext and brackets:
    ``(after a comma, colon or semicolon, any other)``."""
    strong, weak = [], []
    depth, math = 0, False
    for i, char in enumerate(line):
        if char == "$" and (i == 0 or line[i - 1] != "\\"):
            math = not math
        elif math:
            continue
        elif char in "([{":
            depth += 1
        elif char in ")]}":
            depth = max(depth - 1, 0)
        elif char == " " and depth == 0 and i > 0:
            (strong if line[i - 1] in ",:;" else weak).append(i)
    return strong, weak


def _wrap(line: str, spaces, fits) -> list:
    """``line`` broken at some of ``spaces`` (positions of spaces) into as few lines as
    ``fits`` allows, greedily."""
    pieces, start = [], 0
    for space in spaces:
        pieces.append(line[start:space])
        start = space + 1
    pieces.append(line[start:])
    lines, current = [], pieces[0]
    for piece in pieces[1:]:
        candidate = f"{current} {piece}"
        if fits(candidate):
            current = candidate
        else:
            lines.append(current)
            current = piece
    return [*lines, current]


def axis_label(name: str) -> str:
    """E.g. ``"$x_0$ [m]"``."""
    return f"{AXIS_SYMBOLS[name]} [{AXIS_UNITS[name]}]"


def states_text(count: int) -> str:
    """``"1 state"``, ``"18,020 states"``: every count of states in a legend, with
    thousands separators."""
    count = int(count)
    return f"{count:,} state" if count == 1 else f"{count:,} states"
