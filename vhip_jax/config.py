"""Sweep configurations: TOML files read with ``tomllib`` and validated strictly.

Every problem is a :class:`vhip_jax.errors.ConfigError` with a one-line message naming
the key, the value and what is allowed. Unknown keys are errors: a typo must not be
silently ignored.
"""

import dataclasses
import json
import math
import tomllib
from pathlib import Path

import numpy as np

from vhip_jax.batch_runner import DEFAULT_BATCH_SIZE
from vhip_jax.controllers import CONTROLLERS
from vhip_jax.errors import ConfigError
from vhip_jax.grid import AXIS_NAMES, Grid
from vhip_jax.outcomes import BalanceTolerances
from vhip_jax.simulation import PRECISIONS, SOLVERS, SolverSettings

FLOAT32_TOLERANCES = (1e-5, 1e-6)  # default (rtol, atol) with precision = "float32"
DEFAULT_CHUNK_SIZE = 16384  # states per checkpointed chunk (well under a second of work)


@dataclasses.dataclass(frozen=True)
class SweepConfig:
    """A validated sweep: model, controllers, grid and solver settings.

    Attributes:
        g: gravitational acceleration [m/s^2].
        z_final: desired final CoM height [m].
        controllers: controller names, keys of ``vhip_jax.controllers.CONTROLLERS``.
        allow_pulling: apply ``u < 0`` (as if pulling on the ground were possible).
        grid: the grid of initial states.
        settings: solver settings and convergence tolerances.
        chunk_size: states per chunk, the unit of work, of writing and of resuming.
        batch_size: states per vmapped solve (one compile for this shape); at most
            ``chunk_size``.
        text: the TOML text the config was read from (stored with the results).
    """

    g: float
    z_final: float
    controllers: tuple[str, ...]
    allow_pulling: bool
    grid: Grid
    settings: SolverSettings
    chunk_size: int
    batch_size: int
    text: str

    def fingerprint(self) -> str:
        """Every resolved setting that changes results, defaults included, as canonical
        JSON: two sweeps with the same fingerprint compute the same numbers (used to refuse
        a wrong resume). The batch size is left out: results do not depend on it."""
        resolved = {
            "g": self.g,
            "z_final": self.z_final,
            "controllers": list(self.controllers),
            "allow_pulling": self.allow_pulling,
            "grid": {name: axis.tolist() for name, axis in self.grid.axes.items()},
            "settings": dataclasses.asdict(self.settings),
            "chunk_size": self.chunk_size,
        }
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
            f"[grid] {name} = {spec!r}: must be {{ value = v }} or {{ start = a, stop = b, num = n }}"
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


def parse_config(text: str) -> SweepConfig:
    """Validate a TOML sweep configuration given as text."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ConfigError(f"not valid TOML: {error}") from None
    _check_keys(data, "", ("model", "controllers", "grid", "solver", "balance"))
    for section in ("model", "controllers", "grid"):
        if section not in data:
            raise ConfigError(f"section [{section}] is missing")

    model = data["model"]
    _check_keys(model, "model", ("g", "z_final"))
    g = float(_number(model, "model", "g", positive=True))
    z_final = float(_number(model, "model", "z_final", positive=True))

    ctrl = data["controllers"]
    _check_keys(ctrl, "controllers", ("names", "allow_pulling"))
    names = ctrl.get("names")
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise ConfigError(
            f"[controllers] names = {names!r}: must be a non-empty list of names from "
            f"{', '.join(CONTROLLERS)}"
        )
    for name in names:
        if name not in CONTROLLERS:
            raise ConfigError(
                f"[controllers] names: unknown controller {name!r}; allowed: "
                f"{', '.join(CONTROLLERS)}"
            )
    if len(set(names)) != len(names):
        raise ConfigError(f"[controllers] names = {names!r}: a name is repeated")
    allow_pulling = ctrl.get("allow_pulling", False)
    if not isinstance(allow_pulling, bool):
        raise ConfigError(f"[controllers] allow_pulling = {allow_pulling!r}: must be true or false")

    grid_table = data["grid"]
    _check_keys(grid_table, "grid", AXIS_NAMES)
    grid = Grid({name: _axis(grid_table, name) for name in AXIS_NAMES})

    solver = data.get("solver", {})
    _check_keys(solver, "solver", (
            "method", "rtol", "atol", "t_max", "max_steps", "chunk_size",
            "batch_size", "precision",
        ),)
    defaults = SolverSettings()
    method = solver.get("method", defaults.solver)
    if method not in SOLVERS:
        raise ConfigError(f"[solver] method = {method!r}: allowed: {', '.join(SOLVERS)}")
    precision = solver.get("precision", defaults.precision)
    if precision not in PRECISIONS:
        raise ConfigError(f"[solver] precision = {precision!r}: allowed: {', '.join(PRECISIONS)}")
    # float32 cannot resolve the float64 defaults (atol 1e-8 is below its resolution at
    # 1 m): it gets its own, measured to classify the Fig 6 slice alike in fewer steps.
    rtol_default, atol_default = FLOAT32_TOLERANCES if precision == "float32" else (
        defaults.rtol, defaults.atol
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
    )
    chunk_size = int(
        _number(solver, "solver", "chunk_size", DEFAULT_CHUNK_SIZE, positive=True, integer=True)
    )
    batch_size = int(
        _number(solver, "solver", "batch_size", DEFAULT_BATCH_SIZE, positive=True, integer=True)
    )
    return SweepConfig(
        g=g,
        z_final=z_final,
        controllers=tuple(names),
        allow_pulling=allow_pulling,
        grid=grid,
        settings=settings,
        chunk_size=chunk_size,
        batch_size=min(batch_size, chunk_size),
        text=text,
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
