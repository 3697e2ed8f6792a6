"""The settings of a sweep, one row each: config key, default and validator, where the value
lives (in :class:`~vhip_jax.sweep.config.SweepConfig` and in its fingerprint), the result
file's attributes and the words of a refused resume.

Parsing (:func:`vhip_jax.sweep.config.parse_config`), the fingerprint
(:meth:`~vhip_jax.sweep.config.SweepConfig.fingerprint`), the lines of a refused resume
(:mod:`.fingerprint_changes`) and the root attributes of the result file
(:func:`file_attributes`) all read :data:`SETTINGS`, so a new setting is one new row (and,
for a solver setting, the field of :class:`vhip_jax.solve.settings.SolverSettings` it fills).
The controllers and the grid, what a sweep is of rather than how, keep their own parsers in
:mod:`.config`.
"""

import dataclasses
import json
from collections.abc import Callable
from typing import Any

from vhip_jax.core.defaults import CHUNK_SIZE, LANES_PER_DEVICE
from vhip_jax.core.errors import ConfigError
from vhip_jax.core.limits import Limits
from vhip_jax.core.outcomes import BalanceTolerances
from vhip_jax.solve.settings import (
    FLOAT32_TOLERANCES,
    METHODS,
    PRECISIONS,
    SolverSettings,
    default_interior_points,
)
from vhip_jax.sweep.config_values import (
    MISSING,
    check_keys,
    number,
    number_in,
    parse_foot,
    parse_limits,
    parse_refine,
)

#: A parser: ``(value or MISSING, "[section] key", values parsed so far by path) -> value``.
Parser = Callable[[Any, str, dict], Any]


@dataclasses.dataclass(frozen=True)
class Setting:
    """One setting of a sweep.

    Attributes:
        section: its config section (``"solver"``).
        key: its key in the section; None for a setting that is the whole section
            (``[limits]``, ``[balance]``, ``[refine]``).
        path: where the value lives in the :class:`~vhip_jax.sweep.config.SweepConfig`
            (``("settings", "rtol")``: ``config.settings.rtol``), and under the same keys in
            the fingerprint.
        parse: validator and default (:data:`Parser`), given the config's value or
            :data:`MISSING`; its errors name the key, the value and what is allowed.
        attributes: the result file's root attributes of a value, by name.
        label: how a refused resume names it; ``"[section] key"`` by default.
        parts: the names of a value held as a list (a named tuple), so that a refused resume
            names the part that changed.
        fingerprinted: whether a value goes into the fingerprint (a default that a sweep of
            an older version did not record stays out, so that its files still resume).
    """

    section: str
    key: str | None
    path: tuple[str, ...]
    parse: Parser
    attributes: Callable[[Any], dict]
    label: str = ""
    parts: tuple[str, ...] = ()
    fingerprinted: Callable[[Any], bool] = lambda value: True

    @property
    def name(self) -> str:
        """How messages name it: ``"[solver] rtol"``, ``"[limits]"``."""
        if self.label:
            return self.label
        return f"[{self.section}]" if self.key is None else f"[{self.section}] {self.key}"

    def value(self, config) -> Any:
        """Its value in ``config`` (a :class:`~vhip_jax.sweep.config.SweepConfig`)."""
        value = config
        for step in self.path:
            value = getattr(value, step)
        return value


def attribute(name: str) -> Callable[[Any], dict]:
    """The value stored as the root attribute ``name``."""
    return lambda value: {name: value}


def real(*, default=MISSING, integer: bool = False) -> Parser:
    """A finite number > 0 (an integer with ``integer``); ``default`` may be a function of
    the values parsed so far, by path."""
    convert = int if integer else float

    def parse(value, name, parsed):
        fallback = default(parsed) if callable(default) else default
        return convert(number(value, name, default=fallback, positive=True, integer=integer))

    return parse


def flag(default: bool, meaning: str = "true or false") -> Parser:
    """A boolean; ``meaning`` says what true and false do."""

    def parse(value, name, parsed):
        value = default if value is MISSING else value
        if not isinstance(value, bool):
            raise ConfigError(f"{name} = {value!r}: must be {meaning}")
        return value

    return parse


