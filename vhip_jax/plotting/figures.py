"""Figures: region-of-attraction slices of a result file and simulated trajectories.

- :func:`plot_fig6`: the ``(x0, xd0)`` plane at ``zd0 = 0``, ``z0 = zf`` (the paper's Fig 6).
- :func:`plot_fig5`: the 3D slice at ``zd0 = 0`` with axes ``x0, xd0, z0`` (Fig 5).
- :func:`plot_slice`: any 2D slice of a 4D result, outcome codes as categories.
- :func:`plot_trajectories`: ``xd``, ``z`` and the normalized leg force against ``x``
  (Figs 3 and 4).

Every function writes a ``.png`` or ``.pdf`` file with the non-interactive Agg backend.
Simulated maps are drawn as they are stored; the closed forms only appear beside them.
"""

import dataclasses
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import BoundaryNorm, ListedColormap  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from vhip_jax.closed_forms import RATIO_THRESHOLDS  # noqa: E402
from vhip_jax.comparison import closed_form_name
from vhip_jax.controllers import get_controller  # noqa: E402
from vhip_jax.errors import ResultFileError, UsageError  # noqa: E402
from vhip_jax.grid import AXIS_NAMES, AXIS_UNITS  # noqa: E402
from vhip_jax.outcomes import Outcome  # noqa: E402

FIGURES = ("fig6", "fig5", "slice")
OUTPUT_SUFFIXES = (".png", ".pdf")
DPI = 150

AXIS_SYMBOLS = {"x0": r"$x_0$", "z0": r"$z_0$", "xd0": r"$\dot x_0$", "zd0": r"$\dot z_0$"}

#: Fill colour of each controller's simulated region.
CONTROLLER_COLORS = {"clipped": "#9ecae1", "orbital_energy": "#fd8d3c", "lip": "tab:green"}
#: Marker colour of each controller's simulated states (3D figure).
MARKER_COLORS = {"clipped": "tab:blue", "orbital_energy": "tab:orange", "lip": "tab:green"}
#: Line style of each closed-form boundary: (colour, line style, legend label).
CLOSED_FORM_STYLES = {
    "necessary_7": ("navy", "-", "clipped, closed form (5), (7): $z_{crit} > 0$"),
    "orbital_energy_25": ("darkred", "--", "orbital energy, closed form (25)"),
}
#: Colour of each outcome code; -1 marks states a sweep has not computed yet.
OUTCOME_COLORS = {
    -1: "white",
    Outcome.BALANCED: "tab:green",
    Outcome.PULLED: "tab:red",
    Outcome.DIVERGED: "tab:orange",
    Outcome.PASSED_FOOT: "tab:purple",
    Outcome.FELL: "tab:brown",
    Outcome.SINGULAR: "black",
    Outcome.TIMEOUT: "tab:gray",
    Outcome.SOLVER_FAILED: "tab:pink",
}
NOT_COMPUTED = "NOT_COMPUTED"
#: Number of z0 sections of the simulated region drawn on the 3D figure.
FIG5_LAYERS = 5
#: Opacity of a filled simulated region.
FILL_ALPHA = 0.55


# --------------------------------------------------------------------------------------
# Arguments


def check_output_path(path) -> Path:
    """The output path, refused unless it ends in ``.png`` or ``.pdf``."""
    path = Path(path)
    if path.suffix.lower() not in OUTPUT_SUFFIXES:
        raise UsageError(
            f"output {str(path)!r} must end in {' or '.join(OUTPUT_SUFFIXES)}"
        )
    return path


