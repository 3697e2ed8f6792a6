"""A family of sweeps under different limits: nested balanced regions and what is kept.

One result file per limit value (for example ``[limits] leg_force.max`` in 1.5, 2, 3, 5 and
none, from ``configs/limits/``). The left panel is the Fig 6 plane of each file at its
slice nearest ``z0 = z_final``, ``zd0 = 0``, the regions nested from the loosest limit to
the tightest, with the closed-form boundary; the right panel is the balanced fraction of
the closed-form region, over the whole grid, against the limit value. Under a force or
leg-length maximum the balanced set of an xd0 ray can have two ends, so fractions and
areas are reported, not a bisection slope.
"""

import math
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from vhip_jax.analysis.comparison import kept_fraction
from vhip_jax.core.errors import UsageError
from vhip_jax.plotting.plane_drawing import draw_cells, model_text
from vhip_jax.plotting.ratio_lines import draw_plane_closed_form
from vhip_jax.core.grid_slice import resolve_slice
from vhip_jax.plotting.style import axis_label, check_output_path, save_figure, states_text
from vhip_jax.plotting.fig6_foot import draw_band_edges
from vhip_jax.plotting.legend_words import law_words
from vhip_jax.plotting.view import DEFAULT_VIEW, legend_title, plane_window

#: Limit keys a family may vary, with their axis label.
LIMIT_KEYS = {
    "leg_force_max": "leg force maximum $f_{max}$ [-]",
    "leg_force_min": "leg force minimum $f_{min}$ [-]",
    "vertical_force_max": "vertical force maximum [-]",
    "vertical_force_min": "vertical force minimum [-]",
    "leg_length_max": "leg length maximum [m]",
    "leg_length_min": "leg length minimum [m]",
    "friction": r"friction coefficient $\mu$ [-]",
}


def varying_limit(results) -> str:
    """The one limit key whose value differs across the family."""
    varying = [k for k in LIMIT_KEYS if len({getattr(r.limits, k) for r in results}) > 1]
    if len(varying) != 1:
        what = ", ".join(varying) or "none"
        raise UsageError(
            f"a limit family needs files that differ in one limit only; these differ in: {what}"
        )
    return varying[0]


def plot_limits(results, output, *, controller: str = "orbital_energy", view=None) -> Path:
    """The family figure of ``results`` (:class:`vhip_jax.SweepResult`, one per limit value)
    for ``controller``; writes ``output`` (``.png`` or ``.pdf``).

    ``view`` (a :class:`vhip_jax.plotting.view.View`) sets the window of the plane panel
    (``xlim`` of ``x0`` [m], ``ylim`` of ``xd0`` [m/s]; only its states are drawn and
    counted; the fractions stay the whole grid's), the figure's size [in] and resolution.
    """
    output = check_output_path(output)
    view = view or DEFAULT_VIEW
    if len(results) < 2:
        raise UsageError("a limit family needs two or more result files (one per limit value)")
    key = varying_limit(results)
    values = [getattr(r.limits, key) for r in results]
    # Loosest first (None: no limit), so that tighter regions are drawn on top.
    loosest_first = sorted(
        range(len(results)),
        key=lambda i: (
            -math.inf if values[i] is None else (values[i] if "min" in key else -values[i])
        ),
    )
    fig = view.figure((13, 5.8))
    ax, curve = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.25, 1]})
    colors = colormaps["viridis"](np.linspace(0.15, 0.9, len(results)))
    handles = []
    reference = results[loosest_first[0]]
    for color, i in zip(colors, loosest_first):
        result = results[i]
        cut = resolve_slice(result, ("x0", "xd0"), {}, {"z0": result.z_final, "zd0": 0.0})
        window = plane_window(result, cut, view)
        x, y = window.x, window.y
        balanced = window.take(result.controller(controller)["balanced"]).astype(bool)
        draw_cells(ax, x, y, balanced, color, alpha=0.85)
        label = "no limit" if values[i] is None else f"{values[i]:g}"
        handles.append(Patch(facecolor=color, label=f"{label}: {states_text(int(balanced.sum()))}"))
    cut = resolve_slice(reference, ("x0", "xd0"), {}, {"z0": reference.z_final, "zd0": 0.0})
    window = plane_window(reference, cut, view)
    pairing = reference.paired_closed_form(controller)
    if pairing is not None:
        form, form_values = pairing
        if draw_plane_closed_form(ax, reference, window, form, window.take(form_values)):
            handles.append(
                Line2D([], [], color=form.color, linestyle=form.linestyle, label=form.label)
            )
    if not reference.foot.is_point:  # the foot bar, as on every foot figure
        handles += draw_band_edges(ax, window.x, reference, window)
    if window.windowed:
        window.apply_limits(ax)
    ax.set_xlabel(axis_label("x0"))
    ax.set_ylabel(axis_label("xd0"))
    ax.set_title(
        f"{law_words(controller)}: balanced states by {LIMIT_KEYS[key]}\n{cut.describe()}, "
        f"{model_text(reference)}",
        fontsize=10,
    )
    title = LIMIT_KEYS[key] + (f"\n{legend_title(window)}" if window.windowed else "")
    ax.legend(handles=handles, fontsize=8, loc="best", title=title, title_fontsize=8)

    fractions = [kept_fraction(r, controller) for r in results]
    limited = [(v, f) for v, f in zip(values, fractions) if v is not None]
    limited.sort()
    if limited:
        curve.plot(*zip(*limited), "o-", color="tab:blue", label="with the limit")
    for v, f in zip(values, fractions):
        if v is None:
            curve.axhline(f, color="0.4", linestyle="--", label=f"no limit: {f:.3f}")
    curve.set_xlabel(LIMIT_KEYS[key])
    curve.set_ylabel("balanced fraction of the closed-form region [-]")
    curve.set_ylim(0, 1.05)
    curve.grid(True, linewidth=0.4, alpha=0.6)
    curve.legend(fontsize=8)
    states = results[0].grid.size
    curve.set_title(f"share of the closed form kept, whole grid ({states} states)", fontsize=10)
    return save_figure(fig, output)