def choice(options, default: str) -> Parser:
    """One of ``options``."""

    def parse(value, name, parsed):
        value = default if value is MISSING else value
        if value not in options:
            raise ConfigError(f"{name} = {value!r}: allowed: {', '.join(options)}")
        return value

    return parse


def _in_step_samples(value, name, parsed):
    if value is MISSING:
        value = default_interior_points(parsed[("settings", "control_rate")] is not None)
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 64:
        raise ConfigError(f"{name} = {value!r}: must be an integer from 0 (step ends only) to 64")
    return value


def _control_rate(value, name, parsed):
    if value is MISSING:
        return None
    return float(number(value, name, positive=True))


def _control_delay(value, name, parsed) -> int:
    if value is MISSING:
        return 0
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ConfigError(
            f"{name} = {value!r}: must be a whole number of samples >= 0 (0: the law reads "
            "the state of its own sample)"
        )
    if value and parsed[("settings", "control_rate")] is None:
        raise ConfigError(
            f"{name} = {value} without [controllers] rate: a delay counts samples; give "
            "the control rate too (rate = 1000 for 1 kHz), or drop delay for continuous control"
        )
    return value


def _tolerances(table, name, parsed) -> BalanceTolerances:
    table = {} if table is MISSING else table
    fields = BalanceTolerances._fields
    check_keys(table, "balance", fields)
    defaults = BalanceTolerances()
    return BalanceTolerances(
        *(
            float(number_in(table, "balance", f, getattr(defaults, f), positive=True))
            for f in fields
        )
    )


def _lanes(value, name, parsed) -> int:
    lanes = int(number(value, name, default=LANES_PER_DEVICE, positive=True, integer=True))
    return min(lanes, parsed[("chunk_size",)])  # at most one chunk's states


def _tolerance(index: int):
    """The default rtol (0) or atol (1): looser for ``precision = "float32"``."""
    float64 = (_SOLVER.rtol, _SOLVER.atol)

    def default(parsed):
        float32 = parsed[("settings", "precision")] == "float32"
        return (FLOAT32_TOLERANCES if float32 else float64)[index]

    return default


_SOLVER = SolverSettings()

