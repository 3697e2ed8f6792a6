"""The ``dcm_height`` law: the CoP steers the DCM, the height law pushes harder (or less)
where the CoP alone cannot.

With ``w = sqrt(g / z)`` [1/s] read from the current height, the divergent component of
motion (DCM) is ``xi = x + xd / w`` [m]. Since ``w' = -w zd / (2 z)`` and
``xdd = (x - r) u``, exactly (no approximation)::

    xi' = xd (1 + zd / (2 z w)) + (u / w) (x - r).

The law asks for ``xi' = -k w xi``, that is ``(x - r) u = -w D`` with::

    D = k w xi + xd (1 + zd / (2 z w))                                [m/s]

and gets it from the CoP where it can, from the push otherwise:

* height pushes ``h(z*) = max(g + kp (z* - z) - kd zd, 0) / z`` [1/s^2] (a PD law of the
  height toward ``z*``: ``zdd = kp (z* - z) - kd zd`` while it pushes), ``kp = (p wf)^2``
  [1/s^2], ``kd = 2 p wf`` [1/s], ``wf = sqrt(g / zf)``: ``u0 = h(zf)``,
  ``u+ = h((1 + rise) zf)`` >= ``u0`` >= ``u- = h((1 - dip) zf)``;
* if ``u0 > 0`` and ``r0 = x + w D / u0`` lies in the foot ``[-heel, toe]``: ``u = u0`` and
  ``r = r0`` (the height goes to ``zf``, the DCM decays at ``k w``);
* otherwise the CoP goes to the edge ``e`` on ``r0``'s side (``toe`` if ``r0 > toe``,
  ``-heel`` if ``r0 < -heel``; by the sign of ``D`` where ``u0 = 0``) and
  ``u = clip(w D / (e - x), u-, u+)``, the push that puts the CoP exactly on the edge, held
  between the pushes toward ``(1 - dip) zf`` and ``(1 + rise) zf``; ``r = x + w D / u``
  (the edge itself while the clip is inactive; the simulation saturates it to the foot
  otherwise; ``r = x`` where ``u = 0``). At ``r0 = e`` both branches give ``u0``: ``u``
  and ``r`` are continuous there (at ``x = e``, where no push moves ``xi``, ``u = u0``).

So ``xi' = -k w xi`` holds exactly wherever the CoP is inside the foot or the push that
holds it on the edge lies in ``[u-, u+]``. A DCM beyond the toe (``xi > toe``, which
``lip_capture`` cannot bring back: there ``xi' = w (xi - toe) > 0``) is brought back by
pushing up to ``u+`` with the CoP on the toe, the extra push braking by ``(toe - x) (u - g /
z)`` while the CoM rises toward ``(1 + rise) zf``; a CoM behind the heel too slow to reach
the foot is braked less with a push down to ``u-`` (it dips toward ``(1 - dip) zf``). The
height stays in about ``[(1 - dip) zf, (1 + rise) zf]``: ``u`` always lies between the
pushes of two PD laws toward these heights.

Convergence. At ``z = zf``, ``zd = 0`` the CoP command is ``r0 = (1 + k) xi`` (that of
``lip_capture``), so near the rest state ``(0, zf, 0, 0)`` it lies inside a foot with
``heel, toe > 0``: there ``u = u0`` and the closed loop is
exactly the cascade ``zdd = -kp (z - zf) - kd zd``, ``xi' = -k w(z) xi``,
``x' = xd = w(z) (xi - x)``. Its linearization has the poles ``-p wf`` (double, the height),
``-k wf`` (the DCM) and ``-wf`` (the CoM following its DCM): all negative. Beyond the
linearization, every trajectory that stays in the first branch from some time on
converges (the height by itself, then ``xi``, then ``x``), whatever it did on an edge
before. The law comes to rest above the ankle (``x = r = 0``) at ``z = zf``
(``balance_height`` = ``z_final``); a CoM at rest above an edge with the CoP there is an
equilibrium too (``r0 = (1 + k) x`` saturates to the edge).

Why no state: Caron (ICRA 2020) takes ``w`` as a state with ``w' = w^2 - u``, which makes
``xi' = (u / w) (xi - r)`` hold for any ``u``; here that would need the integrated vector
``(x, z, xd, zd, p)`` and its error norm extended by ``w`` (and ``w0`` chosen per start).
``w = sqrt(g / z)`` is a function of the state, and the ``zd`` term of ``D`` is what keeps
the DCM dynamics exact with it.

The functions trace under ``jax.vmap``; they import ``jax.numpy`` where they run.
"""

from typing import NamedTuple

from vhip_jax.controllers.controller import Controller
from vhip_jax.core.errors import ConfigError


