"""Closed-form conditions of the paper, the targets the simulated maps are compared with.

Each is one :class:`ClosedForm` entry of ``CLOSED_FORMS`` (its function, its boundary as a
ratio for the bisection, its dataset name and how plots draw it): adding a closed form is
one entry, and a controller names the one it is compared with. Nothing here is used to
classify a simulated state.

- :mod:`~vhip_jax.closed_forms.point_foot`: (5) and (7), (15), (25), their ratio thresholds;
- :mod:`~vhip_jax.closed_forms.finite_foot`: the capture band, (25) shifted, (25) union,
  (7) union (the bound of any constant-CoP law);
- :mod:`~vhip_jax.closed_forms.cubic_height`: the exact cubic height trajectory (18), the
  reference of the in-step extrema.
"""

from vhip_jax.closed_forms.closed_form import (
    KINDS as KINDS,
    LINE as LINE,
    REGION as REGION,
    ClosedForm as ClosedForm,
)
from vhip_jax.closed_forms.finite_foot import (
    capture_band as capture_band,
    constant_cop_choice as constant_cop_choice,
)
from vhip_jax.closed_forms.point_foot import (
    FOOT_ROUNDING as FOOT_ROUNDING,
    SLOPE_CAPTURE_POINT_15 as SLOPE_CAPTURE_POINT_15,
    SLOPE_NECESSARY_27 as SLOPE_NECESSARY_27,
    SLOPE_ORBITAL_ENERGY_26 as SLOPE_ORBITAL_ENERGY_26,
    capture_point_offset as capture_point_offset,
    cop_shift_equivalent as cop_shift_equivalent,
    necessary_condition as necessary_condition,
    necessary_ratio_threshold as necessary_ratio_threshold,
    orbital_energy_condition as orbital_energy_condition,
    zcrit as zcrit,
)
from vhip_jax.closed_forms.finite_foot import (
    best_constant_cop_condition as best_constant_cop_condition,
)
from vhip_jax.closed_forms.finite_foot import (
    constant_cop_bound_condition as constant_cop_bound_condition,
)
from vhip_jax.closed_forms.finite_foot import (
    orbital_energy_cop_condition as orbital_energy_cop_condition,
)
from vhip_jax.closed_forms.point_foot import (
    orbital_energy_ratio_threshold as orbital_energy_ratio_threshold,
)
from vhip_jax.core.errors import UnknownNameError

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
            legend="(25): orbital energy's region",
        ),
        ClosedForm(
            name="necessary_7",
            equation="(5) and (7)",
            description="necessary condition zcrit > 0, the clipped controller's region",
            evaluate=lambda x0, z0, xd0, zd0, g, z_final: necessary_condition(x0, z0, xd0, zd0, g),
            ratio_threshold=lambda z0, zd0, g, z_final: necessary_ratio_threshold(z0, zd0, g),
            color="navy",
            legend="(5), (7): necessary for any law ($z_{crit} > 0$)",
        ),
        ClosedForm(
            name="capture_point_offset",
            equation="(15)",
            description="the LIP's capture-point line x0 + sqrt(z0 / g) xd0 = 0",
            kind=LINE,
            evaluate=lambda x0, z0, xd0, zd0, g, z_final: capture_point_offset(x0, z0, xd0, g),
            units="m",
            linestyle=":",
            legend=r"(15): the LIP's line $x_0 + \sqrt{z_0/g}\,\dot x_0 = 0$",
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
            legend="(25) shifted: orbital energy's region about the CoP $r^*$",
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
            legend="(25) union: orbital energy's region at the best constant CoP",
            needs_foot=True,
        ),
        ClosedForm(
            name="constant_cop_bound",
            equation="(7) union",
            description="the bound of any law with a constant CoP: the union over r in the "
            "foot of (5), (7) shifted by r",
            evaluate=constant_cop_bound_condition,
            color="navy",
            linestyle="-.",
            legend="(7) union: the outer bound of any law holding its CoP still",
            needs_foot=True,
            bound=True,
            shifted_ratio_threshold=lambda z0, zd0, g, z_final: necessary_ratio_threshold(
                z0, zd0, g
            ),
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
