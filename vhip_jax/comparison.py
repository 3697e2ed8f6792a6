"""Agreement between simulated maps and the closed-form regions they are compared with."""

import numpy as np

from vhip_jax.controllers import get_controller
from vhip_jax.outcomes import Outcome


def closed_form_name(controller_name: str, allow_pulling: bool) -> str | None:
    """The closed form a controller's simulated map should match, or None.

    (25) describes the orbital energy controller under unilateral contact only.
    """
    name = get_controller(controller_name).closed_form
    if allow_pulling and get_controller(controller_name).may_pull:
        return None
    return name


def outcome_counts(outcome: np.ndarray) -> dict:
    """Number of states with each outcome, by outcome name."""
    counts = np.bincount(outcome.ravel().astype(np.int64) + 1, minlength=len(Outcome) + 1)
    result = {o.name: int(counts[int(o) + 1]) for o in Outcome}
    if counts[0]:
        result["NOT_COMPUTED"] = int(counts[0])
    return result


def agreement(balanced: np.ndarray, closed_form: np.ndarray) -> dict:
    """Confusion counts of simulated balance against a closed-form region."""
    sim = balanced.astype(bool).ravel()
    ref = closed_form.astype(bool).ravel()
    both = int((sim & ref).sum())
    either = int((sim | ref).sum())
    return {
        "both": both,
        "simulated_only": int((sim & ~ref).sum()),
        "closed_form_only": int((~sim & ref).sum()),
        "neither": int((~sim & ~ref).sum()),
        "agreement": float((sim == ref).mean()) if sim.size else float("nan"),
        "iou": both / either if either else 1.0,
    }
