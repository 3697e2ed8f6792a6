"""Exceptions raised by vhip_jax. Every message says what was wrong and how to fix it."""


class VhipError(Exception):
    """Base class of every error vhip_jax raises on purpose."""


class ConfigError(VhipError):
    """A sweep configuration (TOML) is invalid."""


class ResultFileError(VhipError):
    """A result file is missing, unreadable, or lacks what was asked of it."""


class ResultFileBroken(ResultFileError):
    """An HDF5 write failed: the file is abandoned, and the HDF5 library may no longer shut
    down cleanly in this process (the CLI exits at once after saying so)."""


class UsageError(VhipError):
    """A command-line argument is invalid."""


class UnknownNameError(VhipError):
    """A controller or closed form that no registry knows was asked for."""
