"""The on-disk cache of compiled lane programs: keys, loading, refusal of foreign code."""

import dataclasses
import functools
import os
import shutil
import subprocess
import sys
import threading

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import vhip_jax
from helpers import config_text
from vhip_jax.controllers import saturated_controller
from vhip_jax.core.limits import Limits
from vhip_jax.solve import executable_cache
from vhip_jax.solve.executable_cache import cache_key, controller_identity, load_or_compile


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    """A JAX cache directory of the test's own (the executables go beside it)."""
    monkeypatch.setattr(executable_cache, "jax_cache_setting", lambda: str(tmp_path / "xla"))
    return tmp_path / "xla-executables"


def _program():
    return jax.jit(lambda x, y: jnp.sin(x) * y + 1.0)


ARGUMENTS = (jax.ShapeDtypeStruct((8,), jnp.float64), jax.ShapeDtypeStruct((), jnp.float64))


def test_a_stored_executable_is_loaded_without_compiling(cache_dir, monkeypatch):
    compiled = load_or_compile(_program(), ARGUMENTS, "entry.pkl")
    assert (cache_dir / "entry.pkl").exists()
    x = jnp.linspace(0.0, 1.0, 8)
    expected = np.asarray(compiled(x, 2.0))

    class Untraceable:
        def lower(self, *args):
            raise AssertionError("compiled although the executable was cached")

    loaded = load_or_compile(Untraceable(), ARGUMENTS, "entry.pkl")
    np.testing.assert_array_equal(np.asarray(loaded(x, 2.0)), expected)


def test_an_unreadable_entry_is_compiled_anew_and_replaced(cache_dir):
    cache_dir.mkdir(parents=True)
    (cache_dir / "entry.pkl").write_bytes(b"not an executable")
    compiled = load_or_compile(_program(), ARGUMENTS, "entry.pkl")
    np.testing.assert_allclose(np.asarray(compiled(jnp.zeros(8), 3.0)), np.ones(8))
    assert (cache_dir / "entry.pkl").read_bytes() != b"not an executable"


def test_a_cache_hit_in_another_thread_does_not_keep_a_fresh_compile_from_being_stored(
    cache_dir,
):
    """Programs compile side by side (``dispatch.prepare_programs``): JAX's cache serving
    one of them, in its thread, says nothing of a compile in another."""

    class HitElsewhereWhileLowering:
        def lower(self, *arguments):
            elsewhere = threading.Thread(
                target=jax.monitoring.record_event, args=(executable_cache._JAX_CACHE_HIT,)
            )
            elsewhere.start()
            elsewhere.join()
            return _program().lower(*arguments)

    hits = executable_cache.jax_cache_hits_here()
    load_or_compile(HitElsewhereWhileLowering(), ARGUMENTS, "entry.pkl")
    assert executable_cache.jax_cache_hits_here() == hits
    assert (cache_dir / "entry.pkl").exists()


def test_nothing_is_stored_without_a_jax_cache_or_a_key(tmp_path, monkeypatch):
    monkeypatch.setattr(executable_cache, "jax_cache_setting", lambda: None)
    assert executable_cache.cache_directory() is None
    load_or_compile(_program(), ARGUMENTS, "entry.pkl")
    monkeypatch.setattr(executable_cache, "jax_cache_setting", lambda: str(tmp_path / "xla"))
    load_or_compile(_program(), ARGUMENTS, None)
    assert not (tmp_path / "xla-executables").exists()


def test_a_program_that_cannot_be_stored_only_costs_the_compile(cache_dir, monkeypatch):
    def refuse(compiled):
        raise ValueError("not serializable")

    monkeypatch.setattr(executable_cache.serialize_executable, "serialize", refuse)
    compiled = load_or_compile(_program(), ARGUMENTS, "entry.pkl")
    np.testing.assert_allclose(np.asarray(compiled(jnp.zeros(8), 3.0)), np.ones(8))
    assert not cache_dir.exists() or not any(cache_dir.iterdir())


