"""Integration settings of a sweep or a trajectory (read from configs without JAX)."""

import dataclasses

from vhip_jax.core.foot import Foot
from vhip_jax.core.limits import Limits
from vhip_jax.core.outcomes import BalanceTolerances

#: Runge-Kutta methods by config name. The plain names run diffrax's tableaus with unrolled
#: stages (several times faster under vmap, see ``unrolled_runge_kutta``); ``*_diffrax``
#: are diffrax's own solver classes, kept for comparison.
METHODS = ("tsit5", "dopri5", "dopri8", "tsit5_diffrax", "dopri5_diffrax")
PRECISIONS = ("float64", "float32")
#: Default ``(rtol, atol)`` with ``precision = "float32"``: float32 cannot resolve the
#: float64 defaults (atol 1e-8 is below its resolution at 1 m); measured to classify the
#: Fig 6 slice alike in fewer steps.
FLOAT32_TOLERANCES = (1e-5, 1e-6)
#: Interior points of every Runge-Kutta step by default. Against the exact cubic with pulling
#: allowed (experiments/in_step_accuracy.py), the largest min_u error is 3.3e-2 at step ends
#: only; with the samples alone 2.1e-3 / 1.3e-3 / 6.6e-4 with 3 / 4 / 5 samples; with the
#: vertices 8.1e-4 with 3 (min_leg_force 8.6e-4), which meets 1e-3 at two samples fewer
#: than the samples alone.
CONTINUOUS_INTERIOR_POINTS = 3
#: Interior points of a control interval by default when the law is sampled: its outputs
#: are held, so the fields move only with the state (measured in docs/digital.md).
SAMPLED_INTERIOR_POINTS = 1


def default_interior_points(sampled: bool) -> int:
    """The default ``in_step_samples`` of the control mode: sampled or continuous."""
    return SAMPLED_INTERIOR_POINTS if sampled else CONTINUOUS_INTERIOR_POINTS


@dataclasses.dataclass(frozen=True)
class SolverSettings:
    """Integration settings (hashable: they are static arguments of the jitted loops).

    Attributes:
        solver: explicit Runge-Kutta method, one of ``METHODS``.
        rtol, atol: relative and absolute tolerances of the PID step-size controller.
        t_max: horizon [s]; a state still undecided then is TIMEOUT.
        max_steps: step budget per trajectory (accepted and rejected); SOLVER_FAILED past it.
        precision: ``"float64"`` (default) or ``"float32"``; float32 is faster on GPUs but
            may need more steps at tight tolerances.
        tolerances: convergence and decision thresholds.
        limits: the bounds a trajectory must respect (``[limits]``; none by default).
        in_step_samples: interior points of every accepted step at which the extrema and
            the instant failures (u < 0, the limits) are evaluated on the step's cubic
            Hermite interpolant (of every control interval, on its exact flow, when
            sampled); 0: at step ends only. None (the default): the default of the control
            mode, :data:`CONTINUOUS_INTERIOR_POINTS` or :data:`SAMPLED_INTERIOR_POINTS`,
            resolved at construction.
        in_step_vertex: whether the in-step extrema of the fields of ``u`` (``min_u``, the
            leg force) are refined by the vertices of the parabolas through neighbouring
            samples (:mod:`vhip_jax.solve.in_step`), for laws with a smooth input
            (``Controller.smooth_input``); False: the samples alone.
        foot: where the centre of pressure may lie (``[model] foot``; the point foot by
            default).
        control_rate: the rate [Hz] at which the law is evaluated and its outputs held
            (``[controllers] rate``, :mod:`vhip_jax.solve.sampled_lanes`); None: the law
            acts continuously (Runge-Kutta).
        control_delay: whole samples between the state a sampled law reads and the sample
            at which its command starts to act (``[controllers] delay``); 0 without
            ``control_rate``.
    """

    solver: str = "tsit5"
    # Chosen by measured step counts: on the Fig 6 slice rtol 1e-6 takes ~100 steps per
    # state against ~210 at 1e-8, with no state classified differently (experiments/).
    rtol: float = 1e-6
    atol: float = 1e-8
    t_max: float = 200.0
    max_steps: int = 20_000
    precision: str = "float64"
    tolerances: BalanceTolerances = BalanceTolerances()
    limits: Limits = Limits()
    in_step_samples: int | None = None
    in_step_vertex: bool = True
    foot: Foot = Foot()
    control_rate: float | None = None
    control_delay: int = 0

    def __post_init__(self):
        if self.in_step_samples is None:
            object.__setattr__(self, "in_step_samples", default_interior_points(self.sampled))

    @property
    def sampled(self) -> bool:
        """Whether the law is evaluated at a control rate and held (digital control)."""
        return self.control_rate is not None


#: Tighter settings for single trajectories (time series, plots, energy checks).
TRAJECTORY_SETTINGS = SolverSettings(rtol=1e-8, atol=1e-10)
