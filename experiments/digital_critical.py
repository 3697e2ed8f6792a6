"""The paper's critical velocity under sampled control, by multisection on simulated outcomes.

At ``x0 = -0.4 m``, ``z0 = zf``, ``zd0 = 0`` the critical velocity ``xd0*`` [m/s] is the
lowest ``xd0`` that the law balances (the basis of (26) and (27); :mod:`vhip_jax.analysis.
thresholds` bisects it for continuous control). A sampled trajectory costs one loop step per
few samples, so a one-state bisection at 20 kHz would run 88,000 samples a step of 40: here
each round simulates ``candidates`` speeds at once in few lanes and keeps the bracket between
the fastest unbalanced and the slowest balanced one (a bracket ``candidates + 1`` times
narrower a round).
"""

import numpy as np

X0 = -0.4  # [m]


def critical_velocity(
    rate,
    *,
    law: str = "orbital_energy",
    delay: int = 0,
    bracket=(0.5, 2.0),
    rounds: int = 4,
    candidates: int = 32,
    g: float = 9.8,
    z_final: float = 1.0,
    t_max: float = 20.0,
) -> float:
    """``xd0*`` [m/s] at ``x0 = X0`` for ``law`` sampled at ``rate`` [Hz] (None: continuous)
    with ``delay`` [samples]; ``bracket``: ``xd0`` [m/s] (slow end unbalanced, fast end
    balanced; NaN where it is not), to ``t_max`` [s]. Relative width
    ``~ (candidates + 1) ** -rounds``."""
    import jax

    from vhip_jax.core.outcomes import Outcome
    from vhip_jax.solve.dispatch import simulate_states
    from vhip_jax.solve.settings import SolverSettings

    settings = SolverSettings(t_max=t_max, control_rate=rate, control_delay=delay if rate else 0)
    devices = jax.local_device_count()
    lanes = max(1, -(-(candidates + 2) // devices))

    def balanced(speeds):
        speeds = np.asarray(speeds, float)
        states = np.stack(
            [np.full_like(speeds, X0), np.full_like(speeds, z_final), speeds, 0 * speeds], 1
        )
        out = simulate_states(
            states, g, z_final, controller=law, settings=settings, lanes_per_device=lanes
        )
        return out["outcome"] == Outcome.BALANCED

    low, high = bracket
    ends = balanced([low, high])
    if ends[0] or not ends[1]:
        return float("nan")
    for _ in range(rounds):
        speeds = np.linspace(low, high, candidates + 2)[1:-1]
        inside = balanced(speeds)
        first = int(np.argmax(inside)) if inside.any() else candidates
        low = speeds[first - 1] if first > 0 else low
        high = speeds[first] if first < candidates else high
    return 0.5 * (low + high)


def lowest_rate_within(rates, values, reference: float, tolerance: float = 0.01):
    """The lowest of ``rates`` (ascending) from which every value is within ``tolerance``
    (relative) of ``reference``, or None."""
    close = np.abs(np.asarray(values) - reference) < tolerance * abs(reference)
    for k in range(len(rates)):
        if close[k:].all():
            return rates[k]
    return None
