"""The compiled CPU peer: one numba-compiled adaptive Runge-Kutta loop per state.

What a performance-minded user would write instead of the JAX sweep: the same problem,
state by state, with ``prange`` over the states on every core. Per state: Tsit5 (diffrax's
tableau) on ``(x, z, xd, zd, ln|x|)``, the RMS error norm over the five components, a
simplified Hairer initial step (from the state and the first derivative only) and a PI step
controller (factor ``0.9 err^(-0.7/5) err_prev^(0.4/5)`` in [0.2, 10] after an accepted
step, ``max(0.2, 0.9 err^(-1/5))`` after a rejected one): the algorithm of the team's shared
peer (``tools/numba_peer.py`` of the shared folder), with its ``solve_all`` signature, so
that either one can be timed (``--peer PATH``). The stopping rule is the sweep's
(:func:`vhip_jax.solve.decision.classify_state`, unilateral contact, no limits), checked
at every accepted step end; there is no in-step sampling. All state lives in scalar locals,
so numba keeps it in registers; ``error_model="numpy"`` makes a division by zero give
inf/NaN as in JAX.

Laws: the orbital energy controller (20) and its clipped form (22).
"""

import numba as nb
import numpy as np

from vhip_jax.core.outcomes import BalanceTolerances, Outcome

# Tsit5 (Tsitouras 2011), the coefficients of diffrax.Tsit5.tableau.
A21 = 0.161
A31, A32 = -0.008480655492356989, 0.335480655492357
A41, A42, A43 = 2.897153057105493, -6.359448489975075, 4.3622954328695815
A51, A52, A53, A54 = (
    5.325864828439257,
    -11.748883564062828,
    7.4955393428898365,
    -0.09249506636175525,
)
A61, A62, A63, A64, A65 = (
    5.86145544294642,
    -12.92096931784711,
    8.159367898576159,
    -0.071584973281401,
    -0.028269050394068383,
)
B1, B2, B3, B4, B5, B6 = (
    0.09646076681806523,
    0.01,
    0.4798896504144996,
    1.379008574103742,
    -3.290069515436081,
    2.324710524099774,
)
# b - b_hat (7 stages, FSAL): the error estimate.
E1, E2, E3, E4, E5, E6, E7 = (
    -0.00178001105222577714,
    -0.0008164344596567469,
    0.007880878010261995,
    -0.1447110071732629,
    0.5823571654525552,
    -0.45808210592918697,
    0.015151515151515152,
)

BALANCED, PULLED, DIVERGED, PASSED_FOOT, FELL, SINGULAR, TIMEOUT, SOLVER_FAILED = (
    int(Outcome.BALANCED),
    int(Outcome.PULLED),
    int(Outcome.DIVERGED),
    int(Outcome.PASSED_FOOT),
    int(Outcome.FELL),
    int(Outcome.SINGULAR),
    int(Outcome.TIMEOUT),
    int(Outcome.SOLVER_FAILED),
)
UNDECIDED = -1
_TOL = BalanceTolerances()
POSITION_TOL, VELOCITY_TOL = _TOL.position, _TOL.velocity  # [m], [m/s]
FOOT_DISTANCE, SINGULARITY_TOL = _TOL.foot_distance, _TOL.singularity  # [m], [-]

#: The laws the peer has, by the sweep's controller names.
LAWS = ("orbital_energy", "clipped")

_JIT = dict(error_model="numpy", fastmath=False, cache=False)


@nb.njit(inline="always", **_JIT)
def command(x, z, xd, zd, g, zf, clipped):
    """Orbital energy input (20) [1/s^2], clipped at 0 for (22)."""
    a = xd / x
    b = zd - a * z
    u = -7.0 * a * a + (3.0 * zf * a**3 - g * a) / b - 10.0 * a**3 * b / g
    if clipped and u < 0.0:  # NaN stays NaN, -inf becomes 0, as jnp.maximum(u, 0)
        u = 0.0
    return u


@nb.njit(inline="always", **_JIT)
def margin(x, z, xd, zd):
    """Singularity margin b / (|zd| + |a z|) [-]."""
    a = xd / x
    return (zd - a * z) / (abs(zd) + abs(a * z))


