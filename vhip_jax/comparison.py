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


def closed_form_threshold_xd0(region: str, x0, z0, zd0, g: float, z_final: float):
    """Closed-form boundary ``xd0*`` [m/s] on the xd0 ray through each ``(x0, z0, zd0)``.

    Both regions depend on ``(x0, xd0)`` only through ``a0 = xd0 / x0``, and by the
    dilation property each ray crosses the boundary once, at ``xd0* = a0* x0``.
    """
    from vhip_jax.closed_forms import RATIO_THRESHOLDS

    return RATIO_THRESHOLDS[region](z0, zd0, g, z_final) * x0


def relative_boundary_distance(region: str, x0, z0, xd0, zd0, g: float, z_final: float):
    """``|xd0 - xd0*| / |xd0*|`` [-]: how far along its xd0 ray a state is from the boundary."""
    threshold = closed_form_threshold_xd0(region, x0, z0, zd0, g, z_final)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.abs(xd0 - threshold) / np.abs(threshold)
