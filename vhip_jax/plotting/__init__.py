"""Figures of result files and trajectories, drawn with matplotlib.

Every function takes parsed values and writes a ``.png`` or ``.pdf`` file; figures are made
without pyplot, so importing or calling these functions leaves matplotlib's backend as the
user chose it. The figures ``vhip-roa plot`` draws, by name: :mod:`vhip_jax.plotting.roa_figures`.
"""
