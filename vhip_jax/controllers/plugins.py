"""Controllers named in a config: a built-in name, or a user's own by import path.

``names = ["orbital_energy", "mylab.controllers:pd_height"]``: the part after the colon
is an attribute of an importable module, either a :class:`vhip_jax.Controller` or a
function returning one, called with the keyword options of the config table
``[controllers.options."mylab.controllers:pd_height"]``. Reading a config only checks the
path's form and that the module can be found (no import, so no JAX); :func:`resolve`
imports it, calls the factory and checks that its functions trace (:mod:`.law_outputs`,
which casts their outputs to the sweep's float dtype). Dask workers import the module like
any other, so it must be importable there too (installed, or on ``PYTHONPATH``).

A reference's identity (its path, its options and a hash of its module's source) goes into
a sweep's fingerprint, so a resume after the module changed is refused.
"""

import dataclasses
import functools
import hashlib
import importlib
import importlib.util
import json
import re
import sys

from vhip_jax.controllers import CONTROLLERS, Controller
from vhip_jax.controllers.law_outputs import checked_law
from vhip_jax.core.errors import ConfigError
from vhip_jax.core.limits import Limits

_IMPORT_PATH = re.compile(r"^[A-Za-z_]\w*(\.[A-Za-z_]\w*)*:[A-Za-z_]\w*(\.[A-Za-z_]\w*)*$")


@dataclasses.dataclass(frozen=True)
class ControllerReference:
    """A controller as a config names it.

    Attributes:
        path: a built-in name (a key of ``CONTROLLERS``) or ``"package.module:attribute"``.
        options_json: the keyword options of a plug-in factory, as canonical JSON
            (``"{}"`` for none).
    """

    path: str
    options_json: str = "{}"

    @property
    def is_plugin(self) -> bool:
        return ":" in self.path

    @property
    def options(self) -> dict:
        return json.loads(self.options_json)

    def identity(self) -> dict:
        """What the fingerprint records: path, options and (plug-ins) the module's hash."""
        if not self.is_plugin:
            return {"name": self.path}
        return {"path": self.path, "options": self.options, "source_sha256": source_hash(self)}


def module_name(reference: ControllerReference) -> str:
    return reference.path.partition(":")[0]


def _find_module(name: str, path: str):
    try:
        spec = importlib.util.find_spec(name)
    except (ImportError, ValueError) as error:
        raise ConfigError(f"controller {path!r}: cannot find module {name!r} ({error})") from None
    if spec is None:
        raise ConfigError(
            f"controller {path!r}: no module {name!r} on the Python path; install it or add "
            "its folder to PYTHONPATH"
        )
    return spec


def source_hash(reference: ControllerReference) -> str:
    """SHA-256 of the source file of the module that defines the plug-in's law (empty for a
    module without one): the module of the factory function, or of a ``Controller``'s
    ``command``. That is the named module unless it re-exports the law from another
    (``vhip_jax.controllers:dcm_height_controller`` hashes ``controllers/dcm_height.py``)."""
    target = _plugin_object(reference)
    law = target.command if isinstance(target, Controller) else target
    defining = sys.modules.get(getattr(law, "__module__", None) or "")
    origin = getattr(defining, "__file__", None)
    if origin is None:  # e.g. a callable object: its class's module is not its law's
        spec = _find_module(module_name(reference), reference.path)
        origin = spec.origin if spec.has_location else None
    if not origin:
        return ""
    try:
        with open(origin, "rb") as handle:
            return hashlib.sha256(handle.read()).hexdigest()
    except OSError as error:
        raise ConfigError(
            f"controller {reference.path!r}: cannot read {origin} ({error.strerror})"
        ) from None


