"""vhip_jax: JAX-vectorized region-of-attraction maps of the variable-height inverted pendulum.

Koolen, Posa and Tedrake, "Balance control using center of mass height variation:
limitations imposed by unilateral contact", IEEE-RAS Humanoids 2016.
"""

import jax

# The solver runs at tight tolerances: float64 is the default (float32 is an option per run).
jax.config.update("jax_enable_x64", True)

__version__ = "0.1.0"

# The public API in one place.
from vhip_jax.batch_runner import simulate_states  # noqa: E402
from vhip_jax.config import SweepConfig, load_config, parse_config  # noqa: E402
from vhip_jax.controllers import CONTROLLERS, Controller, get_controller  # noqa: E402
from vhip_jax.outcomes import BalanceTolerances, Outcome  # noqa: E402
from vhip_jax.results_file import SweepResult, read_result_file  # noqa: E402
from vhip_jax.simulation import SolverSettings, Trajectory, simulate_trajectory  # noqa: E402
from vhip_jax.sweep import run_sweep  # noqa: E402

__all__ = [
    "CONTROLLERS",
    "BalanceTolerances",
    "Controller",
    "Outcome",
    "SolverSettings",
    "SweepConfig",
    "SweepResult",
    "Trajectory",
    "get_controller",
    "load_config",
    "parse_config",
    "read_result_file",
    "run_sweep",
    "simulate_states",
    "simulate_trajectory",
]
