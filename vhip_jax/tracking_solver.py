"""A diffrax solver wrapper that carries running extrema of the trajectory.

Diffrax keeps a solver's state only across accepted steps, so extrema updated in
``step`` see exactly the accepted step ends, at no cost in saved outputs (no
``SaveAt(steps=True)`` at scale).
"""

from collections.abc import Callable
from typing import NamedTuple

import diffrax
import equinox as eqx
import jax.numpy as jnp


class Extrema(NamedTuple):
    """Running extrema over the accepted step ends (and the initial state).

    Attributes:
        min_input: smallest input u commanded [1/s^2].
        max_leg_force: largest normalized leg force u |q| / g [-].
        max_height: largest CoM height z [m].
    """

    min_input: jnp.ndarray
    max_leg_force: jnp.ndarray
    max_height: jnp.ndarray


class ExtremaTrackingSolver(diffrax.AbstractAdaptiveSolver, diffrax.AbstractWrappedSolver):
    """Wraps an adaptive solver; its state also holds :class:`Extrema`.

    Attributes:
        solver: the wrapped Runge-Kutta solver.
        measure: ``(y, args) -> (u, leg_force, z)`` evaluated at each accepted step end.
    """

    solver: diffrax.AbstractSolver
    measure: Callable = eqx.field(static=True)

    @property
    def term_structure(self):
        return self.solver.term_structure

    @property
    def interpolation_cls(self):
        return self.solver.interpolation_cls

    @property
    def term_compatible_contr_kwargs(self):
        return self.solver.term_compatible_contr_kwargs

    def order(self, terms):
        return self.solver.order(terms)

    def error_order(self, terms):
        return self.solver.error_order(terms)

    def init(self, terms, t0, t1, y0, args):
        return self.solver.init(terms, t0, t1, y0, args), Extrema(*self.measure(y0, args))

    def step(self, terms, t0, t1, y0, args, solver_state, made_jump):
        inner_state, extrema = solver_state
        y1, y_error, dense_info, inner_state, result = self.solver.step(
            terms, t0, t1, y0, args, inner_state, made_jump
        )
        u, leg_force, z = self.measure(y1, args)
        extrema = Extrema(
            jnp.minimum(extrema.min_input, u),
            jnp.maximum(extrema.max_leg_force, leg_force),
            jnp.maximum(extrema.max_height, z),
        )
        return y1, y_error, dense_info, (inner_state, extrema), result

    def func(self, terms, t0, y0, args):
        return self.solver.func(terms, t0, y0, args)
