"""Closed-form conditions of the paper, the targets the simulated maps are compared with.

Each is one :class:`ClosedForm` entry of ``CLOSED_FORMS`` (its function, its boundary as a
ratio for the bisection, its dataset name and how plots draw it): adding a closed form is
one entry, and a controller names the one it is compared with. Nothing here is used to
classify a simulated state. All functions broadcast and accept
NumPy arrays. ``a0 = xd0 / x0`` [1/s], ``b0 = zd0 - a0 z0`` [m/s] as in (21).
"""

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from vhip_jax.errors import UnknownNameError
from vhip_jax.foot_closed_forms import best_constant_cop_condition

#: (26) steepest balancing ratio of the orbital energy controller at z0 = zf, zd0 = 0, in
#: units of sqrt(g / z0): a0 <= -sqrt((5 + sqrt(15)) / 10) ~ -0.94197.
SLOPE_ORBITAL_ENERGY_26 = -math.sqrt((5 + math.sqrt(15)) / 10)
#: (27) necessary condition (7) at zd0 = 0, in units of sqrt(g / z0): a0 < -1/sqrt(2).
SLOPE_NECESSARY_27 = -1 / math.sqrt(2)
#: (15) the LIP's capture-point line, in units of sqrt(g / z0).
SLOPE_CAPTURE_POINT_15 = -1.0
#: [m] a start this close to the CoP is above it (as ``[balance] foot_distance``).
FOOT_ROUNDING = 1e-12


def zcrit(x, z, xd, zd, g):
    """(7) height [m] at which the ballistic trajectory (6) from the state reaches x = 0."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return z - zd * x / xd - g * x**2 / (2 * xd**2)


def necessary_condition(x, z, xd, zd, g):
    """(5) and (7): ``x xd < 0`` and ``zcrit > 0``. Exactly the clipped controller's region."""
    with np.errstate(invalid="ignore"):
        return (x * xd < 0) & (zcrit(x, z, xd, zd, g) > 0)


def orbital_energy_condition(x0, z0, xd0, zd0, g, z_final):
    """(25): ``a0 < 0`` and ``7 g + 20 a0 b0 + sqrt(9 g^2 + 120 a0^2 g zf) <= 0``.

    The region of attraction of the orbital energy controller (20) under unilateral
    contact (it fails as soon as it would need ``u < 0``).
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        a0 = xd0 / x0
        b0 = zd0 - a0 * z0
        lhs = 7 * g + 20 * a0 * b0 + np.sqrt(9 * g**2 + 120 * a0**2 * g * z_final)
        return (a0 < 0) & (lhs <= 0)


def capture_point_offset(x0, z0, xd0, g):
    """(15) ``x0 + sqrt(z0 / g) xd0`` [m]: zero on the LIP's balancing line (NaN for z0 < 0)."""
    with np.errstate(invalid="ignore"):
        return x0 + np.sqrt(z0 / g) * xd0


def capture_band(x0, z0, xd0, zd0, g, foot):
    """0-step capturability on a finite foot: ``-heel <= x0 + sqrt(z0 / g) xd0 <= toe`` at
    ``zd0 = 0`` (Koolen et al., IJRR 2012). The region of ``lip_capture``, whose CoP steers
    the capture point (``xi' = w0 (xi - r)``) and whose constant ``u = g / z0`` keeps the
    height only from ``zd0 = 0``."""
    xi0 = capture_point_offset(x0, z0, xd0, g)
    # Closed, to the grid's rounding: from a capture point on an edge, the CoP holds the
    # edge (xi' = 0) and the CoM comes to rest above it.
    heel, toe = foot.heel + FOOT_ROUNDING, foot.toe + FOOT_ROUNDING
    return (-heel <= xi0) & (xi0 <= toe) & (zd0 == 0)


def constant_cop_choice(x0, z0, xd0, g, heel, toe):
    """``r* = clip(x0 + sqrt(z0 / g) xd0, -heel, toe)`` [m]: the CoP ``orbital_energy_cop``
    holds still, the capture point where it lies in the foot."""
    return np.clip(capture_point_offset(x0, z0, xd0, g), -heel, toe)


