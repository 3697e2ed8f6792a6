"""A family of sweeps on feet of different sizes (``configs/foot/``): what the foot gives.

One result file per foot (``[model] foot``; a point-foot file, which has no foot
attributes, has foot length 0), each on its Fig 6 plane (``z0`` nearest ``z_final``,
``zd0`` nearest 0). The left panel is the balanced share of the plane against the foot
length ``heel + toe``, per controller, with the capture band's (the closed form of
``lip_capture``). The middle one is what a height-varying law balances beside the LIP's
band: its balanced set minus the band (added) and the band minus it (lost), as shares of
the plane. The right one draws those sets on the plane of the largest foot, for
``orbital_energy_cop`` where the files hold it.
"""

from pathlib import Path

from matplotlib.patches import Patch

from vhip_jax.analysis.foot_regions import (
    BAND_CONTROLLER,
    band_comparison,
    capture_band_mask,
    plane_at,
)
from vhip_jax.core.errors import UsageError
from vhip_jax.plotting.class_colors import BOTH_COLOR, CLOSED_FORM_ONLY_COLOR, law_color
from vhip_jax.plotting.fig6_foot import draw_band_edges
from vhip_jax.plotting.legend_words import law_words
from vhip_jax.plotting.plane_drawing import draw_cells, dress_plane, line_color, model_text
from vhip_jax.plotting.style import check_output_path, save_figure, states_text
from vhip_jax.plotting.view import DEFAULT_VIEW, legend_title, plane_window

#: What the files of a foot family share (root attributes).
SHARED_ATTRIBUTES = ("g", "z_final", "allow_pulling")
#: The law whose sets the plane panel draws, where the files hold it.
PLANE_CONTROLLER = "orbital_energy_cop"
BAND_COLOR = "black"


def check_foot_family(results) -> None:
    """Refuse files that are not one foot family: fewer than two, one foot for all, or a
    difference besides the foot (gravity, final height, pulling, limits)."""
    if len(results) < 2:
        raise UsageError("a foot family needs two or more result files (one per foot)")
    differ = [k for k in SHARED_ATTRIBUTES if len({str(r.attrs.get(k)) for r in results}) > 1]
    if len({r.limits for r in results}) > 1:
        differ.append("limits")
    if differ:
        raise UsageError(
            "a foot family needs files that differ in the foot only; these also differ in: "
            + ", ".join(differ)
        )
    if len({r.foot for r in results}) < 2:
        raise UsageError(
            f"a foot family needs files of different feet: every file has the same "
            f"{results[0].foot.describe()}"
        )


def family_controllers(results, requested=None) -> list:
    """The controllers drawn: ``requested`` (each in every file) or those every file holds,
    in the first file's order."""
    if requested is None:
        return [n for n in results[0].controllers if all(n in r.controllers for r in results)]
    names = [requested] if isinstance(requested, str) else list(requested)
    for name in names:
        lacking = [str(r.path) for r in results if name not in r.controllers]
        if lacking:
            raise UsageError(f"controller {name!r} is not in {', '.join(lacking)}")
    return names


