"""Where a lane-step's time goes: ablations of the lane loop and the kernels XLA runs.

On one XLA CPU device, 256 lanes, random states moving toward the foot (as
``step_cost.py``), it prints nanoseconds per trajectory-step of:

1. the lane loop as the sweep runs it, with 0 and with the default in-step samples;
2. the same without the measured result fields (an ablation: the field list is emptied,
   so the extrema are neither computed at step ends nor inside steps);
3. a bare Tsit5 step of the same vector field (fixed step, accept test, no step-size
   control, no stopping rule, no extrema) in a ``fori_loop``, with the lane axis first and
   last: what the arithmetic and XLA's loop cost alone;

then the kernels of one profiled run of (1) with the in-step samples, from
``jax.profiler`` (their count per loop iteration and the most expensive), which shows
that the loop is many small fused kernels, each a pass over the lanes.

    python experiments/step_profile.py [--controller orbital_energy] [--repeats 3]
"""

import argparse
import collections
import gzip
import json
import tempfile
import time
from pathlib import Path

import vhip_jax.float64  # noqa: F401  (before any JAX array is made)

import diffrax
import jax
import jax.numpy as jnp
import numpy as np

import vhip_jax.solve.in_step as in_step
import vhip_jax.solve.lane_queue as lane_queue
import vhip_jax.solve.problem as problem
from vhip_jax import SolverSettings, get_controller

LANES = 256


def _states(size: int):
    rng = np.random.default_rng(0)
    x0 = rng.uniform(-0.5, -0.05, size)
    xd0 = -x0 * rng.uniform(0.5, 3.0, size) * np.sqrt(9.8)
    return jnp.asarray(np.stack([x0, np.ones(size), xd0, np.zeros(size)], 1))


def _best(function, repeats: int) -> float:
    function()
    best = float("inf")
    for _ in range(repeats):
        started = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - started)
    return best


def lane_loop(controller, samples: int, repeats: int):
    """``(ns per trajectory-step, run)`` of the lane loop."""
    states = _states(16 * LANES)
    settings = SolverSettings(in_step_samples=samples)

    def run():
        return jax.block_until_ready(
            lane_queue.integrate_queue(
                states,
                jnp.int32(states.shape[0]),
                9.8,
                1.0,
                controller=controller,
                allow_pulling=False,
                settings=settings,
                lanes=LANES,
                refill_every=lane_queue.DEFAULT_REFILL_EVERY,
                refill_lanes=lane_queue.DEFAULT_REFILL_LANES,
            )
        )

    seconds = _best(run, repeats)
    steps = int(np.sum(run()["num_steps"]))
    return seconds / steps * 1e9, run


def without_measured_fields(controller, samples: int, repeats: int) -> float:
    """The lane loop with no measured result field (the module-level lists emptied)."""
    saved = lane_queue.MEASURED_FIELDS, problem.MEASURED_FIELDS, in_step.MEASURED_FIELDS
    lane_queue.MEASURED_FIELDS = problem.MEASURED_FIELDS = in_step.MEASURED_FIELDS = ()
    jax.clear_caches()  # the field list is not part of the jit cache key
    try:
        return lane_loop(controller, samples, repeats)[0]
    finally:
        lane_queue.MEASURED_FIELDS, problem.MEASURED_FIELDS, in_step.MEASURED_FIELDS = saved
        jax.clear_caches()


def bare_step(controller, lane_axis: int, repeats: int, steps: int = 2000) -> float:
    """ns per lane-step of a fixed-step Tsit5 with an accept test, nothing else."""
    tableau = diffrax.Tsit5.tableau
    params = problem.ControlParameters(9.8, 1.0, 1.0)

    def field(y):
        u = controller.command(y[:4], params)
        return jnp.stack([y[2], y[3], y[0] * u, -9.8 + y[1] * u, y[2] / y[0]])

    def step(y, h):
        ks = [field(y)]
        for a in tableau.a_lower:
            ks.append(field(y + h * sum(float(w) * k for w, k in zip(a, ks) if w != 0)))
        y1 = y + h * sum(float(w) * k for w, k in zip(tableau.b_sol, ks) if w != 0)
        e = h * sum(float(w) * k for w, k in zip(tableau.b_error, ks) if w != 0)
        error = jnp.sqrt(jnp.mean((e / (1e-8 + 1e-6 * jnp.abs(y1))) ** 2))
        return jnp.where(error < 1, y1, y)

    batched = jax.vmap(step, in_axes=(lane_axis, None), out_axes=lane_axis)
    loop = jax.jit(lambda y: jax.lax.fori_loop(0, steps, lambda i, y: batched(y, 1e-4), y))
    rng = np.random.default_rng(0)
    y0 = np.tile([-0.3, 1.0, 1.0, 0.0, np.log(0.3)], (LANES, 1)) + 1e-3 * rng.random((LANES, 5))
    y0 = jnp.asarray(y0 if lane_axis == 0 else y0.T.copy())
    seconds = _best(lambda: jax.block_until_ready(loop(y0)), repeats)
    return seconds / steps / LANES * 1e9


def kernel_profile(run, top: int = 12):
    """``(kernels run at every step, [(name, share of kernel time)])``: the kernels run at
    least half as often as the most frequent one are those of the step loop."""
    run()  # compiled before the trace (the ablations cleared JAX's caches)
    with tempfile.TemporaryDirectory() as directory:
        jax.profiler.start_trace(directory)
        run()
        jax.profiler.stop_trace()
        trace = sorted(Path(directory).rglob("*.trace.json.gz"))[-1]
        events = json.load(gzip.open(trace))["traceEvents"]
    durations, counts = collections.Counter(), collections.Counter()
    for event in events:
        name = event.get("name", "")
        if event.get("ph") == "X" and ("fusion" in name or name.startswith(("copy", "select"))):
            durations[name] += event["dur"]
            counts[name] += 1
    iterations = max(counts.values()) if counts else 1
    per_iteration = sum(1 for name in counts if counts[name] >= iterations // 2)
    total = sum(durations.values()) or 1
    return per_iteration, [(name, d / total) for name, d in durations.most_common(top)]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--controller", default="orbital_energy")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    controller = get_controller(args.controller)
    samples = SolverSettings().in_step_samples
    print(f"# {args.controller}, {LANES} lanes, one XLA CPU device, ns per trajectory-step")
    cost0, _ = lane_loop(controller, 0, args.repeats)
    cost, run = lane_loop(controller, samples, args.repeats)
    print(f"lane loop, step ends only            {cost0:6.0f}")
    print(f"lane loop, {samples} in-step samples         {cost:6.0f}")
    bare0 = without_measured_fields(controller, 0, args.repeats)
    print(f"  without measured fields, 0 samples {bare0:6.0f}")
    print(
        f"  without measured fields, {samples} samples "
        f"{without_measured_fields(controller, samples, args.repeats):6.0f}"
    )
    print(f"bare Tsit5 step, lanes first         {bare_step(controller, 0, args.repeats):6.1f}")
    print(f"bare Tsit5 step, lanes last          {bare_step(controller, -1, args.repeats):6.1f}")
    launches, kernels = kernel_profile(run)
    print(
        f"\n# kernels of the lane loop ({samples} samples): {launches} run at every step;"
        " the most expensive:"
    )
    for name, share in kernels:
        print(f"{share:6.1%}  {name}")


if __name__ == "__main__":
    main()
