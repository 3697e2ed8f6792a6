"""Compiled lane programs kept on disk, so that a repeated sweep neither traces nor compiles.

JAX's persistent compilation cache (which the CLI switches on) saves the XLA compile, but
every process still traces and lowers each lane program first: 1-2 s per controller on
two cores, most of a small warm sweep (``results/bench/compile_cache_2026-12-18.txt``).
Here the compiled executable itself is serialized (``jax.experimental.serialize_executable``)
beside JAX's cache, under a key of what is traced into the program: the code of the layers a
lane program is built from (``core``, ``closed_forms``, ``controllers``, ``solve``: the
import-linter layers allow it nothing above them) with docstrings, comments and layout left
out, the versions of Python, JAX, jaxlib and the traced libraries, the platform, the devices
and the host CPU (an executable is compiled for the host's instruction set), ``XLA_FLAGS``, the
controller, the settings, the lane count, the device count and the queue shape. Editing a
docstring, or any module of the upper layers, keeps every stored program.

Only controllers whose every function is a plain function defined in those layers (the
built-in ones, with the closure values and defaults of the adapted ones such as
``saturated``) are cached: their code is hashed with the layers. A plug-in's code can import
anything, so its programs go through JAX's own cache only. A cache file that cannot be read
is compiled anew and replaced; one that cannot be written only costs the compile.
JAX's own cache is used as it is. Only freshly compiled executables are kept: one that JAX served
from its own persistent cache serializes incompletely on the CPU (loaded again, it failed to
run: still so with JAX 0.10.2). So that JAX cannot serve a program under a new key of this
cache (a code change that leaves the program as it was: every run would trace it again),
the program is named after its key (:func:`named_for_key`): after an upgrade each program is
compiled once, then loaded. Where JAX's cache serves a program this cache lacks all the same
(this cache's folder deleted alone, a process stopped between the two writes), the program is
compiled once more under a name JAX has not seen, and kept. The folder is created
private (mode 0700): its files are unpickled, so they must be the user's own.
"""

import dataclasses
import functools
import hashlib
import importlib.metadata
import json
import os
import pickle
import platform
import sys
import tempfile
import threading
import types
from pathlib import Path

import jax
import jaxlib
from jax.experimental import serialize_executable

import vhip_jax
from vhip_jax.core.code_digest import code_digest

#: Plain values a closure or default may hold for its function to be identified by its
#: source.
_PLAIN = (int, float, str, bool, type(None))


PACKAGE_ROOT = Path(vhip_jax.__file__).resolve().parent
#: The subpackages whose code a lane program is traced from (the layers below ``sweep``).
TRACED_PACKAGES = ("core", "closed_forms", "controllers", "solve")
TRACED_ROOTS = tuple(PACKAGE_ROOT / name for name in TRACED_PACKAGES)
#: Libraries whose code is traced into the lane program besides JAX.
TRACED_LIBRARIES = ("diffrax", "equinox", "lineax", "optimistix", "numpy")


def memoized_code_digest(roots, memo: Path | None) -> str:
    """:func:`~vhip_jax.core.code_digest.code_digest` of ``roots``, kept in the JSON file
    ``memo`` (None: none) under every file's path, size and modification time [ns]:
    parsing the traced layers took 0.11 s of every process. Any file added, removed or
    touched computes it anew (Python's own bytecode cache trusts the size and the time in
    whole seconds); a memo that cannot be read or written only costs that."""
    files = sorted(path for root in roots for path in Path(root).rglob("*.py"))
    signature = []
    for path in files:
        stat = path.stat()
        signature.append([str(path), stat.st_size, stat.st_mtime_ns])
    if memo is not None:
        try:
            kept = json.loads(memo.read_text())
            if kept["files"] == signature:
                return str(kept["digest"])
        except (OSError, ValueError, KeyError, TypeError):
            pass
    digest = code_digest(roots)
    if memo is not None:
        _write_atomically(memo, json.dumps({"files": signature, "digest": digest}).encode())
    return digest


def _memo_path() -> Path | None:
    directory = cache_directory()
    return None if directory is None else directory / "traced-code-digest.json"


#: Event JAX records when a compile is served from its persistent cache.
_JAX_CACHE_HIT = "/jax/compilation_cache/cache_hits"
#: JAX's cache hits per thread: JAX records the event in the thread that compiles, and
#: programs compile side by side (``dispatch.prepare_programs``); counted for the whole
#: process, a hit of one compile kept another's fresh executable from being stored, and
#: JAX then served that program, traced again, in every later run.
_hits = threading.local()


def _count_jax_cache_hits(event: str, **_) -> None:
    if event == _JAX_CACHE_HIT:
        _hits.count = jax_cache_hits_here() + 1


