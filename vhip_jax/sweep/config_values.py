"""Validators of single config values: numbers, flags, choices, bounds and the tables of
``[limits]``, ``[model] foot`` and ``[refine]``.

Each raises a :class:`vhip_jax.core.errors.ConfigError` with a one-line message naming the
key, the value and what is allowed. :data:`MISSING` stands for a key the config leaves out.
"""

import math

from vhip_jax.core.errors import ConfigError
from vhip_jax.core.foot import Foot
from vhip_jax.core.grid import AXIS_NAMES
from vhip_jax.core.limits import Limits
from vhip_jax.sweep.refinement import BOUNDARIES, RefineSettings


class _Missing:
    def __repr__(self) -> str:
        return "MISSING"


#: A key the config does not give (its default applies, or it is required).
MISSING = _Missing()


def where(section: str, key: str) -> str:
    """How messages name a key: ``"[solver] rtol"`` (``key`` alone for the top level)."""
    return f"[{section}] {key}" if section else key


def number(value, name: str, *, default=MISSING, positive=False, integer=False):
    """``value`` checked as a finite number (an integer with ``integer``, > 0 with
    ``positive``); ``default`` for a :data:`MISSING` one, an error if there is none."""
    if value is MISSING:
        if default is MISSING:
            raise ConfigError(f"{name} is missing: add it (a number)")
        return default
    kind = "an integer" if integer else "a number"
    if isinstance(value, bool) or not isinstance(value, int if integer else (int, float)):
        raise ConfigError(f"{name} = {value!r}: must be {kind}")
    if not math.isfinite(value):
        raise ConfigError(f"{name} = {value!r}: must be finite, not NaN or inf")
    if positive and value <= 0:
        raise ConfigError(f"{name} = {value!r}: must be > 0")
    return value


def number_in(table: dict, section: str, key: str, default=MISSING, **checks):
    """:func:`number` of ``table[key]``, named ``[section] key``."""
    return number(table.get(key, MISSING), where(section, key), default=default, **checks)


def check_keys(table, section: str, allowed) -> None:
    """``table`` must be a table whose keys are all in ``allowed``."""
    if not isinstance(table, dict):
        raise ConfigError(f"[{section}] must be a table, got {table!r}")
    for key in table:
        if key not in allowed:
            raise ConfigError(
                f"unknown key {where(section, key)}; allowed keys: {', '.join(allowed)}"
            )


def bound(table: dict, name: str, key: str, *, positive: bool = False) -> float | None:
    """``table[key]`` as a number >= 0 (> 0 with ``positive``), None if absent."""
    if key not in table:
        return None
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{name} = {value!r}: must be a number")
    if not math.isfinite(value):
        raise ConfigError(f"{name} = {value!r}: must be finite, not NaN or inf")
    if value < 0 or (positive and value == 0):
        raise ConfigError(f"{name} = {value!r}: must be {'> 0' if positive else '>= 0'}")
    return float(value)


def parse_limits(table) -> Limits:
    """The ``[limits]`` section: each key optional, and each bound of a key optional.

    ``leg_force``, ``vertical_force`` [-] and ``leg_length`` [m] are tables
    ``{ min = a, max = b }`` with ``0 <= a <= b``; ``friction`` is a number ``mu > 0``.
    """
    check_keys(table, "limits", ("leg_force", "vertical_force", "leg_length", "friction"))
    values = {}
    for key in ("leg_force", "vertical_force", "leg_length"):
        if key not in table:
            values[key] = (None, None)
            continue
        bounds = table[key]
        if not isinstance(bounds, dict) or not bounds:
            raise ConfigError(
                f"[limits] {key} = {bounds!r}: must be {{ min = a, max = b }} (either optional)"
            )
        check_keys(bounds, f"limits.{key}", ("min", "max"))
        low = bound(bounds, f"[limits] {key}.min", "min")
        high = bound(bounds, f"[limits] {key}.max", "max")
        if low is not None and high is not None and low > high:
            raise ConfigError(f"[limits] {key}: min = {low:g} > max = {high:g}; need min <= max")
        values[key] = (low, high)
    return Limits(
        leg_force_min=values["leg_force"][0],
        leg_force_max=values["leg_force"][1],
        vertical_force_min=values["vertical_force"][0],
        vertical_force_max=values["vertical_force"][1],
        leg_length_min=values["leg_length"][0],
        leg_length_max=values["leg_length"][1],
        friction=bound(table, "[limits] friction", "friction", positive=True),
    )


