"""Balance controllers: a :class:`Controller` record per law, and the built-in registry.

A controller is a pure function ``u = command(state, params)`` [1/s^2] with what the
simulation needs to know about it: where it balances (the LIP keeps its initial height,
the VHIP controllers aim for ``z_final``), which closed form it is compared with, whether
it can command ``u < 0`` and where it is undefined. Built-in controllers are registered in
``CONTROLLERS``; a user's own is a ``Controller`` in any importable module, named in a
config by its import path (:mod:`vhip_jax.controller_plugins`).

The commands must trace under ``jax.vmap`` (in float64 and float32). The built-in ones
import ``jax.numpy`` where they run, so that reading a config, which looks names up here,
does not start JAX.
"""

import dataclasses
from collections.abc import Callable

from vhip_jax.closed_forms import CLOSED_FORMS
from vhip_jax.errors import ConfigError, UnknownNameError
from vhip_jax.limits import Limits
from vhip_jax.model import ControlParameters

#: Group names a result file keeps for itself (a controller may not be called so).
RESERVED_NAMES = ("closed_form", "sweep_progress", "x0", "z0", "xd0", "zd0")


def orbital_energy_input(state, params: ControlParameters):
    """Orbital energy controller (20): ``u = U(x, x)`` [1/s^2].

    With ``a = xd / x`` [1/s] and ``b = zd - a z`` [m/s] (21),
    ``u = -7 a^2 + (3 zf a^3 - g a) / b - 10 a^3 b / g``. It re-solves the cubic height
    trajectory through the current state at every instant (explicit MPC). Singular at
    ``x = 0`` and ``b = 0``, where it returns a non-finite value on purpose: the simulation
    turns that into the SINGULAR outcome instead of hiding it behind a "safe" value.
    """
    x, z, xd, zd = state[0], state[1], state[2], state[3]
    g, zf = params.g, params.z_final
    a = xd / x
    b = zd - a * z
    return -7.0 * a**2 + (3.0 * zf * a**3 - g * a) / b - 10.0 * a**3 * b / g


def orbital_energy_singularity_margin(state, params: ControlParameters):
    """Relative distance to the singular surface ``b = 0`` of (20) [-], in ``[-1, 1]``.

    ``b / (|zd| + |a z|)``: zero where the velocity points along ``q`` (radially). Near
    ``b = 0`` the input of (20) is unbounded; the simulation stops there as SINGULAR.
    """
    import jax.numpy as jnp

    x, z, xd, zd = state[0], state[1], state[2], state[3]
    a = xd / x
    return (zd - a * z) / (jnp.abs(zd) + jnp.abs(a * z))


def clipped_orbital_energy_input(state, params: ControlParameters):
    """Clipped orbital energy controller (22): ``u = max(U(x, x), 0)`` [1/s^2].

    ``u = 0`` is a ballistic phase (6). NaN (at ``x = 0`` or ``b = 0``) stays NaN, and
    ``-inf`` becomes 0 like any negative value.
    """
    import jax.numpy as jnp

    return jnp.maximum(orbital_energy_input(state, params), 0.0)


def lip_input(state, params: ControlParameters):
    """Linear inverted pendulum with a fixed point foot: ``u = g / z0`` [1/s^2].

    It keeps the CoM height at its initial value ``z0`` when ``zd0 = 0``, so for this
    controller balance means convergence to ``x = 0`` at ``z = z0`` (not ``z_final``). It
    balances only on the capture-point line (15), a set of measure zero: on a grid, the
    states near that line that reach the convergence tolerance count as balanced.
    """
    return params.g / params.z_initial + 0.0 * state[0]


