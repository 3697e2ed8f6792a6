"""Figures of a family of sweeps: boundaries overlaid, and the states that changed.

- :func:`plot_overlay`: per controller, every sweep's simulated boundary in the
  ``(x0, xd0)`` plane, each at its own slice (``z0`` nearest ``z_final``, ``zd0`` nearest
  0), one colour per sweep, the legend naming what differs from the reference.
- :func:`plot_transitions`: the states whose outcome changed between the reference and a
  sweep of the same grid, coloured by transition.
- :func:`plot_controller_pair`: the states of one sweep whose outcome differs between two
  of its controllers, coloured by transition (drawn as :func:`plot_transitions` is, by
  :func:`draw_transitions`).
"""

from pathlib import Path

import numpy as np
from matplotlib.lines import Line2D

from vhip_jax.closed_forms import LINE
from vhip_jax.plotting.fig6_foot import draw_foot_bar
from vhip_jax.plotting.legend_words import law_words
from vhip_jax.plotting.plane_drawing import dress_plane, draw_level
from vhip_jax.core.grid_slice import resolve_slice
from vhip_jax.plotting.style import (
    LINE_COLORS,
    axis_label,
    check_output_path,
    cycled,
    save_figure,
    states_text,
)
from vhip_jax.plotting.view import DEFAULT_VIEW

#: Most transitions named in a legend; the rarer ones are drawn as "other".
MOST_TRANSITIONS = 7


def own_slice(result):
    """The Fig 6 plane of a result: ``z0`` nearest ``z_final``, ``zd0`` nearest 0 (also
    when the grid holds neither, as a sweep of a family may)."""
    wanted = {}
    for name, value in (("z0", result.z_final), ("zd0", 0.0)):
        axis = result.grid.axes[name]
        wanted[name] = float(axis[int(np.argmin(np.abs(axis - value)))])
    return resolve_slice(result, ("x0", "xd0"), {}, wanted)


def plot_overlay(members, controller: str, output) -> Path:
    """Every member's simulated boundary for ``controller``.

    Args:
        members: ``(label, result)`` pairs, the reference first; ``label`` says what
            differs from it (the reference's is its own name).
        controller: a controller of at least the reference.
        output: ``.png`` or ``.pdf`` file.
    """
    output = check_output_path(output)
    fig = DEFAULT_VIEW.figure((7.5, 6.2))
    ax = fig.subplots()
    handles = []
    for index, (label, result) in enumerate(members):
        if controller not in result.controllers:
            continue
        color = cycled(LINE_COLORS, index)
        cut = own_slice(result)
        x, y = result.grid.axes["x0"], result.grid.axes["xd0"]
        balanced = cut.take(result.controller(controller)["balanced"]).astype(float)
        pairing = result.paired_closed_form(controller)
        where = f" ({cut.describe()})"
        if pairing is not None and pairing[0].kind == LINE:
            i, j = np.nonzero(balanced)
            ax.plot(x[i], y[j], "o", color=color, markersize=4)
            handles.append(
                Line2D([], [], color=color, marker="o", linestyle="", label=label + where)
            )
        elif draw_level(ax, x, y, balanced, 0.5, color, "-" if index == 0 else "--"):
            handles.append(
                Line2D(
                    [],
                    [],
                    color=color,
                    linestyle="-" if index == 0 else "--",
                    linewidth=1.6,
                    label=label + where,
                )
            )
    reference = members[0][1]
    x, y = reference.grid.axes["x0"], reference.grid.axes["xd0"]
    handles += draw_foot_bar(ax, reference.foot)  # the reference's foot, as on every foot figure
    dress_plane(ax, x, y)
    ax.set_title(
        f"{law_words(controller)}: simulated boundary of the balanced states, "
        "each sweep at its own slice",
        fontsize=10,
    )
    fig.legend(handles=handles, loc="outside lower center", ncols=1, fontsize=8)
    return save_figure(fig, output)


