"""A digest of the package's own code: what keys the executable cache
(:mod:`vhip_jax.solve.executable_cache`) and versions the closed forms a result file stores.

The digest is of each file's syntax tree without docstrings, so a comment, a blank line or a
docstring edit keeps it; any change of the code changes it. This module imports no array
library (the readers use it).
"""

import ast
import functools
import hashlib
from pathlib import Path

#: The package's folder.
PACKAGE_ROOT = Path(__file__).resolve().parents[1]
#: Where the closed forms (the paper's conditions) live.
CLOSED_FORMS_ROOT = PACKAGE_ROOT / "closed_forms"


def _without_docstrings(tree: ast.AST) -> ast.AST:
    """``tree`` with the docstring of its module, classes and functions removed."""
    for node in ast.walk(tree):
        kinds = (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)
        body = getattr(node, "body", None)
        if isinstance(node, kinds) and body and isinstance(body[0], ast.Expr):
            if isinstance(body[0].value, ast.Constant) and isinstance(body[0].value.value, str):
                node.body = body[1:] or [ast.Pass()]
    return tree


def code_digest(roots) -> str:
    """sha256 of the code of every Python file under ``roots``: its syntax tree without
    docstrings (comments, blank lines and line numbers are not part of it)."""
    digest = hashlib.sha256()
    for root in roots:
        for path in sorted(Path(root).rglob("*.py")):
            tree = _without_docstrings(ast.parse(path.read_bytes(), str(path)))
            digest.update(f"{Path(root).name}/{path.relative_to(root)}".encode())
            digest.update(ast.dump(tree).encode())
    return digest.hexdigest()


@functools.cache
def closed_forms_digest() -> str:
    """The digest of the closed forms' code (``vhip_jax/closed_forms``): stored in a result
    file beside the closed forms it computed, so that a reader knows whether this code would
    compute the same. Taken once per process."""
    return code_digest((CLOSED_FORMS_ROOT,))
