"""A result file as one ``xarray.Dataset``, for notebooks (the optional ``xarray`` extra).

``vhip_jax.open_result(path)`` gives the four axes as coordinates (with ``units`` and
``long_name``), every result field as a variable over ``(controller, x0, z0, xd0, zd0)``,
every closed form as a variable over the axes, and the file's attributes::

    data = vhip_jax.open_result("results/fig6.h5")
    data["balanced"].sel(controller="clipped", z0=1.0, zd0=0.0).plot(x="x0")
"""

import numpy as np

from vhip_jax.errors import UsageError
from vhip_jax.sweep.grid import AXIS_LONG_NAMES, AXIS_NAMES, AXIS_UNITS
from vhip_jax.sweep.result_file import read_result_file


def open_result(path):
    """The result file ``path`` as an ``xarray.Dataset`` (read into memory)."""
    try:
        import xarray
    except ImportError:
        raise UsageError(
            "open_result needs xarray: pip install 'vhip_jax[xarray]' (compare and report "
            "work without it)"
        ) from None
    from vhip_jax.result_fields import FIELDS_BY_NAME

    result = read_result_file(path)
    names = list(result.controllers)
    coordinates = {
        name: (
            name,
            result.grid.axes[name],
            {"units": AXIS_UNITS[name], "long_name": AXIS_LONG_NAMES[name]},
        )
        for name in AXIS_NAMES
    }
    coordinates["controller"] = ("controller", names)
    fields = list(result.controller(names[0]).fields) if names else []
    variables = {}
    for field in fields:
        if not all(field in result.controller(n).fields for n in names):
            continue
        record = FIELDS_BY_NAME.get(field)
        attrs = {"units": record.units, "long_name": record.long_name} if record else {}
        stacked = [result.controller(n)[field] for n in names]
        variables[field] = (("controller", *AXIS_NAMES), np.stack(stacked), attrs)
    for name, values in result.closed_form.items():
        form = result.closed_forms[name]
        attrs = {
            "units": form.units,
            "long_name": f"{form.equation}: {form.description}",
            "kind": form.kind,
        }
        variables[name] = (AXIS_NAMES, values, attrs)
    attrs = {key: value for key, value in result.attrs.items() if _attribute(value)}
    return xarray.Dataset(variables, coords=coordinates, attrs=attrs)


def _attribute(value) -> bool:
    """Whether xarray can keep ``value`` as an attribute as it is."""
    return isinstance(value, (str, int, float, bool)) or hasattr(value, "dtype")
