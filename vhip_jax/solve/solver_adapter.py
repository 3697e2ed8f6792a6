"""The parts of diffrax and equinox the lane loop uses beyond their documented API.

The lane loop (:mod:`vhip_jax.solve.lane_queue`) steps trajectories with diffrax's own
PID controller outside ``diffeqsolve``, so it holds the controller's state between steps,
and that state's layout is private to diffrax: ``(previous inverse scaled error, the one
before, at dtmin)`` in diffrax 0.7. Everything that depends on such details is here, and
the diffrax and equinox versions they were tested with are checked when the solver loads:
outside :data:`SUPPORTED` a one-line :class:`SolverVersionError` says what to install.
``pyproject.toml`` bounds both packages by the same window (``tests/test_solver_adapter.py``
checks that they agree).
"""

import importlib.metadata
import re

import jax.numpy as jnp

from vhip_jax.core.errors import VhipError

#: Package -> (lowest supported version, first unsupported version): the window the lane
#: loop was tested in (diffrax 0.7.2, equinox 0.13.8).
SUPPORTED = {"diffrax": ("0.7", "0.8"), "equinox": ("0.13", "0.14")}


class SolverVersionError(VhipError):
    """An installed diffrax or equinox lies outside the versions the solver was tested with."""


def installed_version(package: str) -> str:
    """The installed version of ``package`` (``importlib.metadata``)."""
    return importlib.metadata.version(package)


def _release(version: str) -> tuple[int, ...]:
    """The leading numeric release of a version string: ``"0.7.2rc1"`` -> ``(0, 7, 2)``."""
    match = re.match(r"\d+(\.\d+)*", version)
    return tuple(int(part) for part in match.group().split(".")) if match else ()


def requirement(package: str) -> str:
    """The pip requirement of ``package``'s supported window, e.g. ``diffrax>=0.7,<0.8``."""
    low, high = SUPPORTED[package]
    return f"{package}>={low},<{high}"


def check_versions() -> None:
    """Raise :class:`SolverVersionError` unless every package of :data:`SUPPORTED` is
    installed in its window."""
    for package, (low, high) in SUPPORTED.items():
        version = installed_version(package)
        if not _release(low) <= _release(version) < _release(high):
            raise SolverVersionError(
                f"{package} {version} is installed, but vhip_jax's solver is tested with "
                f"{package} >= {low}, < {high}: pip install '{requirement(package)}'"
            )


check_versions()


def pid_start(pid, term, t0, t1, y0, args, solver):
    """``diffeqsolve``'s first step: the end of the first step tried (diffrax's initial
    step-size heuristic on ``term``) and the PID error history, a pair of arrays."""
    t_next, (error_1, error_2, _) = pid.init(
        term, t0, t1, y0, None, args, solver.func, solver.error_order(term)
    )
    return t_next, (error_1, error_2)


def pid_adapt(pid, t0, t1, y0, y1, args, y_error, error_order, history):
    """The PID controller's verdict on the step from ``t0`` to ``t1`` [s]: whether to keep
    it, the time reached, the end of the next step tried and the new error history."""
    keep, t, t_next, _, (error_1, error_2, _), _ = pid.adapt_step_size(
        t0, t1, y0, y1, args, y_error, error_order, (*history, False)
    )
    return keep, t, t_next, (error_1, error_2)


def previous_float(x):
    """The floating-point number before ``x`` (``-tiny`` before 0), as equinox's
    ``internal.prevbefore`` computes it."""
    return jnp.where(x == 0, -jnp.finfo(x.dtype).tiny, jnp.nextafter(x, -jnp.inf))
