"""Sweep configurations: TOML files read with ``tomllib`` and validated strictly.

Every problem is a :class:`vhip_jax.core.errors.ConfigError` with a one-line message naming
the key, the value and what is allowed. Unknown keys are errors: a typo must not be
silently ignored.
"""

import dataclasses
import json
import tomllib
from pathlib import Path

import numpy as np

from vhip_jax.controllers import CONTROLLERS, Controller
from vhip_jax.controllers.plugins import ControllerReference, parse_reference, resolve
from vhip_jax.core.errors import ConfigError
from vhip_jax.core.grid import AXIS_NAMES, Grid
from vhip_jax.core.limits import check_fixed_point
from vhip_jax.core.outcomes import DECISION_RULE
from vhip_jax.solve.settings import SolverSettings
from vhip_jax.sweep.config_values import check_keys, number_in
from vhip_jax.sweep.refinement import RefineSettings
from vhip_jax.sweep.settings_table import fingerprint_entries, keys_of, parse_settings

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
        resolved = {
            **fingerprint_entries(self),  # the settings (vhip_jax.sweep.settings_table)
            "controllers": [reference.identity() for reference in self.controllers],
            "grid": {name: axis.tolist() for name, axis in self.grid.axes.items()},
            "executor": executor,
            "decision_rule": DECISION_RULE,
        }
        return json.dumps(resolved, sort_keys=True)


#: Keys of a section that are not settings (:mod:`.settings_table`): what is swept.
_SUBJECT_KEYS = {"controllers": ("names", "options"), "grid": AXIS_NAMES}
#: The sections of a config.
_SECTIONS = ("model", "controllers", "grid", "solver", "balance", "limits", "refine")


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
        check_keys(spec, where, ("value",))
        return np.array([float(number_in(spec, where, "value"))])
    check_keys(spec, where, ("start", "stop", "num"))
    start = number_in(spec, where, "start")
    stop = number_in(spec, where, "stop")
    num = number_in(spec, where, "num", integer=True)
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


def _controllers(ctrl: dict) -> tuple[ControllerReference, ...]:
    names = ctrl.get("names")
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise ConfigError(
            f"[controllers] names = {names!r}: must be a non-empty list of built-in names "
            f"({', '.join(CONTROLLERS)}) or plug-in paths 'package.module:attribute'"
        )
    if len(set(names)) != len(names):
        raise ConfigError(f"[controllers] names = {names!r}: a name is repeated")
    options = ctrl.get("options", {})
    check_keys(options, "controllers.options", names)
    return tuple(parse_reference(name, options.get(name)) for name in names)


def parse_config(text: str) -> SweepConfig:
    """Validate a TOML sweep configuration given as text."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ConfigError(f"not valid TOML: {error}") from None
    check_keys(data, "", _SECTIONS)
    for section in ("model", "controllers", "grid"):
        if section not in data:
            raise ConfigError(f"section [{section}] is missing")
    if "batch_size" in data.get("solver", {}):
        raise ConfigError(
            "[solver] batch_size was renamed lanes_per_device (vmapped lanes per device)"
        )
    for section in ("model", "controllers", "grid", "solver"):
        allowed = (*_SUBJECT_KEYS.get(section, ()), *keys_of(section))
        check_keys(data.get(section, {}), section, allowed)
    references = _controllers(data["controllers"])
    grid = Grid({name: _axis(data["grid"], name) for name in AXIS_NAMES})
    if grid.axes["z0"][0] <= 0:
        raise ConfigError(
            f"[grid] z0 starts at {grid.axes['z0'][0]:g} m: every z0 must be > 0 (the CoM "
            "starts above the ground); raise z0's value or start"
        )
    parsed = parse_settings(data)
    top = {path[0]: value for path, value in parsed.items() if len(path) == 1}
    settings = SolverSettings(
        **{path[1]: value for path, value in parsed.items() if path[0] == "settings"}
    )
    lip_heights = grid.axes["z0"] if any(r.path == "lip" for r in references) else ()
    problem = check_fixed_point(settings.limits, top["z_final"], lip_heights)
    if problem:
        raise ConfigError(f"{problem}: no state could balance; widen the limits")
    return SweepConfig(**top, controllers=references, grid=grid, settings=settings, text=text)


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
