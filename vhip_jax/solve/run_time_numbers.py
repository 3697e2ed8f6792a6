"""The numbers of :class:`SolverSettings` as run-time inputs of one compiled lane program.

What a lane program's code depends on is its *structure*: the method, the precision, the
in-step samples and vertices, whether any limit is set, and whether the law is sampled with
how many samples of delay. The *numbers* (``rtol``, ``atol``, ``t_max`` [s], ``max_steps``,
the balance tolerances, the limits' values, the foot's ``heel``, ``toe`` [m], 0 and 0 for
the point foot, and the control rate [Hz]) are arguments of the program, so sweeps that
differ only in them share one compile (a family over foot lengths or force limits, a law on
the point foot and on a finite one, the tests' many small settings).

:func:`program_structure` gives the settings with every number replaced by
:data:`RUN_TIME` (hashable, the static argument and the executable cache's key);
:func:`run_time_numbers` the numbers as a pytree of arrays of the program's float dtype
(``max_steps`` int32); inside the traced program :func:`with_numbers` puts them back, as
tracers. The arithmetic is the same IEEE arithmetic on the same values: outcomes, step
counts and float fields are those of a program with the numbers folded in.
"""

import dataclasses

import numpy as np

from vhip_jax.core.foot import Foot
from vhip_jax.core.outcomes import BalanceTolerances
from vhip_jax.solve.settings import SolverSettings


class _RunTime:
    """The placeholder of a number given at run time (one instance: equal and hashable)."""

    def __repr__(self) -> str:
        return "run_time"

    def __reduce__(self):
        return "RUN_TIME"


#: Stands for every number in a program's structure.
RUN_TIME = _RunTime()


class RunTimeFoot(Foot):
    """A foot whose ``heel`` and ``toe`` [m] are given at run time, the point foot's 0 and 0
    included. A point foot given so computes what a static one does: the ankle as the CoP
    is a property of the law (``Controller.cop`` None), not of the foot, and a law with a CoP
    saturates it to ``[-0, 0]`` either way."""

    __slots__ = ()

    @property
    def is_point(self) -> bool:
        # Whether it is the point is known at run time only: the program computes as for a
        # finite foot, which gives the point foot's values at heel = toe = 0.
        return False


#: The value of a bound that ``[limits]`` leaves out, in a program with limits: one that
#: no state breaks (every comparison with it is false, as without the bound).
ABSENT_BOUNDS = {
    "leg_force_min": -np.inf,
    "leg_force_max": np.inf,
    "vertical_force_min": -np.inf,
    "vertical_force_max": np.inf,
    "leg_length_min": -np.inf,
    "leg_length_max": np.inf,
    "friction": np.inf,
}


def program_structure(settings: SolverSettings) -> SolverSettings:
    """``settings`` with every number replaced by :data:`RUN_TIME` (what selects a program).

    Sweeps under any ``[limits]`` share one program: every bound is in it, those left out
    given at run time as :data:`ABSENT_BOUNDS` (a family over limits, whichever bounds its
    members set, compiles once per law); every foot, the point foot included, is one
    :class:`RunTimeFoot`."""
    limits = settings.limits
    if limits.any:
        limits = limits._make([RUN_TIME] * len(limits._fields))
    return dataclasses.replace(
        settings,
        rtol=RUN_TIME,
        atol=RUN_TIME,
        t_max=RUN_TIME,
        max_steps=RUN_TIME,
        tolerances=BalanceTolerances(*[RUN_TIME] * len(BalanceTolerances._fields)),
        limits=limits,
        foot=RunTimeFoot(RUN_TIME, RUN_TIME),
        control_rate=None if settings.control_rate is None else RUN_TIME,
    )


def run_time_numbers(settings: SolverSettings, dtype) -> dict:
    """The numbers of ``settings`` as arrays of the float ``dtype`` of the program (its
    precision), ``max_steps`` as int32: the run-time argument of :func:`with_numbers`."""

    def number(value):
        return np.asarray(value, dtype)

    foot = settings.foot
    return {
        "rtol": number(settings.rtol),
        "atol": number(settings.atol),
        "t_max": number(settings.t_max),
        "max_steps": np.asarray(settings.max_steps, np.int32),
        "tolerances": tuple(number(value) for value in settings.tolerances),
        "limits": {
            name: number(ABSENT_BOUNDS[name] if value is None else value)
            for name, value in settings.limits._asdict().items()
        }
        if settings.limits.any
        else {},
        "foot": (number(foot.heel), number(foot.toe)),
        "control_rate": None if settings.control_rate is None else number(settings.control_rate),
    }


def numbers_like(structure: SolverSettings, dtype) -> dict:
    """Numbers of the shapes and dtypes ``structure``'s program takes (zeros in each place:
    what a program is compiled for before any sweep gives its own)."""

    def zero(value):
        return 0 if value is RUN_TIME else value

    return run_time_numbers(
        dataclasses.replace(
            structure,
            rtol=0.0,
            atol=0.0,
            t_max=0.0,
            max_steps=0,
            tolerances=structure.tolerances._make(map(zero, structure.tolerances)),
            limits=structure.limits._make(map(zero, structure.limits)),
            foot=Foot(),
            control_rate=None if structure.control_rate is None else 1.0,
        ),
        dtype,
    )


def with_numbers(structure: SolverSettings, numbers: dict) -> SolverSettings:
    """The settings of a program's structure with its numbers (tracers, inside the program)."""
    return dataclasses.replace(
        structure,
        rtol=numbers["rtol"],
        atol=numbers["atol"],
        t_max=numbers["t_max"],
        max_steps=numbers["max_steps"],
        tolerances=BalanceTolerances(*numbers["tolerances"]),
        limits=structure.limits._replace(**numbers["limits"]),
        foot=RunTimeFoot(*numbers["foot"]),
        control_rate=numbers["control_rate"],
    )
