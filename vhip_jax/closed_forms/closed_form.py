"""The :class:`ClosedForm` record: a closed-form condition, how it is stored and drawn."""

import dataclasses
from collections.abc import Callable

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
        legend: its legend entry on plots, in words with its equation number, e.g.
            ``"(25): orbital energy's region"`` (default: equation and description); no
            registry key.
        needs_foot: ``evaluate`` takes the foot as a seventh argument
            (:class:`vhip_jax.core.foot.Foot`), and the form is computed for sweeps with a
            finite foot only.
        bound: the region is an outer bound for a class of laws, not one law's region: a
            law of that class balances nothing outside it (balanced states outside are
            violations, :mod:`vhip_jax.analysis.bound_violations`); stored as a region.
        shifted_ratio_threshold: for a bound on a finite foot whose boundary on a plane of
            one ``z0``, ``zd0`` is a point-foot ratio line moved to the foot's edges:
            ``(z0, zd0, g, z_final) -> a0*`` [1/s], the rays ``xd0 = a0* (x0 + heel)`` and
            ``xd0 = a0* (x0 - toe)`` (drawn from the formula); None otherwise. Not the
            bisection's ``ratio_threshold``, which is a ratio through the ankle.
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
    bound: bool = False
    shifted_ratio_threshold: Callable | None = None

    @property
    def dtype(self) -> str:
        """Stored data type: a uint8 mask for a region, float64 for a line's distance."""
        return "u1" if self.kind == REGION else "f8"

    @property
    def label(self) -> str:
        """Legend text, e.g. ``"(25): orbital energy's region"``."""
        return self.legend or f"{self.equation}: {self.description}"
