"""The configs shipped with the package: ``configs/`` of the repository, installed as package
data, so that a command that names one (``configs/fig6.toml``) runs from any folder."""

from importlib import resources
from pathlib import Path

#: The folder the shipped configs are named under, in the repository and in commands.
PREFIX = "configs"


def shipped_config(path) -> Path | None:
    """The installed copy of ``configs/...`` ``path``, or None where none is shipped."""
    parts = Path(path).parts
    if len(parts) < 2 or parts[0] != PREFIX or ".." in parts:
        return None
    candidate = resources.files("vhip_jax").joinpath(*parts)
    return Path(str(candidate)) if candidate.is_file() else None


def resolve_config(path) -> Path | None:
    """``path`` where it exists (relative to the working folder as given), else the shipped
    config of that name; None where neither exists."""
    path = Path(path)
    if path.is_file():
        return path
    return shipped_config(path)