def parse_foot(table) -> Foot:
    """``[model] foot = { heel = h, toe = t }`` [m], both >= 0 and each optional (0): where
    the centre of pressure may lie, ``[-heel, toe]`` from the ankle. Absent: a point foot."""
    if not isinstance(table, dict):
        raise ConfigError(
            f"[model] foot = {table!r}: must be {{ heel = h, toe = t }} [m] (both >= 0)"
        )
    check_keys(table, "model.foot", ("heel", "toe"))
    lengths = {}
    for key in ("heel", "toe"):
        value = bound(table, f"[model] foot.{key}", key)
        lengths[key] = 0.0 if value is None else value
    return Foot(**lengths)


def _coarse(value):
    """``[refine] coarse``: an integer >= 1, or a table of one per axis (each axis named,
    e.g. ``{ x0 = 16, z0 = 4, xd0 = 16, zd0 = 4 }``), as the tuple ``(x0, z0, xd0, zd0)``."""
    if isinstance(value, dict):
        check_keys(value, "refine.coarse", AXIS_NAMES)
        missing = [name for name in AXIS_NAMES if name not in value]
        if missing:
            raise ConfigError(
                f"[refine] coarse = {value!r}: give a spacing for every axis, missing "
                f"{', '.join(missing)} (or one integer for all)"
            )
        return tuple(
            int(number(value[name], f"[refine] coarse.{name}", positive=True, integer=True))
            for name in AXIS_NAMES
        )
    return int(number(value, "[refine] coarse", positive=True, integer=True))


def parse_refine(table) -> RefineSettings:
    """The ``[refine]`` section: ``coarse`` (an integer >= 1), ``audit`` (a share in
    ``[0, 1)`` or a count >= 1), ``audit_rounds`` (an integer >= 0) and the checks
    ``closed_form_check``, ``follow_errors``, ``mirror_check``, ``zero_lines`` (true
    or false), each
    optional."""
    check_keys(
        table,
        "refine",
        (
            "coarse",
            "audit",
            "audit_rounds",
            "closed_form_check",
            "follow_errors",
            "mirror_check",
            "zero_lines",
            "boundaries",
        ),
    )
    defaults = RefineSettings()
    coarse = _coarse(table.get("coarse", defaults.coarse))
    audit = table.get("audit", defaults.audit)
    if isinstance(audit, bool) or not isinstance(audit, (int, float)) or not audit >= 0:
        raise ConfigError(
            f"[refine] audit = {audit!r}: must be a share in [0, 1) of the inferred states, "
            "or a count >= 1"
        )
    if audit >= 1 and audit != int(audit):
        raise ConfigError(f"[refine] audit = {audit!r}: a count (>= 1) must be a whole number")
    rounds = table.get("audit_rounds", defaults.audit_rounds)
    if isinstance(rounds, bool) or not isinstance(rounds, int) or rounds < 0:
        raise ConfigError(f"[refine] audit_rounds = {rounds!r}: must be an integer >= 0")
    flags = {}
    for key in ("closed_form_check", "follow_errors", "mirror_check", "zero_lines"):
        value = table.get(key, getattr(defaults, key))
        if not isinstance(value, bool):
            raise ConfigError(f"[refine] {key} = {value!r}: must be true or false")
        flags[key] = value
    boundaries = table.get("boundaries", defaults.boundaries)
    if boundaries not in BOUNDARIES:
        raise ConfigError(
            f"[refine] boundaries = {boundaries!r}: allowed: {', '.join(map(repr, BOUNDARIES))} "
            "(every outcome boundary, or only balanced / not balanced)"
        )
    return RefineSettings(
        coarse=coarse,
        audit=float(audit),
        audit_rounds=rounds,
        boundaries=boundaries,
        **flags,
    )
