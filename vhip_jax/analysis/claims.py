"""The paper's quantitative claims: paper value, closed-form value, simulated value.

Every "simulated" number comes from simulating the dynamics (bisection on outcomes or
direct trajectories); the closed forms are computed beside them for comparison.
"""

import math

import numpy as np

from vhip_jax import closed_forms
from vhip_jax.analysis.thresholds import empirical_ratio_threshold
from vhip_jax.core.defaults import G, Z_FINAL
from vhip_jax.core.outcomes import Outcome
from vhip_jax.solve.dispatch import simulate_states
from vhip_jax.solve.settings import TRAJECTORY_SETTINGS, SolverSettings
from vhip_jax.solve.trajectory import simulate_trajectory

X0_COP = -0.4  # [m] where the paper states its CoP equivalents
SLOPE_RAYS_X0 = (-0.4, -0.25, -0.1, 0.1, 0.25, 0.4)  # [m] rays used to measure the slopes


def _claim(name, paper, closed_form, simulated, unit="", note=""):
    agree = None
    if simulated is not None and closed_form is not None and isinstance(simulated, float):
        agree = abs(simulated - closed_form) <= 1e-3 * max(abs(closed_form), 1e-12)
    return {
        "claim": name,
        "paper": paper,
        "closed_form": closed_form,
        "simulated": simulated,
        "unit": unit,
        "simulated_matches_closed_form": agree,
        "note": note,
    }


def slope_claims(settings: SolverSettings = TRAJECTORY_SETTINGS) -> list[dict]:
    """(26), (27), the 6 % and 39 % figures and the 2.3 cm / 11.7 cm CoP equivalents."""
    x0 = np.array(SLOPE_RAYS_X0)
    omega = math.sqrt(G / Z_FINAL)
    measured = {}
    for controller in ("orbital_energy", "clipped"):
        rays = empirical_ratio_threshold(
            controller, x0, Z_FINAL, 0.0, G, Z_FINAL, settings=settings
        )
        if not rays.bracket_ok.all():
            raise RuntimeError(f"{controller}: bisection bracket failed on some ray")
        slopes = rays.ratio / omega
        measured[controller] = (float(np.mean(slopes)), float(np.ptp(slopes)))
    oe, oe_spread = measured["orbital_energy"]
    cl, cl_spread = measured["clipped"]
    s26, s27 = closed_forms.SLOPE_ORBITAL_ENERGY_26, closed_forms.SLOPE_NECESSARY_27
    rays_note = f"mean over rays x0 = {', '.join(map(str, SLOPE_RAYS_X0))} m; spread "
    return [
        _claim(
            "(26) slope a0*/sqrt(g/z0), orbital energy controller, z0 = zf, zd0 = 0",
            -0.94,
            s26,
            oe,
            "-",
            rays_note + f"{oe_spread:.1e}",
        ),
        _claim(
            "(26) velocity deficit vs LIP, 1 - abs(slope)",
            6.0,
            100 * (1 + s26),
            100 * (1 + oe),
            "%",
        ),
        _claim(
            "(27) slope a0*/sqrt(g/z0), clipped controller = necessary condition (7)",
            -0.71,
            s27,
            cl,
            "-",
            rays_note + f"{cl_spread:.1e}",
        ),
        _claim(
            "(27) velocity deficit vs LIP, 1 - abs(slope)",
            39.0,
            100 * (1 + s27),
            100 * (1 + cl),
            "%",
            "the paper's 39 % does not follow from (27): 1 - 1/sqrt(2) = 29.3 % "
            "(and 1/(1/sqrt(2)) - 1 = 41.4 %); both closed form and simulation give 29.3 %",
        ),
        _claim(
            "CoP shift equivalent at x0 = -0.4 m, orbital energy controller",
            2.3,
            100 * closed_forms.cop_shift_equivalent(X0_COP, s26),
            100 * closed_forms.cop_shift_equivalent(X0_COP, oe),
            "cm",
        ),
        _claim(
            "CoP shift equivalent at x0 = -0.4 m, clipped controller",
            11.7,
            100 * closed_forms.cop_shift_equivalent(X0_COP, s27),
            100 * closed_forms.cop_shift_equivalent(X0_COP, cl),
            "cm",
        ),
    ]


