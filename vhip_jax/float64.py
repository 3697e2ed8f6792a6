"""Importing this module switches JAX to float64, where the numerics start.

The solver runs at tight tolerances, so float64 is the default (``[solver] precision =
"float32"`` is an option per sweep). Every module that computes with JAX imports this one
first; reading configs and result files never does, and so never starts JAX.
"""

import jax

jax.config.update("jax_enable_x64", True)