def parse_fix(items) -> dict:
    """``["z0=1.0", "zd0=0"]`` -> ``{"z0": 1.0, "zd0": 0.0}`` [m, m/s]."""
    fixed = {}
    for item in items or ():
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name or not text.strip():
            raise UsageError(f"--fix {item!r}: expected AXIS=VALUE, e.g. --fix z0=1.0")
        if name not in AXIS_NAMES:
            known = ", ".join(AXIS_NAMES)
            raise UsageError(f"--fix {item!r}: unknown axis {name!r}; axes: {known}")
        try:
            value = float(text)
        except ValueError:
            raise UsageError(f"--fix {item!r}: {text.strip()!r} is not a number") from None
        if not math.isfinite(value):
            raise UsageError(f"--fix {item!r}: the value must be finite")
        if name in fixed:
            raise UsageError(f"--fix {name} given twice")
        fixed[name] = value
    return fixed


def parse_axes(text: str) -> tuple:
    """``"x0,xd0"`` -> ``("x0", "xd0")``: the horizontal and vertical axes of a slice."""
    names = tuple(n.strip() for n in text.split(","))
    if len(names) != 2 or len(set(names)) != 2 or not set(names) <= set(AXIS_NAMES):
        raise UsageError(
            f"--axes {text!r}: expected two different axes out of {', '.join(AXIS_NAMES)}, "
            "e.g. --axes x0,xd0"
        )
    return names


def parse_state(text: str) -> tuple:
    """``"-0.3,1,0.8,0"`` -> ``(x0, z0, xd0, zd0)`` [m, m, m/s, m/s]."""
    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 4 or not all(math.isfinite(v) for v in values):
        raise UsageError(
            f"--state {text!r}: expected four finite numbers x0,z0,xd0,zd0, e.g. -0.3,1,0.8,0"
        )
    return values


# --------------------------------------------------------------------------------------
# Slices of a result


@dataclasses.dataclass(frozen=True)
class Slice:
    """Where a figure cuts the 4D grid.

    Attributes:
        axes: the axes that vary on the figure, in plotting order.
        indices: grid index of every other axis.
        values: the grid value [m or m/s] at each of those indices.
    """

    axes: tuple
    indices: dict
    values: dict

    def take(self, array: np.ndarray) -> np.ndarray:
        """The part of a 4D ``(x0, z0, xd0, zd0)`` array on this slice, axes in order."""
        index = tuple(self.indices.get(name, slice(None)) for name in AXIS_NAMES)
        kept = [name for name in AXIS_NAMES if name not in self.indices]
        return np.transpose(array[index], [kept.index(name) for name in self.axes])

    def describe(self) -> str:
        """E.g. ``"z0 = 1 m, zd0 = 0 m/s"``."""
        return ", ".join(
            f"{AXIS_SYMBOLS[n]} = {self.values[n]:.4g} {AXIS_UNITS[n]}"
            for n in AXIS_NAMES
            if n in self.values
        )


def nearest_index(axis: np.ndarray, name: str, value: float) -> int:
    """Index of the grid value of ``axis`` nearest ``value``; refused outside the grid."""
    spacing = np.max(np.diff(axis)) if len(axis) > 1 else 0.0
    tolerance = 0.5 * spacing + 1e-9 * max(1.0, abs(value))
    if value < axis[0] - tolerance or value > axis[-1] + tolerance:
        span = f"{axis[0]:g}" if len(axis) == 1 else f"[{axis[0]:g}, {axis[-1]:g}]"
        raise ResultFileError(
            f"{name} = {value:g} {AXIS_UNITS[name]} is outside the result's {name} grid {span}"
        )
    return int(np.argmin(np.abs(axis - value)))