def saturated_controller(limits: Limits = Limits()) -> "Controller":
    """The orbital energy law (20) saturated to the leg-force limits, generalizing (22):
    ``u = clip(U(x, x), f_min g / |q|, f_max g / |q|)`` [1/s^2], an absent minimum meaning 0
    (unilateral contact) and an absent maximum none. Without force limits it is exactly the
    clipped controller."""
    low, high = limits.leg_force_min, limits.leg_force_max

    def command(state, params):
        import jax.numpy as jnp

        u = orbital_energy_input(state, params)
        leg = jnp.hypot(state[0], state[1])
        # jnp.maximum keeps NaN (undefined input) as NaN, like the clipped law.
        u = jnp.maximum(u, 0.0) if not low else jnp.maximum(u, low * params.g / leg)
        return u if high is None else jnp.minimum(u, high * params.g / leg)

    bounds = "u >= 0" if not low else f"f >= {low:g}"
    if high is not None:
        bounds += f", f <= {high:g}"
    return Controller(
        name="saturated",
        description=f"orbital energy controller (20) saturated to the leg force ({bounds})",
        command=command,
        closed_form="necessary_7",
        may_pull=False,
        singularity_margin=orbital_energy_singularity_margin,
        for_limits=saturated_controller,
    )


def capture_point(state, params: ControlParameters):
    """The LIP's instantaneous capture point ``xi = x + xd / w0`` [m], ``w0 = sqrt(g / z0)``."""
    import jax.numpy as jnp

    return state[0] + state[2] / jnp.sqrt(params.g / params.z_initial)


def lip_capture_controller(gain: float = 1.0) -> "Controller":
    """The constant-height LIP, ``u = g / z0``, with its CoP on the capture point's far side:
    ``r = xi + gain xi`` [m] (saturated to the foot by the simulation). Unsaturated,
    ``xi' = w0 (xi - r) = -gain w0 xi``; saturated at the toe, ``xi' = w0 (xi - toe)``, which
    is negative iff ``xi < toe``. So it balances exactly from the capture band
    ``-heel < xi0 < toe`` at ``zd0 = 0``: 0-step capturability (Koolen et al., IJRR 2012).

    Args:
        gain: ``k`` [-] > 0.
    """
    if not gain > 0:
        raise ConfigError(f"lip_capture: gain = {gain!r}: must be > 0")

    def cop(state, params):
        return (1.0 + gain) * capture_point(state, params)

    return Controller(
        name="lip_capture",
        description=f"constant-height LIP with its CoP on the capture point, k = {gain:g}",
        command=lip_input,
        balance_height=initial_height,
        closed_form="capture_band",
        may_pull=False,
        foot_guard=False,
        cop=cop,
    )


def dcm_height_controller(
    gain: float = 1.0, height_pole: float = 2.0, rise: float = 0.25, dip: float = 0.25
) -> "Controller":
    """The CoP and the height together (:mod:`vhip_jax.dcm_height`): the CoP steers the DCM
    ``xi = x + xd / w``, ``w = sqrt(g / z)``, to ``xi' = -k w xi`` while a PD law takes the
    height to ``zf``; where the CoP saturates, the push ``u`` takes over, held between the
    pushes toward ``(1 - dip) zf`` and ``(1 + rise) zf``. It comes to rest above the ankle
    at ``z_final``. No closed form.

    Args:
        gain: ``k`` [-] > 0.
        height_pole: ``p`` [-] > 0, the height's double pole at ``-p sqrt(g / zf)``.
        rise, dip: the height band, fractions of ``zf`` [-]: ``rise >= 0``,
            ``0 <= dip < 1``.
    """
    from vhip_jax.dcm_height import DcmHeightGains, dcm_height_law

    if not (gain > 0 and height_pole > 0 and rise >= 0 and 0 <= dip < 1):
        raise ConfigError(
            f"dcm_height: gain = {gain!r}, height_pole = {height_pole!r}, rise = {rise!r}, "
            f"dip = {dip!r}: need gain > 0, height_pole > 0, rise >= 0 and 0 <= dip < 1"
        )
    gains = DcmHeightGains(float(gain), float(height_pole), float(rise), float(dip))

    def command(state, params):
        return dcm_height_law(state, params, gains)[0]

    def cop(state, params):
        return dcm_height_law(state, params, gains)[1]

    return Controller(
        name="dcm_height",
        description=f"CoP on the DCM and a PD height that pushes where the CoP saturates, "
        f"k = {gain:g}, p = {height_pole:g}, z in [{1 - dip:g}, {1 + rise:g}] zf",
        command=command,
        may_pull=False,
        foot_guard=False,
        cop=cop,
    )