def plot_foot_family(results, output, *, controllers=None, view=None) -> Path:
    """The foot-family figure of ``results`` (:class:`vhip_jax.SweepResult`, one per foot);
    writes ``output`` (``.png`` or ``.pdf``).

    ``view`` (a :class:`vhip_jax.plotting.view.View`) sets the window of the plane panel
    (``xlim`` of ``x0`` [m], ``ylim`` of ``xd0`` [m/s]; only its states are drawn and
    counted; the shares stay the whole plane's), the figure's size [in] and resolution.
    """
    output = check_output_path(output)
    view = view or DEFAULT_VIEW
    check_foot_family(results)
    names = family_controllers(results, controllers)
    order = sorted(range(len(results)), key=lambda i: (results[i].foot.length, results[i].foot))
    results = [results[i] for i in order]
    planes = [plane_at(r) for r in results]
    lengths = [100 * r.foot.length for r in results]  # [cm]
    varying = [n for n in names if n != BAND_CONTROLLER]
    fig = view.figure((18.0, 7.4) if varying else (7.0, 6.0))
    axes = fig.subplots(
        1,
        3 if varying else 1,
        squeeze=False,
        gridspec_kw={"width_ratios": [1, 1, 1.15]} if varying else None,
    )
    counts = {n: [band_comparison(r, n, cut) for r, cut in zip(results, planes)] for n in names}
    share = axes[0][0]
    for name in names:
        values = [_percent(c["balanced"], c) for c in counts[name]]
        share.plot(lengths, values, "o-", color=line_color(results[0], name), label=law_words(name))
    band = [_percent(c["band"], c) for c in counts[names[0]]]
    share.plot(
        lengths, band, "s--", color=BAND_COLOR, mfc="none", ms=9, label="capture band (closed form)"
    )
    _dress_curve(share, "balanced share of the plane [%]", "balanced share of each file's plane")
    if varying:
        _draw_band_differences(axes[0][1], results[0], lengths, {n: counts[n] for n in varying})
        name = PLANE_CONTROLLER if PLANE_CONTROLLER in varying else varying[0]
        _draw_plane(axes[0][2], results[-1], plane_window(results[-1], planes[-1], view), name)
    fig.suptitle(
        f"Balance against foot length (heel + toe), each file at its own plane "
        f"({planes[0].describe()}), {model_text(results[0], foot=False)}",
        fontsize=11,
    )
    return save_figure(fig, output)


def _percent(count: int, comparison: dict) -> float:
    """``count`` in % of the computed states of the plane (NaN where none is computed)."""
    return 100 * count / comparison["states"] if comparison["states"] else float("nan")


def _dress_curve(ax, ylabel: str, title: str):
    ax.set_xlabel("foot length heel + toe [cm]")
    ax.set_ylabel(ylabel)
    ax.set_ylim(bottom=0)
    ax.grid(True, linewidth=0.4, alpha=0.6)
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=10)


def _draw_band_differences(ax, first, lengths, counts: dict):
    """Per height-varying law (``counts``: its :func:`band_comparison` on each file), its
    balanced set minus the band and the band minus it."""
    for name, entries in counts.items():
        color = line_color(first, name)
        added = [_percent(c["added"], c) for c in entries]
        lost = [_percent(c["lost"], c) for c in entries]
        ax.plot(
            lengths, added, "o-", color=color, label=f"{law_words(name)}: balanced outside the band"
        )
        ax.plot(
            lengths, lost, "v--", color=color, label=f"{law_words(name)}: band states not balanced"
        )
    _dress_curve(
        ax, "share of the plane [%]", "what height variation adds to the LIP's band, and takes"
    )


def _draw_plane(ax, result, window, name):
    """The band states ``name`` keeps, those it adds and those it loses, in ``window`` (a
    :class:`vhip_jax.plotting.view.PlaneWindow` of the plane)."""
    x, y = window.x, window.y
    data = result.controller(name)
    computed = window.take(data.computed).astype(bool)
    band = window.take(capture_band_mask(result)) & computed
    balanced = window.take(data["balanced"]).astype(bool) & computed
    # The one table's meanings: both hold, the law alone, the closed form alone.
    handles, words = [], law_words(name)
    for mask, color, what in (
        (band & balanced, BOTH_COLOR, f"band states {words} balances"),
        (balanced & ~band, law_color(name), f"added: {words} balances outside the band"),
        (band & ~balanced, CLOSED_FORM_ONLY_COLOR, f"lost: band states {words} does not balance"),
    ):
        draw_cells(ax, x, y, mask, color, alpha=1.0)
        handles.append(Patch(facecolor=color, label=f"{what} ({states_text(int(mask.sum()))})"))
    handles += draw_band_edges(ax, x, result, window)
    dress_plane(ax, x, y, window)
    ax.legend(
        handles=handles,
        fontsize=7,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.1),
        title=legend_title(window),
        title_fontsize=7,
    )
    ax.set_title(
        f"{words} beside the capture band: {result.foot.describe()}\n{window.describe()}",
        fontsize=10,
    )