class DcmHeightGains(NamedTuple):
    """The gains of the ``dcm_height`` law.

    Attributes:
        gain: ``k`` [-] > 0, the DCM decays at ``k w``.
        height_pole: ``p`` [-] > 0, the height PD's double pole at ``-p wf``.
        rise: how far above ``zf`` the law may push the CoM, a fraction of ``zf`` [-] >= 0.
        dip: how far below ``zf`` it may let it sink, a fraction of ``zf`` [-] in ``[0, 1)``.
    """

    gain: float = 1.0
    height_pole: float = 2.0
    rise: float = 0.25
    dip: float = 0.25


def height_push(state, params, target, pole):
    """``h(z*) = max(g + kp (z* - z) - kd zd, 0) / z`` [1/s^2] toward ``target = z*`` [m],
    ``kp = (p wf)^2``, ``kd = 2 p wf``, ``wf = sqrt(g / zf)`` (``p = pole``)."""
    import jax.numpy as jnp

    z, zd = state[1], state[3]
    wf = jnp.sqrt(params.g / params.z_final)
    kp, kd = (pole * wf) ** 2, 2.0 * pole * wf
    return jnp.maximum(params.g + kp * (target - z) - kd * zd, 0.0) / z


def dcm_demand(state, params, gain):
    """``(w, D)``: ``w = sqrt(g / z)`` [1/s] and ``D = k w xi + xd (1 + zd / (2 z w))``
    [m/s], so that ``(x - r) u = -w D`` gives ``xi' = -k w xi``."""
    import jax.numpy as jnp

    x, z, xd, zd = state[0], state[1], state[2], state[3]
    w = jnp.sqrt(params.g / z)
    xi = x + xd / w
    return w, gain * w * xi + xd * (1.0 + zd / (2.0 * z * w))


def dcm_height_law(state, params, gains: DcmHeightGains):
    """``(u, r)``: the input [1/s^2] and the CoP [m] (unclipped) of the law (module
    docstring)."""
    import jax.numpy as jnp

    x, zf = state[0], params.z_final
    heel, toe = params.heel, params.toe
    w, demand = dcm_demand(state, params, gains.gain)
    u0 = height_push(state, params, zf, gains.height_pole)
    u_up = height_push(state, params, (1.0 + gains.rise) * zf, gains.height_pole)
    u_down = height_push(state, params, (1.0 - gains.dip) * zf, gains.height_pole)
    pushing = u0 > 0
    r0 = x + w * demand / jnp.where(pushing, u0, 1.0)
    inside = pushing & (r0 >= -heel) & (r0 <= toe)
    # The edge on r0's side (on D's side where u0 = 0, the limit of r0 as u0 -> 0).
    ahead = jnp.where(pushing, r0 > toe, demand > 0)
    gap = jnp.where(ahead, toe, -heel) - x
    on_edge = gap == 0
    need = jnp.where(on_edge, u0, w * demand / jnp.where(on_edge, 1.0, gap))
    u = jnp.where(inside, u0, jnp.clip(need, u_down, u_up))
    positive = u > 0
    r = jnp.where(positive, x + w * demand / jnp.where(positive, u, 1.0), x)
    return u, r


def dcm_height_controller(
    gain: float = 1.0, height_pole: float = 2.0, rise: float = 0.25, dip: float = 0.25
) -> "Controller":
    """The CoP and the height together (this module's laws): the CoP steers the DCM
    ``xi = x + xd / w``, ``w = sqrt(g / z)``, to ``xi' = -k w xi`` while a PD law takes the
    height to ``zf``; where the CoP saturates, the push ``u`` takes over, held between the
    pushes toward ``(1 - dip) zf`` and ``(1 + rise) zf``. It comes to rest above the ankle
    at ``z_final``. No closed form.

    Args:
        gain: ``k`` [-] > 0.
        height_pole: ``p`` [-] > 0, the height's double pole at ``-p sqrt(g / zf)``.
        rise, dip: the height band, fractions of ``zf`` [-]: ``rise >= 0``,
            ``0 <= dip < 1``.
    """
    if not (gain > 0 and height_pole > 0 and rise >= 0 and 0 <= dip < 1):
        raise ConfigError(
            f"dcm_height: gain = {gain!r}, height_pole = {height_pole!r}, rise = {rise!r}, "
            f"dip = {dip!r}: need gain > 0, height_pole > 0, rise >= 0 and 0 <= dip < 1"
        )
    gains = DcmHeightGains(float(gain), float(height_pole), float(rise), float(dip))

    def command(state, params):
        return dcm_height_law(state, params, gains)[0]

    def cop(state, params):
        return dcm_height_law(state, params, gains)[1]

    return Controller(
        name="dcm_height",
        display_name="DCM and height",
        description=f"CoP on the DCM and a PD height that pushes where the CoP saturates, "
        f"k = {gain:g}, p = {height_pole:g}, z in [{1 - dip:g}, {1 + rise:g}] zf",
        command=command,
        may_pull=False,
        foot_guard=False,
        cop=cop,
        # D and r0 are odd in (x, xd), the pushes even, the edges swap on a symmetric foot.
        mirror_symmetric=True,
    )
