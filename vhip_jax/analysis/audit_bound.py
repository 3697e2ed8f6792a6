"""How many inferred states may still be wrong: a one-sided Clopper-Pearson bound from a
refined sweep's last audit round (:mod:`vhip_jax.sweep.refinement`).

An audit round integrates ``n`` states drawn uniformly, without replacement, from the states
inferred at that moment and finds ``k`` of them wrongly inferred. The largest share ``p`` of
wrong states that still gives ``k`` or fewer with probability ``1 - confidence`` is the
upper bound: the ``confidence`` quantile of ``Beta(k + 1, n - k)``. It is computed here by
bisection on the binomial tail (NumPy and ``math``; scipy is not a dependency). A draw
without replacement varies less than the binomial, so the bound is conservative for it.
With ``k = 0`` it is ``1 - (1 - confidence)^(1 / n)``, about ``3 / n`` at 95 %.
"""

import math

import numpy as np

#: The confidence of the bounds printed by ``info`` [-].
CONFIDENCE = 0.95


def binomial_cdf(k: int, n: int, p: float) -> float:
    """``P(X <= k)`` [-] for ``X ~ Binomial(n, p)``, summed in log space (no overflow for
    large ``n``)."""
    if k < 0:
        return 0.0
    if k >= n or p <= 0.0:
        return 1.0
    if p >= 1.0:
        return 0.0
    i = np.arange(k + 1, dtype=float)
    log_terms = (
        math.lgamma(n + 1)
        - np.array([math.lgamma(j + 1) + math.lgamma(n - j + 1) for j in i])
        + i * math.log(p)
        + (n - i) * math.log1p(-p)
    )
    peak = log_terms.max()
    return float(min(1.0, math.exp(peak) * np.exp(log_terms - peak).sum()))


def clopper_pearson_upper(k: int, n: int, confidence: float = CONFIDENCE) -> float:
    """The one-sided upper bound [-] on a share ``p`` at ``confidence`` from ``k``
    successes in ``n`` draws: the ``p`` where ``P(X <= k) = 1 - confidence``. 1 where
    ``n = 0`` (nothing drawn, nothing known) or ``k = n``.

    Raises:
        ValueError: ``n < 0``, ``k`` outside ``[0, n]`` or ``confidence`` outside ``(0, 1)``.
    """
    if n < 0 or not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n, got k = {k}, n = {n}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence!r}: must lie in (0, 1)")
    if n == 0 or k == n:
        return 1.0
    alpha = 1.0 - confidence
    if k == 0:
        return -math.expm1(math.log(alpha) / n)  # exact, and accurate for large n
    low, high = k / n, 1.0  # the tail falls from >= 1/2 at p = k / n to 0 at p = 1
    for _ in range(200):
        middle = 0.5 * (low + high)
        if binomial_cdf(k, n, middle) > alpha:
            low = middle
        else:
            high = middle
        if high - low <= 1e-15 * high:
            break
    return high


def inferred_error_bound(
    audit: dict | None,
    inferred: int | None = None,
    drawn_from: int | None = None,
    confidence: float = CONFIDENCE,
) -> dict | None:
    """The bound on the share of a refined controller's inferred states that are wrong,
    from its last audit round (``ControllerResult.refine``); None where no audit round ran.

    The last round drew its sample from ``drawn_from`` inferred states; what was integrated
    after it (the sample, the boxes around its mismatches) left the others' inferred
    outcomes as they were, so at most ``share_of_drawn x drawn_from`` of the ``inferred``
    states left are wrong.

    Args:
        audit: ``{"verdict": ..., "rounds": [{"sample": n, "mismatches": {...}}]}``.
        inferred: the states inferred in the end, or None if not known.
        drawn_from: the states inferred when the last round drew, or None if not known.

    Returns:
        ``{"round", "sample", "wrong", "share_of_drawn", "share", "states"}``: the round it
        comes from, its sample size and mismatches, the bound on the share of the states it
        drew from [-], on the share of the ``inferred`` states [-] and on their number
        (``share`` and ``states`` None where ``inferred`` or ``drawn_from`` is not known).
    """
    rounds = (audit or {}).get("rounds") or []
    if not rounds:
        return None
    last = rounds[-1]
    sample = int(last.get("sample", 0))
    wrong = int(sum(last.get("mismatches", {}).values()))
    share_of_drawn = clopper_pearson_upper(min(wrong, sample), sample, confidence)
    share = states = None
    if inferred is not None and drawn_from is not None:
        states = min(inferred, math.floor(share_of_drawn * drawn_from))
        share = min(1.0, share_of_drawn * drawn_from / inferred) if inferred else 0.0
    return {
        "round": len(rounds) - 1,
        "sample": sample,
        "wrong": wrong,
        "confidence": confidence,
        "share_of_drawn": share_of_drawn,
        "share": share,
        "states": states,
    }


def drawn_from(rounds: list | None, inferred: int) -> int | None:
    """The states inferred when the last audit round drew its sample: those inferred in
    the end and every state integrated in that round and after it (all of them inferred
    when it drew), from the rounds table (``ControllerResult.rounds``); None without it."""
    if not rounds:
        return None
    audits = [i for i, r in enumerate(rounds) if r.get("phase") == "audit"]
    if not audits:
        return None
    return inferred + sum(int(r["states"]) for r in rounds[audits[-1] :])


def percent_at_most(share: float) -> str:
    """A share [-] as a percentage rounded up to two significant digits, so that it stays
    an upper bound: ``9.45e-5 -> "0.0095"``, ``0.95 -> "95"``."""
    value = 100.0 * share
    if value <= 0:
        return "0"
    if value >= 10:
        return f"{math.ceil(value):.0f}"
    digits = 1 - math.floor(math.log10(value))
    scale = 10**digits
    rounded = math.ceil(value * scale - 1e-9) / scale
    return f"{rounded:.{digits}f}"
