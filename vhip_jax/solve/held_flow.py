"""The exact flow of the VHIP under a held input: what a sampled controller's state does
between two samples.

With the input ``u`` [1/s^2] and the CoP ``r`` [m] held, (3) is linear with constant
coefficients: ``sdd = u s`` for the lever ``s = x - r`` and ``zdd = u z - g``. After a time
``tau`` [s], with ``kappa = u tau^2``::

    s(tau)  = s0 C + sd0 tau S           sd(tau) = s0 u tau S + sd0 C
    z(tau)  = z0 C + zd0 tau S - g tau^2 D
    zd(tau) = z0 u tau S + zd0 C - g tau S

where ``C = cosh(sqrt(kappa))``, ``S = sinh(sqrt(kappa)) / sqrt(kappa)`` and
``D = (C - 1) / kappa = S^2 / (C + 1)`` are entire functions of ``kappa``: hyperbolic for
``u > 0``, ballistic (``C = S = 1``, ``D = 1/2``) for ``u = 0``, trigonometric for ``u < 0``
(applied only when pulling is allowed). Written with ``S`` and ``D`` rather than ``g / u``
they keep their precision as ``u`` goes to 0 (the form ``z = g / u + A e^(wt) + B e^(-wt)``
cancels ``g / u`` against itself); ``C - 1`` and ``S`` come from ``expm1``, without
cancellation. At a huge ``kappa`` they overflow and the state is non-finite:
SOLVER_FAILED, as a Runge-Kutta step that overflows.

Two facts make the failures at interval ends exact for ``u >= 0``: ``s`` is of one sign or
monotone on an interval (``s = P e^(wt) + Q e^(-wt)``), so it crosses ``x = r`` inside an
interval only if its ends differ in sign; and ``z`` is concave, monotone, or convex and
above ``g / u > 0`` (``z - g / u`` has the form of ``s``), so its minimum lies at an end.
Also ``d(s sd)/dt = sd^2 + u s^2 >= 0``: once the CoM moves away from the CoP
(``s sd >= 0``) it does so until the interval's end.
"""

import jax.numpy as jnp


def flow_functions(u, tau, fractions, oscillating: bool):
    """``[(C, S, D)]`` of the held flow after ``f tau`` [s] for each ``f`` of ``fractions``
    (increasing, in ``(0, 1]``), under the input ``u`` [1/s^2].

    ``oscillating`` (static): whether ``u < 0`` may be applied (pulling allowed); without
    it ``u < 0`` is clipped to 0 here (such a state is PULLED at its sample, never moved
    on). For ``u >= 0`` one ``expm1`` serves every fraction: ``e^(f a) - 1`` for the
    fractions ``j / n`` is built by ``m_j = m_{j-1} e_1 + m_1`` (no cancellation).
    """
    growth = jnp.maximum(u, 0.0)
    a = jnp.sqrt(growth) * tau  # sqrt(kappa) at the whole interval
    n = round(1 / fractions[0])
    if any(abs(f * n - round(f * n)) > 1e-12 for f in fractions):
        raise ValueError(f"fractions {fractions} are not multiples of 1 / {n}")
    m1 = jnp.expm1(a / n)
    e1 = m1 + 1.0
    powers, m = {}, m1
    for j in range(1, n + 1):
        if j > 1:
            m = m * e1 + m1
        powers[j] = m
    out = []
    for f in fractions:
        m = powers[round(f * n)]
        e = m + 1.0
        at = a * f
        c = 1.0 + 0.5 * m * m / e
        safe = jnp.where(at == 0, 1.0, at)
        s = jnp.where(at == 0, 1.0, 0.5 * m * (m + 2.0) / (e * safe))
        if oscillating:
            b = jnp.sqrt(jnp.maximum(-u, 0.0)) * tau * f
            safe_b = jnp.where(b == 0, 1.0, b)
            pulling = u < 0
            c = jnp.where(pulling, jnp.cos(b), c)
            s = jnp.where(pulling, jnp.where(b == 0, 1.0, jnp.sin(safe_b) / safe_b), s)
        out.append((c, s, s * s / (c + 1.0)))
    return out


def flow_state(state, u, r, g, tau, functions):
    """The state ``(x, z, xd, zd)`` [m, m, m/s, m/s] a time ``tau`` [s] after ``state``
    under the held input ``u`` [1/s^2] and CoP ``r`` [m] (None: the ankle), gravity ``g``
    [m/s^2], given ``functions = (C, S, D)`` at ``u tau^2`` (:func:`flow_functions`)."""
    c, s, d = functions
    x, z, xd, zd = state[0], state[1], state[2], state[3]
    lever = x if r is None else x - r
    ts = tau * s
    lever1 = lever * c + xd * ts
    return jnp.stack(
        [
            lever1 if r is None else lever1 + r,
            z * c + zd * ts - g * tau * tau * d,
            lever * u * ts + xd * c,
            z * u * ts + zd * c - g * ts,
        ]
    )


def held_flow(state, u, r, g, tau, oscillating: bool = True):
    """The exact state a time ``tau`` [s] after ``state`` under the held ``u`` [1/s^2] and
    ``r`` [m] (see :func:`flow_state`); ``oscillating`` as for :func:`flow_functions`."""
    (functions,) = flow_functions(u, tau, (1.0,), oscillating)
    return flow_state(state, u, r, g, tau, functions)
