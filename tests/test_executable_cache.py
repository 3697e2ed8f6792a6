"""The on-disk cache of compiled lane programs: keys, loading, refusal of foreign code."""

import dataclasses
import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import vhip_jax
from vhip_jax.controllers import saturated_controller
from vhip_jax.limits import Limits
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