def orbital_energy_cop_point(params: ControlParameters):
    """``r* = clip(x0 + sqrt(z0 / g) xd0, -heel, toe)`` [m]: the CoP ``orbital_energy_cop``
    chooses at ``t = 0`` and holds (the capture point, where it lies in the foot)."""
    import jax.numpy as jnp

    xi0 = params.x_initial + params.xd_initial * jnp.sqrt(params.z_initial / params.g)
    return jnp.clip(xi0, -params.heel, params.toe)


def orbital_energy_cop_input(state, params: ControlParameters):
    """(20) about the constant CoP ``r*`` (:func:`orbital_energy_cop_point`): the orbital
    energy law of the state seen from ``r*``, ``(x - r*, z, xd, zd)`` [1/s^2]; ``g / z`` at
    rest above ``r*`` (``x = r*``, ``xd = 0``), where (20) is 0 / 0."""
    import jax.numpy as jnp

    lever = state.at[0].add(-orbital_energy_cop_point(params))
    at_rest = (lever[0] == 0) & (state[2] == 0)
    return jnp.where(at_rest, params.g / state[1], orbital_energy_input(lever, params))


def orbital_energy_cop_margin(state, params: ControlParameters):
    """The singularity margin of (20) about ``r*`` [-]."""
    lever = state.at[0].add(-orbital_energy_cop_point(params))
    return orbital_energy_singularity_margin(lever, params)


def final_height(params: ControlParameters):
    """Balance at the desired final height ``z_final`` [m] (the VHIP controllers)."""
    return params.z_final


def initial_height(params: ControlParameters):
    """Balance at the initial height ``z0`` [m] (the constant-height LIP)."""
    return params.z_initial


