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

import functools

import numpy as np

from vhip_jax.analysis.file_comparison import decode_outcomes
from vhip_jax.core.errors import UsageError
from vhip_jax.core.outcomes import NOT_COMPUTED
from vhip_jax.core.grid import AXIS_LONG_NAMES, AXIS_NAMES, AXIS_UNITS, box_shape
from vhip_jax.sweep.result_layout import SIMULATED
from vhip_jax.sweep.result_reader import read_result_file


def open_result(path):
    """The result file ``path`` as an ``xarray.Dataset`` whose variables are read lazily:
    each selection reads only its own part of the file, when its values are first needed
    (``.values``, arithmetic, plotting; ``.load()`` reads everything), one controller and
    one field at a time, so that one controller's outcome of a 4001 x 4001 file costs that
    16 MB array, not the file."""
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
    groups = [result.controller(n) for n in names]
    coordinates = {
        name: (
            name,
            result.grid.axes[name],
            {"units": AXIS_UNITS[name], "long_name": AXIS_LONG_NAMES[name]},
        )
        for name in AXIS_NAMES
    }
    coordinates["controller"] = ("controller", names)
    dims = ("controller", *AXIS_NAMES)
    fields = list(groups[0].fields) if names else []
    variables = {}
    for field in fields:
        if not all(field in group.fields for group in groups):
            continue
        record = FIELDS_BY_NAME.get(field)
        attrs = {"units": record.units, "long_name": record.long_name} if record else {}
        if field == "outcome":
            table, recode = shared_code_table(groups)
            attrs["flag_values"] = np.array(list(table), np.int8)
            attrs["flag_meanings"] = " ".join(table.values())
            array = ControllerStack(groups, field, np.dtype(np.int8), recode)
        else:
            array = ControllerStack(groups, field, groups[0].fields.dtype(field))
        variables[field] = _lazy_variable(xarray, dims, array, attrs)
    if names:
        variables[SIMULATED] = _lazy_variable(
            xarray,
            dims,
            ControllerStack(groups, SIMULATED, np.dtype("u1")),
            {
                "units": "1",
                "long_name": "1 where the state was integrated, 0 where a boundary-adaptive "
                "sweep inferred its outcome (every other field is NaN there)",
                "flag_values": np.array([0, 1], "u1"),
                "flag_meanings": "inferred integrated",
            },
        )
    for name in result.closed_form:
        form = result.closed_forms[name]
        attrs = {
            "units": form.units,
            "long_name": f"{form.equation}: {form.description}",
            "kind": form.kind,
        }
        array = FileArray(result.closed_form, name, result.closed_form.dtype(name))
        variables[name] = _lazy_variable(xarray, AXIS_NAMES, array, attrs)
    attrs = {
        key: _netcdf_attribute(value) for key, value in result.attrs.items() if _attribute(value)
    }
    return xarray.Dataset(variables, coords=coordinates, attrs=attrs)


def _lazy_variable(xarray, dims, array, attrs):
    """An ``xarray.Variable`` over ``array`` (a :class:`FileArray` or
    :class:`ControllerStack`) that reads only what a selection of it needs."""
    from xarray.core import indexing

    return xarray.Variable(dims, indexing.LazilyIndexedArray(_backend_array_class()(array)), attrs)


class FileArray:
    """One 4D array of a result file (a :class:`vhip_jax.sweep.result_reader.LazyArrays`
    entry), read box by box."""

    def __init__(self, arrays, name: str, dtype):
        self.arrays, self.name, self.dtype = arrays, name, np.dtype(dtype)
        self.shape = tuple(arrays.shape)

    def read(self, box: tuple) -> np.ndarray:
        """``array[box]`` (one ``int`` or positive-step ``slice`` per axis)."""
        return self.arrays.read_box(self.name, box)


class ControllerStack:
    """One field of every controller as a 5D array ``(controller, x0, z0, xd0, zd0)``, read
    box by box, one controller at a time. ``recode``: per controller, a lookup table from
    its outcome codes (plus 128) to the stack's shared codes, or None where they agree."""

    def __init__(self, groups, field: str, dtype, recode=None):
        self.groups, self.field, self.dtype = list(groups), field, np.dtype(dtype)
        self.recode = recode or [None] * len(self.groups)
        self.shape = (len(self.groups), *self.groups[0].fields.shape)

    def read(self, box: tuple) -> np.ndarray:
        which, rest = box[0], box[1:]
        if isinstance(which, slice):
            picked = range(len(self.groups))[which]
            parts = [self._one(i, rest) for i in picked]
            if parts:
                return np.stack(parts)
            return np.empty((0, *box_shape(rest, self.shape[1:])), self.dtype)
        return self._one(int(which), rest)

    def _one(self, i: int, box: tuple) -> np.ndarray:
        fields = self.groups[i].fields
        if self.field == SIMULATED:
            return fields.simulated_box(box).astype(self.dtype)
        values = fields.read_box(self.field, box)
        if self.recode[i] is not None:
            values = self.recode[i][values.astype(np.int16) + 128]
        return values


@functools.cache
def _backend_array_class():
    """The xarray side of a :class:`FileArray` or :class:`ControllerStack`: xarray's
    documented backend protocol (a ``BackendArray`` with basic indexing), so that
    selections compose lazily and each read gets one box of plain ints and positive-step
    slices. Made on first use: xarray is an optional extra."""
    from xarray.backends import BackendArray
    from xarray.core import indexing

    class ResultBackendArray(BackendArray):
        def __init__(self, array):
            self.array = array
            self.shape, self.dtype = array.shape, array.dtype

        def __getitem__(self, key):
            return indexing.explicit_indexing_adapter(
                key, self.shape, indexing.IndexingSupport.BASIC, self._read
            )

        def _read(self, key: tuple) -> np.ndarray:
            return self.array.read(tuple(key))

    return ResultBackendArray


def shared_code_table(groups) -> tuple[dict, list]:
    """One code table for the outcome of every controller (the first's; the codes of a
    group whose table differs renumbered by name) and, per group, the int8 lookup table
    (indexed by code + 128) that renumbers it, or None where its table is the first's."""
    table = dict(groups[0].outcome_names)
    recode = []
    for data in groups:
        if data.outcome_names == table:
            recode.append(None)
            continue
        by_name = {name: code for code, name in table.items()}
        lookup = np.full(256, NOT_COMPUTED, np.int8)
        for code, name in data.outcome_names.items():
            if name not in by_name:
                by_name[name] = max(table) + 1
                table[by_name[name]] = name
            lookup[code + 128] = by_name[name]
        recode.append(lookup)
    return table, recode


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
    # Shared strings (8 bytes per state), not a string each (a '<U12' array is 48).
    names = outcome.copy(data=decode_outcomes(outcome.values, flag_table(outcome)))
    names.attrs = {"long_name": "outcome name"}
    return names.rename("outcome_name")
