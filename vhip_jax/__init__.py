"""vhip_jax: JAX-vectorized region-of-attraction maps of the variable-height inverted pendulum.

Koolen, Posa and Tedrake, "Balance control using center of mass height variation:
limitations imposed by unilateral contact", IEEE-RAS Humanoids 2016.

The public API is listed here. Names load on first use, so that reading a config or a
result file does not start JAX. The numerics run in float64 through ``jax.enable_x64`` in
the calling thread and leave the process's ``jax_enable_x64`` as the user set it.
"""

import importlib

#: Public name -> module that defines it.
_PUBLIC = {
    "CLOSED_FORMS": "vhip_jax.closed_forms",
    "CONTROLLERS": "vhip_jax.controllers",
    "RESULT_FIELDS": "vhip_jax.core.result_fields",
    "BalanceTolerances": "vhip_jax.core.outcomes",
    "ClosedForm": "vhip_jax.closed_forms",
    "ConfigError": "vhip_jax.core.errors",
    "ControlParameters": "vhip_jax.core.model",
    "Controller": "vhip_jax.controllers",
    "DamagedResultFile": "vhip_jax.core.errors",
    "ResultFileBusy": "vhip_jax.core.errors",
    "DaskExecutor": "vhip_jax.sweep.dask_executor",
    "LocalExecutor": "vhip_jax.sweep.local_executor",
    "Outcome": "vhip_jax.core.outcomes",
    "OutputPathError": "vhip_jax.core.errors",
    "ResultField": "vhip_jax.core.result_fields",
    "ResultFileError": "vhip_jax.core.errors",
    "SolverSettings": "vhip_jax.solve.settings",
    "SweepConfig": "vhip_jax.sweep.config",
    "SweepResult": "vhip_jax.sweep.result_reader",
    "Trajectory": "vhip_jax.solve.trajectory",
    "UnknownNameError": "vhip_jax.core.errors",
    "UsageError": "vhip_jax.core.errors",
    "VhipError": "vhip_jax.core.errors",
    "compare_result": "vhip_jax.analysis.comparison",
    "get_closed_form": "vhip_jax.closed_forms",
    "get_controller": "vhip_jax.controllers",
    "load_config": "vhip_jax.sweep.config",
    "open_result": "vhip_jax.analysis.xarray_result",
    "outcome_names": "vhip_jax.analysis.xarray_result",
    "parse_config": "vhip_jax.sweep.config",
    "plot_outcomes": "vhip_jax.plotting.xarray_outcomes",
    "read_result_file": "vhip_jax.sweep.result_reader",
    "run_sweep": "vhip_jax.sweep.run",
    "simulate_states": "vhip_jax.solve.dispatch",
    "simulate_trajectory": "vhip_jax.solve.trajectory",
}

__all__ = sorted(_PUBLIC) + ["__version__"]


def __getattr__(name: str):
    if name == "__version__":
        from vhip_jax.core.version import package_version

        return package_version()
    if name in _PUBLIC:
        value = getattr(importlib.import_module(_PUBLIC[name]), name)
        globals()[name] = value  # later lookups skip this function
        return value
    raise AttributeError(f"module 'vhip_jax' has no attribute {name!r}")


def __dir__():
    return __all__