def parse_reference(path, options=None) -> ControllerReference:
    """Check a config's controller entry without importing it; a :class:`ConfigError`
    naming what is wrong otherwise."""
    if not isinstance(path, str):
        raise ConfigError(f"[controllers] names: {path!r} is not a string")
    options = {} if options is None else options
    if not isinstance(options, dict):
        raise ConfigError(f"[controllers.options.{path!r}] must be a table of options")
    if ":" not in path:
        if path not in CONTROLLERS:
            raise ConfigError(
                f"[controllers] names: unknown controller {path!r}; built-in: "
                f"{', '.join(CONTROLLERS)}, or a plug-in given as 'package.module:attribute'"
            )
        if options:
            raise ConfigError(
                f"[controllers.options] {path!r}: built-in controllers take no options"
            )
        return ControllerReference(path)
    if not _IMPORT_PATH.match(path):
        raise ConfigError(
            f"[controllers] names: {path!r} is not an import path; write "
            "'package.module:attribute', e.g. 'mylab.controllers:pd_height'"
        )
    _find_module(path.partition(":")[0], path)
    try:
        options_json = json.dumps(options, sort_keys=True)
    except TypeError as error:
        raise ConfigError(f"[controllers.options.{path!r}]: {error}") from None
    return ControllerReference(path, options_json)


def _plugin_object(reference: ControllerReference):
    name, _, attribute = reference.path.partition(":")
    try:
        module = importlib.import_module(name)
    except Exception as error:  # the user's module may raise anything while importing
        raise ConfigError(
            f"controller {reference.path!r}: importing {name!r} failed: "
            f"{type(error).__name__}: {error}"
        ) from None
    target = module
    for part in attribute.split("."):
        if not hasattr(target, part):
            raise ConfigError(
                f"controller {reference.path!r}: module {name!r} has no attribute {attribute!r}"
            )
        target = getattr(target, part)
    return target


def resolve(reference: ControllerReference, limits: Limits = Limits()) -> Controller:
    """The :class:`Controller` a reference names, for a sweep under ``limits`` (one object
    per reference and limits, so that its compiled programs are reused). Plug-ins are
    imported, their factory called with the options, and their command traced once under
    ``vmap`` in float64 and float32. A law with ``for_limits`` is adapted to the limits."""
    controller = _resolve(reference)
    if controller.for_limits is None:
        return controller
    return _adapted(controller, limits, reference.path if reference.is_plugin else None)


@functools.lru_cache(maxsize=None)
def _adapted(controller: Controller, limits: Limits, plugin: str | None) -> Controller:
    """``controller.for_limits(limits)``; a plug-in's (``plugin``: its path) checked like
    the law it adapts."""
    adapted = controller.for_limits(limits)
    if not isinstance(adapted, Controller):
        raise ConfigError(
            f"controller {controller.name!r}: for_limits returned "
            f"{type(adapted).__name__}, not a vhip_jax.Controller"
        )
    return adapted if plugin is None else checked_law(adapted, plugin)


@functools.lru_cache(maxsize=None)
def _resolve(reference: ControllerReference) -> Controller:
    if not reference.is_plugin:
        return CONTROLLERS[reference.path]
    target = _plugin_object(reference)
    options = reference.options
    if isinstance(target, Controller):
        if options:
            raise ConfigError(
                f"controller {reference.path!r} is a Controller, not a function returning "
                "one: it takes no options"
            )
        controller = target
    elif callable(target):
        try:
            controller = target(**options)
        except Exception as error:  # the user's factory may raise anything
            raise ConfigError(
                f"controller {reference.path!r}: calling it with options {options} failed: "
                f"{type(error).__name__}: {error}"
            ) from None
        if not isinstance(controller, Controller):
            raise ConfigError(
                f"controller {reference.path!r} returned {type(controller).__name__}, "
                "not a vhip_jax.Controller"
            )
    else:
        raise ConfigError(
            f"controller {reference.path!r} is a {type(target).__name__}: it must be a "
            "vhip_jax.Controller or a function returning one"
        )
    return checked_law(controller, reference.path)


def as_controller(controller) -> Controller:
    """A :class:`Controller`, or the built-in or plug-in one a name or import path gives."""
    if isinstance(controller, Controller):
        if CONTROLLERS.get(controller.name) is controller:
            return controller
        return _checked_object(controller)
    if isinstance(controller, str):
        return resolve(parse_reference(controller))
    if isinstance(controller, ControllerReference):
        return resolve(controller)
    raise TypeError(f"expected a Controller or a controller name, got {controller!r}")


@functools.lru_cache(maxsize=None)
def _checked_object(controller: Controller) -> Controller:
    """A user's :class:`Controller` object, checked and cast once (one object per law, so
    that its compiled programs are reused)."""
    return checked_law(controller, controller.name)
