"""Sweeps: config, grid, chunk tasks, executors, the result store (journal, lock, HDF5 file)
and the sweep loop. Reading configs and result files here imports no JAX."""
