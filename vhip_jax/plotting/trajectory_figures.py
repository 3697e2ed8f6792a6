"""Figures of simulated trajectories: ``xd``, ``z`` and the leg force against ``x``
(the paper's Figs 3 and 4)."""

import math
from pathlib import Path

import numpy as np

from vhip_jax.core.control_timing import ControlTiming
from vhip_jax.core.defaults import G, Z_FINAL
from vhip_jax.plotting.style import LINE_COLORS, check_output_path, cycled, save_figure
from vhip_jax.plotting.view import DEFAULT_VIEW


def run_label(run) -> str:
    """E.g. ``"orbital_energy from (-0.3, 1, 0.8, 0): BALANCED"``."""
    state = ", ".join(f"{v:g}" for v in run.initial_state)
    symbols = r"$(x_0, z_0, \dot x_0, \dot z_0)$"
    return f"{run.controller} from {symbols} = ({state}): {run.trajectory.outcome.name}"


def plot_trajectories(
    runs,
    output,
    *,
    g: float = G,
    z_final: float = Z_FINAL,
    allow_pulling: bool = False,
    control: ControlTiming = ControlTiming(),
) -> Path:
    """One row per run: ``xd`` vs ``x``, ``z`` vs ``x`` and the normalized leg force
    ``u |q| / g`` vs ``x``, like Figs 3 and 4; each row's title gives the outcome.

    Args:
        runs: :class:`vhip_jax.solve.trajectory.TrajectoryRun` (``simulate_runs``).
        output: ``.png`` or ``.pdf`` file.
        g: gravitational acceleration they were simulated with [m/s^2].
        z_final: desired final height [m].
        allow_pulling: whether ``u < 0`` was applied (said in the title).
        control: the law's control rate and delay (said in the title when sampled).
    """
    output = check_output_path(output)
    names = list(dict.fromkeys(run.controller for run in runs))
    fig = DEFAULT_VIEW.figure((12, 3.0 * len(runs) + 0.6))
    rows = fig.subplots(len(runs), 3, squeeze=False)
    for row, run in zip(rows, runs):
        _draw_trajectory_row(row, run, g, z_final, cycled(LINE_COLORS, names.index(run.controller)))
    pulling = ", pulling allowed (u < 0 applied)" if allow_pulling else ""
    sampled = "" if control.continuous else f"\nlaw {control.describe()}"
    fig.suptitle(
        f"Simulated trajectories: $g$ = {g:g} m/s$^2$, $z_f$ = {z_final:g} m{pulling}{sampled}"
    )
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


def _draw_trajectory_row(row, run, g, z_final, color):
    """The three panels of one trajectory."""
    trajectory = run.trajectory
    state, force = densify(trajectory.t, trajectory.state, trajectory.leg_force)
    x, z, xd = state[:, 0], state[:, 1], state[:, 2]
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
    ax_xd.plot(
        span,
        -span * math.sqrt(g / z_final),
        "k:",
        linewidth=1.2,
        label=r"$x + \sqrt{z_f/g}\,\dot x = 0$",
    )
    ax_z.axhline(z_final, color="0.4", linestyle="--", linewidth=1.0, label=r"$z_f$")
    ax_force.axhline(0.0, color="0.4", linestyle="--", linewidth=1.0, label="no pulling below")
    if force.min() < 0:
        ax_force.fill_between(span, min(force.min(), 0) * 1.05, 0, color="tab:red", alpha=0.1)
    ax_xd.set_ylabel(r"$\dot x$ [m/s]")
    ax_z.set_ylabel(r"$z$ [m]")
    ax_force.set_ylabel(r"normalized leg force $u\,\|q\|/g$ [-]")
    ax_xd.legend(fontsize=8, loc="best")
    ax_z.legend(fontsize=8, loc="best")
    ax_z.set_title(run_label(run), fontsize=10)
