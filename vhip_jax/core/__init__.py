"""The core: the model, the grid and its slices, the foot, the limits, the outcomes, the
per-state result fields, the errors and the defaults. No JAX configuration, no matplotlib."""
