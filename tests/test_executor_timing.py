"""Chunk seconds under pipelining: shares of the wall time, compile charged to its chunk."""

import time

import numpy as np
import pytest

import vhip_jax
from vhip_jax.core.result_fields import FIELDS_BY_NAME, SOLVER_FIELDS
from vhip_jax.sweep import local_executor
from vhip_jax.sweep.chunk_task import PendingChunk

COMPILE = 1.0  # [s] the first chunk of each controller
DEVICE = 0.2  # [s] device work per chunk, one chunk at a time


class Clock:
    def __init__(self):
        self.now = 0.0
        self.device_free = 0.0

    def __call__(self):
        return self.now


class DeviceWork:
    """Results that are ready once the (serial) device has done this chunk's work."""

    def __init__(self, clock):
        self.clock = clock
        clock.device_free = max(clock.device_free, clock.now) + DEVICE
        self.ready = clock.device_free

    def result(self):
        self.clock.now = max(self.clock.now, self.ready)
        # One state's results, as the solver gives them.
        solved = {name: np.zeros(1, FIELDS_BY_NAME[name].dtype) for name in SOLVER_FIELDS}
        return {**solved, "final_state": np.zeros((1, 4))}


def _fake_devices(monkeypatch, clock, compiled, per_dispatch):
    """Dispatches that compile once per controller, then keep the device busy for DEVICE
    seconds per chunk."""

    def fake_start_chunks(config_text, controller, chunks, num_devices):
        started = clock.now
        if controller not in compiled:  # the dispatch compiles, the devices keep working
            compiled.add(controller)
            clock.now += COMPILE
        works = [DeviceWork(clock) for _ in chunks]
        return [
            PendingChunk(work, clock.now - started if i == 0 else 0.0)
            for i, work in enumerate(works)
        ]

    monkeypatch.setattr(local_executor, "start_chunks", fake_start_chunks)
    monkeypatch.setattr(local_executor, "chunks_per_dispatch", lambda *a: per_dispatch)
    # The fake dispatches compile themselves: nothing is prepared ahead.
    monkeypatch.setattr(local_executor, "prepare_programs_of", lambda *a: None)


def test_chunks_dispatched_together_share_their_time_and_the_shares_add_up(monkeypatch):
    clock = Clock()
    monkeypatch.setattr(time, "perf_counter", clock)
    _fake_devices(monkeypatch, clock, set(), per_dispatch=2)
    tasks = [("a", 0), ("a", 1), ("a", 2), ("b", 0)]
    results = list(vhip_jax.LocalExecutor().run("", tasks))
    assert [(controller, chunk) for controller, chunk, _, _ in results] == tasks
    seconds = {(controller, chunk): s for controller, chunk, _, s in results}
    # a's first two chunks went together and split their compile and work evenly.
    assert seconds[("a", 0)] == pytest.approx(seconds[("a", 1)])
    assert seconds[("a", 0)] + seconds[("a", 1)] == pytest.approx(COMPILE + 2 * DEVICE)
    assert sum(seconds.values()) == pytest.approx(clock.now)


def test_each_chunk_is_charged_its_own_compile_and_the_shares_add_up(monkeypatch):
    clock = Clock()
    monkeypatch.setattr(time, "perf_counter", clock)
    compiled = set()

    _fake_devices(monkeypatch, clock, compiled, per_dispatch=1)
    tasks = [("a", 0), ("a", 1), ("b", 0), ("b", 1)]
    results = list(vhip_jax.LocalExecutor().run("", tasks))
    assert [(controller, chunk) for controller, chunk, _, _ in results] == tasks
    for _, _, arrays, _ in results:  # every stored field, the derived ones included
        assert set(arrays) == {field.name for field in vhip_jax.RESULT_FIELDS}
    seconds = {(controller, chunk): s for controller, chunk, _, s in results}
    assert seconds[("a", 0)] == pytest.approx(COMPILE + DEVICE)
    assert seconds[("b", 0)] == pytest.approx(COMPILE + DEVICE)  # not charged to a's last
    assert seconds[("b", 1)] == pytest.approx(DEVICE)
    assert sum(seconds.values()) == pytest.approx(clock.now)  # a partition of the wall time