def resolve_slice(result, axes, fixed: dict, defaults: dict) -> Slice:
    """The slice with ``axes`` varying and every other axis at its nearest grid value.

    Args:
        result: a :class:`vhip_jax.results_file.SweepResult`.
        axes: names of the axes that vary (each needs at least two grid values).
        fixed: requested values of other axes (from ``--fix``).
        defaults: values used for axes not in ``fixed``; an axis in neither must have a
            single grid value.
    """
    grid_axes = result.grid.axes
    for name in axes:
        if len(grid_axes[name]) < 2:
            raise ResultFileError(
                f"{str(result.path)!r} has a single {name} value ({grid_axes[name][0]:g} "
                f"{AXIS_UNITS[name]}): this figure needs {name} to vary"
            )
    for name in fixed:
        if name in axes:
            raise UsageError(f"--fix {name}: {name} is an axis of this figure, it cannot be fixed")
    indices, values = {}, {}
    for name in AXIS_NAMES:
        if name in axes:
            continue
        axis = grid_axes[name]
        wanted = fixed.get(name, defaults.get(name))
        if wanted is None and len(axis) > 1:
            raise UsageError(
                f"{name} has {len(axis)} values in {str(result.path)!r}: "
                f"choose one with --fix {name}=VALUE"
            )
        index = 0 if wanted is None else nearest_index(axis, name, wanted)
        indices[name], values[name] = index, float(axis[index])
    return Slice(tuple(axes), indices, values)


def simulated_controllers(result, requested=None) -> list:
    """Names of the requested controllers (default: all), each checked to be in ``result``."""
    present = list(result.controllers)
    if requested is None:
        return present
    names = [requested] if isinstance(requested, str) else list(requested)
    for name in names:
        if name not in result.controllers:
            raise ResultFileError(
                f"controller {name!r} is not in {str(result.path)!r}; "
                f"it holds: {', '.join(present) or 'none'}"
            )
    return names


def default_controller(result, preferred: str = "clipped") -> str:
    """``preferred`` if the result holds it, else its first controller."""
    if preferred in result.controllers:
        return preferred
    if not result.controllers:
        raise ResultFileError(f"{str(result.path)!r} holds no controller")
    return next(iter(result.controllers))


def paired_closed_form(result, controller_name: str):
    """Name of the closed-form region the controller's simulated map is compared with, or
    None (none exists, or it does not apply because pulling was allowed)."""
    return closed_form_name(controller_name, bool(result.attrs.get("allow_pulling", False)))


def model_text(result) -> str:
    """``"g = 9.8 m/s², zf = 1 m"`` from the result's attributes."""
    g, z_final = float(result.attrs["g"]), float(result.attrs["z_final"])
    return f"$g$ = {g:g} m/s$^2$, $z_f$ = {z_final:g} m"


def axis_label(name: str) -> str:
    """E.g. ``"$x_0$ [m]"``."""
    return f"{AXIS_SYMBOLS[name]} [{AXIS_UNITS[name]}]"


# --------------------------------------------------------------------------------------
# Drawing helpers


def save_figure(fig, output) -> Path:
    """Write ``fig`` to ``output`` (``.png`` or ``.pdf``, parent folders created) and close it."""
    output = check_output_path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(output, dpi=DPI)
    plt.close(fig)
    return output


def draw_cells(ax, x, y, mask, color, alpha=0.35):
    """Fill the grid cells where ``mask`` (shape ``(len(x), len(y))``) is true."""
    values = np.where(mask, 1.0, np.nan).T
    ax.pcolormesh(
        x, y, values, shading="nearest", cmap=ListedColormap([color]), vmin=0, vmax=1,
        alpha=alpha, linewidth=0, rasterized=True,
    )


def draw_boundary(ax, x, y, mask, color, linestyle) -> bool:
    """Contour of a boolean region on the grid; returns False when it has no boundary."""
    values = np.asarray(mask, float).T
    if values.min() == values.max():
        return False
    ax.contour(x, y, values, levels=[0.5], colors=[color], linestyles=[linestyle], linewidths=1.6)
    return True


def draw_disagreement(ax, x, y, simulated, closed_form, color):
    """``x`` markers where the simulated and closed-form regions differ; returns the count."""
    i, j = np.nonzero(np.asarray(simulated, bool) != np.asarray(closed_form, bool))
    if len(i):
        ax.plot(x[i], y[j], "x", color=color, markersize=6, markeredgewidth=1.5, zorder=5)
    return len(i)