def test_wrappers_of_package_functions_have_no_identity():
    from vhip_jax.controllers import orbital_energy_input

    @functools.wraps(orbital_energy_input)
    def doubled(state, params):  # same __module__ and __qualname__, other code
        return 2.0 * orbital_energy_input(state, params)

    assert executable_cache.function_identity(orbital_energy_input) is not None
    assert executable_cache.function_identity(doubled) is None
    assert executable_cache.function_identity(functools.partial(orbital_energy_input)) is None


def test_only_controllers_made_of_package_code_have_an_identity():
    assert controller_identity(vhip_jax.get_controller("clipped")) is not None
    outside = vhip_jax.Controller(name="mine", command=lambda state, params: 0.0 * state[0])
    assert controller_identity(outside) is None
    # A package function holding a foreign value in its closure is not identified either.
    mixed = dataclasses.replace(
        vhip_jax.get_controller("clipped"), balance_height=lambda params: params.z_final
    )
    assert controller_identity(mixed) is None


def test_the_key_follows_settings_and_closure_values():
    devices = jax.local_devices()[:1]
    settings = vhip_jax.SolverSettings()

    def key(controller, settings=settings):
        return cache_key(controller, False, settings, 256, devices, ARGUMENTS)

    capped = saturated_controller(Limits(leg_force_max=3.0))
    assert key(capped) is not None
    assert key(capped) == key(saturated_controller(Limits(leg_force_max=3.0)))
    assert key(capped) != key(saturated_controller(Limits(leg_force_max=2.0)))
    assert key(capped) != key(capped, dataclasses.replace(settings, rtol=1e-7))
    outside = vhip_jax.Controller(name="mine", command=lambda state, params: 0.0 * state[0])
    assert key(outside) is None


def test_repeated_cli_sweeps_with_both_caches_agree(tmp_path):
    """Fresh HOME: a cold sweep stores its programs in the cache folder; a second one finds
    them (the folder does not grow); a third one runs after its executables were deleted
    while JAX's cache holds the programs: JAX serves them, so each is compiled once more
    under a name JAX has not seen, and kept (an executable JAX loaded from its own cache
    serializes incompletely: stored, it failed to run with "Function ... not found"); a
    fourth one loads what the third stored. All four give the same arrays."""
    config = tmp_path / "small.toml"
    grid = {"x0": (-0.4, -0.1, 7), "xd0": (0.5, 1.5, 7)}
    config.write_text(config_text(["clipped"], grid=grid))
    environment = {
        key: value for key, value in os.environ.items() if not key.startswith(("JAX_", "VHIP_"))
    }
    environment["HOME"] = str(tmp_path / "home")
    cache = tmp_path / "home" / ".cache" / "vhip_jax"
    executables = cache / "xla-executables"

    def cache_files():
        return sorted(p for p in cache.rglob("*") if p.is_file())

    outcomes = []
    for run in range(4):
        if run == 2:
            shutil.rmtree(executables)
        output = tmp_path / f"run{run}.h5"
        sweep = subprocess.run(
            [sys.executable, "-c", _SWEEP_AND_SAY_WHAT_WAS_IMPORTED]
            + ["sweep", str(config), "-o", str(output), "-q"],
            env=environment,
            check=True,
            capture_output=True,
            text=True,
        )
        # A program loaded from this cache is not traced: neither diffrax nor the lane
        # loop's modules are imported (0.75 s of a warm process); one compiled needs both.
        assert sweep.stdout.split()[-1] == ("loaded" if run in (1, 3) else "traced")
        outcomes.append(vhip_jax.read_result_file(output).controller("clipped")["min_u"])
        if run == 0:
            assert any(executables.iterdir())  # the cold run stored its fresh executable
            stored = cache_files()
        if run == 1:
            assert cache_files() == stored  # found, not compiled and stored again
        if run == 2:
            assert any(executables.iterdir())  # compiled afresh under another name, kept
    for repeated in outcomes[1:]:
        np.testing.assert_array_equal(outcomes[0], repeated)


_SWEEP_AND_SAY_WHAT_WAS_IMPORTED = """
import atexit, runpy, sys
traced = lambda: "diffrax" in sys.modules or "vhip_jax.solve.lane_queue" in sys.modules
atexit.register(lambda: print("traced" if traced() else "loaded"))
sys.argv = ["vhip-roa", *sys.argv[1:]]
runpy.run_module("vhip_jax", run_name="__main__")
"""


