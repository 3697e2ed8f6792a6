"""The :class:`Controller` record: a balance law and what the simulation needs to know
about it."""

import dataclasses
from collections.abc import Callable

from vhip_jax.closed_forms import CLOSED_FORMS
from vhip_jax.core.errors import ConfigError, UnknownNameError
from vhip_jax.core.limits import Limits
from vhip_jax.core.model import ControlParameters

#: Group names a result file keeps for itself (a controller may not be called so).
RESERVED_NAMES = ("closed_form", "sweep_progress", "x0", "z0", "xd0", "zd0")


def final_height(params: ControlParameters):
    """Balance at the desired final height ``z_final`` [m] (the VHIP controllers)."""
    return params.z_final


def initial_height(params: ControlParameters):
    """Balance at the initial height ``z0`` [m] (the constant-height LIP)."""
    return params.z_initial


def default_display_name(name: str) -> str:
    """A controller's name in words for a legend: ``"pd_height"`` -> ``"pd height"`` (a
    plug-in's, or a law the registry does not know)."""
    return name.replace("_", " ")


@dataclasses.dataclass(frozen=True, kw_only=True)
class Controller:
    """A balance controller and what the simulation needs to know about it.

    Only ``name`` and ``command`` are required, for example
    ``Controller(name="pd_height", command=my_law)``.

    Attributes:
        name: registry key, used in configs and as the HDF5 group name.
        command: ``u = command(state, params)`` [1/s^2], with ``state = (x, z, xd, zd)``
            [m, m, m/s, m/s] and ``params`` a :class:`vhip_jax.core.model.ControlParameters`;
            traceable by JAX under ``vmap``.
        description: one line for help texts, files and plots.
        display_name: a short name in words for figures' legends, e.g. ``"clipped orbital
            energy"`` (default: ``name`` with spaces for underscores): legends never show
            a registry key.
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
        mirror_symmetric: the law is symmetric under ``x -> -x``: at the mirrored state
            ``(-x, z, -xd, zd)``, with the start mirrored too (``x_initial``,
            ``xd_initial`` of ``params``) and on a foot with ``heel == toe``, it commands the
            same ``u``, the mirrored CoP ``-r`` and the same singularity margin. Then the
            mirrored starts of a sweep have equal outcomes, and ``vhip-roa compare FILE
            --mirror`` counts the pairs that differ. False (the default): not known to be.
    """

    name: str
    command: Callable
    description: str = ""
    display_name: str = ""
    balance_height: Callable[[ControlParameters], object] = final_height
    closed_form: str | None = None
    may_pull: bool = True
    singularity_margin: Callable | None = None
    foot_guard: bool = True
    for_limits: Callable[[Limits], "Controller"] | None = None
    cop: Callable | None = None
    constant_cop: bool = False
    smooth_input: bool = False
    mirror_symmetric: bool = False

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name or "/" in self.name:
            raise ConfigError(
                f"controller name {self.name!r}: must be a non-empty string without '/'"
            )
        if self.name in RESERVED_NAMES or self.name.startswith("."):
            raise ConfigError(
                f"controller name {self.name!r} is reserved in result files; choose another"
            )
        if not isinstance(self.display_name, str):
            raise ConfigError(f"controller {self.name!r}: display_name must be a string")
        if not self.display_name:  # frozen: set the derived default once
            object.__setattr__(self, "display_name", default_display_name(self.name))
        for field in ("command", "balance_height"):
            if not callable(getattr(self, field)):
                raise ConfigError(f"controller {self.name!r}: {field} must be a function")
        if not isinstance(self.mirror_symmetric, bool):
            raise ConfigError(
                f"controller {self.name!r}: mirror_symmetric must be True or False, not "
                f"{self.mirror_symmetric!r}"
            )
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