@dataclasses.dataclass(frozen=True, kw_only=True)
class Controller:
    """A balance controller and what the simulation needs to know about it.

    Only ``name`` and ``command`` are required, for example
    ``Controller(name="pd_height", command=my_law)``.

    Attributes:
        name: registry key, used in configs and as the HDF5 group name.
        command: ``u = command(state, params)`` [1/s^2], with ``state = (x, z, xd, zd)``
            [m, m, m/s, m/s] and ``params`` a :class:`vhip_jax.model.ControlParameters`;
            traceable by JAX under ``vmap``.
        description: one line for help texts, files and plots.
        balance_height: ``params -> z`` [m], the height of the fixed point the controller
            converges to (default: ``z_final``).
        closed_form: name of the closed form (a key of
            ``vhip_jax.closed_forms.CLOSED_FORMS``) the simulated map is compared with,
            or None.
        may_pull: whether the law can command ``u < 0`` at all; only then does
            ``allow_pulling`` change anything (and a closed form derived under unilateral
            contact no longer applies).
        singularity_margin: ``(state, params) -> m`` [-], a relative distance to where the
            law is undefined; the state is SINGULAR where ``|m|`` falls below the
            tolerance or ``m`` changes sign. None: defined everywhere.
        foot_guard: integrate ``ln|x|`` beside the state so that step-size control sees
            the approach to the foot. Needed where a ballistic phase (a polynomial, zero
            error estimate) could let a step jump past a switch or past ``x = 0`` (the
            clipped law); the LIP passes over the foot and takes ~14x fewer steps without.
        for_limits: ``limits -> Controller``, for a law that adapts to the sweep's
            ``[limits]`` (the ``saturated`` controller), or None.
        cop: ``r = cop(state, params)`` [m], the centre of pressure the law commands on a
            finite foot (``[model] foot``), unclipped: the simulation holds it inside the
            foot and records how far outside it was (``max_cop_saturation``). None: the
            ankle, ``r = 0`` (every law of the paper).
        constant_cop: the law's CoP is a function of the initial state only (read from
            ``params``), held still along the trajectory; the point-foot decision rules
            then hold in ``x - r``. False for a CoP that moves with the state: then only
            rules true for any CoP inside the foot decide early.
        smooth_input: ``u`` and the leg force are smooth along a trajectory (no clip, no
            saturated CoP), so that a parabola through three samples may refine their
            in-step extrema (``[solver] in_step_vertex``). False (the default) for a law
            with a kink: there the parabola's vertex overshoots (the clipped law's
            ``min_u`` came out at -4e4 where ``u >= 0``).
    """

    name: str
    command: Callable
    description: str = ""
    balance_height: Callable[[ControlParameters], object] = final_height
    closed_form: str | None = None
    may_pull: bool = True
    singularity_margin: Callable | None = None
    foot_guard: bool = True
    for_limits: Callable[[Limits], "Controller"] | None = None
    cop: Callable | None = None
    constant_cop: bool = False
    smooth_input: bool = False

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name or "/" in self.name:
            raise ConfigError(
                f"controller name {self.name!r}: must be a non-empty string without '/'"
            )
        if self.name in RESERVED_NAMES or self.name.startswith("."):
            raise ConfigError(
                f"controller name {self.name!r} is reserved in result files; choose another"
            )
        for field in ("command", "balance_height"):
            if not callable(getattr(self, field)):
                raise ConfigError(f"controller {self.name!r}: {field} must be a function")
        if self.cop is not None and not callable(self.cop):
            raise ConfigError(f"controller {self.name!r}: cop must be a function or None")
        if self.singularity_margin is not None and not callable(self.singularity_margin):
            raise ConfigError(
                f"controller {self.name!r}: singularity_margin must be a function or None"
            )
        if self.closed_form is not None and self.closed_form not in CLOSED_FORMS:
            raise UnknownNameError(
                f"controller {self.name!r}: unknown closed form {self.closed_form!r}; "
                f"known closed forms: {', '.join(CLOSED_FORMS)}"
            )

    def closed_form_for(self, allow_pulling: bool) -> str | None:
        """The closed form the simulated map is compared with, or None: a closed form
        holds under unilateral contact only, so it does not apply to a law that pulls."""
        return None if allow_pulling and self.may_pull else self.closed_form


CONTROLLERS: dict[str, Controller] = {
    c.name: c
    for c in (
        Controller(
            name="orbital_energy",
            description="orbital energy controller (20), fails as soon as it needs u < 0",
            command=orbital_energy_input,
            closed_form="orbital_energy_25",
            may_pull=True,
            singularity_margin=orbital_energy_singularity_margin,
            smooth_input=True,
        ),
        Controller(
            name="clipped",
            description="clipped orbital energy controller (22), u = max(U, 0)",
            command=clipped_orbital_energy_input,
            closed_form="necessary_7",
            may_pull=False,
            singularity_margin=orbital_energy_singularity_margin,
        ),
        Controller(
            name="lip",
            description="constant-height LIP with a fixed point foot, u = g / z0",
            command=lip_input,
            balance_height=initial_height,
            closed_form="capture_point_offset",
            may_pull=False,
            foot_guard=False,
            smooth_input=True,
        ),
        saturated_controller(),
        lip_capture_controller(),
        Controller(
            name="orbital_energy_cop",
            description="orbital energy controller (20) about the CoP r* = clip(capture "
            "point, foot) held still",
            command=orbital_energy_cop_input,
            closed_form="orbital_energy_25_cop",
            may_pull=True,
            singularity_margin=orbital_energy_cop_margin,
            cop=lambda state, params: orbital_energy_cop_point(params) + 0.0 * state[0],
            constant_cop=True,
            smooth_input=True,
        ),
        dcm_height_controller(),
    )
}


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