def draw_capture_point_line(ax, x, z0, g):
    """(15) the LIP line ``x0 + sqrt(z0 / g) xd0 = 0`` in the ``(x0, xd0)`` plane."""
    ax.plot(x, -x * math.sqrt(g / z0), color="black", linestyle=":", linewidth=1.6)


def states_text(count: int) -> str:
    """``"1 state"``, ``"12 states"``."""
    return f"{count} state" if count == 1 else f"{count} states"


def completeness_note(result) -> str:
    """A title suffix for a result file whose sweep did not finish."""
    return "" if result.complete else " (INCOMPLETE sweep)"


# --------------------------------------------------------------------------------------
# Fig 6


def plot_fig6(result, output, *, controllers=None, fixed=None) -> Path:
    """The ``(x0, xd0)`` plane at ``zd0 = 0``, ``z0 = zf`` (nearest grid values), like Fig 6.

    Simulated regions are filled cells (a controller without a closed form, the LIP, as
    dots: it balances only on a line), closed forms are outlines, and ``x`` markers show
    the states where a simulated map and its closed form disagree.
    """
    names = simulated_controllers(result, controllers)
    g, z_final = float(result.attrs["g"]), float(result.attrs["z_final"])
    cut = resolve_slice(result, ("x0", "xd0"), fixed or {}, {"z0": z_final, "zd0": 0.0})
    x, y = result.grid.axes["x0"], result.grid.axes["xd0"]
    fig, ax = plt.subplots(figsize=(7.5, 6.2), layout="constrained")
    handles = []
    by_size = sorted(names, key=lambda n: -int(result.controllers[n]["balanced"].sum()))
    for name in by_size:  # largest region first, so that nested ones stay visible
        handles += _draw_simulated(ax, x, y, cut, result, name)
    for region, (color, style, label) in CLOSED_FORM_STYLES.items():
        if draw_boundary(ax, x, y, cut.take(result.closed_form[region]), color, style):
            handles.append(Line2D([], [], color=color, linestyle=style, linewidth=1.6, label=label))
    draw_capture_point_line(ax, x, cut.values["z0"], g)
    handles.append(
        Line2D([], [], color="black", linestyle=":", linewidth=1.6,
               label=r"LIP line (15): $x_0 + \sqrt{z_0/g}\,\dot x_0 = 0$")
    )
    handles += _draw_all_disagreements(ax, x, y, cut, result, names)
    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(y[0], y[-1])
    ax.axhline(0, color="0.6", linewidth=0.6, zorder=0)
    ax.axvline(0, color="0.6", linewidth=0.6, zorder=0)
    ax.set_xlabel(axis_label("x0"))
    ax.set_ylabel(axis_label("xd0"))
    ax.set_title(
        f"States from which balance is achieved: {cut.describe()}\n{model_text(result)}"
        + completeness_note(result)
    )
    fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=8)
    return save_figure(fig, output)


def _draw_simulated(ax, x, y, cut, result, name) -> list:
    """One controller's simulated balanced states; returns its legend handles."""
    balanced = cut.take(result.controllers[name]["balanced"]).astype(bool)
    color = CONTROLLER_COLORS.get(name, "tab:olive")
    label = f"{name}, simulated: balanced ({states_text(int(balanced.sum()))})"
    if get_controller(name).closed_form is None:
        i, j = np.nonzero(balanced)
        ax.plot(x[i], y[j], "o", color=color, markersize=4, zorder=4)
        return [Line2D([], [], color=color, marker="o", linestyle="", label=label)]
    draw_cells(ax, x, y, balanced, color, alpha=FILL_ALPHA)
    return [Patch(facecolor=color, alpha=FILL_ALPHA, label=label)]


