"""Integration: the problem, one trajectory, the unrolled Runge-Kutta step, the lane loop
and the dispatch of states to the devices. ``settings`` imports no JAX; every other module
here switches JAX to float64 (:mod:`vhip_jax.float64`)."""
