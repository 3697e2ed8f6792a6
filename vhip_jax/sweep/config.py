"""Sweep configurations: TOML files read with ``tomllib`` and validated strictly.

Every problem is a :class:`vhip_jax.core.errors.ConfigError` with a one-line message naming
the key, the value and what is allowed. Unknown keys are errors: a typo must not be
silently ignored.
"""

import dataclasses
import json
import math
import tomllib
from pathlib import Path

import numpy as np

from vhip_jax.controllers.plugins import ControllerReference, parse_reference, resolve
from vhip_jax.controllers import CONTROLLERS, Controller
from vhip_jax.core.defaults import CHUNK_SIZE, LANES_PER_DEVICE
from vhip_jax.core.errors import ConfigError
from vhip_jax.core.foot import Foot
from vhip_jax.core.limits import Limits, check_fixed_point
from vhip_jax.core.outcomes import DECISION_RULE, BalanceTolerances
from vhip_jax.solve.settings import FLOAT32_TOLERANCES, METHODS, PRECISIONS, SolverSettings
from vhip_jax.core.grid import AXIS_NAMES, Grid
from vhip_jax.sweep.refinement import RefineSettings

#: Where a sweep's chunks ran: part of the fingerprint, since float fields may differ in
#: their last bits between the two (see the README, "Devices and clusters").
EXECUTORS = ("local", "dask")


@dataclasses.dataclass(frozen=True)
class SweepConfig:
    """A validated sweep: model, controllers, grid and solver settings.

    Attributes:
        g: gravitational acceleration [m/s^2].
        z_final: desired final CoM height [m].
        controllers: the controllers as the config names them (built-in names or plug-in
            import paths with their options); :meth:`resolve_controllers` gives the
            :class:`vhip_jax.Controller` objects.
        allow_pulling: apply ``u < 0`` (as if pulling on the ground were possible).
        grid: the grid of initial states.
        settings: solver settings and convergence tolerances.
        chunk_size: states per chunk, the unit of work, of writing and of resuming.
        lanes_per_device: vmapped lanes per device (the compile shape); at most
            ``chunk_size``. Float results may differ in their last bits between lane
            counts, so it is part of the fingerprint.
        text: the TOML text the config was read from (stored with the results).
        refine: the ``[refine]`` section of a boundary-adaptive sweep, or None for a full
            sweep (every state integrated).
    """

    g: float
    z_final: float
    controllers: tuple[ControllerReference, ...]
    allow_pulling: bool
    grid: Grid
    settings: SolverSettings
    chunk_size: int
    lanes_per_device: int
    text: str
    refine: RefineSettings | None = None

    def resolve_controllers(self) -> tuple[Controller, ...]:
        """The controllers (plug-ins imported and checked); a :class:`ConfigError` naming
        a plug-in that cannot be loaded, or two controllers with one name."""
        limits = self.settings.limits
        controllers = tuple(resolve(reference, limits) for reference in self.controllers)
        names = [c.name for c in controllers]
        for name in names:
            if names.count(name) > 1:
                raise ConfigError(
                    f"[controllers] names: two controllers are called {name!r} (the HDF5 "
                    "group name); give one of them another name"
                )
        return controllers

    def fingerprint(self, executor: str = "local") -> str:
        """Every resolved setting that changes results, defaults included, as canonical
        JSON: two sweeps with the same fingerprint compute the same numbers (used to refuse
        a wrong resume). It includes each plug-in's identity (path, options, source hash),
        the lane count and the executor (``"local"`` or ``"dask"``), whose float results
        may differ in their last bits, and the version of the decision rule
        (:data:`vhip_jax.core.outcomes.DECISION_RULE`)."""
        if executor not in EXECUTORS:
            raise ValueError(f"executor {executor!r}: one of {', '.join(EXECUTORS)}")
        settings = dataclasses.asdict(self.settings)
        if self.settings.foot.is_point:
            del settings["foot"]  # a point-foot sweep keeps the fingerprint it always had
        resolved = {
            "g": self.g,
            "z_final": self.z_final,
            "controllers": [reference.identity() for reference in self.controllers],
            "allow_pulling": self.allow_pulling,
            "grid": {name: axis.tolist() for name, axis in self.grid.axes.items()},
            "settings": settings,
            "chunk_size": self.chunk_size,
            "lanes_per_device": self.lanes_per_device,
            "executor": executor,
            "decision_rule": DECISION_RULE,
        }
        if self.refine is not None:  # absent from a full sweep's, which stays as it was
            resolved["refine"] = dataclasses.asdict(self.refine)
        return json.dumps(resolved, sort_keys=True)


def _where(section, key):
    return f"[{section}] {key}" if section else key


