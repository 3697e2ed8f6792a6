"""The installed package's version."""

from importlib.metadata import PackageNotFoundError, version


def package_version() -> str:
    """The installed vhip_jax version (``"unknown"`` when run from an uninstalled tree)."""
    try:
        return version("vhip_jax")
    except PackageNotFoundError:
        return "unknown"
