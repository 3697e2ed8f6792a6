"""Simulating a set of states in fixed-size vmapped batches, over every local JAX device.

Under ``vmap`` a solve runs until its slowest lane is done, so the solve is cut into
segments of ``segment_steps`` steps: after each, finished trajectories leave and the
undecided ones are packed into full batches of ``batch_size`` (the last one padded) for
the next segment. States decided at ``t = 0`` never enter a solve. Every call reuses one
compiled function per batch shape; with several local devices, groups of batches run
side by side through ``jax.pmap``. Each trajectory's path depends on its own state only,
so results do not depend on the batch, the chunk or the device count.
"""

import functools

import jax
import jax.numpy as jnp
import numpy as np

from vhip_jax.outcomes import UNDECIDED, Outcome
from vhip_jax.simulation import (
    PRECISIONS,
    BatchResult,
    Progress,
    SolverSettings,
    advance_batch,
    batch_result,
    start_batch,
)

DEFAULT_BATCH_SIZE = 512  # states per vmapped solve (the compile shape)


@functools.lru_cache(maxsize=None)
def _device_parallel(function, controller_name, allow_pulling, settings, num_devices, in_axes):
    one = functools.partial(
        function, controller_name=controller_name, allow_pulling=allow_pulling,
        settings=settings,
    )
    return jax.pmap(one, in_axes=in_axes, devices=jax.local_devices()[:num_devices])


def _pad(values: np.ndarray, size: int) -> np.ndarray:
    if len(values) == size:
        return values
    return np.concatenate([values, np.repeat(values[:1], size - len(values), axis=0)])


def _tree_take(tree, index):
    return jax.tree.map(lambda a: a[index], tree)


def _slots(count: int, batch_size: int, num_devices: int) -> np.ndarray:
    """Rows of a ``num_devices x batch_size`` group that hold ``count`` real lanes, spread
    evenly over the devices (a batch takes as long as its slowest lane)."""
    per_device = -(-count // num_devices)
    rows = np.arange(num_devices)[:, None] * batch_size + np.arange(per_device)[None, :]
    return rows.ravel()[:count]


def _place(tree, index, slots, group, filler):
    """A group-sized copy of ``tree[index]`` with the real rows at ``slots``."""

    def one(values, fill):
        out = np.repeat(values[index[:1]], group, axis=0)
        if fill is not None:
            out[...] = fill
        out[slots] = values[index]
        return out

    return jax.tree.map(one, tree, filler)


class _Batches:
    """Runs a jitted batch function on groups of ``num_devices`` batches."""

    def __init__(self, controller_name, allow_pulling, settings, batch_size, num_devices):
        self.static = dict(
            controller_name=controller_name, allow_pulling=allow_pulling, settings=settings
        )
        self.batch_size = batch_size
        self.num_devices = num_devices
        self.group = batch_size * num_devices

    def __call__(self, function, in_axes, *arrays, g, z_final):
        """Apply ``function`` to the leading-axis arrays (each a pytree of ``group`` rows)."""
        if self.num_devices == 1:
            out = function(*arrays, g, z_final, **self.static)
            return jax.tree.map(np.asarray, out)
        run = _device_parallel(function, *self.static.values(), self.num_devices, in_axes)
        shaped = jax.tree.map(
            lambda a: a.reshape((self.num_devices, self.batch_size) + a.shape[1:]), arrays
        )
        out = run(*shaped, g, z_final)
        return jax.tree.map(lambda a: np.asarray(a).reshape((self.group,) + a.shape[2:]), out)


def simulate_states(
    states,
    g: float,
    z_final: float,
    *,
    controller_name: str,
    allow_pulling: bool = False,
    settings: SolverSettings = SolverSettings(),
    batch_size: int = DEFAULT_BATCH_SIZE,
    num_devices: int | None = None,
) -> BatchResult:
    """Simulate ``states`` (``(N, 4)``: ``x0, z0, xd0, zd0`` [m, m, m/s, m/s]).

    Args:
        g: gravitational acceleration [m/s^2].
        z_final: desired final height [m].
        controller_name: a key of ``vhip_jax.controllers.CONTROLLERS``.
        allow_pulling: apply ``u < 0`` instead of stopping with PULLED.
        settings: solver settings and tolerances.
        batch_size: states per vmapped solve (the compile shape).
        num_devices: local devices to use (default: all).

    Returns:
        NumPy per-state results.
    """
    dtype = PRECISIONS[settings.precision]
    states = np.asarray(states, dtype=dtype).reshape(-1, 4)
    num_devices = num_devices or jax.local_device_count()
    batches = _Batches(controller_name, allow_pulling, settings, batch_size, num_devices)
    g_, zf_ = jnp.asarray(g, dtype), jnp.asarray(z_final, dtype)
    group = batches.group

    # Cheap, and always on one device: the same compiled code for every device count.
    parts = []
    for start in range(0, len(states), batch_size):
        part = _pad(states[start : start + batch_size], batch_size)
        out = jax.tree.map(np.asarray, start_batch(jnp.asarray(part), g_, zf_, **batches.static))
        # Sliced as NumPy arrays: slicing JAX arrays would compile once per length.
        parts.append(_tree_take(out, slice(0, min(batch_size, len(states) - start))))
    progress = jax.tree.map(lambda *a: np.concatenate(a), *parts)

    # Padding lanes carry a decided outcome, so they take the benign path and stop at once.
    padding = jax.tree.map(lambda _: None, progress)._replace(outcome=np.int8(Outcome.BALANCED))
    alive = np.flatnonzero(progress.outcome == UNDECIDED)
    while alive.size:
        for start in range(0, alive.size, group):
            index = alive[start : start + group]
            slots = _slots(index.size, batch_size, num_devices)
            out = batches(
                advance_batch, (0, 0, None, None),
                _place(states, index, slots, group, None),
                _place(progress, index, slots, group, padding),
                g=g_, z_final=zf_,
            )
            for field, values in zip(Progress._fields, out):
                jax.tree.map(
                    lambda dst, src: dst.__setitem__(index, src[slots]),
                    getattr(progress, field), values,
                )
        alive = alive[progress.outcome[alive] == UNDECIDED]
    return batch_result(progress)
