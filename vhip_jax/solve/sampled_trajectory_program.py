"""The traced code of one sampled trajectory (:mod:`.sampled_trajectory` compiles it, or
loads it from the executable cache without importing this module, the lane program's
modules or diffrax)."""

from typing import NamedTuple

import jax
import jax.numpy as jnp

from vhip_jax.core.model import lever_state, normalized_leg_force
from vhip_jax.core.outcomes import UNDECIDED
from vhip_jax.solve.held_flow import held_flow
from vhip_jax.solve.run_time_numbers import with_numbers
from vhip_jax.solve.sampled_lanes import (
    held_command,
    initial_sampled_result,
    next_sample,
    sampled_law,
    start_sampled_lane,
)
from vhip_jax.solve.sampled_trajectory import POINTS_PER_INTERVAL


def _capacity(max_points: int) -> int:
    """Samples kept in the buffer: ``max_points`` less the deciding point, even (a full
    buffer is halved)."""
    return max(2, (max_points - 1) // 2 * 2)


#: The value of a buffer's row that holds no sample.
_EMPTY = {"t": jnp.inf, "state": 0.0, "u": 0.0, "r": 0.0}


class _Carry(NamedTuple):
    run: object  # the lane's run (sampled_lanes._Run)
    outcome: jnp.ndarray
    kept: dict  # the kept samples: t, state, u, r (capacity rows; t = inf where none)
    stride: jnp.ndarray  # every stride-th sample is kept (int32, a power of 2)
    u: jnp.ndarray  # the command of the last sample taken
    r: jnp.ndarray


def sampled_arrays(
    state0, g, z_final, numbers, *, controller, allow_pulling, structure, max_points
):
    settings = with_numbers(structure, numbers)
    law = sampled_law(controller, settings, allow_pulling)
    initial = initial_sampled_result(state0, g, z_final, controller, allow_pulling, settings)
    lane = start_sampled_lane(state0, g, z_final, law)
    args = lane.args
    dtype = lane.run.state.dtype
    capacity = _capacity(max_points)

    def command(run):
        u, r = held_command(run, args, law)
        return u, jnp.zeros_like(u) if r is None else r

    def halved(kept, stride):
        """Every other kept sample: the buffer is full."""
        half = capacity // 2
        return {
            name: jnp.concatenate([values[0::2], jnp.full_like(values[:half], _EMPTY[name])])
            for name, values in kept.items()
        }, stride * 2

    def body(carry: _Carry) -> _Carry:
        run, stride = carry.run, carry.stride
        u, r = command(run)
        keep = run.k % stride == 0
        full = keep & (run.k // stride >= capacity)
        kept, stride = jax.lax.cond(full, halved, lambda *c: c, carry.kept, stride)
        index = jnp.where(keep, run.k // stride, capacity)  # out of bounds: dropped
        values = {"t": run.t, "state": run.state, "u": u, "r": r}
        kept = {name: kept[name].at[index].set(values[name], mode="drop") for name in kept}
        run, outcome = next_sample(run, args, law)
        return _Carry(run, outcome, kept, stride, u, r)

    u0, r0 = command(lane.run)
    start = _Carry(
        run=lane.run,
        outcome=initial["outcome"].astype(jnp.int8),
        kept={
            "t": jnp.full((capacity,), jnp.inf, dtype),
            "state": jnp.zeros((capacity, 4), dtype),
            "u": jnp.zeros((capacity,), dtype),
            "r": jnp.zeros((capacity,), dtype),
        },
        stride=jnp.int32(1),
        u=u0,
        r=r0,
    )
    end = jax.lax.while_loop(lambda c: c.outcome == UNDECIDED, body, start)
    kept, run = end.kept, end.run

    def leg_force(state, u, r):
        lever = lever_state(state, None if controller.cop is None else r)
        return normalized_leg_force(lever, u, g)

    # The interior points of each kept interval, on the exact held flow.
    count = jnp.sum(jnp.isfinite(kept["t"]))
    index = jnp.arange(capacity)
    t_next = jnp.where(index + 1 < count, jnp.roll(kept["t"], -1), run.t)
    decided_inside = (count == 0) | (kept["t"][jnp.maximum(count - 1, 0)] != run.t)
    intervals = jnp.maximum(count - 1 + decided_inside, 1)
    n = jnp.clip((max_points - 1) // intervals, 1, POINTS_PER_INTERVAL)
    n = jnp.where(end.stride == 1, n, 1)
    period = (1.0 / settings.control_rate).astype(dtype)
    j = jnp.arange(1, POINTS_PER_INTERVAL, dtype=dtype)
    tau = jnp.broadcast_to(j * period / n.astype(dtype), (capacity, POINTS_PER_INTERVAL - 1))
    t_inner = kept["t"][:, None] + tau
    valid = (j[None, :] < n) & (t_inner < t_next[:, None]) & (index < count)[:, None]

    def flow(state, u, r, tau):
        return held_flow(state, u, None if controller.cop is None else r, g, tau, law.pulling)

    inner_state = jax.vmap(jax.vmap(flow, in_axes=(None, None, None, 0)), in_axes=(0, 0, 0, 0))(
        kept["state"], kept["u"], kept["r"], tau
    )
    inner = {
        "t": t_inner,
        "state": inner_state,
        "u": jnp.broadcast_to(kept["u"][:, None], tau.shape),
        "r": jnp.broadcast_to(kept["r"][:, None], tau.shape),
        "valid": valid,
    }
    inner["leg_force"] = jax.vmap(jax.vmap(leg_force))(inner["state"], inner["u"], inner["r"])
    kept = {**kept, "leg_force": jax.vmap(leg_force)(kept["state"], kept["u"], kept["r"])}
    final = {"t": run.t, "state": run.state, "u": end.u, "r": end.r}
    final["leg_force"] = leg_force(run.state, end.u, end.r)
    return {
        "kept": kept,
        "inner": inner,
        "final": final,
        "outcome": end.outcome,
        "num_samples": run.k,
        "stride": end.stride,
    }
