"""Lane programs prepared ahead in background threads (``dispatch.prepare_programs``): each
program is made once, whoever asks first, and a failure there surfaces in the dispatch."""

import functools
import threading
import time

import numpy as np
import pytest

import vhip_jax
from helpers import LANES, config_text
from vhip_jax.solve import dispatch
from vhip_jax.sweep.local_executor import LocalExecutor, prepare_sweeps

STATE = np.array([[-0.3, 1.0, 1.1, 0.0]])  # inside (25): balances


@pytest.fixture(autouse=True)
def two_threads(monkeypatch):
    """The default of two threads (the suite runs without: tests/conftest.py)."""
    monkeypatch.delenv("VHIP_JAX_COMPILE_THREADS", raising=False)


@pytest.fixture
def counted(monkeypatch):
    """``dispatch._queue_program`` made slow (so that the threads overlap), its makings
    counted per controller, and kept in memory as it keeps its programs (an lru_cache,
    which alone would make a program twice when two threads ask at once)."""
    calls, real = {}, dispatch._queue_program
    guard = threading.Lock()

    @functools.lru_cache(maxsize=None)
    def slow(controller, *rest):
        with guard:
            calls[controller.name] = calls.get(controller.name, 0) + 1
        time.sleep(0.3)
        return real(controller, *rest)

    monkeypatch.setattr(dispatch, "_queue_program", slow)
    return calls


def _specs(names):
    settings = vhip_jax.SolverSettings()
    return [(vhip_jax.get_controller(n), False, settings, LANES, None) for n in names]


def test_a_program_being_prepared_is_not_made_again_by_its_dispatch(counted):
    # Both threads are busy with the two programs when the dispatch of the first one asks.
    pool = dispatch.prepare_programs(_specs(["orbital_energy", "clipped"]))
    result = dispatch.simulate_states(
        STATE, 9.8, 1.0, controller="orbital_energy", lanes_per_device=LANES
    )
    pool.shutdown(wait=True)
    assert result["outcome"][0] == vhip_jax.Outcome.BALANCED
    assert counted == {"orbital_energy": 1, "clipped": 1}


def test_one_program_is_left_to_its_dispatch(counted):
    assert dispatch.prepare_programs(_specs(["clipped", "clipped"])) is None
    assert counted == {}


def test_one_program_is_prepared_ahead_of_other_work(counted):
    """A refined sweep writes its closed forms before its first dispatch: its executor
    prepares even a single program then, and the dispatch finds it made."""
    pool = dispatch.prepare_programs(_specs(["clipped"]), ahead=True)
    pool.shutdown(wait=True)
    assert counted == {"clipped": 1}
    result = dispatch.simulate_states(STATE, 9.8, 1.0, controller="clipped", lanes_per_device=LANES)
    assert result["outcome"][0] == vhip_jax.Outcome.BALANCED
    assert counted == {"clipped": 1}


def test_the_programs_of_several_sweeps_are_prepared_once_each(counted):
    """The paper prepares the programs of all its sweeps to compute at its start: a law
    two sweeps share with the same settings is one program."""
    first = vhip_jax.parse_config(config_text(["orbital_energy", "clipped"]))
    second = vhip_jax.parse_config(config_text(["clipped"], g=3.71))  # g: a run-time number
    pool = prepare_sweeps([first, second])
    pool.shutdown(wait=True)
    assert counted == {"orbital_energy": 1, "clipped": 1}


def test_programs_prepared_for_a_sweep_that_stops_early_are_dropped(monkeypatch, counted):
    """A refined sweep interrupted before its first round (or resumed from a journal that
    holds every chunk) releases what its executor prepared: the programs not started are
    not compiled (Python would wait for them at exit)."""
    monkeypatch.setenv("VHIP_JAX_COMPILE_THREADS", "1")
    executor = LocalExecutor()
    executor.prepare(config_text(["orbital_energy", "clipped"]), ["orbital_energy", "clipped"])
    executor.release()
    time.sleep(0.8)  # the first, under way, finishes; the second never starts
    assert counted == {"orbital_energy": 1}


def test_a_program_that_fails_ahead_raises_in_its_dispatch(monkeypatch):
    def broken(*args):
        raise RuntimeError("the lane program could not be built")

    monkeypatch.setattr(dispatch, "_queue_program", broken)
    pool = dispatch.prepare_programs(_specs(["orbital_energy", "clipped"]))
    pool.shutdown(wait=True)  # the failures ahead are swallowed
    with pytest.raises(RuntimeError, match="could not be built"):
        dispatch.simulate_states(STATE, 9.8, 1.0, controller="clipped", lanes_per_device=LANES)


def test_the_thread_count_comes_from_the_environment(monkeypatch, counted):
    monkeypatch.setenv("VHIP_JAX_COMPILE_THREADS", "0")
    assert dispatch.prepare_programs(_specs(["orbital_energy", "clipped"])) is None
    assert counted == {}
    monkeypatch.setenv("VHIP_JAX_COMPILE_THREADS", "two")
    with pytest.raises(vhip_jax.VhipError, match="whole number of threads"):
        dispatch.prepare_programs(_specs(["orbital_energy", "clipped"]))
