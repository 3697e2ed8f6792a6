"""A compiled CPU baseline: one numba-compiled adaptive Runge-Kutta loop per state.

What a performance-minded user would write instead of the JAX sweep, written to be fast:
the same problem as the sweep, state by state, with ``prange`` over the states on every
core. Per state: Tsit5 (diffrax's tableau) on ``(x, z, xd, zd, ln|x|)``, the RMS error norm
over the five components, diffrax's initial step heuristic, and the step-size control of
the sweep (diffrax's default integral controller: safety 0.9, factor in [1, 10] after an
accepted step and [0.2, 0.9] after a rejected one) or a PI controller (``--pi``). The
stopping rule is the sweep's (``vhip_jax.solve.decision.classify_state``, unilateral
contact, no limits) checked at every accepted step end. All state lives in scalar locals
(no per-step arrays), so numba keeps it in registers; ``error_model="numpy"`` makes a
division by zero give inf/NaN as in JAX.

It has no in-step sampling and no early decision: it is the plain per-state loop.

Usage::

    python experiments/numba_baseline.py --fig6-size 201
    python experiments/numba_baseline.py --grid4d-shape 20 10 50 10   # 1e5 states
"""

import argparse
import math
import time

import numba as nb
import numpy as np

# Tsit5 (Tsitouras 2011), the coefficients of diffrax.Tsit5.tableau.
C2, C3, C4, C5 = 0.161, 0.327, 0.9, 0.9800255409045097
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
# b - b_hat (7 stages, FSAL), as diffrax's Tsit5 error estimate.
E1, E2, E3, E4, E5, E6, E7 = (
    -0.00178001105222577714,
    -0.0008164344596567469,
    0.007880878010261995,
    -0.1447110071732629,
    0.5823571654525552,
    -0.45808210592918697,
    0.015151515151515152,
)

# Outcome codes of vhip_jax.core.outcomes.Outcome (the project is not imported: the baseline
# stands alone).
BALANCED, PULLED, DIVERGED, PASSED_FOOT, FELL, SINGULAR, TIMEOUT, SOLVER_FAILED = range(8)
UNDECIDED = -2
# vhip_jax.core.outcomes.BalanceTolerances defaults.
POSITION_TOL, VELOCITY_TOL, FOOT_DISTANCE, SINGULARITY_TOL = 1e-4, 1e-3, 1e-12, 1e-6

_JIT = dict(error_model="numpy", fastmath=False, cache=False)
#: The laws the baseline has.
CONTROLLERS = ("orbital_energy", "clipped")


@nb.njit(inline="always", **_JIT)
def command(x, z, xd, zd, g, zf, clipped):
    """Orbital energy input (20) [1/s^2], clipped at 0 for (22)."""
    a = xd / x
    b = zd - a * z
    u = -7.0 * a * a + (3.0 * zf * a * a * a - g * a) / b - 10.0 * a * a * a * b / g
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
    """``classify_state`` of the sweep (unilateral contact, no limits) or UNDECIDED."""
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
def sq_scaled(v, y0, y1, rtol, atol):
    s = atol + max(abs(y0), abs(y1)) * rtol
    return (v / s) * (v / s)


