"""Chunk seconds under pipelining: shares of the wall time, compile charged to its chunk."""

import time

import numpy as np
import pytest

from vhip_jax import sweep
from vhip_jax.chunk_task import PendingChunk
from vhip_jax.simulation import BatchResult

COMPILE = 1.0  # [s] the first chunk of each controller
DEVICE = 0.2  # [s] device work per chunk, one chunk at a time


class _Clock:
    def __init__(self):
        self.now = 0.0
        self.device_free = 0.0

    def __call__(self):
        return self.now


class _DeviceWork:
    """Results that are ready once the (serial) device has done this chunk's work."""

    def __init__(self, clock):
        self.clock = clock
        clock.device_free = max(clock.device_free, clock.now) + DEVICE
        self.ready = clock.device_free

    def result(self):
        self.clock.now = max(self.clock.now, self.ready)
        one = np.zeros(1)
        return BatchResult(
            np.zeros(1, np.int8), one, one, one, one, np.zeros(1, np.int32), np.zeros((1, 4))
        )


def test_each_chunk_is_charged_its_own_compile_and_the_shares_add_up(monkeypatch):
    clock = _Clock()
    monkeypatch.setattr(time, "perf_counter", clock)
    compiled = set()

    def fake_start_chunk(config_text, controller, chunk, num_devices):
        started = clock.now
        if controller not in compiled:  # the dispatch compiles, the devices keep working
            compiled.add(controller)
            clock.now += COMPILE
        return PendingChunk(_DeviceWork(clock), clock.now - started)

    monkeypatch.setattr(sweep, "start_chunk", fake_start_chunk)
    tasks = [("a", 0), ("a", 1), ("b", 0), ("b", 1)]
    seconds = {
        (controller, chunk): s for controller, chunk, _, s in sweep.LocalExecutor().run("", tasks)
    }
    assert seconds[("a", 0)] == pytest.approx(COMPILE + DEVICE)
    assert seconds[("b", 0)] == pytest.approx(COMPILE + DEVICE)  # not charged to a's last
    assert seconds[("b", 1)] == pytest.approx(DEVICE)
    assert sum(seconds.values()) == pytest.approx(clock.now)  # a partition of the wall time
