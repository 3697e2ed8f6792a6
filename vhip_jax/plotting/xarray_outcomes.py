"""Outcome maps of :func:`vhip_jax.open_result` drawn by xarray, in the outcome colours of
``vhip-roa plot``."""

import itertools

import numpy as np

from vhip_jax.analysis.file_comparison import decode_outcomes
from vhip_jax.analysis.xarray_result import flag_table
from vhip_jax.core.errors import UsageError
from vhip_jax.core.outcomes import NOT_COMPUTED_NAME
from vhip_jax.plotting.outcome_colors import OTHER_OUTCOME_COLORS, OUTCOME_COLORS_BY_NAME


def plot_outcomes(outcome, **kwargs):
    """Plot a selection of ``open_result(path).outcome`` by xarray, one colour per outcome
    (those of ``vhip-roa plot``) and the outcome names on the colour bar.

    A 2D selection is drawn as xarray draws it (``pcolormesh``), ``x0`` horizontal unless
    ``x`` or ``y`` says otherwise; more dimensions need ``col`` or ``row`` (a facet grid,
    e.g. ``col="controller"``), and dimensions of one value are dropped where there are
    more; a 1D selection is a line with the names on the y axis. Only the outcomes present
    are shown. ``kwargs`` go to ``DataArray.plot`` (``cbar_kwargs``
    merged with the colour bar's ticks). Returns what it returns.
    """
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.ticker import FuncFormatter

    table = flag_table(outcome)
    names = decode_outcomes(outcome.values, table)
    order = dict.fromkeys([NOT_COMPUTED_NAME, *(table[code] for code in sorted(table))])
    shown = [name for name in order if np.any(names == name)]
    index = np.zeros(names.shape, np.int8)
    for position, name in enumerate(shown):
        index[names == name] = position
    data = outcome.copy(data=index)
    data.attrs = {"long_name": "outcome"}
    unknown = itertools.cycle(OTHER_OUTCOME_COLORS)
    colors = [OUTCOME_COLORS_BY_NAME.get(name) or next(unknown) for name in shown]
    facets = [kwargs[key] for key in ("row", "col") if kwargs.get(key) is not None]
    if data.ndim - len(facets) > 2:  # e.g. a single-valued z0 and zd0 not selected
        data = data.squeeze([d for d in data.dims if data.sizes[d] == 1 and d not in facets])
    if data.ndim == 1:
        lines = data.plot(marker="o", drawstyle="steps-mid", **kwargs)
        lines[0].axes.set_yticks(range(len(shown)), shown)
        lines[0].axes.set_ylabel("outcome")
        return lines
    if data.ndim - len(facets) != 2:
        raise UsageError(
            f"plot_outcomes draws 1D or 2D selections (or facets of them with col= or row=); "
            f"this one has dimensions {', '.join(map(str, data.dims))}: select the others, "
            "e.g. .sel(controller='clipped', z0=1.0, zd0=0.0)"
        )
    if "x" not in kwargs and "y" not in kwargs and "x0" in data.dims and "x0" not in facets:
        kwargs["x"] = "x0"
    ticks = FuncFormatter(lambda v, _: shown[round(v)] if 0 <= round(v) < len(shown) else "")
    cbar_kwargs = {"ticks": range(len(shown)), "format": ticks, "label": "outcome"}
    return data.plot(
        cmap=ListedColormap(colors),
        norm=BoundaryNorm(np.arange(len(shown) + 1) - 0.5, len(shown)),
        cbar_kwargs={**cbar_kwargs, **kwargs.pop("cbar_kwargs", {})},
        **kwargs,
    )