def _draw_all_disagreements(ax, x, y, cut, result, names) -> list:
    """``x`` markers for every controller paired with a closed form; legend handles."""
    handles = []
    for name in names:
        region = paired_closed_form(result, name)
        if region is None:
            continue
        color = CLOSED_FORM_STYLES[region][0]
        count = draw_disagreement(
            ax, x, y, cut.take(result.controllers[name]["balanced"]),
            cut.take(result.closed_form[region]), color,
        )
        handles.append(
            Line2D([], [], color=color, marker="x", linestyle="", markeredgewidth=1.5,
                   label=f"{name} vs {region} disagree: {states_text(count)}")
        )
    return handles


# --------------------------------------------------------------------------------------
# Fig 5


def plot_fig5(result, output, *, controller=None, fixed=None) -> Path:
    """3D slice at ``zd0 = 0`` (nearest grid value), axes ``x0, xd0, z0``, like Fig 5.

    The controller's simulated balanced states are drawn as filled horizontal sections at
    a few ``z0`` grid values; the closed-form boundary ``xd0 = a0*(z0) x0`` (both nappes
    of the cone, within the plotted box) is a translucent surface, and red ``x`` markers
    show every grid state where simulation and closed form disagree.
    """
    name = simulated_controllers(result, controller or default_controller(result))[0]
    cut = resolve_slice(result, ("x0", "xd0", "z0"), fixed or {}, {"zd0": 0.0})
    axes = result.grid.axes
    balanced = cut.take(result.controllers[name]["balanced"]).astype(bool)
    fig = plt.figure(figsize=(8.5, 7.5), layout="constrained")
    ax = fig.add_subplot(projection="3d", computed_zorder=False)
    color = MARKER_COLORS.get(name, "tab:olive")
    handles = _draw_simulated_layers(ax, axes, balanced, name, color)
    region = paired_closed_form(result, name)
    if region is not None:
        handles += _draw_closed_form_surface(ax, result, cut, region)
        count = _draw_disagreement_3d(ax, result, cut, name, region)
        handles.append(
            Line2D([], [], color="red", marker="x", linestyle="", markeredgewidth=1.5,
                   label=f"{name} vs {region} disagree: {states_text(count)}")
        )
    ax.set_xlim(axes["x0"][0], axes["x0"][-1])
    ax.set_ylim(axes["xd0"][0], axes["xd0"][-1])
    ax.set_zlim(axes["z0"][0], axes["z0"][-1])
    ax.set_xlabel(axis_label("x0"))
    ax.set_ylabel(axis_label("xd0"))
    ax.set_zlabel(axis_label("z0"))
    ax.view_init(elev=28, azim=-58)
    ax.set_title(
        f"{name}: states from which balance is achieved, {cut.describe()}\n"
        f"{model_text(result)}"
        + completeness_note(result),
        fontsize=10,
    )
    fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=8)
    return save_figure(fig, output)


def _draw_simulated_layers(ax, axes, balanced, name, color, num_layers=FIG5_LAYERS) -> list:
    """The simulated balanced states of a few ``z0`` grid values as filled horizontal
    sections (each a Fig 6 style slice at its height)."""
    x0, xd0, z0 = axes["x0"], axes["xd0"], axes["z0"]
    layers = np.unique(np.linspace(0, len(z0) - 1, num_layers).round().astype(int))
    x_mesh, xd_mesh = np.meshgrid(x0, xd0, indexing="ij")
    for k in layers:
        section = balanced[:, :, k].astype(float)
        if section.max() == 0:
            continue
        ax.contourf(x_mesh, xd_mesh, section, levels=[0.5, 1.5], zdir="z", offset=z0[k],
                    colors=[color], alpha=0.45, zorder=2)
        ax.contour(x_mesh, xd_mesh, section, levels=[0.5], zdir="z", offset=z0[k],
                   colors=[color], linewidths=0.8, zorder=2)
    heights = ", ".join(f"{z0[k]:.3g}" for k in layers)
    label = f"{name}, simulated: balanced at $z_0$ = {heights} m"
    return [Patch(facecolor=color, alpha=0.45, label=label)]


