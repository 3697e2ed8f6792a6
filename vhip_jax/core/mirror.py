"""The mirror ``(x0, z0, xd0, zd0) -> (-x0, z0, -xd0, zd0)`` on a grid and a foot.

The VHIP is symmetric under ``x -> -x``; so is a law marked ``Controller.mirror_symmetric``
on a foot with ``heel == toe``. On a grid whose ``x0`` and ``xd0`` axes are mirror images by
index, state ``(i, j, k, l)`` mirrors to ``(n - 1 - i, j, m - 1 - k, l)``, and both states of
such a pair must end alike. The refinement uses this as a check (:mod:`vhip_jax.sweep.
refinement`), ``compare --mirror`` counts the pairs off (:mod:`vhip_jax.analysis.mirror_pairs`).
"""

import numpy as np

#: Relative tolerance [-] on ``value[i] == -value[n - 1 - i]`` along a mirrored axis; also
#: the absolute one [m, m/s] for values at 0.
MIRROR_RTOL = 1e-12

#: The mirrored axes, by name, and their position in the grid's shape.
MIRRORED_AXES = {"x0": 0, "xd0": 2}

#: The mirror, in words.
MIRROR = "(x0, z0, xd0, zd0) -> (-x0, z0, -xd0, zd0)"


def axis_mirror_problem(name: str, values) -> str | None:
    """Why the axis ``name`` [m or m/s] is not its own mirror image by index (value ``i``
    equal to minus value ``n - 1 - i``, to :data:`MIRROR_RTOL` relative, or absolute at
    0), or None where it is."""
    values = np.asarray(values, float)
    twin = values[::-1]
    gap = np.abs(values + twin)
    scale = np.maximum(np.abs(values), np.abs(twin))
    bad = np.flatnonzero((gap > MIRROR_RTOL * scale) & (gap > MIRROR_RTOL))
    if not bad.size:
        return None
    i = int(bad[0])
    j = len(values) - 1 - i
    return (
        f"the {name} axis is not symmetric: {name}[{i}] = {values[i]:.17g} but {name}[{j}] = "
        f"{values[j]:.17g} (mirror pairs need {name}[i] = -{name}[n - 1 - i])"
    )


def mirror_problems(axes: dict, foot) -> list[str]:
    """What keeps a grid (its axis values [m, m/s] by name) and a foot
    (:class:`vhip_jax.core.foot.Foot`) from having mirror pairs: an axis ``x0`` or ``xd0``
    not symmetric, a foot with ``heel != toe``; empty where they have them."""
    problems = [
        problem
        for name in MIRRORED_AXES
        if (problem := axis_mirror_problem(name, axes[name])) is not None
    ]
    if foot.heel != foot.toe:
        problems.append(
            f"the foot is not symmetric: heel = {foot.heel:g} m, toe = {foot.toe:g} m "
            "(mirror pairs need heel == toe)"
        )
    return problems
