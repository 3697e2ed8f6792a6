"""The queue machinery of the lane programs: trajectories on a fixed set of vmapped lanes,
each lane taking the next state of the queue once its trajectory is decided.

Shared by the Runge-Kutta lanes (:mod:`.lane_queue`) and the sampled-control lanes
(:mod:`.sampled_lanes`): what a lane is and how it steps is theirs; the queue order, the
refills and the writing of results are here.
"""

import jax
import jax.numpy as jnp

from vhip_jax.core.outcomes import IDLE_LANE, UNDECIDED
from vhip_jax.solve.problem import augmented_state, start_state, trajectory_args


def select_lanes(mask, new, old):
    """Per-lane choice between two pytrees whose leaves have the lane axis first."""

    def one(a, b):
        return jnp.where(mask.reshape(mask.shape + (1,) * (a.ndim - 1)), a, b)

    return jax.tree.map(one, new, old)


def initial_result(state0, g, z_final, parts, controller) -> dict:
    """Result at ``t = 0``: decided there (moving away, at the foot, below ground, undefined
    input), or ``UNDECIDED``; ``parts`` holds the problem's ``measure``, ``decide`` and
    ``foot``."""
    state0 = start_state(state0)
    args = trajectory_args(controller, state0, g, z_final, parts.foot)
    u, measured = parts.measure(augmented_state(state0, args.cop_initial), args)
    return {
        "outcome": parts.decide(state0, args, u),
        **measured,
        "t_end": jnp.zeros_like(state0[0]),
        "num_steps": jnp.int32(0),
        "final_state": state0,
    }


def initial_results(queue, count, g, z_final, parts, controller, block) -> dict:
    """:func:`initial_result` of the first ``count`` rows, ``block`` rows at a time (so a
    short queue costs little); rows past the last block are left zero."""

    def one_block(rows):
        return jax.vmap(lambda state0: initial_result(state0, g, z_final, parts, controller))(rows)

    def fill(i, results):
        start = i * block
        values = one_block(jax.lax.dynamic_slice_in_dim(queue, start, block))
        return jax.tree.map(
            lambda out, v: jax.lax.dynamic_update_slice_in_dim(out, v, start, 0), results, values
        )

    shapes = jax.eval_shape(one_block, queue[:block])
    empty = jax.tree.map(lambda a: jnp.zeros((queue.shape[0],) + a.shape[1:], a.dtype), shapes)
    return jax.lax.fori_loop(0, (count + block - 1) // block, fill, empty)


def run_lanes(
    queue, count, initial, *, start, step, result, lanes, refill_every, refill_lanes
) -> dict:
    """The queue of ``queue``'s first ``count`` rows run on ``lanes`` refilled lanes.

    Args:
        queue: ``(capacity, 4)`` initial states.
        count: rows to simulate (dynamic).
        initial: the results at ``t = 0`` (per row, leaves with the row axis first); a row
            whose ``"outcome"`` is UNDECIDED there takes a lane, the others keep these.
        start: ``rows -> lanes``, the lanes at the start of ``rows`` (vmapped; a lane is a
            named tuple with at least ``slot`` and ``outcome``).
        step: ``lanes -> lanes``, one step of every lane (vmapped); applied where a lane
            runs (``outcome`` UNDECIDED).
        result: ``lanes -> dict``, a lane's results, keyed as ``initial``.
        lanes, refill_every, refill_lanes: as for :func:`integrate_queue_with`.

    Returns:
        ``initial`` with the rows that took a lane replaced by their lanes' results.
    """
    capacity = queue.shape[0]
    refill_width = min(refill_lanes, lanes)
    to_solve = (jnp.arange(capacity) < count) & (initial["outcome"] == UNDECIDED)
    # The rows to integrate, in queue order, then ``capacity`` (no row).
    (order,) = jnp.nonzero(to_solve, size=capacity, fill_value=capacity)
    num_to_solve = jnp.sum(to_solve, dtype=jnp.int32)

    def started(position, gets):
        """Lanes at the start of row ``order[position]`` where ``gets``, idle elsewhere."""
        slot = jnp.where(gets, order[jnp.minimum(position, capacity - 1)], capacity).astype(
            jnp.int32
        )
        fresh = start(queue[jnp.minimum(slot, capacity - 1)])
        return fresh._replace(
            slot=slot, outcome=jnp.where(gets, fresh.outcome, jnp.int8(IDLE_LANE))
        )

    def write(lane, results):
        """Store the results of the lanes whose trajectory ended; they become idle."""
        ended = (lane.outcome != UNDECIDED) & (lane.slot < capacity)
        # Other lanes write out of bounds, which drops the write.
        index = jnp.where(ended, lane.slot, capacity)
        results = jax.tree.map(
            lambda out, value: out.at[index].set(value, mode="drop"), results, result(lane)
        )
        idle = lane._replace(
            slot=jnp.where(ended, capacity, lane.slot),
            outcome=jnp.where(ended, jnp.int8(IDLE_LANE), lane.outcome),
        )
        return idle, results

    def refill(lane, taken):
        """Up to ``refill_width`` idle lanes take the next states; the others wait for the next
        refill. Starting only those keeps a refill's cost a fraction of a step's."""
        (lane_index,) = jnp.nonzero(lane.outcome != UNDECIDED, size=refill_width, fill_value=lanes)
        position = taken + jnp.arange(refill_width, dtype=jnp.int32)
        gets = (lane_index < lanes) & (position < num_to_solve)
        # A lane index of ``lanes`` (fewer idle lanes than ``refill_width``) is dropped.
        lane = jax.tree.map(
            lambda a, b: a.at[lane_index].set(b, mode="drop"), lane, started(position, gets)
        )
        return lane, taken + jnp.sum(gets, dtype=jnp.int32)

    def running(lane):
        return lane.outcome == UNDECIDED

    def steps(lane):
        return jax.lax.fori_loop(
            0,
            refill_every,
            lambda _, lane: select_lanes(running(lane), step(lane), lane),
            lane,
        )

    def cond(carry):
        lane, taken, _ = carry
        return jnp.any(running(lane)) | (taken < num_to_solve)

    def body(carry):
        # The results live outside the ``cond``: carried through one, they were copied
        # at each refill (a cost that grew with the queue's capacity).
        lane, taken, results = carry
        lane, results = write(steps(lane), results)
        lane, taken = jax.lax.cond(taken < num_to_solve, refill, lambda *c: c, lane, taken)
        return lane, taken, results

    # Every lane starts idle (zeros, never stepped or written) and is filled by refills, so
    # that every trajectory starts from the same compiled code (a start at another
    # width rounds differently).
    shapes = jax.eval_shape(start, queue[:lanes])
    lane = jax.tree.map(lambda a: jnp.zeros(a.shape, a.dtype), shapes)._replace(
        slot=jnp.full(lanes, capacity, jnp.int32),
        outcome=jnp.full(lanes, IDLE_LANE, jnp.int8),
    )
    lane, taken = jax.lax.fori_loop(
        0, -(-lanes // refill_width), lambda _, c: refill(*c), (lane, jnp.int32(0))
    )
    _, _, results = jax.lax.while_loop(cond, body, (lane, taken, initial))
    return results
