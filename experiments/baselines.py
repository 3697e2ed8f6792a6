"""Reference implementations the project's sweep is benchmarked against.

- :func:`scipy_outcomes`: a plain loop of ``scipy.integrate.solve_ivp`` (RK45), one state at
  a time, with terminal events that stop each trajectory once its fate is decided and a
  pure-Python port of :func:`vhip_jax.solve.decision.classify_state`.
- :func:`make_naive_vmap`: one ``jax.vmap`` of ``diffrax.diffeqsolve`` over a whole batch
  (Tsit5, default ``PIDController``, ``dt0=None``, no ``p = ln|x|`` component, no chunking),
  stopped by a diffrax event with the same decision rule.

State ``(x, z, xd, zd)`` [m, m, m/s, m/s]; input ``u`` [1/s^2]; ``g`` [m/s^2]; ``zf`` [m].
Only the orbital energy controller (20) and the clipped controller (22) are ported. The
naive vmap computes in the precision JAX is in: call it inside ``jax.enable_x64(True)``.
"""

import functools
import math
import time

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
from scipy.integrate import solve_ivp

from vhip_jax import Outcome, get_controller
from vhip_jax.core.model import ControlParameters
from vhip_jax.core.outcomes import UNDECIDED
from vhip_jax.solve.decision import classify_state

PORTED_CONTROLLERS = ("orbital_energy", "clipped")
MOVING_AWAY = "moving_away"  # event marker: DIVERGED or PASSED_FOOT by the side of the foot

# ---------------------------------------------------------------------------------------
# Pure-Python controller laws and classification (scalar floats)
# ---------------------------------------------------------------------------------------


def orbital_energy_u(x, z, xd, zd, g, zf):
    """Orbital energy controller (20) [1/s^2]; NaN where it is undefined (x = 0 or b = 0).

    ``a = xd / x`` [1/s], ``b = zd - a z`` [m/s],
    ``u = -7 a^2 + (3 zf a^3 - g a) / b - 10 a^3 b / g``. Powers are written as products
    so that huge ``|a|`` overflows to inf instead of raising.
    """
    try:
        a = xd / x
        b = zd - a * z
        a3 = a * a * a
        return -7.0 * a * a + (3.0 * zf * a3 - g * a) / b - 10.0 * a3 * b / g
    except ZeroDivisionError:
        return math.nan


def clipped_u(x, z, xd, zd, g, zf):
    """Clipped controller (22): ``max(U, 0)`` [1/s^2]; NaN stays NaN."""
    u = orbital_energy_u(x, z, xd, zd, g, zf)
    return u if math.isnan(u) else max(u, 0.0)


LAWS = {"orbital_energy": orbital_energy_u, "clipped": clipped_u}


def singularity_margin(x, z, xd, zd):
    """Relative distance to the singular surface ``b = 0`` of (20) [-], NaN at ``x = 0``."""
    try:
        a = xd / x
        return (zd - a * z) / (abs(zd) + abs(a * z))
    except ZeroDivisionError:
        return math.nan


def classify_py(state, u, z_target, x_initial, margin, margin_initial, tol, may_pull):
    """Port of :func:`vhip_jax.solve.decision.classify_state` without pulling allowed.

    Both ported laws are undefined at ``x = 0``, so reaching the foot unconverged is
    SINGULAR. ``may_pull``: whether the law can command ``u < 0`` (only then PULLED).
    Returns an :class:`Outcome` code or ``UNDECIDED``.
    """
    x, z, xd, zd = state
    if not all(math.isfinite(v) for v in state):
        return int(Outcome.SOLVER_FAILED)
    converged = (
        abs(x) <= tol.position
        and abs(z - z_target) <= tol.position
        and abs(xd) <= tol.velocity
        and abs(zd) <= tol.velocity
    )
    moving_away = x * xd >= 0 and x != 0
    if converged and math.isfinite(u):
        return int(Outcome.BALANCED)
    if z <= 0:
        return int(Outcome.FELL)
    if not math.isfinite(u):
        return int(Outcome.SINGULAR)
    if abs(margin) <= tol.singularity or margin * margin_initial < 0:
        return int(Outcome.SINGULAR)
    if abs(x) <= tol.foot_distance:
        return int(Outcome.SINGULAR)
    if moving_away and x * x_initial < 0:
        return int(Outcome.PASSED_FOOT)
    if moving_away:
        return int(Outcome.DIVERGED)
    if may_pull and u < 0:
        return int(Outcome.PULLED)
    return UNDECIDED