def jax_cache_hits_here() -> int:
    """The compiles JAX's persistent cache has served in this thread so far."""
    return getattr(_hits, "count", 0)


jax.monitoring.register_event_listener(_count_jax_cache_hits)


@functools.lru_cache(maxsize=1)
def host_description() -> str:
    """The machine, and its CPU model and instruction-set features (Linux ``cpuinfo``)."""
    keys = ("model name", "flags", "Features", "CPU implementer", "CPU architecture", "CPU part")
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
    except OSError:
        lines = []
    seen, keep = set(), []
    for line in lines:
        key = line.split(":", 1)[0].strip()
        if key in keys and key not in seen:
            seen.add(key)
            keep.append(line)
    return "\n".join([platform.platform(), platform.machine(), *keep])


def _plain(value) -> bool:
    return isinstance(value, _PLAIN) or (
        isinstance(value, tuple) and all(_plain(item) for item in value)
    )


def function_identity(function):
    """A JSON-ready identity of a plain function defined in the traced layers' files, or
    None: its file, qualified name, defaults and the plain values (or such functions) its
    closure holds. Wrappers (``functools.wraps`` copies the name, not the code), bound
    methods, partials and callable objects have none."""
    if not isinstance(function, types.FunctionType):
        return None
    code_file = Path(function.__code__.co_filename).resolve()
    if not any(root in code_file.parents for root in TRACED_ROOTS):
        return None
    values = []
    for value in (
        *(cell.cell_contents for cell in function.__closure__ or ()),
        *(function.__defaults__ or ()),
        *(function.__kwdefaults__ or {}).values(),
    ):
        if _plain(value):
            values.append(value)
        elif function_identity(value) is not None:
            values.append(function_identity(value))
        else:
            return None
    return [str(code_file.relative_to(PACKAGE_ROOT)), function.__qualname__, values]


def controller_identity(controller):
    """A JSON-ready identity of a controller made of the traced layers' functions, or None."""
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


def equinox_error_mode() -> str:
    """What equinox's runtime checks do in this process (``EQX_ON_ERROR``): the value
    equinox read when it was imported, else the one it will read."""
    config = sys.modules.get("equinox._config")
    mode = getattr(config, "EQX_ON_ERROR", None)
    return str(mode) if mode else os.environ.get("EQX_ON_ERROR", "raise")


