"""Simulating a set of states on every local JAX device.

States decided at ``t = 0`` (moving away, at the foot, below ground, undefined input)
never enter a solve. The others are dealt out to the devices and integrated by
:func:`vhip_jax.lane_queue.integrate_queue`: ``batch_size`` vmapped lanes per device, each
taking the next state of its device's queue as soon as its trajectory is decided, so no
lane waits for the slowest trajectory of a batch. Every call reuses one compiled function
per ``batch_size``; with several devices the queues run side by side through ``jax.pmap``.
A trajectory's arithmetic depends on its own state only (and on the compile shape), so
results do not depend on the chunk, the order of the states or the device count.
"""

import functools

import jax
import jax.numpy as jnp
import numpy as np

from vhip_jax.lane_queue import DEFAULT_REFILL_EVERY, DEFAULT_REFILL_LANES, integrate_queue
from vhip_jax.simulation import PRECISIONS, BatchResult, SolverSettings

DEFAULT_BATCH_SIZE = 256  # vmapped lanes per device (the compile shape)
QUEUE_DEPTH = 64  # states per lane and call: a call's queue holds QUEUE_DEPTH * batch_size


@functools.lru_cache(maxsize=None)
def _queue_runner(controller_name, allow_pulling, settings, batch_size, num_devices):
    """``(queues (D, capacity, 4), counts (D,), g, z_final) -> BatchResult`` of shape
    ``(D, capacity)``, one queue per device."""
    one = functools.partial(
        integrate_queue, controller_name=controller_name, allow_pulling=allow_pulling,
        settings=settings, lanes=batch_size, refill_every=DEFAULT_REFILL_EVERY,
        refill_lanes=DEFAULT_REFILL_LANES,
    )
    # pmap even for one device: the same compiled program for every device count, so that
    # results agree to the last bit (jit and pmap may contract a * b + c differently).
    return jax.pmap(one, in_axes=(0, 0, None, None), devices=jax.local_devices()[:num_devices])


class PendingStates:
    """States handed to the devices (JAX dispatches asynchronously); :meth:`result` waits."""

    def __init__(self, num_states: int, calls: list):
        self._num_states = num_states
        self._calls = calls  # (row offset, per-device rows, device outputs)

    def result(self) -> BatchResult:
        """NumPy per-state results, in the order of the states given."""
        result = None
        for offset, shares, out in self._calls:
            out = jax.tree.map(np.asarray, out)
            if result is None:
                result = jax.tree.map(
                    lambda a: np.empty((self._num_states,) + a.shape[2:], a.dtype), out
                )
            for d, share in enumerate(shares):
                for field, values in zip(result, out):
                    field[offset + share] = values[d, : share.size]
        return result


def dispatch_states(
    states,
    g: float,
    z_final: float,
    *,
    controller_name: str,
    allow_pulling: bool = False,
    settings: SolverSettings = SolverSettings(),
    batch_size: int = DEFAULT_BATCH_SIZE,
    num_devices: int | None = None,
) -> PendingStates:
    """Start simulating ``states`` (``(N, 4)``: ``x0, z0, xd0, zd0`` [m, m, m/s, m/s]) and
    return at once, so that the caller can write earlier results while the devices work.

    Args:
        g: gravitational acceleration [m/s^2].
        z_final: desired final height [m].
        controller_name: a key of ``vhip_jax.controllers.CONTROLLERS``.
        allow_pulling: apply ``u < 0`` instead of stopping with PULLED.
        settings: solver settings and tolerances.
        batch_size: vmapped lanes per device (the compile shape).
        num_devices: local devices to use (default: all).
    """
    dtype = PRECISIONS[settings.precision]
    states = np.asarray(states, dtype=dtype).reshape(-1, 4)
    available = jax.local_device_count()
    num_devices = available if num_devices is None else num_devices
    if not 1 <= num_devices <= available:
        raise ValueError(
            f"num_devices = {num_devices}: this process has {available} local JAX device(s); "
            "on the CPU, XLA_FLAGS=--xla_force_host_platform_device_count=N sets how many"
        )
    run = _queue_runner(controller_name, allow_pulling, settings, batch_size, num_devices)
    g_, zf_ = jnp.asarray(g, dtype), jnp.asarray(z_final, dtype)
    capacity = QUEUE_DEPTH * batch_size
    calls = []
    for start in range(0, max(len(states), 1), capacity * num_devices):
        block = states[start : start + capacity * num_devices]
        # Dealt out in a fixed shuffled order: every device gets about as many states to
        # integrate (not decided at t = 0) whatever the grid's pattern.
        order = np.random.default_rng(0).permutation(len(block))
        shares = [order[d::num_devices] for d in range(num_devices)]
        filler = block[:1] if len(block) else np.ones((1, 4), dtype)
        queues = np.repeat(filler[None], num_devices, axis=0).repeat(capacity, axis=1)
        for d, share in enumerate(shares):
            queues[d, : share.size] = block[share]
        counts = np.array([share.size for share in shares], np.int32)
        calls.append((start, shares, run(queues, counts, g_, zf_)))
    return PendingStates(len(states), calls)


def simulate_states(states, g: float, z_final: float, **options) -> BatchResult:
    """Simulate ``states`` (``(N, 4)``: ``x0, z0, xd0, zd0`` [m, m, m/s, m/s]) and wait for
    the NumPy per-state results; ``g`` [m/s^2], ``z_final`` [m] and the keyword ``options``
    (``controller_name``, ``allow_pulling``, ``settings``, ``batch_size``, ``num_devices``)
    as for :func:`dispatch_states`."""
    return dispatch_states(states, g, z_final, **options).result()