def _number(table, section, key, default=None, *, positive=False, integer=False):
    if key not in table:
        if default is None:
            raise ConfigError(f"{_where(section, key)} is missing: add it (a number)")
        return default
    value = table[key]
    kind = "an integer" if integer else "a number"
    if isinstance(value, bool) or not isinstance(value, int if integer else (int, float)):
        raise ConfigError(f"{_where(section, key)} = {value!r}: must be {kind}")
    if not math.isfinite(value):
        raise ConfigError(f"{_where(section, key)} = {value!r}: must be finite, not NaN or inf")
    if positive and value <= 0:
        raise ConfigError(f"{_where(section, key)} = {value!r}: must be > 0")
    return value


def _check_keys(table, section, allowed):
    if not isinstance(table, dict):
        raise ConfigError(f"[{section}] must be a table, got {table!r}")
    for key in table:
        if key not in allowed:
            raise ConfigError(
                f"unknown key {_where(section, key)}; allowed keys: {', '.join(allowed)}"
            )


def _axis(grid_table, name):
    if name not in grid_table:
        raise ConfigError(
            f"[grid] {name} is missing: give {{ value = v }} or {{ start = a, stop = b, num = n }}"
        )
    spec = grid_table[name]
    where = f"grid.{name}"
    if not isinstance(spec, dict):
        raise ConfigError(
            f"[grid] {name} = {spec!r}: must be {{ value = v }} or "
            "{ start = a, stop = b, num = n }"
        )
    if "value" in spec:
        _check_keys(spec, where, ("value",))
        return np.array([float(_number(spec, where, "value"))])
    _check_keys(spec, where, ("start", "stop", "num"))
    start = _number(spec, where, "start")
    stop = _number(spec, where, "stop")
    num = _number(spec, where, "num", integer=True)
    if num < 1:
        raise ConfigError(f"[grid.{name}] num = {num}: must be >= 1")
    if start > stop:
        raise ConfigError(f"[grid.{name}] start = {start} > stop = {stop}: need start <= stop")
    if num > 1 and start == stop:
        raise ConfigError(
            f"[grid.{name}] start = stop = {start} with num = {num}: use {{ value = {start} }}"
        )
    if num == 1 and start != stop:
        raise ConfigError(f"[grid.{name}] num = 1 with start != stop: use num >= 2 or value")
    return np.linspace(float(start), float(stop), num)


def _in_step_samples(solver: dict, default: int) -> int:
    value = solver.get("in_step_samples", default)
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 64:
        raise ConfigError(
            f"[solver] in_step_samples = {value!r}: must be an integer from 0 (step ends only) "
            "to 64"
        )
    return value


def _in_step_vertex(solver: dict, default: bool) -> bool:
    value = solver.get("in_step_vertex", default)
    if not isinstance(value, bool):
        raise ConfigError(
            f"[solver] in_step_vertex = {value!r}: must be true (refine the in-step extrema "
            "of u by parabolas) or false (the samples alone)"
        )
    return value


def _bound(table: dict, where: str, name: str, *, positive: bool = False):
    if name not in table:
        return None
    value = table[name]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{where} = {value!r}: must be a number")
    if not math.isfinite(value):
        raise ConfigError(f"{where} = {value!r}: must be finite, not NaN or inf")
    if value < 0 or (positive and value == 0):
        raise ConfigError(f"{where} = {value!r}: must be {'> 0' if positive else '>= 0'}")
    return float(value)


def parse_limits(table) -> Limits:
    """The ``[limits]`` section: each key optional, and each bound of a key optional.

    ``leg_force``, ``vertical_force`` [-] and ``leg_length`` [m] are tables
    ``{ min = a, max = b }`` with ``0 <= a <= b``; ``friction`` is a number ``mu > 0``.
    """
    _check_keys(table, "limits", ("leg_force", "vertical_force", "leg_length", "friction"))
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
        _check_keys(bounds, f"limits.{key}", ("min", "max"))
        low = _bound(bounds, f"[limits] {key}.min", "min")
        high = _bound(bounds, f"[limits] {key}.max", "max")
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
        friction=_bound(table, "[limits] friction", "friction", positive=True),
    )


def parse_foot(table) -> Foot:
    """``[model] foot = { heel = h, toe = t }`` [m], both >= 0 and each optional (0): where
    the centre of pressure may lie, ``[-heel, toe]`` from the ankle. Absent: a point foot."""
    if not isinstance(table, dict):
        raise ConfigError(
            f"[model] foot = {table!r}: must be {{ heel = h, toe = t }} [m] (both >= 0)"
        )
    _check_keys(table, "model.foot", ("heel", "toe"))
    lengths = {}
    for key in ("heel", "toe"):
        value = _bound(table, f"[model] foot.{key}", key)
        lengths[key] = 0.0 if value is None else value
    return Foot(**lengths)


def parse_refine(table) -> RefineSettings:
    """The ``[refine]`` section: ``coarse`` (an integer >= 1), ``audit`` (a share in
    ``[0, 1)`` or a count >= 1) and ``audit_rounds`` (an integer >= 0), each optional."""
    _check_keys(table, "refine", ("coarse", "audit", "audit_rounds"))
    defaults = RefineSettings()
    coarse = _number(table, "refine", "coarse", defaults.coarse, positive=True, integer=True)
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
    return RefineSettings(coarse=int(coarse), audit=float(audit), audit_rounds=rounds)