def orbital_energy_cop_condition(x0, z0, xd0, zd0, g, z_final, foot):
    """(25) about the constant CoP ``r*`` (:func:`constant_cop_choice`): (25) at
    ``(x0 - r*, z0, xd0, zd0)``, plus the states already at rest above ``r*`` (``xd0 = 0``,
    ``zd0 = 0``, ``z0 = zf`` with ``x0`` in the foot). The region of ``orbital_energy_cop``."""
    r = constant_cop_choice(x0, z0, xd0, g, foot.heel, foot.toe)
    # A start above r* to the grid's rounding (x0 at a foot edge) is above it: there (20)
    # is undefined, as at x0 = 0 on a point foot (the simulation's foot_distance, 1e-12 m).
    lever = np.where(np.abs(x0 - r) <= FOOT_ROUNDING, 0.0, x0 - r)
    # At rest exactly above r*: the law holds it there (off by a rounding it is singular).
    at_rest = (x0 - r == 0) & (xd0 == 0) & (zd0 == 0) & (z0 == z_final)
    return orbital_energy_condition(lever, z0, xd0, zd0, g, z_final) | at_rest


def necessary_ratio_threshold(z0, zd0, g):
    """Boundary of (7) as a ratio ``a0* = xd0* / x0`` [1/s] (negative): (7) holds iff
    ``a0 < a0*``. From ``z0 w^2 + zd0 w - g / 2 = 0`` with ``w = -a0``; needs ``z0 > 0``."""
    return -(np.sqrt(zd0**2 + 2 * g * z0) - zd0) / (2 * z0)


def orbital_energy_ratio_threshold(z0, zd0, g, z_final, iterations=200):
    """Boundary of (25) as a ratio ``a0* = xd0* / x0`` [1/s], by bisection on (25).

    By the dilation property (proved for ``z0 > 0``) (25) holds for every ``a0 <= a0*``
    and for no ``a0`` in ``(a0*, 0)``, so bisection in ``log(-a0)`` is exact to round-off.
    """
    z0, zd0, g, z_final = np.broadcast_arrays(
        *(np.asarray(v, float) for v in (z0, zd0, g, z_final))
    )

    def holds(a0):
        return orbital_energy_condition(np.ones_like(a0), z0, a0, zd0, g, z_final)

    low, high = np.full(z0.shape, -30.0), np.full(z0.shape, 30.0)  # log(-a0)
    for _ in range(iterations):
        mid = 0.5 * (low + high)
        inside = holds(-np.exp(mid))
        high = np.where(inside, mid, high)
        low = np.where(inside, low, mid)
    return -np.exp(high)


REGION = "region"  #: a closed form that is a set of states (stored as a uint8 mask)
LINE = "line"  #: a closed form that is a line, stored as a signed distance, zero on it
KINDS = (REGION, LINE)


@dataclasses.dataclass(frozen=True, kw_only=True)
class ClosedForm:
    """A closed-form condition of the paper, computed beside the simulated maps.

    Attributes:
        name: registry key and dataset name under ``/closed_form`` in result files.
        equation: the paper's equation numbers, e.g. ``"(25)"``.
        description: one line for files, tables and legends.
        kind: ``REGION`` (``evaluate`` gives a mask, compared state by state with the
            simulated balanced set) or ``LINE`` (``evaluate`` gives a signed distance
            whose zero level is the line, drawn but not compared: a line has no area).
        evaluate: ``(x0, z0, xd0, zd0, g, z_final) -> values`` on NumPy arrays.
        ratio_threshold: ``(z0, zd0, g, z_final) -> a0*`` [1/s], the boundary on each
            xd0 ray as a ratio ``xd0* / x0`` (the bisection's reference), or None.
        units: units of the stored values.
        color, linestyle: how plots draw its boundary (matplotlib names).
        legend: its legend entry on plots (default: equation and description).
        needs_foot: ``evaluate`` takes the foot as a seventh argument
            (:class:`vhip_jax.foot.Foot`), and the form is computed for sweeps with a
            finite foot only.
    """

    name: str
    equation: str
    description: str
    kind: str = REGION
    evaluate: Callable | None = None
    ratio_threshold: Callable | None = None
    units: str = "1"
    color: str = "black"
    linestyle: str = "-"
    legend: str | None = None
    needs_foot: bool = False

    @property
    def dtype(self) -> str:
        """Stored data type: a uint8 mask for a region, float64 for a line's distance."""
        return "u1" if self.kind == REGION else "f8"

    @property
    def label(self) -> str:
        """Legend text, e.g. ``"orbital energy, closed form (25)"``."""
        return self.legend or f"{self.equation}: {self.description}"


