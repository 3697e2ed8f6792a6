"""Explicit Runge-Kutta step with its stages unrolled, as a diffrax solver.

diffrax's Runge-Kutta solvers loop over their stages with an inner while loop that
writes every stage into a buffer; vmapped inside the integration loop this cost 530-710 ns
per trajectory-step for Tsit5 on this project's 5-component system, against about 100 ns
with the stages unrolled in Python so that XLA can fuse them (``experiments/step_cost.py``
with ``--method tsit5_diffrax`` and ``tsit5``). The method is diffrax's own Butcher
tableau (``diffrax.Tsit5.tableau`` etc.); everything else (step-size control, events,
saving) stays diffrax's.
"""

from typing import ClassVar

import diffrax
import jax.numpy as jnp


class UnrolledRungeKutta(diffrax.AbstractAdaptiveSolver):
    """An FSAL explicit Runge-Kutta method with an embedded error estimate.

    Attributes:
        method: the diffrax solver whose tableau and orders are used (e.g. ``diffrax.Tsit5``).
    """

    method: type
    term_structure: ClassVar = diffrax.AbstractTerm
    interpolation_cls: ClassVar = diffrax.LocalLinearInterpolation

    def __check_init__(self):
        if not self.method.tableau.fsal:
            raise ValueError(f"{self.method.__name__}: only FSAL tableaus are supported")

    def order(self, terms):
        return self.method().order(terms)

    def error_order(self, terms):
        return self.method().error_order(terms)

    def init(self, terms, t0, t1, y0, args):
        return terms.vf(t0, y0, args)

    def step(self, terms, t0, t1, y0, args, solver_state, made_jump):
        tableau = self.method.tableau
        h = t1 - t0
        f0 = jnp.where(made_jump, terms.vf(t0, y0, args), solver_state)
        ks = [f0]
        for c, a in zip(tableau.c, tableau.a_lower):
            increment = sum(float(a_j) * k for a_j, k in zip(a, ks) if a_j != 0)
            ks.append(terms.vf(t0 + float(c) * h, y0 + h * increment, args))
        y1 = y0 + h * sum(float(b) * k for b, k in zip(tableau.b_sol, ks) if b != 0)
        y_error = h * sum(float(e) * k for e, k in zip(tableau.b_error, ks) if e != 0)
        # FSAL: the last stage is evaluated at (t1, y1).
        return y1, y_error, dict(y0=y0, y1=y1), ks[-1], diffrax.RESULTS.successful

    def func(self, terms, t0, y0, args):
        return terms.vf(t0, y0, args)
