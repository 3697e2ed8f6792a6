"""vhip_jax: JAX-vectorized region-of-attraction maps of the variable-height inverted pendulum.

Koolen, Posa and Tedrake, "Balance control using center of mass height variation:
limitations imposed by unilateral contact", IEEE-RAS Humanoids 2016.
"""

import jax

# The solver runs at tight tolerances: float64 is the default (float32 is an option per run).
jax.config.update("jax_enable_x64", True)

__version__ = "0.1.0"
