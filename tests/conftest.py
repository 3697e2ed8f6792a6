import os

import numpy as np
import pytest

import jax

# The CLI's on-disk compilation cache stays out of the tests (and out of the home folder);
# tests/test_cli.py turns it on where it is the subject.
os.environ.setdefault("VHIP_JAX_COMPILE_CACHE", "off")

# JAX's backend starts here, before any test: the CLI's main() asks for one CPU device per
# core (XLA_FLAGS) when it is the first to start it, which made the test process's device
# count depend on which test ran first (and so on pytest-xdist's scheduling). It is one
# CPU device now, whatever the order; the device-count tests compare it with two in a
# subprocess.
jax.devices()


#: Test files that compile the same lane programs (controller, settings and lane count),
#: heaviest group first. Each group runs in one pytest-xdist worker (``--dist loadgroup``),
#: its files one after the other in this order, so that a program is compiled once for
#: all of them (a process keeps the last 16; XLA compiles are most of the suite's time).
#: Every other file is a group of its own, after these.
SHARED_PROGRAMS = {
    # The feet of tests/test_finite_foot.py (0.1 m) in the foot figures, dcm_height's
    # trajectories, the paper's limits (leg force <= 2) in the limits figure.
    "feet": (
        "test_finite_foot.py",
        "test_cop_height_law.py",
        "test_foot_trajectories.py",
        "test_plotting.py",
        "test_paper_and_report.py",
    ),
    # 256 lanes and the default settings (the built-in laws and the plug-ins), pulling
    # allowed; single trajectories of the built-in laws.
    "default_lanes": (
        "test_analysis.py",
        "test_file_comparison.py",
        "test_lip_and_pulling.py",
        "test_sweep_vs_closed_forms.py",
        "test_refined_readers.py",
        "test_in_step.py",
        "test_mirror_symmetry.py",
        "test_paper_cases.py",
        "test_cubic_and_controllers.py",
        "test_controller_plugins.py",
        "test_limits.py",
    ),
    # 16 and 32 lanes.
    "small_chunks": (
        "test_io_faults.py",
        "test_refined_sweep.py",
        "test_cli.py",
        "test_results_file.py",
        "test_bench_smoke.py",
        "test_resume_refusals.py",
    ),
    "eight_lanes": ("test_lane_queue.py", "test_file_contracts.py", "test_read_while_running.py"),
    "sixty_four_lanes": ("test_resume_and_invariance.py", "test_dask.py", "test_precision.py"),
}
_GROUP_OF = {name: group for group, names in SHARED_PROGRAMS.items() for name in names}
_GROUP_RANK = {group: rank for rank, group in enumerate(SHARED_PROGRAMS)}


def pytest_configure(config):
    # pytest-xdist registers it too; without xdist (-p no:xdist) the mark only orders.
    config.addinivalue_line("markers", "xdist_group(name): tests run in one xdist worker")


def pytest_collection_modifyitems(items):
    """Each test in its file's group (``xdist_group``), and the groups' files in the order
    of ``SHARED_PROGRAMS``, before the other files (in their own order)."""

    def place(item):
        name = item.path.name
        group = _GROUP_OF.get(name)
        if group is None:
            return (len(SHARED_PROGRAMS), 0)
        return (_GROUP_RANK[group], SHARED_PROGRAMS[group].index(name))

    for item in items:
        item.add_marker(pytest.mark.xdist_group(_GROUP_OF.get(item.path.name, item.path.name)))
    items.sort(key=place)  # stable: within a file, and among the other files, as collected


@pytest.fixture
def rng():
    return np.random.default_rng(20161115)


def _memory_maps() -> int:
    try:
        with open(f"/proc/{os.getpid()}/maps") as maps:
            return sum(1 for _ in maps)
    except OSError:
        return 0


@pytest.fixture(autouse=True)
def _few_compiled_programs():
    """Drop JAX's compiled programs when the session maps many memory regions: each
    compiled program maps hundreds, and past Linux's vm.max_map_count (65,530) the next
    compile crashes the process."""
    yield
    if _memory_maps() > 30_000:
        import gc

        import jax

        jax.clear_caches()
        gc.collect()