@nb.njit(inline="always", **_JIT)
def classify(x, z, xd, zd, u, zf, x0, m0):
    """The sweep's outcome rule (unilateral contact, no limits), or UNDECIDED."""
    if not (np.isfinite(x) and np.isfinite(z) and np.isfinite(xd) and np.isfinite(zd)):
        return SOLVER_FAILED
    if (
        abs(x) <= POSITION_TOL
        and abs(z - zf) <= POSITION_TOL
        and abs(xd) <= VELOCITY_TOL
        and abs(zd) <= VELOCITY_TOL
        and np.isfinite(u)
    ):
        return BALANCED
    if z <= 0.0:
        return FELL
    if not np.isfinite(u):
        return SINGULAR
    m = margin(x, z, xd, zd)
    if abs(m) <= SINGULARITY_TOL or m * m0 < 0.0:
        return SINGULAR
    if abs(x) <= FOOT_DISTANCE:
        return SINGULAR  # the orbital energy law is not defined at the foot
    if x * xd >= 0.0 and x != 0.0:
        return PASSED_FOOT if x * x0 < 0.0 else DIVERGED
    if u < 0.0:
        return PULLED
    return UNDECIDED


@nb.njit(inline="always", **_JIT)
def scaled_square(v, y0, y1, rtol, atol):
    """``(v / (atol + max(|y0|, |y1|) rtol))^2``: one component of the RMS norm."""
    return (v / (atol + max(abs(y0), abs(y1)) * rtol)) ** 2


