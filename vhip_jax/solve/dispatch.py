"""Simulating a set of states on every local JAX device.

States decided at ``t = 0`` (moving away, at the foot, below ground, undefined input)
never take a lane. The others are dealt out to the devices and integrated by
:func:`vhip_jax.solve.lane_queue.integrate_queue`: ``lanes_per_device`` vmapped lanes per
device, each taking the next state of its device's queue as soon as its trajectory is
decided, so no lane waits for the slowest trajectory of a batch. Every call reuses one
compiled function per lane count; with several devices the queues run side by side
through ``jax.pmap``. A trajectory's arithmetic depends on its own state and on the
compiled program (the lane count), not on the chunk, the order of the states or the
number of devices.

Everything here runs with JAX in float64 in the calling thread (``jax.enable_x64``, a
thread-local setting), whatever the process's ``jax_enable_x64``: a float32 sweep makes its
arrays float32 explicitly.
"""

import collections
import concurrent.futures
import functools
import os
import threading

import jax
import jax.numpy as jnp
import numpy as np

from vhip_jax.core.defaults import LANES_PER_DEVICE
from vhip_jax.core.errors import UsageError
from vhip_jax.solve.executable_cache import (
    abstract,
    cache_key,
    load_or_compile_built,
    named_for_key,
)
from vhip_jax.solve.run_time_numbers import numbers_like, program_structure, run_time_numbers
from vhip_jax.solve.settings import SolverSettings
from vhip_jax.controllers.plugins import as_controller

QUEUE_DEPTH = 64  # states per lane and call: a call's queue holds QUEUE_DEPTH * lanes


def _queue_runner(
    controller, allow_pulling, structure, lanes_per_device, num_devices, key=None, suffix=""
):
    """``(queues (D, capacity, 4), counts (D,), g, z_final, numbers) -> results`` of shape
    ``(D, capacity)``, one queue per device; ``structure`` and ``numbers`` the settings'
    (:mod:`vhip_jax.solve.run_time_numbers`); ``key`` the executable cache's, which names the
    program with ``suffix`` (:func:`~vhip_jax.solve.executable_cache.named_for_key`)."""
    # The solver's modules (and diffrax) are imported only to trace a program: one loaded
    # from the executable cache needs neither (0.75 s of a warm sweep's process).
    from vhip_jax.solve.lane_queue import (
        DEFAULT_REFILL_EVERY,
        DEFAULT_REFILL_LANES,
        integrate_queue_with,
    )

    one = functools.partial(
        integrate_queue_with,
        controller=controller,
        allow_pulling=allow_pulling,
        structure=structure,
        lanes=lanes_per_device,
        refill_every=DEFAULT_REFILL_EVERY,
        refill_lanes=DEFAULT_REFILL_LANES,
    )
    # pmap even for one device: the same compiled program for every device count, so that
    # results agree to the last bit (jit and pmap may contract a * b + c differently).
    return jax.pmap(
        named_for_key(one, key, suffix),
        in_axes=(0, 0, None, None, None),
        devices=jax.local_devices()[:num_devices],
    )


#: Compiled lane programs kept in memory. Each maps about 750 memory regions, and Linux
#: allows a process 65,530 (vm.max_map_count): past about 80 programs the next compile
#: crashed the process (a test session did). Evicted programs stay in the executable cache.
PROGRAMS_KEPT = 16


@functools.lru_cache(maxsize=PROGRAMS_KEPT)
def _queue_program(controller, allow_pulling, structure, lanes_per_device, num_devices):
    """The compiled :func:`_queue_runner` for its one argument shape and the settings'
    ``structure``: loaded from the executable cache where it was kept (no tracing, no
    compile), else compiled. The settings' numbers are its last argument."""
    dtype = np.dtype(structure.precision)
    capacity = QUEUE_DEPTH * lanes_per_device
    arguments = (
        jax.ShapeDtypeStruct((num_devices, capacity, 4), dtype),
        jax.ShapeDtypeStruct((num_devices,), jnp.int32),
        jax.ShapeDtypeStruct((), dtype),
        jax.ShapeDtypeStruct((), dtype),
        abstract(numbers_like(structure, dtype)),
    )
    devices = jax.local_devices()[:num_devices]
    key = cache_key(controller, allow_pulling, structure, lanes_per_device, devices, arguments)
    spec = (controller, allow_pulling, structure, lanes_per_device, num_devices, key)

    def make(suffix):
        return _queue_runner(*spec, suffix=suffix)

    return load_or_compile_built(make, arguments, key, devices)


#: One lock per program: a dispatch waits for a compile of its program already under way
#: (:func:`prepare_programs`) instead of compiling it a second time.
_program_locks = collections.defaultdict(threading.Lock)
_locks_guard = threading.Lock()
#: Threads that compile programs ahead (XLA:CPU compiles one program on about one core);
#: ``VHIP_JAX_COMPILE_THREADS=N`` sets another count, 0 none (each dispatch compiles its own
#: program, as where other processes keep every core busy: the test suite's workers).
PREPARE_WORKERS = 2


def prepare_workers() -> int:
    """The threads :func:`prepare_programs` uses: ``$VHIP_JAX_COMPILE_THREADS``, else
    :data:`PREPARE_WORKERS`."""
    text = os.environ.get("VHIP_JAX_COMPILE_THREADS", "").strip()
    if not text:
        return PREPARE_WORKERS
    if not text.isdigit():
        raise UsageError(
            f"VHIP_JAX_COMPILE_THREADS={text!r}: give a whole number of threads >= 0 "
            "(0: no compiling ahead)"
        )
    return int(text)


