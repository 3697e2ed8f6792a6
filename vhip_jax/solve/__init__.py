"""Integration: the problem, one trajectory, the unrolled Runge-Kutta step, the lane loop
and the dispatch of states to the devices. ``settings`` imports no JAX. The entry points
(``dispatch.dispatch_states``, ``trajectory.simulate_trajectory``) run in float64 through
``jax.enable_x64`` in the calling thread and leave the process's ``jax_enable_x64`` alone;
``solver_adapter`` holds what they use of diffrax and equinox beyond the documented API."""