def _draw_closed_form_surface(ax, result, cut, region) -> list:
    """Wireframe of the closed-form boundary ``xd0 = a0*(z0, zd0) x0`` inside the box."""
    axes, g, z_final = result.grid.axes, float(result.attrs["g"]), float(result.attrs["z_final"])
    z0 = axes["z0"][axes["z0"] > 0]
    ratio = RATIO_THRESHOLDS[region](z0, cut.values["zd0"], g, z_final)  # [1/s], < 0
    color = CLOSED_FORM_STYLES[region][0]
    for side, x_edge in ((-1, axes["x0"][0]), (1, axes["x0"][-1])):
        if side * x_edge <= 0:
            continue
        xd_edge = axes["xd0"][-1] if side < 0 else axes["xd0"][0]
        reach = np.minimum(abs(x_edge), abs(xd_edge / ratio))  # largest |x0| inside the box
        x = side * np.linspace(0.0, 1.0, 15)[:, None] * reach[None, :]
        ax.plot_surface(x, ratio[None, :] * x, np.broadcast_to(z0, x.shape), color=color,
                        alpha=0.25, linewidth=0, shade=False, zorder=1)
        ax.plot_wireframe(x, ratio[None, :] * x, np.broadcast_to(z0, x.shape), color=color,
                          linewidth=0.5, rstride=2, cstride=2, zorder=1)
    label = f"boundary of {CLOSED_FORM_STYLES[region][2]}"
    return [Patch(facecolor=color, alpha=0.35, edgecolor=color, label=label)]


def _draw_disagreement_3d(ax, result, cut, name, region) -> int:
    """Red ``x`` markers where the simulated map and the closed form disagree."""
    simulated = cut.take(result.controllers[name]["balanced"]).astype(bool)
    closed = cut.take(result.closed_form[region]).astype(bool)
    i, j, k = np.nonzero(simulated != closed)
    if len(i):
        axes = result.grid.axes
        ax.scatter(axes["x0"][i], axes["xd0"][j], axes["z0"][k], marker="x", color="red", s=20,
                   zorder=3)
    return len(i)


# --------------------------------------------------------------------------------------
# Any 2D slice


