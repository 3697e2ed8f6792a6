"""How many XLA devices the CPU shows: one per core, set before JAX starts its backend.

XLA:CPU barely multithreads the lane loop's code, so a sweep runs one device per core
(``--xla_force_host_platform_device_count``). The count is read once, when JAX starts its
backend; this module sets it through ``XLA_FLAGS`` and imports no JAX.
"""

import os
import sys
import warnings

__all__ = ["DEVICE_COUNT_FLAG", "cpu_cores", "use_one_device_per_core"]

#: The XLA flag that sets the number of CPU devices.
DEVICE_COUNT_FLAG = "xla_force_host_platform_device_count"


def cpu_cores() -> int:
    """The cores this process may run on (its CPU affinity where the OS has one)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def _backend_started() -> bool:
    """Whether JAX has started its backend (then ``XLA_FLAGS`` is read already)."""
    if "jax" not in sys.modules:
        return False
    bridge = sys.modules.get("jax._src.xla_bridge")
    started = getattr(bridge, "backends_are_initialized", None)
    return True if started is None else bool(started())


def use_one_device_per_core() -> int | None:
    """Ask for one XLA CPU device per core in ``XLA_FLAGS``, unless it already names a
    device count (the user's choice wins). Call it before JAX starts its backend, e.g.
    first thing in a command's ``main``.

    Returns:
        The device count asked for, or None where nothing was set: ``XLA_FLAGS`` names a
        count already, or JAX has started its backend, where the flag would come too late
        (a ``RuntimeWarning`` says so, and ``XLA_FLAGS`` is left as it is).
    """
    flags = os.environ.get("XLA_FLAGS", "")
    if DEVICE_COUNT_FLAG in flags:
        return None
    count = cpu_cores()
    if _backend_started():
        warnings.warn(
            f"one XLA device per core ({count}) was asked for after JAX started its backend, "
            "so it has no effect: call use_one_device_per_core() before the first JAX "
            f"computation, or set XLA_FLAGS=--{DEVICE_COUNT_FLAG}=N before Python starts",
            RuntimeWarning,
            stacklevel=2,
        )
        return None
    os.environ["XLA_FLAGS"] = f"{flags} --{DEVICE_COUNT_FLAG}={count}".strip()
    return count