@nb.njit(**_JIT)
def solve_one(x, z, xd, zd, g, zf, clipped, rtol, atol, t_max, max_steps, pi):
    """``(outcome, steps tried)`` of one initial state."""
    x0 = x
    m0 = margin(x, z, xd, zd)
    u = command(x, z, xd, zd, g, zf, clipped)
    code = classify(x, z, xd, zd, u, zf, x0, m0)
    if code != UNDECIDED:
        return code, 0
    p = math.log(abs(x))
    # k1: the vector field at the current state (FSAL).
    k1x, k1z, k1xd, k1zd, k1p = xd, zd, x * u, -g + z * u, xd / x

    # diffrax's initial step (_select_initial_step), RMS norm over the 5 components.
    d0 = (
        sq_scaled(x, x, x, rtol, atol)
        + sq_scaled(z, z, z, rtol, atol)
        + sq_scaled(xd, xd, xd, rtol, atol)
        + sq_scaled(zd, zd, zd, rtol, atol)
        + sq_scaled(p, p, p, rtol, atol)
    )
    d1 = (
        sq_scaled(k1x, x, x, rtol, atol)
        + sq_scaled(k1z, z, z, rtol, atol)
        + sq_scaled(k1xd, xd, xd, rtol, atol)
        + sq_scaled(k1zd, zd, zd, rtol, atol)
        + sq_scaled(k1p, p, p, rtol, atol)
    )
    d0 = math.sqrt(d0 / 5.0)
    d1 = math.sqrt(d1 / 5.0)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    xe, ze, xde, zde = x + h0 * k1x, z + h0 * k1z, xd + h0 * k1xd, zd + h0 * k1zd
    ue = command(xe, ze, xde, zde, g, zf, clipped)
    d2 = (
        sq_scaled(xde - k1x, x, x, rtol, atol)
        + sq_scaled(zde - k1z, z, z, rtol, atol)
        + sq_scaled(xe * ue - k1xd, xd, xd, rtol, atol)
        + sq_scaled(-g + ze * ue - k1zd, zd, zd, rtol, atol)
        + sq_scaled(xde / xe - k1p, p, p, rtol, atol)
    )
    d2 = math.sqrt(d2 / 5.0) / h0
    max_d = max(d1, d2)
    h1 = max(1e-6, h0 * 1e-3) if max_d <= 1e-15 else (0.01 / max_d) ** 0.2
    h = min(100.0 * h0, h1)
    if not np.isfinite(h):
        h = 1e-6

    t = 0.0
    prev_inv = 1.0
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
        err = math.sqrt(
            (
                sq_scaled(ex, x, nx, rtol, atol)
                + sq_scaled(ez, z, nz, rtol, atol)
                + sq_scaled(exd, xd, nxd, rtol, atol)
                + sq_scaled(ezd, zd, nzd, rtol, atol)
                + sq_scaled(ep, p, np_, rtol, atol)
            )
            / 5.0
        )
        if not (err < 1.0):  # rejected (NaN included): shrink by the I controller
            factor = 0.2 if not np.isfinite(err) else min(0.9, max(0.2, 0.9 * err**-0.2))
            h *= factor
            continue
        t += h
        x, z, xd, zd, p = nx, nz, nxd, nzd, np_
        k1x, k1z, k1xd, k1zd, k1p = k7x, k7z, k7xd, k7zd, k7p
        code = classify(x, z, xd, zd, un, zf, x0, m0)
        if code != UNDECIDED:
            return code, step + 1
        if t >= t_max:
            return TIMEOUT, step + 1
        inv = 1.0 / err if err > 0.0 else math.inf
        if pi:
            factor = 0.9 * inv ** (0.7 / 5.0) * prev_inv ** (-0.4 / 5.0)
            prev_inv = min(inv, 1e4)
        else:
            factor = 0.9 * inv**0.2
        h *= min(10.0, max(1.0, factor))
    return SOLVER_FAILED, max_steps


@nb.njit(parallel=True, **_JIT)
def solve_all(states, g, zf, clipped, rtol, atol, t_max, max_steps, pi):
    """Outcome codes (int8) and steps tried (int32) of ``states`` ``(N, 4)``."""
    n = states.shape[0]
    codes = np.empty(n, np.int8)
    steps = np.empty(n, np.int32)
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
            pi,
        )
        codes[i] = c
        steps[i] = s
    return codes, steps


def compile_baseline() -> float:
    """Compile both variants [s] (a few seconds; paid once per process)."""
    started = time.perf_counter()
    tiny = np.array([[-0.3, 1.0, 1.1, 0.0]])
    for clipped in (False, True):
        for pi in (False, True):
            solve_all(tiny, 9.8, 1.0, clipped, 1e-6, 1e-8, 200.0, 100, pi)
    return time.perf_counter() - started


def run_baseline(states, controller, g, z_final, *, rtol, atol, t_max, max_steps, pi=False):
    """Outcomes and steps of ``states`` for "orbital_energy" or "clipped"."""
    if controller not in CONTROLLERS:
        raise ValueError(f"the numba baseline has {' and '.join(CONTROLLERS)}, not {controller!r}")
    states = np.ascontiguousarray(states, dtype=np.float64)
    clipped = controller == "clipped"
    return solve_all(states, g, z_final, clipped, rtol, atol, t_max, max_steps, pi)


def _grid(shape):
    ranges = ((-0.5, 0.5), (0.8, 1.2), (-1.5, 1.5), (-0.3, 0.3))
    axes = [
        np.linspace(lo, hi, n) if n > 1 else np.array([0.5 * (lo + hi)])
        for (lo, hi), n in zip(ranges, shape)
    ]
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh], 1)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--fig6-size", type=int, default=None, help="Fig 6 slice of N x N states")
    p.add_argument("--grid4d-shape", type=int, nargs=4, default=None, help="4D grid points")
    p.add_argument("--pi", action="store_true", help="PI step control instead of diffrax's")
    args = p.parse_args(argv)
    if args.grid4d_shape:
        states = _grid(args.grid4d_shape)
    else:
        n = args.fig6_size or 201
        states = _grid((n, 1, n, 1))
        states[:, 1], states[:, 3] = 1.0, 0.0
    print(f"compile {compile_baseline():.1f} s, {nb.get_num_threads()} threads")
    for controller in CONTROLLERS:
        started = time.perf_counter()
        codes, steps = run_baseline(
            states,
            controller,
            9.8,
            1.0,
            rtol=1e-6,
            atol=1e-8,
            t_max=200.0,
            max_steps=20000,
            pi=args.pi,
        )
        seconds = time.perf_counter() - started
        counts = np.bincount(codes.astype(np.int64), minlength=8).tolist()
        print(
            f"{controller}: {len(states)} states {seconds:.2f} s {len(states) / seconds:,.0f}"
            f" states/s, mean steps {steps.mean():.1f}, counts {counts}"
        )


if __name__ == "__main__":
    main()