def figure_case_claims(settings: SolverSettings = TRAJECTORY_SETTINGS) -> list[dict]:
    """Fig 3 (orbital energy from xd0 = 1.0, 0.9, 0.8) and Fig 4 (clipped from 0.8)."""
    claims = []
    cases = [
        ("Fig 3: orbital energy, xd0 = 1.0", "orbital_energy", 1.0, False, "BALANCED"),
        ("Fig 3: orbital energy, xd0 = 0.9", "orbital_energy", 0.9, False, "BALANCED"),
        ("Fig 3: orbital energy, xd0 = 0.8, unilateral", "orbital_energy", 0.8, False, "PULLED"),
        (
            "Fig 3: orbital energy, xd0 = 0.8, pulling allowed",
            "orbital_energy",
            0.8,
            True,
            "BALANCED",
        ),
        ("Fig 4: clipped, xd0 = 0.8", "clipped", 0.8, False, "BALANCED"),
    ]
    for name, controller, xd0, pulling, expected in cases:
        trajectory = simulate_trajectory(
            (-0.3, 1.0, xd0, 0.0),
            G,
            Z_FINAL,
            controller=controller,
            allow_pulling=pulling,
            settings=settings,
        )
        note = f"min u = {float(trajectory.u.min()):.4g} 1/s^2"
        claims.append(_claim(name, expected, None, trajectory.outcome.name, "outcome", note))
    return claims


def _outcomes(controller, states, settings):
    result = simulate_states(states, G, Z_FINAL, controller=controller, settings=settings)
    return result["outcome"]


def dilation_claims(
    num_rays: int = 2048, seed: int = 2016, settings: SolverSettings = SolverSettings()
) -> list[dict]:
    """Dilation (balanced at xd0 implies balanced at c xd0, c >= 1) on random rays, and the
    double cone (at zd0 = 0, z0 = zf the outcome depends on x0, xd0 only through a0)."""
    rng = np.random.default_rng(seed)
    claims = []
    x0 = rng.uniform(0.02, 0.5, num_rays) * rng.choice([-1, 1], num_rays)
    z0 = rng.uniform(0.5, 1.5, num_rays)
    zd0 = rng.uniform(-0.5, 0.5, num_rays)
    a0 = -rng.uniform(0.3, 3.0, num_rays) * np.sqrt(G / z0)
    c = rng.uniform(1.0, 3.0, num_rays)
    for controller in ("orbital_energy", "clipped"):
        slow = _outcomes(controller, np.stack([x0, z0, a0 * x0, zd0], 1), settings)
        fast = _outcomes(controller, np.stack([x0, z0, c * a0 * x0, zd0], 1), settings)
        balanced = slow == Outcome.BALANCED
        violations = int(np.sum(balanced & (fast != Outcome.BALANCED)))
        claims.append(
            _claim(
                f"dilation property, {controller}: violations on random rays",
                0,
                None,
                violations,
                "states",
                f"{num_rays} rays, z0 in [0.5, 1.5] m, zd0 in [-0.5, 0.5] m/s; "
                f"{int(balanced.sum())} balanced before dilation",
            )
        )
        scale = rng.uniform(0.2, 1.0, num_rays)
        cone_a = _outcomes(
            controller, np.stack([x0, np.ones_like(x0), a0 * x0, 0 * x0], 1), settings
        )
        cone_b = _outcomes(
            controller,
            np.stack([scale * x0, np.ones_like(x0), a0 * scale * x0, 0 * x0], 1),
            settings,
        )
        claims.append(
            _claim(
                f"double cone, {controller}: states whose outcome changes along a fixed a0",
                0,
                None,
                int(np.sum(cone_a != cone_b)),
                "states",
                f"{num_rays} pairs (x0, a0 x0) and (k x0, a0 k x0), k in [0.2, 1], "
                "z0 = zf = 1 m, zd0 = 0",
            )
        )
    return claims


def claims_markdown(claims: list[dict]) -> str:
    """The claims table."""

    def fmt(v):
        if v is None:
            return "-"
        if isinstance(v, float):
            return f"{v:.6g}"
        return str(v)

    lines = [
        "# The paper's quantitative claims, reproduced",
        "",
        "Koolen, Posa, Tedrake, Humanoids 2016; g = 9.8 m/s^2, zf = 1 m. *Closed form*: computed",
        "by `vhip_jax.closed_forms`. *Simulated*: measured by simulating the dynamics (bisection",
        "on simulated outcomes along xd0 rays, or direct trajectories). Regenerate with",
        "`vhip-roa paper`.",
        "",
        "| claim | paper | closed form | simulated | unit | note |",
        "|---|---|---|---|---|---|",
    ]
    for c in claims:
        lines.append(
            f"| {c['claim']} | {fmt(c['paper'])} | {fmt(c['closed_form'])} | {fmt(c['simulated'])} "
            f"| {c['unit']} | {c['note']} |"
        )
    return "\n".join(lines) + "\n"