def draw_transitions(ax, x, y, before: np.ndarray, after: np.ndarray) -> int:
    """Mark the states of a 2D slice whose outcome name differs from ``before`` to ``after``
    (arrays of names over ``(x, y)``), one colour per transition, the commonest named in
    the legend with their counts; returns how many states differ."""
    changed = before != after
    pairs = [f"{a} -> {b}" for a, b in zip(before[changed], after[changed])]
    kinds, counts = np.unique(pairs, return_counts=True) if pairs else ([], [])
    ranked = [k for _, k in sorted(zip(-np.asarray(counts), kinds))]
    shown = ranked[:MOST_TRANSITIONS]
    i, j = np.nonzero(changed)
    handles = []
    for index, kind in enumerate(shown + (["other"] if len(ranked) > len(shown) else [])):
        if kind == "other":
            mask = np.array([p not in shown for p in pairs])
        else:
            mask = np.array([p == kind for p in pairs])
        color = cycled(LINE_COLORS + ("black", "tab:pink"), index)
        ax.plot(x[i[mask]], y[j[mask]], "s", color=color, markersize=3.5, linestyle="")
        handles.append(
            Line2D(
                [],
                [],
                color=color,
                marker="s",
                linestyle="",
                label=f"{kind}: {states_text(int(mask.sum()))}",
            )
        )
    if not pairs:
        ax.text(0.5, 0.5, "no state differs", transform=ax.transAxes, ha="center", va="center")
    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(y[0], y[-1])
    ax.set_xlabel(axis_label("x0"))
    ax.set_ylabel(axis_label("xd0"))
    ax.legend(handles=handles, fontsize=7, loc="upper right")
    return int(changed.sum())


def plot_transitions(reference, member, label: str, output) -> Path:
    """The states whose outcome changed from ``reference`` to ``member`` (same grid), on the
    reference's slice, one panel per controller in both, coloured by transition."""
    from vhip_jax.analysis.file_comparison import check_same_grid, outcome_names

    output = check_output_path(output)
    check_same_grid(reference, member)
    names = [n for n in reference.controllers if n in member.controllers]
    fig = DEFAULT_VIEW.figure((5.2 * max(len(names), 1), 5.4))
    axes = fig.subplots(1, max(len(names), 1), squeeze=False)
    cut = own_slice(reference)
    x, y = reference.grid.axes["x0"], reference.grid.axes["xd0"]
    for ax, name in zip(axes[0], names):
        before = cut.take(outcome_names(reference.controller(name)))
        after = cut.take(outcome_names(member.controller(name)))
        changed = draw_transitions(ax, x, y, before, after)
        draw_foot_bar(ax, member.foot)
        ax.set_title(f"{law_words(name)}: {states_text(changed)} changed", fontsize=10)
    fig.suptitle(
        f"Outcomes that changed from the reference to {label} ({cut.describe()})", fontsize=10
    )
    return save_figure(fig, output)


def plot_controller_pair(result, first: str, second: str, label: str, output) -> Path:
    """The states of one sweep whose outcome under controller ``first`` differs from that
    under ``second``, on the sweep's own slice, coloured by transition; ``label`` names
    the sweep."""
    from vhip_jax.analysis.file_comparison import outcome_names

    output = check_output_path(output)
    fig = DEFAULT_VIEW.figure((6.2, 5.6))
    ax = fig.subplots()
    cut = own_slice(result)
    x, y = result.grid.axes["x0"], result.grid.axes["xd0"]
    before = cut.take(outcome_names(result.controller(first)))
    after = cut.take(outcome_names(result.controller(second)))
    changed = draw_transitions(ax, x, y, before, after)
    draw_foot_bar(ax, result.foot)
    ax.set_title(
        f"{label}: outcome under {law_words(first)} -> under {law_words(second)}\n"
        f"{states_text(changed)} differ ({cut.describe()})",
        fontsize=10,
    )
    return save_figure(fig, output)