# ---------------------------------------------------------------------------------------
# scipy solve_ivp loop
# ---------------------------------------------------------------------------------------


class BudgetExceeded(Exception):
    """Raised from the vector field when a state uses up its evaluation or time budget."""


def _events(law, g, zf, state0, tol, may_pull):
    """Terminal event functions and the outcome each one implies (in priority order).

    Each event crosses zero where one rule of the classification starts to hold; the final
    state is classified with :func:`classify_py`, and the event's own outcome is used only
    if the root landed a rounding error short of the decided region.
    """
    x0 = state0[0]
    margin0 = singularity_margin(*state0)
    side = math.copysign(1.0, margin0) if math.isfinite(margin0) else 1.0

    def converged(t, y):
        x, z, xd, zd = y.tolist()
        return max(
            abs(x) - tol.position,
            abs(z - zf) - tol.position,
            abs(xd) - tol.velocity,
            abs(zd) - tol.velocity,
        )

    def fell(t, y):
        return float(y[1])

    def singular(t, y):
        m = singularity_margin(*y.tolist())
        return side * m - tol.singularity if math.isfinite(m) else -1.0

    def pulled(t, y):
        return law(*y.tolist(), g, zf) if may_pull else 1.0

    def at_foot(t, y):
        return float(y[0]) * x0

    def moving_away(t, y):
        return -float(y[0]) * float(y[2])

    table = [
        (converged, int(Outcome.BALANCED)),
        (fell, int(Outcome.FELL)),
        (singular, int(Outcome.SINGULAR)),
        (at_foot, int(Outcome.SINGULAR)),
        (moving_away, MOVING_AWAY),
        (pulled, int(Outcome.PULLED)),
    ]
    functions = []
    for fn, _ in table:
        fn.terminal = True
        fn.direction = -1.0
        functions.append(fn)
    return functions, [code for _, code in table]


def _event_outcome(sol, codes, x0):
    """Outcome implied by the first event that fired, or UNDECIDED."""
    for i, code in enumerate(codes):
        if len(sol.t_events[i]):
            if code == MOVING_AWAY:
                x_end = float(sol.y_events[i][0][0])
                return int(Outcome.PASSED_FOOT if x_end * x0 < 0 else Outcome.DIVERGED)
            return code
    return UNDECIDED


def scipy_one(
    state0, controller_name, g, zf, settings, *, max_evaluations, max_seconds, max_step=math.inf
):
    """Simulate one initial state with ``solve_ivp`` (RK45); returns ``(outcome, nfev)``.

    Args:
        state0: ``(x0, z0, xd0, zd0)`` [m, m, m/s, m/s].
        controller_name: ``"orbital_energy"`` or ``"clipped"``.
        g: gravitational acceleration [m/s^2]; zf: final height [m].
        settings: :class:`vhip_jax.SolverSettings` (rtol, atol, t_max [s],
            tolerances).
        max_evaluations: vector-field evaluations allowed before SOLVER_FAILED.
        max_seconds: wall-clock seconds allowed before SOLVER_FAILED [s].
        max_step: largest step of RK45 [s] (``inf``: scipy's default).
    """
    law = LAWS[controller_name]
    may_pull = controller_name == "orbital_energy"
    tol = settings.tolerances
    state0 = tuple(float(v) for v in state0)
    margin0 = singularity_margin(*state0)
    x0 = state0[0]

    def decide(y):
        y = tuple(float(v) for v in y)
        u = law(*y, g, zf)
        return classify_py(y, u, zf, x0, singularity_margin(*y), margin0, tol, may_pull)

    initial = decide(state0)
    if initial != UNDECIDED:
        return initial, 0
    deadline = time.perf_counter() + max_seconds
    count = [0]

    def rhs(t, y):
        count[0] += 1
        if count[0] > max_evaluations or (count[0] % 256 == 0 and time.perf_counter() > deadline):
            raise BudgetExceeded
        x, z, xd, zd = y.tolist()
        u = law(x, z, xd, zd, g, zf)
        return [xd, zd, x * u, -g + z * u]

    events, codes = _events(law, g, zf, state0, tol, may_pull)
    try:
        with np.errstate(all="ignore"):
            sol = solve_ivp(
                rhs,
                (0.0, settings.t_max),
                np.array(state0),
                method="RK45",
                rtol=settings.rtol,
                atol=settings.atol,
                events=events,
                max_step=max_step,
            )
    except BudgetExceeded:
        return int(Outcome.SOLVER_FAILED), count[0]
    if sol.status < 0:
        return int(Outcome.SOLVER_FAILED), count[0]
    decided = decide(sol.y[:, -1])
    if decided == UNDECIDED and sol.status == 1:
        decided = _event_outcome(sol, codes, x0)
    if decided == UNDECIDED:
        decided = int(Outcome.TIMEOUT)
    return decided, count[0]