_UPDATE_SCRIPT = """
import sys
import jax, jax.numpy as jnp
jax.config.update("jax_compilation_cache_dir", sys.argv[1])
jax.config.update("jax_persistent_cache_min_compile_time_secs", 0)
from vhip_jax.solve import executable_cache
executable_cache.jax_cache_setting = lambda: sys.argv[1]
program = jax.jit(lambda x: jnp.sin(x) * 3.0 + jnp.cos(x) ** 2)
if sys.argv[3] == "named":
    program = executable_cache.named_for_key(program, sys.argv[2])
compiled = executable_cache.load_or_compile(
    program, (jax.ShapeDtypeStruct((16,), jnp.float64),), sys.argv[2]
)
print(executable_cache.jax_cache_hits_here(), float(compiled(jnp.ones(16))[0]))
"""


def test_an_executable_served_by_jax_s_cache_is_not_stored_and_jax_s_key_is_left_alone(
    tmp_path,
):
    """Under a new key of this cache (the traced code changed, the program did not) JAX's
    own cache serves the program: it is used but not kept (it would not run once loaded
    again), and both runs give the same numbers."""
    before, after = (
        _run_update(tmp_path, "before-update.pkl"),
        _run_update(tmp_path, "after-update.pkl"),
    )
    assert (before[0], after[0]) == ("0", "1")  # compiled afresh, then served by JAX
    assert before[1] == after[1]
    executables = tmp_path / "xla-executables"
    assert (executables / "before-update.pkl").exists()
    assert not (executables / "after-update.pkl").exists()


def test_a_program_named_after_its_key_is_compiled_and_kept_under_a_new_key(tmp_path):
    """The lane programs carry their key in their name (``named_for_key``): under a new key
    JAX's cache cannot serve them, so the fresh compile is kept and later runs load it
    instead of tracing it again; the numbers stay the same."""
    before = _run_update(tmp_path, "before-update.pkl", named=True)
    after = _run_update(tmp_path, "after-update.pkl", named=True)
    assert (before[0], after[0]) == ("0", "0")  # JAX's cache served neither
    assert before[1] == after[1]
    executables = tmp_path / "xla-executables"
    assert (executables / "before-update.pkl").exists()
    assert (executables / "after-update.pkl").exists()


def _run_update(tmp_path, key: str, named: bool = False) -> list[str]:
    """JAX's cache hits and the program's first number, from a new process that loads or
    compiles ``_UPDATE_SCRIPT``'s program under ``key`` (both caches under ``tmp_path``)."""
    out = subprocess.run(
        [sys.executable, "-c", _UPDATE_SCRIPT, str(tmp_path / "xla"), key]
        + ["named" if named else "plain"],
        capture_output=True,
        text=True,
        check=True,
    )
    return out.stdout.split()


def test_the_key_follows_the_traced_code_not_its_docstrings_or_comments(tmp_path):
    module = tmp_path / "layer" / "law.py"
    module.parent.mkdir()
    source = '''"""A law."""\n\n\ndef command(x):\n    """Its input."""\n    return 2.0 * x\n'''
    module.write_text(source)
    digest = executable_cache.code_digest([module.parent])
    module.write_text(source.replace("input.", "input [1/s^2].\n\n    More.") + "# a note\n")
    assert executable_cache.code_digest([module.parent]) == digest
    module.write_text(source.replace("2.0 * x", "3.0 * x"))
    assert executable_cache.code_digest([module.parent]) != digest


def test_functions_above_the_traced_layers_have_no_identity():
    from vhip_jax.sweep.chunk_task import chunk_states

    assert executable_cache.function_identity(chunk_states) is None


