"""A finite foot: where the centre of pressure (CoP) may lie.

The CoP ``r`` [m] lies on the ground inside the foot ``[-heel, toe]``, measured from the
ankle (the point foot's origin). The leg force acts along the line from the CoP to the CoM,
so ``xdd = (x - r) u`` (:func:`vhip_jax.core.model.vhip_acceleration`). ``heel = toe = 0`` is the
paper's point foot. This module imports no array library (configs name it).
"""

from typing import NamedTuple


class Foot(NamedTuple):
    """The support polygon of a 2D foot.

    Attributes:
        heel: length behind the ankle [m], >= 0.
        toe: length in front of the ankle [m], >= 0.
    """

    heel: float = 0.0
    toe: float = 0.0

    @property
    def is_point(self) -> bool:
        """The paper's point foot (the CoP is the ankle)."""
        return self.heel == 0 and self.toe == 0

    @property
    def length(self) -> float:
        """``heel + toe`` [m]."""
        return self.heel + self.toe

    def describe(self) -> str:
        """``"point foot"`` or ``"foot [-0.05, 0.1] m"``."""
        return "point foot" if self.is_point else f"foot [{-self.heel:g}, {self.toe:g}] m"


def saturated_cop(foot: Foot, r):
    """The commanded CoP ``r`` [m] held inside the foot (a CoP cannot leave it)."""
    import jax.numpy as jnp

    return jnp.clip(r, -foot.heel, foot.toe)


def cop_saturation(foot: Foot, r):
    """How far the law's own command ``r`` [m] lies outside the foot [m] (0 inside)."""
    import jax.numpy as jnp

    return jnp.maximum(jnp.maximum(r - foot.toe, -foot.heel - r), 0.0)
