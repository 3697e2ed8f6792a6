"""A plug-in's fingerprint hashes the module that defines its law, not the one that names it."""

import hashlib
import sys
from pathlib import Path

import vhip_jax
from vhip_jax.controllers.plugins import parse_reference, source_hash

PACKAGE = Path(vhip_jax.__file__).resolve().parent


def sha256(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def test_a_reexported_factory_is_hashed_over_its_defining_module():
    reference = parse_reference("vhip_jax.controllers:dcm_height_controller")
    assert source_hash(reference) == sha256(PACKAGE / "controllers" / "dcm_height.py")
    assert source_hash(reference) != sha256(PACKAGE / "controllers" / "__init__.py")


def test_a_plugin_module_that_reexports_a_law_hashes_the_law(tmp_path, monkeypatch):
    (tmp_path / "lab_laws.py").write_text(
        "import vhip_jax\n\n"
        "def push(state, params):\n    return params.g / state[1]\n\n"
        "def constant_height():\n    return vhip_jax.Controller(name='lab', command=push)\n\n"
        "CONTROLLER = vhip_jax.Controller(name='lab_instance', command=push)\n"
    )
    (tmp_path / "lab_index.py").write_text(
        "from lab_laws import CONTROLLER, constant_height  # noqa: F401\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    try:
        laws = sha256(tmp_path / "lab_laws.py")
        assert source_hash(parse_reference("lab_index:constant_height")) == laws
        assert source_hash(parse_reference("lab_index:CONTROLLER")) == laws  # its command's
        assert source_hash(parse_reference("lab_laws:constant_height")) == laws
    finally:
        for name in ("lab_laws", "lab_index"):
            sys.modules.pop(name, None)