def _program(controller, allow_pulling, structure, lanes_per_device, num_devices):
    """:func:`_queue_program`, one compile per program even across threads."""
    key = (controller, allow_pulling, structure, lanes_per_device, num_devices)
    with _locks_guard:
        lock = _program_locks[key]
    with lock:
        return _queue_program(*key)


def _prepare_one(spec) -> None:
    with jax.enable_x64(True):  # thread-local: as dispatch_states compiles it
        try:
            _program(*spec)
        except Exception:  # noqa: BLE001 - the dispatch that needs it compiles it and raises
            pass


def prepare_programs(specs, ahead: bool = False) -> concurrent.futures.Executor | None:
    """Start loading or compiling the lane programs of ``specs`` (``(controller,
    allow_pulling, settings, lanes_per_device, num_devices)`` each, ``num_devices`` None for
    all) in :func:`prepare_workers` threads, and return at once: a sweep of several laws
    compiles two of them at a time instead of one after the other. A dispatch of a program
    being prepared waits for it; a program that fails here is compiled again, and its
    error raised, by the dispatch. ``ahead``: the caller has other work before its first
    dispatch (a refined sweep's closed forms), so even one program is prepared. Returns
    the thread pool (its threads end with its work; ``shutdown(cancel_futures=True)``
    drops what has not started), or None where there is nothing to prepare."""
    workers = prepare_workers()
    if workers == 0:
        return None
    available = jax.local_device_count()
    keys = []
    for controller, allow_pulling, settings, lanes, devices in specs:
        key = (
            as_controller(controller),
            allow_pulling,
            program_structure(settings),
            lanes,
            available if devices is None else devices,
        )
        if key not in keys:
            keys.append(key)
    if len(keys) < (1 if ahead else 2):
        return None  # one program: its dispatch compiles it as soon
    pool = concurrent.futures.ThreadPoolExecutor(workers, "vhip-jax-compile")
    for key in keys:
        pool.submit(_prepare_one, key)
    pool.shutdown(wait=False)
    return pool


class PendingStates:
    """States handed to the devices (JAX dispatches asynchronously); :meth:`result` waits."""

    def __init__(self, num_states: int, calls: list):
        self._num_states = num_states
        self._calls = calls  # (row offset, per-device rows, device outputs)

    @jax.enable_x64(True)
    def result(self) -> dict:
        """NumPy per-state results keyed by field name, in the order of the states given."""
        result = None
        for offset, shares, out in self._calls:
            out = jax.tree.map(np.asarray, out)
            if result is None:
                result = {
                    name: np.empty((self._num_states,) + a.shape[2:], a.dtype)
                    for name, a in out.items()
                }
            for d, share in enumerate(shares):
                for name, values in out.items():
                    result[name][offset + share] = values[d, : share.size]
        return result


@jax.enable_x64(True)
def dispatch_states(
    states,
    g: float,
    z_final: float,
    *,
    controller,
    allow_pulling: bool = False,
    settings: SolverSettings = SolverSettings(),
    lanes_per_device: int = LANES_PER_DEVICE,
    num_devices: int | None = None,
) -> PendingStates:
    """Start simulating ``states`` (``(N, 4)``: ``x0, z0, xd0, zd0`` [m, m, m/s, m/s]) and
    return at once, so that the caller can write earlier results while the devices work.

    Args:
        g: gravitational acceleration [m/s^2].
        z_final: desired final height [m].
        controller: a :class:`vhip_jax.Controller`, a built-in name or a plug-in path.
        allow_pulling: apply ``u < 0`` instead of stopping with PULLED.
        settings: solver settings and tolerances.
        lanes_per_device: vmapped lanes per device (the compile shape).
        num_devices: local devices to use (default: all).
    """
    controller = as_controller(controller)
    dtype = np.dtype(settings.precision)
    states = np.asarray(states, dtype=dtype).reshape(-1, 4)
    available = jax.local_device_count()
    num_devices = available if num_devices is None else num_devices
    if not 1 <= num_devices <= available:
        raise ValueError(
            f"num_devices = {num_devices}: this process has {available} local JAX device(s); "
            "on the CPU, XLA_FLAGS=--xla_force_host_platform_device_count=N sets how many"
        )
    structure = program_structure(settings)
    run = _program(controller, allow_pulling, structure, lanes_per_device, num_devices)
    numbers = run_time_numbers(settings, dtype)
    g_, zf_ = jnp.asarray(g, dtype), jnp.asarray(z_final, dtype)
    capacity = QUEUE_DEPTH * lanes_per_device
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
        calls.append((start, shares, run(queues, counts, g_, zf_, numbers)))
    return PendingStates(len(states), calls)


def simulate_states(states, g: float, z_final: float, **options) -> dict:
    """Simulate ``states`` (``(N, 4)``: ``x0, z0, xd0, zd0`` [m, m, m/s, m/s]) and wait for
    the NumPy per-state results, keyed by field name (``outcome``, ``min_u``, ...,
    ``final_state``); ``g`` [m/s^2], ``z_final`` [m] and the keyword ``options``
    (``controller``, ``allow_pulling``, ``settings``, ``lanes_per_device``,
    ``num_devices``) as for :func:`dispatch_states`."""
    return dispatch_states(states, g, z_final, **options).result()