CLOSED_FORMS: dict[str, ClosedForm] = {
    c.name: c
    for c in (
        ClosedForm(
            name="orbital_energy_25",
            equation="(25)",
            description="region of attraction of the orbital energy controller",
            evaluate=orbital_energy_condition,
            ratio_threshold=orbital_energy_ratio_threshold,
            color="darkred",
            linestyle="--",
            legend="orbital energy, closed form (25)",
        ),
        ClosedForm(
            name="necessary_7",
            equation="(5) and (7)",
            description="necessary condition zcrit > 0, the clipped controller's region",
            evaluate=lambda x0, z0, xd0, zd0, g, z_final: necessary_condition(x0, z0, xd0, zd0, g),
            ratio_threshold=lambda z0, zd0, g, z_final: necessary_ratio_threshold(z0, zd0, g),
            color="navy",
            legend="clipped, closed form (5), (7): $z_{crit} > 0$",
        ),
        ClosedForm(
            name="capture_point_offset",
            equation="(15)",
            description="the LIP's capture-point line x0 + sqrt(z0 / g) xd0 = 0",
            kind=LINE,
            evaluate=lambda x0, z0, xd0, zd0, g, z_final: capture_point_offset(x0, z0, xd0, g),
            units="m",
            linestyle=":",
            legend=r"LIP line (15): $x_0 + \sqrt{z_0/g}\,\dot x_0 = 0$",
        ),
        ClosedForm(
            name="capture_band",
            equation="band",
            description="the LIP's capture band on the foot, -heel <= x0 + sqrt(z0 / g) xd0 <= toe",
            evaluate=lambda x0, z0, xd0, zd0, g, z_final, foot: capture_band(
                x0, z0, xd0, zd0, g, foot
            ),
            color="darkgreen",
            linestyle="-.",
            legend=r"capture band: $-h \leq x_0 + \sqrt{z_0/g}\,\dot x_0 \leq t$",
            needs_foot=True,
        ),
        ClosedForm(
            name="orbital_energy_25_cop",
            equation="(25) shifted",
            description="(25) about the constant CoP r* = clip(x0 + sqrt(z0 / g) xd0, foot)",
            evaluate=orbital_energy_cop_condition,
            color="purple",
            linestyle="--",
            legend="orbital energy about r*, (25) shifted",
            needs_foot=True,
        ),
        ClosedForm(
            name="best_constant_cop",
            equation="(25) union",
            description="(25) at the best constant CoP: the union over r in the foot of (25) "
            "shifted by r",
            evaluate=best_constant_cop_condition,
            color="darkorange",
            linestyle=":",
            legend="orbital energy, best constant CoP, (25) union",
            needs_foot=True,
        ),
    )
}


def get_closed_form(name: str) -> ClosedForm:
    """The registered closed form called ``name``; an :class:`UnknownNameError` otherwise."""
    try:
        return CLOSED_FORMS[name]
    except KeyError:
        raise UnknownNameError(
            f"unknown closed form {name!r}; known closed forms: {', '.join(CLOSED_FORMS)}"
        ) from None


def cop_shift_equivalent(x0, slope):
    """Centre-of-pressure shift [m] that gives the LIP the same lower limit on ``xd0``.

    A LIP whose CoP moves by ``d`` balances at ``xd0 = -(x0 - d) sqrt(g / z0)``; equating
    with ``xd0 = slope x0 sqrt(g / z0)`` gives ``|d| = |x0| (1 + slope)``
    (2.3 cm for (26) and 11.7 cm for (27) at ``x0 = -0.4 m``).
    """
    return abs(x0) * (1 + slope)
