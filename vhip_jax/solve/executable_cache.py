"""Compiled lane programs kept on disk, so that a repeated sweep neither traces nor compiles.

JAX's persistent compilation cache (which the CLI switches on) saves the XLA compile, but
every process still traces and lowers the lane program first: about 0.7 s per controller,
most of a small warm sweep. Here the compiled executable itself is serialized
(``jax.experimental.serialize_executable``) beside JAX's cache, under a key of everything
that shapes the program: the source of this package, the JAX and jaxlib versions, the
platform, the devices and the host CPU (an executable is compiled for the host's
instruction set), ``XLA_FLAGS``, the controller, the settings, the lane count, the device
count and the queue shape.

Only controllers whose every function lives in this package (the built-in ones, with the
closure values of the adapted ones such as ``saturated``) are cached: their code is
hashed with the package. A plug-in's code can import anything, so its programs go through
JAX's own cache only. A cache file that cannot be read is compiled anew and replaced.
"""

import dataclasses
import functools
import hashlib
import json
import os
import pickle
import platform
import tempfile
from pathlib import Path

import jax
import jaxlib
from jax.experimental import serialize_executable

import vhip_jax

#: Plain values a closure may hold for its function to be identified by its source.
_PLAIN = (int, float, str, bool, type(None))


@functools.lru_cache(maxsize=1)
def package_digest() -> str:
    """sha256 of every Python source file of this package."""
    digest = hashlib.sha256()
    root = Path(vhip_jax.__file__).parent
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


@functools.lru_cache(maxsize=1)
def host_description() -> str:
    """The CPU model and its instruction-set flags (Linux), or the platform string."""
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
    except OSError:
        return platform.platform()
    keep = [line for line in lines if line.startswith(("model name", "flags"))][:2]
    return "\n".join(keep) or platform.platform()


def function_identity(function):
    """A JSON-ready identity of a function defined in this package, or None: its module,
    qualified name and the plain values (or package functions) its closure holds."""
    module = getattr(function, "__module__", "") or ""
    if not module.startswith("vhip_jax."):
        return None
    cells = []
    for cell in getattr(function, "__closure__", None) or ():
        value = cell.cell_contents
        if isinstance(value, _PLAIN):
            cells.append(value)
        elif callable(value) and function_identity(value) is not None:
            cells.append(function_identity(value))
        else:
            return None
    return [module, function.__qualname__, cells]


def controller_identity(controller):
    """A JSON-ready identity of a controller made of this package's functions, or None."""
    identity = {}
    for field in dataclasses.fields(controller):
        value = getattr(controller, field.name)
        if callable(value):
            value = function_identity(value)
            if value is None:
                return None
        identity[field.name] = value
    return identity


def jax_cache_setting() -> str | None:
    """JAX's persistent compilation cache directory, if one is configured."""
    return jax.config.jax_compilation_cache_dir or os.environ.get("JAX_COMPILATION_CACHE_DIR")


def cache_directory() -> Path | None:
    """Where executables are kept: ``<JAX's cache>-executables`` beside JAX's persistent
    compilation cache (``~/.cache/vhip_jax/xla-executables`` from the CLI), when one is
    configured, else None (no caching)."""
    jax_cache = jax_cache_setting()
    if not jax_cache:
        return None
    path = Path(jax_cache)
    return path.with_name(path.name + "-executables")


def cache_key(controller, allow_pulling, settings, lanes_per_device, devices, arguments):
    """The file name of a program's executable, or None where it is not cached."""
    identity = controller_identity(controller)
    if identity is None:
        return None
    description = {
        "package": package_digest(),
        "jax": jax.__version__,
        "jaxlib": jaxlib.__version__,
        "platform": [jax.default_backend(), [d.device_kind for d in devices]],
        "host": host_description(),
        "xla_flags": os.environ.get("XLA_FLAGS", ""),
        "x64": bool(jax.config.jax_enable_x64),
        "controller": identity,
        "allow_pulling": allow_pulling,
        "settings": repr(settings),
        "lanes_per_device": lanes_per_device,
        "arguments": [[list(a.shape), str(a.dtype)] for a in arguments],
    }
    text = json.dumps(description, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest() + ".pkl"


def load_or_compile(function, arguments, key: str | None):
    """The compiled ``function`` for ``arguments``: loaded from the cache where ``key`` is
    there, else compiled (and stored when ``key`` is given)."""
    directory = cache_directory()
    path = directory / key if directory is not None and key is not None else None
    if path is not None and path.exists():
        try:
            payload = pickle.loads(path.read_bytes())
            return serialize_executable.deserialize_and_load(*payload)
        except Exception:  # noqa: BLE001  (any unreadable entry is compiled anew)
            pass
    compiled = function.lower(*arguments).compile()
    if path is not None:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            payload = pickle.dumps(serialize_executable.serialize(compiled))
            with tempfile.NamedTemporaryFile(dir=path.parent, delete=False) as tmp:
                tmp.write(payload)
            os.replace(tmp.name, path)
        except OSError:
            pass  # an unwritable cache only costs the compile next time
    return compiled