#: Every setting, in the order parsed: a row's parser may read the rows above it.
SETTINGS: tuple[Setting, ...] = (
    Setting("model", "g", ("g",), real(), attribute("g")),
    Setting("model", "z_final", ("z_final",), real(), attribute("z_final")),
    Setting(
        "model",
        "foot",
        ("settings", "foot"),
        lambda table, name, parsed: parse_foot({} if table is MISSING else table),
        lambda foot: {} if foot.is_point else {"foot_heel": foot.heel, "foot_toe": foot.toe},
        label="[model] foot (heel, toe)",
        fingerprinted=lambda foot: not foot.is_point,  # a point foot's as it always was
    ),
    Setting(
        "controllers",
        "allow_pulling",
        ("allow_pulling",),
        flag(False),
        attribute("allow_pulling"),
    ),
    Setting(
        "controllers",
        "rate",
        ("settings", "control_rate"),
        _control_rate,
        lambda rate: {} if rate is None else {"control_rate": rate},
        fingerprinted=lambda rate: rate is not None,  # a continuous sweep's as it always was
    ),
    Setting(
        "controllers",
        "delay",
        ("settings", "control_delay"),
        _control_delay,
        lambda delay: {"control_delay": delay} if delay else {},
        fingerprinted=lambda delay: delay != 0,
    ),
    Setting(
        "solver",
        "method",
        ("settings", "solver"),
        choice(METHODS, _SOLVER.solver),
        attribute("solver"),
    ),
    Setting(
        "solver",
        "precision",
        ("settings", "precision"),
        choice(PRECISIONS, _SOLVER.precision),
        attribute("precision"),
    ),
    Setting("solver", "rtol", ("settings", "rtol"), real(default=_tolerance(0)), attribute("rtol")),
    Setting("solver", "atol", ("settings", "atol"), real(default=_tolerance(1)), attribute("atol")),
    Setting(
        "solver", "t_max", ("settings", "t_max"), real(default=_SOLVER.t_max), attribute("t_max")
    ),
    Setting(
        "solver",
        "max_steps",
        ("settings", "max_steps"),
        real(default=_SOLVER.max_steps, integer=True),
        attribute("max_steps"),
    ),
    Setting(
        "solver",
        "in_step_samples",
        ("settings", "in_step_samples"),
        _in_step_samples,
        attribute("in_step_samples"),
    ),
    Setting(
        "solver",
        "in_step_vertex",
        ("settings", "in_step_vertex"),
        flag(
            _SOLVER.in_step_vertex,
            "true (refine the in-step extrema of u by parabolas) or false (the samples alone)",
        ),
        attribute("in_step_vertex"),
    ),
    Setting(
        "solver",
        "chunk_size",
        ("chunk_size",),
        real(default=CHUNK_SIZE, integer=True),
        attribute("chunk_size"),
    ),
    Setting(
        "solver", "lanes_per_device", ("lanes_per_device",), _lanes, attribute("lanes_per_device")
    ),
    Setting(
        "balance",
        None,
        ("settings", "tolerances"),
        _tolerances,
        lambda tolerances: {f"tolerance_{k}": v for k, v in tolerances._asdict().items()},
        parts=tuple(f"[balance] {name}" for name in BalanceTolerances._fields),
    ),
    Setting(
        "limits",
        None,
        ("settings", "limits"),
        lambda table, name, parsed: parse_limits({} if table is MISSING else table),
        lambda limits: {
            "limits": json.dumps(limits._asdict()),
            "limits_description": limits.describe(),
        },
        parts=tuple(
            "[limits] " + name.replace("_min", ".min").replace("_max", ".max")
            for name in Limits._fields
        ),
    ),
    Setting(
        "refine",
        None,
        ("refine",),
        lambda table, name, parsed: None if table is MISSING else parse_refine(table),
        lambda refine: {} if refine is None else {"refine": json.dumps(dataclasses.asdict(refine))},
        fingerprinted=lambda refine: refine is not None,  # a full sweep's as it always was
    ),
)

#: Rows by path.
BY_PATH = {row.path: row for row in SETTINGS}

#: What the fingerprint holds beside the config, and how a refused resume names it.
DERIVED_LABELS = {
    "executor": "executor (local or Dask)",
    "decision_rule": "the decision rule's version (outcomes of this version of vhip_jax)",
}


def keys_of(section: str) -> tuple[str, ...]:
    """The keys of ``section`` that are settings (rows with a key)."""
    return tuple(row.key for row in SETTINGS if row.section == section and row.key is not None)


def parse_settings(data: dict) -> dict:
    """Every setting of the TOML ``data`` (sections already checked for unknown keys),
    validated, by path."""
    parsed = {}
    for row in SETTINGS:
        if row.key is None:
            value = data.get(row.section, MISSING)
        else:
            value = data.get(row.section, {}).get(row.key, MISSING)
        parsed[row.path] = row.parse(value, row.name, parsed)
    return parsed


def jsonable(value):
    """A value as the fingerprint holds it (a dataclass as its dict, or as its own
    ``as_fingerprint`` says)."""
    if hasattr(value, "as_fingerprint"):
        return value.as_fingerprint()
    return dataclasses.asdict(value) if dataclasses.is_dataclass(value) else value


def fingerprint_entries(config) -> dict:
    """The settings of ``config`` as the fingerprint nests them, by their paths."""
    resolved: dict = {}
    for row in SETTINGS:
        value = row.value(config)
        if not row.fingerprinted(value):
            continue
        *outer, last = row.path
        place = resolved
        for step in outer:
            place = place.setdefault(step, {})
        place[last] = jsonable(value)
    return resolved


def file_attributes(config) -> dict:
    """The result file's root attributes of ``config``'s settings, by name."""
    attributes = {}
    for row in SETTINGS:
        attributes.update(row.attributes(row.value(config)))
    return attributes