def parse_config(text: str) -> SweepConfig:
    """Validate a TOML sweep configuration given as text."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ConfigError(f"not valid TOML: {error}") from None
    _check_keys(data, "", ("model", "controllers", "grid", "solver", "balance", "limits", "refine"))
    for section in ("model", "controllers", "grid"):
        if section not in data:
            raise ConfigError(f"section [{section}] is missing")

    model = data["model"]
    _check_keys(model, "model", ("g", "z_final", "foot"))
    g = float(_number(model, "model", "g", positive=True))
    z_final = float(_number(model, "model", "z_final", positive=True))
    foot = parse_foot(model.get("foot", {}))

    ctrl = data["controllers"]
    _check_keys(ctrl, "controllers", ("names", "allow_pulling", "options"))
    names = ctrl.get("names")
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise ConfigError(
            f"[controllers] names = {names!r}: must be a non-empty list of built-in names "
            f"({', '.join(CONTROLLERS)}) or plug-in paths 'package.module:attribute'"
        )
    if len(set(names)) != len(names):
        raise ConfigError(f"[controllers] names = {names!r}: a name is repeated")
    options = ctrl.get("options", {})
    _check_keys(options, "controllers.options", names)
    references = tuple(parse_reference(name, options.get(name)) for name in names)
    allow_pulling = ctrl.get("allow_pulling", False)
    if not isinstance(allow_pulling, bool):
        raise ConfigError(f"[controllers] allow_pulling = {allow_pulling!r}: must be true or false")

    grid_table = data["grid"]
    _check_keys(grid_table, "grid", AXIS_NAMES)
    grid = Grid({name: _axis(grid_table, name) for name in AXIS_NAMES})

    solver = data.get("solver", {})
    if "batch_size" in solver:
        raise ConfigError(
            "[solver] batch_size was renamed lanes_per_device (vmapped lanes per device)"
        )
    _check_keys(
        solver,
        "solver",
        (
            "method",
            "rtol",
            "atol",
            "t_max",
            "max_steps",
            "chunk_size",
            "lanes_per_device",
            "precision",
            "in_step_samples",
            "in_step_vertex",
        ),
    )
    defaults = SolverSettings()
    method = solver.get("method", defaults.solver)
    if method not in METHODS:
        raise ConfigError(f"[solver] method = {method!r}: allowed: {', '.join(METHODS)}")
    precision = solver.get("precision", defaults.precision)
    if precision not in PRECISIONS:
        raise ConfigError(f"[solver] precision = {precision!r}: allowed: {', '.join(PRECISIONS)}")
    rtol_default, atol_default = (
        FLOAT32_TOLERANCES if precision == "float32" else (defaults.rtol, defaults.atol)
    )
    balance = data.get("balance", {})
    fields = BalanceTolerances._fields
    _check_keys(balance, "balance", fields)
    tolerances = BalanceTolerances(
        *(
            float(_number(balance, "balance", f, getattr(BalanceTolerances(), f), positive=True))
            for f in fields
        )
    )
    limits = parse_limits(data.get("limits", {}))
    lip_heights = grid.axes["z0"] if any(r.path == "lip" for r in references) else ()
    problem = check_fixed_point(limits, z_final, lip_heights)
    if problem:
        raise ConfigError(f"{problem}: no state could balance; widen the limits")
    settings = SolverSettings(
        solver=method,
        rtol=float(_number(solver, "solver", "rtol", rtol_default, positive=True)),
        atol=float(_number(solver, "solver", "atol", atol_default, positive=True)),
        t_max=float(_number(solver, "solver", "t_max", defaults.t_max, positive=True)),
        max_steps=int(
            _number(solver, "solver", "max_steps", defaults.max_steps, positive=True, integer=True)
        ),
        precision=precision,
        tolerances=tolerances,
        limits=limits,
        in_step_samples=_in_step_samples(solver, defaults.in_step_samples),
        in_step_vertex=_in_step_vertex(solver, defaults.in_step_vertex),
        foot=foot,
    )
    chunk_size = int(
        _number(solver, "solver", "chunk_size", CHUNK_SIZE, positive=True, integer=True)
    )
    lanes = int(
        _number(solver, "solver", "lanes_per_device", LANES_PER_DEVICE, positive=True, integer=True)
    )
    return SweepConfig(
        g=g,
        z_final=z_final,
        controllers=references,
        allow_pulling=allow_pulling,
        grid=grid,
        settings=settings,
        chunk_size=chunk_size,
        lanes_per_device=min(lanes, chunk_size),
        text=text,
        refine=parse_refine(data["refine"]) if "refine" in data else None,
    )


def load_config(path) -> SweepConfig:
    """Read and validate a TOML sweep configuration file."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ConfigError(f"config file {str(path)!r} does not exist") from None
    except OSError as error:
        raise ConfigError(f"cannot read config file {str(path)!r}: {error.strerror}") from None
    return parse_config(text)