def cache_key(
    controller, allow_pulling, settings, lanes_per_device, devices, arguments, program="lanes"
):
    """The file name of a program's executable, or None where it is not cached.
    ``program``: ``"lanes"`` (a sweep's lane program) or ``"trajectory"`` (one trajectory,
    its steps kept: a ``diffeqsolve``, whose runtime checks follow ``EQX_ON_ERROR``)."""
    identity = controller_identity(controller)
    if identity is None:
        return None
    description = {
        "traced_code": TRACED_CODE_DIGEST,
        "python": platform.python_version(),  # the memoized digest no longer tells them apart
        "jax": jax.__version__,
        "jaxlib": jaxlib.__version__,
        "libraries": {name: importlib.metadata.version(name) for name in TRACED_LIBRARIES},
        "platform": [jax.default_backend(), [[d.id, d.device_kind] for d in devices]],
        "host": host_description(),
        "xla_flags": os.environ.get("XLA_FLAGS", ""),
        "x64": bool(jax.config.jax_enable_x64),
        "controller": identity,
        "allow_pulling": allow_pulling,
        "settings": repr(settings),
        "lanes_per_device": lanes_per_device,
        "arguments": [[list(a.shape), str(a.dtype)] for a in jax.tree.leaves(arguments)],
        "argument_tree": str(jax.tree.structure(arguments)),
    }
    if program != "lanes":  # the lane programs' keys as they were
        description["program"] = program
        description["eqx_on_error"] = equinox_error_mode()
    text = json.dumps(description, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest() + ".pkl"


def named_for_key(function, key: str | None, suffix: str = ""):
    """``function`` jitted under a name that carries ``key`` and ``suffix`` (``key`` None:
    left as it is).

    The name is part of the program JAX's own persistent cache hashes, so whenever this
    cache's key changes (the traced code, a library's version), JAX's key changes with it:
    JAX cannot serve a program this cache would have to trace anew each run, and the fresh
    compile is kept here. XLA inlines the named call: the arithmetic is unchanged."""
    if key is None:
        return function

    def program(*args, **kwargs):
        return function(*args, **kwargs)

    program.__name__ = program.__qualname__ = f"program_{key.removesuffix('.pkl')[:16]}{suffix}"
    return jax.jit(program)


def load_or_compile(function, arguments, key: str | None, rename=None, devices=None):
    """The compiled ``function`` for ``arguments``: loaded from the cache where ``key`` is
    there, else compiled (and stored when ``key`` is given). ``devices``: those the program
    runs on, as compiled (a loaded executable is otherwise given every device of the
    process: a one-device program then asked for a shard per device).

    ``rename``, where given, makes the same program under another name: ``rename(suffix)``,
    lowered as ``function`` is. Where JAX's cache serves ``function`` although this cache
    lacks it (this cache's folder deleted alone, a process stopped between the two caches'
    writes), it is compiled afresh under a name JAX has not seen and kept, instead of being
    traced again each run. The name follows this cache's folder (its inode): a folder
    deleted again gets a new one, which JAX cannot serve either."""
    directory = cache_directory()
    path = directory / key if directory is not None and key is not None else None
    if path is not None and path.exists():
        try:
            payload = pickle.loads(path.read_bytes())
            return serialize_executable.deserialize_and_load(*payload, execution_devices=devices)
        except Exception:  # noqa: BLE001  (any unreadable entry is compiled anew)
            pass
    compiled, served = _compiled(function, arguments)
    if path is not None and served and rename is not None:
        suffix = _folder_suffix(directory)
        if suffix is not None:
            compiled, served = _compiled(rename(suffix), arguments)
    # An executable JAX loaded from its own cache serializes incompletely on the CPU (run
    # after loading, it failed with "Function ... not found"): only fresh ones are kept.
    if path is not None and not served:
        _store(compiled, path)
    return compiled


def _folder_suffix(directory: Path) -> str | None:
    """A name suffix of this cache's folder (created private if need be), or None where it
    cannot be made (then nothing can be kept either)."""
    try:
        directory.mkdir(mode=0o700, parents=True, exist_ok=True)
        return f"_fresh{directory.stat().st_ino}"
    except OSError:
        return None


def abstract(tree):
    """``tree``'s arrays as the shapes and dtypes a program is lowered for."""
    return jax.tree.map(lambda a: jax.ShapeDtypeStruct(a.shape, a.dtype), tree)


def load_or_compile_built(make, arguments, key: str | None, devices=None):
    """:func:`load_or_compile` of ``make("")``, where ``make(suffix)`` makes the jitted (or
    pmapped) program named after ``key`` with ``suffix`` (:func:`named_for_key`), so that
    a program JAX serves although this cache lacks it is compiled again under another name.
    ``make`` is called only to lower the program, so that what it imports (the traced
    modules, diffrax) is not loaded with a kept one. ``devices``: those it runs on, as for
    :func:`load_or_compile` (give them: None loads it onto every device of the process)."""

    def rename(suffix):
        return _MadeWhenLowered(make, suffix)

    return load_or_compile(_MadeWhenLowered(make, ""), arguments, key, rename, devices)


def load_or_compile_jitted(build, arguments, key: str | None, devices=None):
    """:func:`load_or_compile_built` of ``jax.jit(build())`` named after ``key``;
    ``build() -> function`` is called only to lower it."""

    def make(suffix):
        function = build()
        return jax.jit(function) if key is None else named_for_key(function, key, suffix)

    return load_or_compile_built(make, arguments, key, devices)


class _MadeWhenLowered:
    """``make(suffix)``, made when lowered."""

    def __init__(self, make, suffix: str):
        self.make, self.suffix = make, suffix

    def lower(self, *arguments):
        return self.make(self.suffix).lower(*arguments)


def _compiled(function, arguments):
    """``function`` compiled for ``arguments``, and whether JAX's cache served it."""
    hits = jax_cache_hits_here()
    compiled = function.lower(*arguments).compile()
    return compiled, jax_cache_hits_here() != hits


def _store(compiled, path: Path) -> None:
    """Write ``compiled`` to ``path`` atomically; any failure only costs the compile next
    time (a program serialization does not support, a full disk, ...)."""
    try:
        payload = pickle.dumps(serialize_executable.serialize(compiled))
    except Exception:  # noqa: BLE001
        return
    _write_atomically(path, payload)


def _write_atomically(path: Path, payload: bytes) -> None:
    """``payload`` into ``path`` through a temporary file in its folder (created private);
    a failure leaves nothing behind."""
    tmp = None
    try:
        path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path.parent, delete=False) as tmp:
            tmp.write(payload)
        os.replace(tmp.name, path)
    except Exception:  # noqa: BLE001
        if tmp is not None:
            Path(tmp.name).unlink(missing_ok=True)


#: Taken when the solver is imported, so that an edit made later in a long-lived process
#: (a notebook, a Dask worker) cannot file the old program under the new code.
TRACED_CODE_DIGEST = memoized_code_digest(TRACED_ROOTS, _memo_path())