def scipy_outcomes(
    states,
    controller_name,
    g,
    zf,
    settings,
    *,
    max_evaluations=120_000,
    max_seconds=10.0,
    max_step=math.inf,
):
    """Outcome codes (int8) and vector-field evaluations of ``scipy_one`` for each state.

    Args:
        states: ``(N, 4)`` initial states [m, m, m/s, m/s].
        max_evaluations, max_seconds: per-state budget (see :func:`scipy_one`).
        max_step: largest RK45 step [s].
    Returns:
        ``(outcomes, nfev, budget_exceeded)``: two ``(N,)`` arrays and a count.
    """
    outcomes = np.empty(len(states), dtype=np.int8)
    nfev = np.empty(len(states), dtype=np.int64)
    exceeded = 0
    for i, state in enumerate(states):
        code, n = scipy_one(
            state,
            controller_name,
            g,
            zf,
            settings,
            max_evaluations=max_evaluations,
            max_seconds=max_seconds,
            max_step=max_step,
        )
        outcomes[i], nfev[i] = code, n
        exceeded += int(code == Outcome.SOLVER_FAILED and n > 0)
    return outcomes, nfev, exceeded


# ---------------------------------------------------------------------------------------
# Naive single-vmap diffrax
# ---------------------------------------------------------------------------------------


def _naive_one(state0, g, zf, controller_name, settings):
    """One diffrax solve of the bare 4-state system; returns ``(outcome, num_steps)``."""
    controller = get_controller(controller_name)
    params = ControlParameters(g, zf, state0[1])
    tol = settings.tolerances
    z_target = controller.balance_height(params)
    margin0 = controller.singularity_margin(state0, params)

    def decide(state):
        u = controller.command(state, params)
        at_foot = jnp.isfinite(controller.command(state.at[0].set(0.0), params))
        margin = controller.singularity_margin(state, params)
        return classify_state(state, u, z_target, state0[0], margin, margin0, at_foot, False, tol)

    def vector_field(t, y, args):
        u = controller.command(y, params)
        return jnp.stack([y[2], y[3], y[0] * u, -g + y[1] * u])

    event = diffrax.Event(lambda t, y, args, **kwargs: decide(y) != UNDECIDED)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(vector_field),
        diffrax.Tsit5(),
        t0=0.0,
        t1=settings.t_max,
        dt0=None,
        y0=state0,
        saveat=diffrax.SaveAt(t1=True),
        stepsize_controller=diffrax.PIDController(rtol=settings.rtol, atol=settings.atol),
        event=event,
        max_steps=settings.max_steps,
        throw=False,
    )
    decided = decide(sol.ys[-1])
    fallback = jnp.where(
        sol.result == diffrax.RESULTS.successful, Outcome.TIMEOUT, Outcome.SOLVER_FAILED
    )
    outcome = jnp.where(decided != UNDECIDED, decided, fallback).astype(jnp.int8)
    return outcome, sol.stats["num_steps"]


def make_naive_vmap(controller_name, settings):
    """Jitted ``states (N, 4) -> (outcome (N,), num_steps (N,))``: one vmap, no chunking."""
    one = functools.partial(_naive_one, controller_name=controller_name, settings=settings)

    @jax.jit
    def run(states, g, zf):
        return jax.vmap(one, in_axes=(0, None, None))(states, g, zf)

    return run
