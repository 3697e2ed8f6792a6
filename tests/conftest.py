import os
import shutil
import tempfile

# One compilation cache for the whole test session, shared by the pytest-xdist workers and
# by the commands the tests run in subprocesses: a lane program compiled by one process is
# loaded by the others, so each test can take the inputs its property needs without
# recompiling what another test compiled (the suite is mostly XLA compiles). The session
# starts it empty, as a fresh clone does, and removes it at the end. Set before JAX is
# imported, which reads it; the workers inherit it from the process that starts them.
if "VHIP_JAX_TEST_CACHE" not in os.environ:
    os.environ["VHIP_JAX_TEST_CACHE"] = tempfile.mkdtemp(prefix="vhip_jax_test_cache_")
    _CACHE_OWNER = True
else:
    _CACHE_OWNER = False
# JAX's cache and, beside it, the executables (``xla-executables``): both in the folder.
_XLA_CACHE = os.path.join(os.environ["VHIP_JAX_TEST_CACHE"], "xla")
os.environ["VHIP_JAX_COMPILE_CACHE"] = _XLA_CACHE
os.environ["JAX_COMPILATION_CACHE_DIR"] = _XLA_CACHE
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0.5")
# The tests check properties on small inputs, where XLA's compile is most of the time: LLVM's
# cheapest optimization level compiles a lane program in about 60 % of the time. It changes
# the last digits of the float fields (not the outcomes); every comparison within the suite
# is between programs compiled alike, since subprocesses inherit the flags.
# One CPU device, in the test process and in the commands it starts (which would otherwise
# take one per core): the same programs, so that they share the session's cache. The tests
# of device counts ask for two explicitly (the last count in XLA_FLAGS wins).
_FAST_COMPILE = "--xla_backend_optimization_level=0 --xla_llvm_disable_expensive_passes=true"
_ONE_DEVICE = "--xla_force_host_platform_device_count=1"
os.environ["XLA_FLAGS"] = f"{_ONE_DEVICE} {os.environ.get('XLA_FLAGS', '')} {_FAST_COMPILE}".strip()

# No compiling ahead in threads (vhip_jax.solve.dispatch.prepare_programs): the two workers
# keep both cores busy, so the threads find no idle core and only add contention;
# tests/test_program_preparation.py turns them on for itself.
os.environ.setdefault("VHIP_JAX_COMPILE_THREADS", "0")
# Nor figures drawn in a second process (vhip_jax.workflows.figure_worker), for the same
# reason; tests/test_figure_worker.py turns it on for itself.
os.environ.setdefault("VHIP_JAX_FIGURE_WORKER", "0")

import jax  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

# JAX's backend starts here, before any test: the CLI's main() asks for one CPU device per
# core (XLA_FLAGS) when it is the first to start it, which made the test process's device
# count depend on which test ran first (and so on pytest-xdist's scheduling). It is one
# CPU device now, whatever the order; the device-count tests compare it with two in a
# subprocess.
jax.devices()


#: The slowest test files, longest first (their summed durations in a full run of
#: 2026-12-22, on a loaded machine). pytest-xdist's ``loadfile`` deals whole files out in
#: collection order, so these go first and the last minutes do not run on one worker while
#: the other idles.
LONGEST_FIRST = (
    "test_limits.py",
    "test_plotting.py",
    "test_lane_queue.py",
    "test_controller_plugins.py",
    "test_refined_sweep.py",
    "test_paper_and_report.py",
    "test_figure_classes.py",
    "test_sampled_control.py",
    "test_sampled_trajectory.py",
    "test_mirror_symmetry.py",
    "test_executable_cache.py",
    "test_resume_and_invariance.py",
    "test_dask.py",
    "test_foot_trajectories.py",
    "test_bench_smoke.py",
    "test_cop_height_law.py",
    "test_matplotlib_backend.py",
    "test_read_while_running.py",
    "test_in_step.py",
    "test_io_faults.py",
    "test_command_faults.py",
    "test_no_global_state.py",
    "test_numba_baseline.py",
    "test_finite_foot.py",
)


#: ``VHIP_JAX_TEST_COMPILE_LOG=DIR``: each test process appends to ``DIR/<worker>.jsonl`` a
#: line per JAX trace, lowering and XLA compile of over 0.05 s, with its seconds, its test and
#: its function's name (what docs/testing.md quotes of the suite's compile time).
_COMPILE_EVENTS = (
    "jaxpr_trace_duration",
    "jaxpr_to_mlir_module_duration",
    "backend_compile_duration",
)
_current_test = {"id": None}


def _log_compiles(folder: str) -> None:
    import json

    path = os.path.join(folder, f"{os.environ.get('PYTEST_XDIST_WORKER', 'main')}.jsonl")

    def listen(event, seconds, fun_name="", **_):
        name = event.rsplit("/", 1)[-1]
        if name in _COMPILE_EVENTS and seconds > 0.05:
            line = {"event": name, "s": seconds, "test": _current_test["id"], "fun": fun_name}
            with open(path, "a") as log:
                log.write(json.dumps(line) + "\n")

    jax.monitoring.register_event_duration_secs_listener(listen)


if os.environ.get("VHIP_JAX_TEST_COMPILE_LOG"):
    _log_compiles(os.environ["VHIP_JAX_TEST_COMPILE_LOG"])


def pytest_runtest_setup(item):
    _current_test["id"] = item.nodeid


def pytest_collection_modifyitems(items):
    rank = {name: number for number, name in enumerate(LONGEST_FIRST)}
    # A stable sort: the tests of a file keep their order.
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))


def pytest_unconfigure(config):
    if _CACHE_OWNER:
        shutil.rmtree(os.environ["VHIP_JAX_TEST_CACHE"], ignore_errors=True)


@pytest.fixture(autouse=True)
def package_batches_at_the_tests_lane_count(monkeypatch):
    """The package's own batches of a few states (the bisected slopes of ``report``,
    ``paper`` and ``threshold``, the paper's dilation claims) run at the tests' lane count,
    ``helpers.LANES``, as the tests' sweeps and simulations do. At the package's default of
    256 lanes they would compile programs of their own, and a bisection over six rays takes
    ~20 s there against ~1.3 s at 8 lanes (its lanes step together, the empty ones too).
    The lane count changes a trajectory's last digits only."""
    import functools

    from helpers import LANES
    from vhip_jax.analysis import claims, thresholds

    for module in (claims, thresholds):
        few_lanes = functools.partial(module.simulate_states, lanes_per_device=LANES)
        monkeypatch.setattr(module, "simulate_states", few_lanes)


@pytest.fixture
def rng():
    return np.random.default_rng(20161115)
