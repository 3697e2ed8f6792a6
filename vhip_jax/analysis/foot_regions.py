"""A finite foot, on the planes of result files: the LIP's capture band and what a law that
moves the height balances beside it.

The capture band ``-heel <= x0 + sqrt(z0 / g) xd0 <= toe`` (at ``zd0 = 0``) is the exact region
of ``lip_capture``, the LIP whose CoP steers its capture point. A height-varying law such as
``orbital_energy_cop`` ((20) about the constant CoP ``r* = clip(capture point, foot)``)
*adds* the states it balances outside the band and *loses* the band's states it does not
balance. Counts are over the computed states of a plane (a 2D slice, axes ``x0, xd0``).
"""

import numpy as np

from vhip_jax.closed_forms import capture_band
from vhip_jax.core.grid_slice import resolve_slice
from vhip_jax.core.grid import AXIS_NAMES

#: The controller whose region is the band (a constant height, the CoP steering the
#: capture point).
BAND_CONTROLLER = "lip_capture"
#: ``z0 / zf`` from which (20) about ``r*`` balances the band's moving states: there the
#: shifted state has ``a = -sqrt(g / z0)``, and at ``zd0 = 0`` (25) reads
#: ``-13 + sqrt(9 + 120 zf / z0) <= 0``, true iff ``z0 >= 0.75 zf``.
BAND_HEIGHT_RATIO = 0.75


def capture_band_mask(result) -> np.ndarray:
    """The capture band of the file's foot (4D mask): the stored closed form where the file
    holds it (a finite foot), else evaluated (a point foot's is empty)."""
    if "capture_band" in result.closed_form:
        return result.closed_form["capture_band"].astype(bool)
    mesh = np.meshgrid(*(result.grid.axes[name] for name in AXIS_NAMES), indexing="ij")
    x0, z0, xd0, zd0 = mesh
    return np.asarray(capture_band(x0, z0, xd0, zd0, result.g, result.foot), bool)


def plane_at(result, z0=None, zd0: float = 0.0):
    """The ``(x0, xd0)`` plane nearest ``z0`` (default ``z_final``) and ``zd0`` (a
    :class:`vhip_jax.core.grid_slice.Slice`)."""
    wanted = {"z0": result.z_final if z0 is None else z0, "zd0": zd0}
    nearest = {
        name: float(axis[int(np.argmin(np.abs(axis - wanted[name])))])
        for name, axis in ((n, result.grid.axes[n]) for n in ("z0", "zd0"))
    }
    return resolve_slice(result, ("x0", "xd0"), {}, nearest)


def band_comparison(result, controller: str, cut) -> dict:
    """Controller ``controller``'s balanced set beside the capture band on plane ``cut``.

    Returns:
        ``states`` (computed states of the plane), ``band``, ``balanced``, ``kept`` (band
        states it balances), ``added`` (balanced outside the band), ``lost`` (band states
        it does not balance) and ``lost_at_rest`` (those of them with ``xd0 = 0``: at rest
        above their CoP ``r* = x0``, where (20) about ``r*`` is singular), each a count.
    """
    data = result.controller(controller)
    computed = cut.take(data.computed).astype(bool)
    band = cut.take(capture_band_mask(result)) & computed
    balanced = cut.take(data["balanced"]).astype(bool) & computed
    at_rest = np.zeros_like(band)
    at_rest[:, result.grid.axes["xd0"] == 0] = True
    lost = band & ~balanced
    return {
        "states": int(computed.sum()),
        "band": int(band.sum()),
        "balanced": int(balanced.sum()),
        "kept": int((band & balanced).sum()),
        "added": int((balanced & ~band).sum()),
        "lost": int(lost.sum()),
        "lost_at_rest": int((lost & at_rest).sum()),
    }
