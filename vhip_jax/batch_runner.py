"""Simulating a set of states in fixed-size vmapped batches, over every local JAX device.

States decided at ``t = 0`` (moving away from the foot, at the foot, below ground, ...)
are filled in directly; only the others go through the solver, packed into full batches
of ``batch_size`` (the last one padded) so that every call reuses one compiled function.
With several local devices, groups of batches run side by side through ``jax.pmap``.
"""

import functools

import jax
import jax.numpy as jnp
import numpy as np

from vhip_jax.outcomes import UNDECIDED
from vhip_jax.simulation import (
    BatchResult,
    SolverSettings,
    decided_at_start,
    initial_outcomes,
    simulate_batch,
)


@functools.lru_cache(maxsize=None)
def _device_parallel(controller_name, allow_pulling, settings, num_devices):
    one = functools.partial(
        simulate_batch, controller_name=controller_name, allow_pulling=allow_pulling,
        settings=settings,
    )
    return jax.pmap(one, in_axes=(0, None, None), devices=jax.local_devices()[:num_devices])


def _pad(states: np.ndarray, size: int) -> np.ndarray:
    if len(states) == size:
        return states
    return np.concatenate([states, np.repeat(states[:1], size - len(states), axis=0)])


def _initial_codes(states, g, z_final, controller_name, allow_pulling, settings, batch_size):
    codes = []
    for start in range(0, len(states), batch_size):
        part = states[start : start + batch_size]
        padded = jnp.asarray(_pad(part, batch_size))
        out = initial_outcomes(
            padded, g, z_final, controller_name=controller_name,
            allow_pulling=allow_pulling, settings=settings,
        )
        codes.append(np.asarray(out)[: len(part)])
    return np.concatenate(codes)


def simulate_states(
    states: np.ndarray,
    g: float,
    z_final: float,
    *,
    controller_name: str,
    allow_pulling: bool,
    settings: SolverSettings,
    batch_size: int,
    num_devices: int | None = None,
) -> BatchResult:
    """Simulate ``states`` (``(N, 4)``) and return NumPy per-state results.

    Args:
        batch_size: states per vmapped solve (the compile shape).
        num_devices: local devices to use (default: all).
    """
    states = np.asarray(states, dtype=np.float64)
    num_devices = num_devices or jax.local_device_count()
    g_, zf_ = jnp.asarray(g, jnp.float64), jnp.asarray(z_final, jnp.float64)
    codes = _initial_codes(states, g_, zf_, controller_name, allow_pulling, settings, batch_size)
    result = {k: np.array(v) for k, v in decided_at_start(states, g_, zf_, controller_name, codes)._asdict().items()}
    todo = np.flatnonzero(codes == UNDECIDED)
    group = batch_size * num_devices
    for start in range(0, len(todo), group):
        index = todo[start : start + group]
        padded = _pad(states[index], group)
        if num_devices > 1:
            run = _device_parallel(controller_name, allow_pulling, settings, num_devices)
            out = run(jnp.asarray(padded.reshape(num_devices, batch_size, 4)), g_, zf_)
            out = [np.asarray(v).reshape((group,) + v.shape[2:]) for v in out]
        else:
            out = simulate_batch(
                jnp.asarray(padded), g_, zf_, controller_name=controller_name,
                allow_pulling=allow_pulling, settings=settings,
            )
            out = [np.asarray(v) for v in out]
        for name, values in zip(BatchResult._fields, out):
            result[name][index] = values[: len(index)]
    return BatchResult(**result)
