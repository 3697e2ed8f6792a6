"""The per-state results of a sweep: one record per field, used everywhere they go.

The integration loop reduces the measured fields along each trajectory, the chunk task
casts and derives the stored arrays, the result file creates, writes and reads one dataset
per field with its units and long name, and ``info`` and ``compare`` list them. Adding a
field is one entry of ``RESULT_FIELDS``.
"""

import dataclasses
from collections.abc import Callable

import numpy as np

from vhip_jax.core.limits import friction_ratio, leg_length
from vhip_jax.core.model import normalized_leg_force
from vhip_jax.core.outcomes import NOT_COMPUTED, Outcome

#: How a measured quantity is reduced along a trajectory.
MIN, MAX = "min", "max"
#: The field of the CoP commands outside the foot (measured by the solver itself).
COP_SATURATION = "max_cop_saturation"


@dataclasses.dataclass(frozen=True, kw_only=True)
class ResultField:
    """One per-state result.

    Attributes:
        name: dataset name in a controller's group.
        dtype: NumPy type stored.
        units: units of the values (``"1"``: dimensionless).
        long_name: one line for the file and for ``info``.
        fill: value of a state not computed yet (the HDF5 fill value).
        measure: ``(state, u, g) -> value``, evaluated at the initial state and at every
            accepted step end and reduced with ``reduction``; None for a field the solver
            loop or ``derive`` provides.
        reduction: ``MIN`` or ``MAX`` (with ``measure``).
        vertex: whether the extremum inside a step is refined by the vertex of the parabola
            through neighbouring samples (:mod:`vhip_jax.solve.in_step`): for the fields of
            ``u``, which vary fastest along a step.
        derive: ``fields -> values`` from the other fields of a chunk (NumPy), or None.
    """

    name: str
    dtype: str
    units: str
    long_name: str
    fill: float
    measure: Callable | None = None
    reduction: str | None = None
    vertex: bool = False
    derive: Callable | None = None

    def __post_init__(self):
        if (self.measure is None) != (self.reduction is None):
            raise ValueError(f"result field {self.name!r}: give measure and reduction together")
        if self.vertex and self.measure is None:
            raise ValueError(f"result field {self.name!r}: vertex needs a measure")


RESULT_FIELDS: tuple[ResultField, ...] = (
    ResultField(
        name="outcome",
        dtype="i1",
        units="1",
        long_name="outcome code (see flag_values and flag_meanings)",
        fill=NOT_COMPUTED,
    ),
    ResultField(
        name="balanced",
        dtype="u1",
        units="1",
        long_name="1 where the simulated state converged (outcome == 0)",
        fill=0,
        derive=lambda fields: fields["outcome"] == Outcome.BALANCED,
    ),
    ResultField(
        name="min_u",
        dtype="f8",
        units="1/s^2",
        long_name="smallest input u commanded along the trajectory",
        fill=np.nan,
        measure=lambda state, u, g: u,
        reduction=MIN,
        vertex=True,
    ),
    ResultField(
        name="max_leg_force",
        dtype="f8",
        units="1",
        long_name="largest normalized leg force u |q| / g",
        fill=np.nan,
        measure=normalized_leg_force,
        reduction=MAX,
        vertex=True,
    ),
    ResultField(
        name="min_leg_force",
        dtype="f8",
        units="1",
        long_name="smallest normalized leg force u |q| / g",
        fill=np.nan,
        measure=normalized_leg_force,
        reduction=MIN,
        vertex=True,
    ),
    ResultField(
        name="min_leg_length",
        dtype="f8",
        units="m",
        long_name="shortest leg |q| = sqrt(x^2 + z^2) along the trajectory",
        fill=np.nan,
        measure=lambda state, u, g: leg_length(state),
        reduction=MIN,
    ),
    ResultField(
        name="max_leg_length",
        dtype="f8",
        units="m",
        long_name="longest leg |q| = sqrt(x^2 + z^2) along the trajectory",
        fill=np.nan,
        measure=lambda state, u, g: leg_length(state),
        reduction=MAX,
    ),
    ResultField(
        name="max_friction_ratio",
        dtype="f8",
        units="1",
        long_name="largest |x| / z while u > 0: the friction coefficient the force needs",
        fill=np.nan,
        measure=lambda state, u, g: friction_ratio(state, u),
        reduction=MAX,
    ),
    ResultField(
        name="max_z",
        dtype="f8",
        units="m",
        long_name="largest CoM height along the trajectory",
        fill=np.nan,
        measure=lambda state, u, g: state[1],
        reduction=MAX,
    ),
    ResultField(
        name=COP_SATURATION,
        dtype="f8",
        units="m",
        long_name="largest distance by which the law's own CoP command lay outside the foot "
        "(at step ends; 0 for a law without a CoP)",
        fill=np.nan,
        # The CoP is not in (state, u, g): the solver measures it (problem_functions).
        measure=lambda state, u, g: 0.0 * u,
        reduction=MAX,
    ),
    ResultField(
        name="t_end",
        dtype="f8",
        units="s",
        long_name="time at which the outcome was decided",
        fill=np.nan,
    ),
    ResultField(
        name="num_steps",
        dtype="i4",
        units="1",
        long_name="solver steps, accepted and rejected",
        fill=-1,
    ),
)

FIELDS_BY_NAME = {field.name: field for field in RESULT_FIELDS}
#: The fields reduced along a trajectory by the integration loop.
MEASURED_FIELDS = tuple(field for field in RESULT_FIELDS if field.measure is not None)
#: The measured fields whose in-step extremum is refined by a parabola's vertex.
VERTEX_FIELDS = tuple(field for field in MEASURED_FIELDS if field.vertex)
#: The fields the solver computes (the others are derived from them).
SOLVER_FIELDS = tuple(field.name for field in RESULT_FIELDS if field.derive is None)


def stored_arrays(solved: dict) -> dict:
    """The stored arrays of a chunk (every field, in its dtype) from the solver's
    per-state results ``solved`` (NumPy arrays keyed by field name)."""
    arrays = {}
    for field in RESULT_FIELDS:
        values = field.derive(solved) if field.derive is not None else solved[field.name]
        arrays[field.name] = np.asarray(values).astype(field.dtype)
    return arrays