def test_the_traced_code_s_digest_is_kept_until_a_file_changes(tmp_path, monkeypatch):
    layer = tmp_path / "layer"
    layer.mkdir()
    (layer / "law.py").write_text("def command(x):\n    return 2.0 * x\n")
    memo = tmp_path / "memo" / "digest.json"
    digest = executable_cache.memoized_code_digest([layer], memo)
    assert digest == executable_cache.code_digest([layer]) and memo.exists()

    def parse_again(roots):
        raise AssertionError("parsed although no file changed")

    with monkeypatch.context() as patch:
        patch.setattr(executable_cache, "code_digest", parse_again)
        assert executable_cache.memoized_code_digest([layer], memo) == digest
    (layer / "law.py").write_text("def command(x):\n    return 3.0 * x\n")
    changed = executable_cache.memoized_code_digest([layer], memo)
    assert changed == executable_cache.code_digest([layer]) != digest
    (layer / "other.py").write_text("y = 1\n")  # a file added
    assert executable_cache.memoized_code_digest([layer], memo) != changed
    memo.write_text("{not json")  # unreadable: computed anew and replaced
    assert executable_cache.memoized_code_digest([layer], memo) == executable_cache.code_digest(
        [layer]
    )
    assert executable_cache.memoized_code_digest([layer], None) == executable_cache.code_digest(
        [layer]
    )


_SIMULATE_AND_SAY_WHETHER_TRACED = """
import sys
from vhip_jax.cli import check_errors_without_callbacks, main
check_errors_without_callbacks()  # as main() does, before equinox is imported here
from vhip_jax.solve import executable_cache
traced = []
lower = executable_cache._MadeWhenLowered.lower
executable_cache._MadeWhenLowered.lower = lambda self, *a: traced.append(1) or lower(self, *a)
state = ["--x0", "-0.3", "--z0", "1", "--xd0", "0.8"]
code = main(["simulate", *state, "-c", "clipped", *sys.argv[1:]])
print("traced" if traced else "loaded")
sys.exit(code)
"""


@pytest.mark.parametrize("sampled", [[], ["--rate", "200"]], ids=["continuous", "sampled"])
def test_a_trajectory_program_is_loaded_by_the_next_simulate(tmp_path, sampled):
    """``vhip-roa simulate`` keeps its trajectory program (equinox's checks give NaN, so the
    program holds no host callback) and the next run loads it, with the same numbers; at a
    control rate too."""
    environment = {
        key: value
        for key, value in os.environ.items()
        if not key.startswith(("JAX_", "VHIP_", "EQX_"))
    }
    environment["HOME"] = str(tmp_path / "home")
    # Two devices, as the command has on two cores: a loaded one-device program must still
    # run on one (loaded onto every device, it asked for a shard per device).
    flags = environment.get("XLA_FLAGS", "").replace("device_count=1", "device_count=2")
    environment["XLA_FLAGS"] = flags
    runs = [
        subprocess.run(
            [sys.executable, "-c", _SIMULATE_AND_SAY_WHETHER_TRACED, *sampled],
            env=environment,
            check=True,
            capture_output=True,
            text=True,
        ).stdout.splitlines()
        for _ in range(2)
    ]
    assert [run[-1] for run in runs] == ["traced", "loaded"]
    assert runs[0][:-1] == runs[1][:-1]  # the same outcome and extrema
    assert any((tmp_path / "home" / ".cache" / "vhip_jax" / "xla-executables").glob("*.pkl"))


def test_a_program_jax_serves_is_compiled_again_under_the_folder_s_name(cache_dir, monkeypatch):
    """This cache lacks the program and JAX's cache serves it: it is compiled once more
    under a name carrying the cache folder's inode (a folder deleted again, a new name JAX
    cannot serve), and that fresh executable is kept."""
    real = executable_cache._compiled
    calls = []

    def first_served(function, arguments):
        compiled, served = real(function, arguments)
        calls.append(function)
        return compiled, served or len(calls) == 1

    monkeypatch.setattr(executable_cache, "_compiled", first_served)
    suffixes = []

    def rename(suffix):
        suffixes.append(suffix)
        return _program()

    load_or_compile(_program(), ARGUMENTS, "entry.pkl", rename)
    assert suffixes == [f"_fresh{cache_dir.stat().st_ino}"] and len(calls) == 2
    assert (cache_dir / "entry.pkl").exists()