@nb.njit(**_JIT)
def solve_one(x, z, xd, zd, g, zf, clipped, rtol, atol, t_max, max_steps):
    """``(outcome, steps tried)`` of one initial state [m, m, m/s, m/s]."""
    x0 = x
    m0 = margin(x, z, xd, zd)
    u = command(x, z, xd, zd, g, zf, clipped)
    code = classify(x, z, xd, zd, u, zf, x0, m0)
    if code != UNDECIDED:
        return code, 0
    p = np.log(abs(x))
    # k1: the vector field at the current state (FSAL).
    k1x, k1z, k1xd, k1zd, k1p = xd, zd, x * u, -g + z * u, xd / x

    # Initial step: Hairer's heuristic from the state and its derivative only.
    d0 = (
        scaled_square(x, x, x, rtol, atol)
        + scaled_square(z, z, z, rtol, atol)
        + scaled_square(xd, xd, xd, rtol, atol)
        + scaled_square(zd, zd, zd, rtol, atol)
        + scaled_square(p, p, p, rtol, atol)
    )
    d1 = (
        scaled_square(k1x, x, x, rtol, atol)
        + scaled_square(k1z, z, z, rtol, atol)
        + scaled_square(k1xd, xd, xd, rtol, atol)
        + scaled_square(k1zd, zd, zd, rtol, atol)
        + scaled_square(k1p, p, p, rtol, atol)
    )
    d0 = np.sqrt(d0 / 5)
    d1 = np.sqrt(d1 / 5)
    h = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1

    t = 0.0
    prev_err = 1.0
    for step in range(max_steps):
        if t + h > t_max:
            h = t_max - t
        # Stages 2-6 (each: the state, then the vector field).
        sx = x + h * A21 * k1x
        sz = z + h * A21 * k1z
        sxd = xd + h * A21 * k1xd
        szd = zd + h * A21 * k1zd
        su = command(sx, sz, sxd, szd, g, zf, clipped)
        k2x, k2z, k2xd, k2zd, k2p = sxd, szd, sx * su, -g + sz * su, sxd / sx

        sx = x + h * (A31 * k1x + A32 * k2x)
        sz = z + h * (A31 * k1z + A32 * k2z)
        sxd = xd + h * (A31 * k1xd + A32 * k2xd)
        szd = zd + h * (A31 * k1zd + A32 * k2zd)
        su = command(sx, sz, sxd, szd, g, zf, clipped)
        k3x, k3z, k3xd, k3zd, k3p = sxd, szd, sx * su, -g + sz * su, sxd / sx

        sx = x + h * (A41 * k1x + A42 * k2x + A43 * k3x)
        sz = z + h * (A41 * k1z + A42 * k2z + A43 * k3z)
        sxd = xd + h * (A41 * k1xd + A42 * k2xd + A43 * k3xd)
        szd = zd + h * (A41 * k1zd + A42 * k2zd + A43 * k3zd)
        su = command(sx, sz, sxd, szd, g, zf, clipped)
        k4x, k4z, k4xd, k4zd, k4p = sxd, szd, sx * su, -g + sz * su, sxd / sx

        sx = x + h * (A51 * k1x + A52 * k2x + A53 * k3x + A54 * k4x)
        sz = z + h * (A51 * k1z + A52 * k2z + A53 * k3z + A54 * k4z)
        sxd = xd + h * (A51 * k1xd + A52 * k2xd + A53 * k3xd + A54 * k4xd)
        szd = zd + h * (A51 * k1zd + A52 * k2zd + A53 * k3zd + A54 * k4zd)
        su = command(sx, sz, sxd, szd, g, zf, clipped)
        k5x, k5z, k5xd, k5zd, k5p = sxd, szd, sx * su, -g + sz * su, sxd / sx

        sx = x + h * (A61 * k1x + A62 * k2x + A63 * k3x + A64 * k4x + A65 * k5x)
        sz = z + h * (A61 * k1z + A62 * k2z + A63 * k3z + A64 * k4z + A65 * k5z)
        sxd = xd + h * (A61 * k1xd + A62 * k2xd + A63 * k3xd + A64 * k4xd + A65 * k5xd)
        szd = zd + h * (A61 * k1zd + A62 * k2zd + A63 * k3zd + A64 * k4zd + A65 * k5zd)
        su = command(sx, sz, sxd, szd, g, zf, clipped)
        k6x, k6z, k6xd, k6zd, k6p = sxd, szd, sx * su, -g + sz * su, sxd / sx

        nx = x + h * (B1 * k1x + B2 * k2x + B3 * k3x + B4 * k4x + B5 * k5x + B6 * k6x)
        nz = z + h * (B1 * k1z + B2 * k2z + B3 * k3z + B4 * k4z + B5 * k5z + B6 * k6z)
        nxd = xd + h * (B1 * k1xd + B2 * k2xd + B3 * k3xd + B4 * k4xd + B5 * k5xd + B6 * k6xd)
        nzd = zd + h * (B1 * k1zd + B2 * k2zd + B3 * k3zd + B4 * k4zd + B5 * k5zd + B6 * k6zd)
        np_ = p + h * (B1 * k1p + B2 * k2p + B3 * k3p + B4 * k4p + B5 * k5p + B6 * k6p)
        un = command(nx, nz, nxd, nzd, g, zf, clipped)
        k7x, k7z, k7xd, k7zd, k7p = nxd, nzd, nx * un, -g + nz * un, nxd / nx

        ex = h * (E1 * k1x + E2 * k2x + E3 * k3x + E4 * k4x + E5 * k5x + E6 * k6x + E7 * k7x)
        ez = h * (E1 * k1z + E2 * k2z + E3 * k3z + E4 * k4z + E5 * k5z + E6 * k6z + E7 * k7z)
        exd = h * (
            E1 * k1xd + E2 * k2xd + E3 * k3xd + E4 * k4xd + E5 * k5xd + E6 * k6xd + E7 * k7xd
        )
        ezd = h * (
            E1 * k1zd + E2 * k2zd + E3 * k3zd + E4 * k4zd + E5 * k5zd + E6 * k6zd + E7 * k7zd
        )
        ep = h * (E1 * k1p + E2 * k2p + E3 * k3p + E4 * k4p + E5 * k5p + E6 * k6p + E7 * k7p)
        err = (
            scaled_square(ex, x, nx, rtol, atol)
            + scaled_square(ez, z, nz, rtol, atol)
            + scaled_square(exd, xd, nxd, rtol, atol)
            + scaled_square(ezd, zd, nzd, rtol, atol)
            + scaled_square(ep, p, np_, rtol, atol)
        )
        err = np.sqrt(err / 5)
        if not np.isfinite(err):
            h *= 0.2
            continue
        if err > 1.0:  # rejected
            h *= max(0.2, 0.9 * err ** (-1.0 / 5))
            continue
        t += h
        x, z, xd, zd, p = nx, nz, nxd, nzd, np_
        k1x, k1z, k1xd, k1zd, k1p = k7x, k7z, k7xd, k7zd, k7p
        code = classify(x, z, xd, zd, un, zf, x0, m0)
        if code != UNDECIDED:
            return code, step + 1
        if t >= t_max:
            return TIMEOUT, step + 1
        factor = 0.9 * err ** (-0.7 / 5) * prev_err ** (0.4 / 5) if err > 0 else 10.0
        prev_err = max(err, 1e-4)
        h *= min(10.0, max(0.2, factor))
    return SOLVER_FAILED, max_steps


@nb.njit(parallel=True, **_JIT)
def solve_all(states, g, zf, clipped, rtol, atol, t_max, max_steps):
    """Outcome codes (int8) and steps tried (int64) of ``states`` ``(N, 4)`` [m, m, m/s,
    m/s]; ``g`` [m/s^2], ``zf`` [m], ``clipped``: law (22) instead of (20), ``t_max`` [s]."""
    n = states.shape[0]
    codes = np.empty(n, np.int8)
    steps = np.empty(n, np.int64)
    for i in nb.prange(n):
        c, s = solve_one(
            states[i, 0],
            states[i, 1],
            states[i, 2],
            states[i, 3],
            g,
            zf,
            clipped,
            rtol,
            atol,
            t_max,
            max_steps,
        )
        codes[i] = c
        steps[i] = s
    return codes, steps
