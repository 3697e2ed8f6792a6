"""Balance controllers: a :class:`Controller` record per law, and the built-in registry.

A controller is a pure function ``u = command(state, params)`` [1/s^2] with what the
simulation needs to know about it: where it balances (the LIP keeps its initial height,
the VHIP controllers aim for ``z_final``), which closed form it is compared with, whether
it can command ``u < 0`` and where it is undefined. Built-in controllers are registered in
``CONTROLLERS``; a user's own is a ``Controller`` in any importable module, named in a
config by its import path (:mod:`vhip_jax.controllers.plugins`).

The commands must trace under ``jax.vmap`` (in float64 and float32). The built-in ones
import ``jax.numpy`` where they run, so that reading a config, which looks names up here,
does not start JAX.
"""

from vhip_jax.controllers.controller import (
    RESERVED_NAMES as RESERVED_NAMES,
    Controller as Controller,
    default_display_name as default_display_name,
    final_height as final_height,
    initial_height as initial_height,
)
from vhip_jax.controllers.dcm_height import (
    dcm_height_controller as dcm_height_controller,
)
from vhip_jax.controllers.foot_laws import (
    capture_point as capture_point,
    lip_capture_controller as lip_capture_controller,
    orbital_energy_cop_input as orbital_energy_cop_input,
    orbital_energy_cop_margin as orbital_energy_cop_margin,
    orbital_energy_cop_point as orbital_energy_cop_point,
)
from vhip_jax.controllers.point_foot_laws import (
    lip_input as lip_input,
    orbital_energy_input as orbital_energy_input,
    saturated_controller as saturated_controller,
)
from vhip_jax.controllers.point_foot_laws import (
    clipped_orbital_energy_input as clipped_orbital_energy_input,
)
from vhip_jax.controllers.point_foot_laws import (
    orbital_energy_singularity_margin as orbital_energy_singularity_margin,
)
from vhip_jax.core.errors import UnknownNameError

CONTROLLERS: dict[str, Controller] = {
    c.name: c
    for c in (
        Controller(
            name="orbital_energy",
            display_name="orbital energy",
            description="orbital energy controller (20), fails as soon as it needs u < 0",
            command=orbital_energy_input,
            closed_form="orbital_energy_25",
            may_pull=True,
            singularity_margin=orbital_energy_singularity_margin,
            smooth_input=True,
            mirror_symmetric=True,  # reads x and xd through a = xd / x only
        ),
        Controller(
            name="clipped",
            display_name="clipped orbital energy",
            description="clipped orbital energy controller (22), u = max(U, 0)",
            command=clipped_orbital_energy_input,
            closed_form="necessary_7",
            may_pull=False,
            singularity_margin=orbital_energy_singularity_margin,
            mirror_symmetric=True,
        ),
        Controller(
            name="lip",
            display_name="LIP",
            description="constant-height LIP with a fixed point foot, u = g / z0",
            command=lip_input,
            balance_height=initial_height,
            closed_form="capture_point_offset",
            may_pull=False,
            foot_guard=False,
            smooth_input=True,
            mirror_symmetric=True,  # u = g / z0 reads neither x nor xd
        ),
        saturated_controller(),
        lip_capture_controller(),
        Controller(
            name="orbital_energy_cop",
            display_name="orbital energy about r*",
            description="orbital energy controller (20) about the CoP r* = clip(capture "
            "point, foot) held still",
            command=orbital_energy_cop_input,
            closed_form="orbital_energy_25_cop",
            may_pull=True,
            singularity_margin=orbital_energy_cop_margin,
            cop=lambda state, params: orbital_energy_cop_point(params) + 0.0 * state[0],
            constant_cop=True,
            smooth_input=True,
            # r* is odd in (x0, xd0) on a symmetric foot, and (20) about it as at the ankle.
            mirror_symmetric=True,
        ),
        dcm_height_controller(),
    )
}


def display_name(name: str) -> str:
    """The legend words of the law called ``name``: the built-in's ``display_name``, else
    the name in words (:func:`default_display_name`)."""
    law = CONTROLLERS.get(name)
    return law.display_name if law is not None else default_display_name(name)


def get_controller(name: str) -> Controller:
    """The built-in controller called ``name``; an :class:`UnknownNameError` (listing the
    known names) otherwise."""
    try:
        return CONTROLLERS[name]
    except KeyError:
        raise UnknownNameError(
            f"unknown controller {name!r}; built-in controllers: {', '.join(CONTROLLERS)}, "
            "or a plug-in 'package.module:attribute'"
        ) from None
