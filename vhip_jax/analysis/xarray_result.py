"""A result file as one ``xarray.Dataset``, for notebooks (the optional ``xarray`` extra).

``vhip_jax.open_result(path)`` gives the four axes as coordinates (with ``units`` and
``long_name``), every result field as a variable over ``(controller, x0, z0, xd0, zd0)``,
``simulated`` (1 where the state was integrated; 0 where a boundary-adaptive sweep
inferred its outcome, and the float fields are NaN), every closed form as a variable over
the axes, and the file's attributes. ``outcome``
keeps the file's code table as CF ``flag_values`` and ``flag_meanings``, which
:func:`outcome_names` decodes and :func:`vhip_jax.plotting.xarray_outcomes.plot_outcomes`
writes on the colour bar::

    data = vhip_jax.open_result("results/fig6.h5")
    data["balanced"].sel(controller="clipped", z0=1.0, zd0=0.0).plot(x="x0")
    vhip_jax.outcome_names(data.outcome)  # "BALANCED", "PULLED", ... ("NOT_COMPUTED")
    vhip_jax.plot_outcomes(data.outcome.sel(controller="clipped", z0=1.0, zd0=0.0))
"""

import numpy as np

from vhip_jax.analysis.file_comparison import decode_outcomes
from vhip_jax.core.errors import UsageError
from vhip_jax.core.outcomes import NOT_COMPUTED
from vhip_jax.core.grid import AXIS_LONG_NAMES, AXIS_NAMES, AXIS_UNITS
from vhip_jax.sweep.result_layout import SIMULATED
from vhip_jax.sweep.result_reader import read_result_file


def open_result(path):
    """The result file ``path`` as an ``xarray.Dataset`` (read into memory)."""
    try:
        import xarray
    except ImportError:
        raise UsageError(
            "open_result needs xarray: pip install 'vhip_jax[xarray]' (compare and report "
            "work without it)"
        ) from None
    from vhip_jax.core.result_fields import FIELDS_BY_NAME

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
        if field == "outcome":
            table, values = _shared_codes([result.controller(n) for n in names])
            attrs["flag_values"] = np.array(list(table), values.dtype)
            attrs["flag_meanings"] = " ".join(table.values())
        else:
            # Read without keeping: the stack is the one copy in memory.
            values = np.stack([result.controller(n).fields.read(field) for n in names])
        variables[field] = (("controller", *AXIS_NAMES), values, attrs)
    if names:
        simulated = np.stack([result.controller(n).simulated for n in names]).astype("u1")
        variables[SIMULATED] = (
            ("controller", *AXIS_NAMES),
            simulated,
            {
                "units": "1",
                "long_name": "1 where the state was integrated, 0 where a boundary-adaptive "
                "sweep inferred its outcome (every other field is NaN there)",
                "flag_values": np.array([0, 1], "u1"),
                "flag_meanings": "inferred integrated",
            },
        )
    for name in result.closed_form:
        values, form = result.closed_form.read(name), result.closed_forms[name]
        attrs = {
            "units": form.units,
            "long_name": f"{form.equation}: {form.description}",
            "kind": form.kind,
        }
        variables[name] = (AXIS_NAMES, values, attrs)
    attrs = {
        key: _netcdf_attribute(value) for key, value in result.attrs.items() if _attribute(value)
    }
    return xarray.Dataset(variables, coords=coordinates, attrs=attrs)


def _shared_codes(controllers) -> tuple[dict, np.ndarray]:
    """One code table for the outcome of every controller (the first's; the codes of a
    group whose table differs renumbered by name) and the stacked codes."""
    table = dict(controllers[0].outcome_names)
    stacked = []
    for data in controllers:
        codes = data["outcome"]
        if data.outcome_names != table:
            by_name = {name: code for code, name in table.items()}
            renumbered = np.full_like(codes, NOT_COMPUTED)
            for code, name in data.outcome_names.items():
                if name not in by_name:
                    by_name[name] = max(table) + 1
                    table[by_name[name]] = name
                renumbered[codes == code] = by_name[name]
            codes = renumbered
        stacked.append(codes)
    return table, np.stack(stacked)


def _attribute(value) -> bool:
    """Whether xarray can keep ``value`` as an attribute as it is."""
    return isinstance(value, (str, int, float, bool)) or hasattr(value, "dtype")


def _netcdf_attribute(value):
    """``value`` as netCDF can store it: booleans as 0 or 1 (``to_netcdf`` refuses them)."""
    if isinstance(value, (bool, np.bool_)):
        return int(value)
    return value


def flag_table(outcome) -> dict:
    """Code to outcome name, from the CF ``flag_values`` and ``flag_meanings`` of an
    ``outcome`` DataArray of :func:`open_result` (or a selection of it)."""
    attrs = getattr(outcome, "attrs", {})
    if "flag_values" not in attrs or "flag_meanings" not in attrs:
        raise UsageError(
            "this array has no flag_values and flag_meanings attributes: give the outcome "
            "variable of vhip_jax.open_result (or a selection of it, whose attributes stay)"
        )
    values = np.atleast_1d(attrs["flag_values"])
    meanings = str(attrs["flag_meanings"]).split()
    return {int(code): name for code, name in zip(values, meanings)}


def outcome_names(outcome):
    """The outcome name of each state of ``outcome`` (``open_result(path).outcome`` or a
    selection of it), by its own ``flag_values`` and ``flag_meanings``: a DataArray of
    strings on the same coordinates, ``NOT_COMPUTED`` where not computed.

    E.g. ``(vhip_jax.outcome_names(data.outcome) == "PULLED").sum("x0")``.
    """
    names = outcome.copy(data=decode_outcomes(outcome.values, flag_table(outcome)).astype(str))
    names.attrs = {"long_name": "outcome name"}
    return names.rename("outcome_name")