def plot_slice(result, output, *, controller=None, axes=("x0", "xd0"), fixed=None) -> Path:
    """A 2D slice of the outcome codes of one controller, with its closed-form boundary.

    Axes not in ``axes`` sit at their nearest grid value to ``fixed`` (default ``z0 = zf``
    and ``zd0 = 0``; others must be fixed unless they have a single value).
    """
    name = simulated_controllers(result, controller or default_controller(result))[0]
    defaults = {"z0": float(result.attrs["z_final"]), "zd0": 0.0}
    cut = resolve_slice(result, tuple(axes), fixed or {}, defaults)
    x, y = (result.grid.axes[n] for n in cut.axes)
    codes = cut.take(result.controllers[name]["outcome"]).astype(int)
    fig, ax = plt.subplots(figsize=(7.5, 6.2), layout="constrained")
    categories = list(OUTCOME_COLORS)
    cmap = ListedColormap([OUTCOME_COLORS[c] for c in categories])
    norm = BoundaryNorm(np.arange(min(categories) - 0.5, max(categories) + 1.5), cmap.N)
    ax.pcolormesh(x, y, codes.T, shading="nearest", cmap=cmap, norm=norm, rasterized=True)
    handles = _outcome_handles(codes)
    region = paired_closed_form(result, name)
    if region is not None:
        color, style, label = CLOSED_FORM_STYLES[region]
        if draw_boundary(ax, x, y, cut.take(result.closed_form[region]), "white", "-"):
            draw_boundary(ax, x, y, cut.take(result.closed_form[region]), color, style)
            handles.append(Line2D([], [], color=color, linestyle=style, linewidth=1.6, label=label))
    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(y[0], y[-1])
    ax.set_xlabel(axis_label(cut.axes[0]))
    ax.set_ylabel(axis_label(cut.axes[1]))
    ax.set_title(
        f"{name}: simulated outcome, {cut.describe()}\n{model_text(result)}"
        + completeness_note(result)
    )
    ax.legend(handles=handles, loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    return save_figure(fig, output)


def _outcome_handles(codes: np.ndarray) -> list:
    """Legend patches for the outcome codes present in ``codes``, with their counts."""
    handles = []
    for code, color in OUTCOME_COLORS.items():
        count = int(np.sum(codes == code))
        if count:
            label = NOT_COMPUTED if code == -1 else Outcome(code).name
            handles.append(Patch(facecolor=color, edgecolor="0.5", label=f"{label} ({count})"))
    return handles


def plot_result(path, figure: str, output, *, controller=None, fix=(), axes=None) -> Path:
    """Read the result file ``path`` and draw ``figure`` (one of ``FIGURES``) to ``output``."""
    from vhip_jax.results_file import read_result_file

    if figure not in FIGURES:
        raise UsageError(f"unknown figure {figure!r}; figures: {', '.join(FIGURES)}")
    output = check_output_path(output)
    fixed = parse_fix(fix)
    plot_axes = parse_axes(axes) if axes else None
    if plot_axes is not None and figure != "slice":
        raise UsageError(f"--axes applies to --figure slice only, not {figure}")
    result = read_result_file(path)
    if figure == "fig6":
        return plot_fig6(result, output, controllers=controller, fixed=fixed)
    if figure == "fig5":
        return plot_fig5(result, output, controller=controller, fixed=fixed)
    plot_axes = plot_axes or ("x0", "xd0")
    return plot_slice(result, output, controller=controller, axes=plot_axes, fixed=fixed)


# --------------------------------------------------------------------------------------
# Trajectories (Figs 3 and 4)


@dataclasses.dataclass(frozen=True)
class TrajectoryRun:
    """One simulated trajectory and what it was simulated from.

    Attributes:
        controller: controller name.
        initial_state: ``(x0, z0, xd0, zd0)`` [m, m, m/s, m/s].
        trajectory: the :class:`vhip_jax.simulation.Trajectory`.
    """

    controller: str
    initial_state: tuple
    trajectory: object

    @property
    def label(self) -> str:
        """E.g. ``"orbital_energy from (-0.3, 1, 0.8, 0): BALANCED"``."""
        state = ", ".join(f"{v:g}" for v in self.initial_state)
        symbols = r"$(x_0, z_0, \dot x_0, \dot z_0)$"
        return f"{self.controller} from {symbols} = ({state}): {self.trajectory.outcome.name}"


def simulate_runs(states, controllers, g, z_final, allow_pulling) -> list:
    """Simulate every combination of ``states`` and ``controllers``."""
    from vhip_jax.simulation import simulate_trajectory

    for name in controllers:
        try:
            get_controller(name)
        except KeyError as error:
            raise UsageError(error.args[0]) from None
    runs = []
    for name in controllers:
        for state in states:
            trajectory = simulate_trajectory(
                state, g, z_final, controller_name=name, allow_pulling=allow_pulling
            )
            runs.append(TrajectoryRun(name, tuple(state), trajectory))
    return runs


def plot_trajectories(
    states, controllers, output, *, g=9.8, z_final=1.0, allow_pulling=False
) -> Path:
    """One row per (state, controller): ``xd`` vs ``x``, ``z`` vs ``x`` and the normalized
    leg force ``u |q| / g`` vs ``x``, like Figs 3 and 4; each row's title gives the outcome.

    Args:
        states: initial states ``(x0, z0, xd0, zd0)`` [m, m, m/s, m/s].
        controllers: controller names.
        output: ``.png`` or ``.pdf`` file.
        g: gravitational acceleration [m/s^2].
        z_final: desired final height [m].
        allow_pulling: apply ``u < 0`` as if pulling on the ground were possible.
    """
    output = check_output_path(output)
    runs = simulate_runs(states, controllers, g, z_final, allow_pulling)
    fig, rows = plt.subplots(
        len(runs), 3, figsize=(12, 3.0 * len(runs) + 0.6), layout="constrained", squeeze=False
    )
    for row, run in zip(rows, runs):
        _draw_trajectory_row(row, run, g, z_final)
    pulling = ", pulling allowed (u < 0 applied)" if allow_pulling else ""
    fig.suptitle(f"Simulated trajectories: $g$ = {g:g} m/s$^2$, $z_f$ = {z_final:g} m{pulling}")
    return save_figure(fig, output)


def densify(t, state, leg_force, per_step: int = 8):
    """Points between the accepted steps: cubic Hermite in time for ``x`` and ``z`` (with
    ``xd`` and ``zd`` as slopes; exact on a ballistic phase, a parabola), linear for the
    velocities [m/s] and the normalized leg force [-].

    Returns ``(state, leg_force)`` with ``per_step`` points per step.
    """
    t, state, leg_force = (np.asarray(v, float) for v in (t, state, leg_force))
    if len(t) < 2:
        return state, leg_force
    h = np.diff(t)[:, None]
    s = np.linspace(0.0, 1.0, per_step, endpoint=False)[None, :]
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2

    def hermite(p, v):
        start = h00 * p[:-1, None] + h10 * h * v[:-1, None]
        return start + h01 * p[1:, None] + h11 * h * v[1:, None]

    def linear(v):
        return (1 - s) * v[:-1, None] + s * v[1:, None]

    columns = [hermite(state[:, 0], state[:, 2]), hermite(state[:, 1], state[:, 3])]
    columns += [linear(state[:, 2]), linear(state[:, 3])]
    dense = np.stack([c.ravel() for c in columns], axis=1)
    return np.vstack([dense, state[-1:]]), np.append(linear(leg_force).ravel(), leg_force[-1])


def _draw_trajectory_row(row, run: TrajectoryRun, g, z_final):
    """The three panels of one trajectory."""
    trajectory = run.trajectory
    state, force = densify(trajectory.t, trajectory.state, trajectory.leg_force)
    x, z, xd = state[:, 0], state[:, 1], state[:, 2]
    color = MARKER_COLORS.get(run.controller, "tab:olive")
    ax_xd, ax_z, ax_force = row
    ax_xd.plot(x, xd, color=color, label=f"outcome: {trajectory.outcome.name}")
    ax_z.plot(x, z, color=color)
    ax_force.plot(x, force, color=color)
    for ax in row:
        ax.plot(x[:1], (xd if ax is ax_xd else z if ax is ax_z else force)[:1], "o", color=color)
        ax.set_xlabel(r"$x$ [m]")
        ax.grid(True, linewidth=0.4, alpha=0.6)
    span = np.array([min(x.min(), 0.0), max(x.max(), 0.0)])
    pad = 0.03 * max(span[1] - span[0], 1e-3)
    for ax in row:
        ax.set_xlim(span[0] - pad, span[1] + pad)
    ax_xd.plot(span, -span * math.sqrt(g / z_final), "k:", linewidth=1.2,
               label=r"$x + \sqrt{z_f/g}\,\dot x = 0$")
    ax_z.axhline(z_final, color="0.4", linestyle="--", linewidth=1.0, label=r"$z_f$")
    ax_force.axhline(0.0, color="0.4", linestyle="--", linewidth=1.0, label="no pulling below")
    if force.min() < 0:
        ax_force.fill_between(span, min(force.min(), 0) * 1.05, 0, color="tab:red", alpha=0.1)
    ax_xd.set_ylabel(r"$\dot x$ [m/s]")
    ax_z.set_ylabel(r"$z$ [m]")
    ax_force.set_ylabel(r"normalized leg force $u\,\|q\|/g$ [-]")
    ax_xd.legend(fontsize=8, loc="best")
    ax_z.legend(fontsize=8, loc="best")
    ax_z.set_title(run.label, fontsize=10)
