"""Figures of result files and trajectories (matplotlib, non-interactive Agg backend).
Every function takes parsed values and writes a ``.png`` or ``.pdf`` file."""
