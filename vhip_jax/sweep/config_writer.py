"""Writing sweep configs: TOML text from nested dicts of the config's sections.

What the tests and the benchmarks build configs with, so that every config written by code
has one spelling. The config's value types are few (numbers, booleans, strings, lists and
inline tables), so the TOML is written here rather than by a dependency.

    >>> print(config_text({"model": {"g": 9.8}, "grid": {"x0": grid_axis((-0.5, 0.5, 3))}}))
    [model]
    g = 9.8
    <BLANKLINE>
    [grid]
    x0 = { start = -0.5, stop = 0.5, num = 3 }
    <BLANKLINE>

``tomllib.loads(config_text(tables))`` gives ``tables`` back (None values left out).
"""

import json
import math
import numbers
import re

import numpy as np

__all__ = ["config_text", "grid_axis", "toml_value"]

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def toml_key(key: str) -> str:
    """A key as TOML: bare where it can be, quoted otherwise (``"user_laws:pd_height"``)."""
    if not isinstance(key, str):
        raise TypeError(f"config key {key!r} is a {type(key).__name__}: keys must be strings")
    return key if _BARE_KEY.fullmatch(key) else json.dumps(key, ensure_ascii=False)


def toml_value(value) -> str:
    """One value as TOML: booleans lower case, integers as integers, floats as ``repr``
    (``inf``, ``-inf``, ``nan`` included), strings quoted, lists and tuples as arrays,
    dicts as inline tables. NumPy scalars are written as the Python number they hold."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        number = float(value)
        return repr(number) if math.isfinite(number) else str(number)  # inf, -inf, nan
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # a valid TOML basic string
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(item) for item in value) + "]"
    if isinstance(value, dict):
        items = ", ".join(
            f"{toml_key(key)} = {toml_value(item)}"
            for key, item in value.items()
            if item is not None
        )
        return "{ " + items + " }" if items else "{}"
    raise TypeError(
        f"cannot write {value!r} ({type(value).__name__}) to a config: give a number, a "
        "boolean, a string, a list or a dict"
    )


def grid_axis(spec) -> dict:
    """A ``[grid]`` axis from a short spec [m or m/s]: a number ``v`` -> ``{ value = v }``;
    ``(start, stop, num)`` -> ``{ start, stop, num }``; ``(v,)`` -> ``{ value = v }``; a
    dict is taken as written."""
    if isinstance(spec, dict):
        return dict(spec)
    if isinstance(spec, (tuple, list)):
        if len(spec) == 1:
            return {"value": spec[0]}
        if len(spec) == 3:
            start, stop, num = spec
            return {"start": start, "stop": stop, "num": num}
        raise ValueError(f"grid axis {spec!r}: give a number, (value,) or (start, stop, num)")
    return {"value": spec}


def config_text(tables: dict) -> str:
    """The TOML text of a config from ``{section: {key: value}}``, e.g.
    ``{"model": {"g": 9.8}, "controllers": {"names": ["clipped"]}}``.

    A section's values are written as ``key = value`` lines in the order given, dicts as
    inline tables (``x0 = { value = 0.0 }``, ``options = { "mod:law" = { k = 1.0 } }``);
    keys whose value is None are left out (the config's default then), and so is a section
    whose value is None. Sections are separated by a blank line.
    """
    blocks = []
    for section, keys in tables.items():
        if keys is None:
            continue
        if not isinstance(keys, dict):
            raise TypeError(
                f"config section [{section}] = {keys!r}: give each section as a dict of its "
                "keys, e.g. {'model': {'g': 9.8}}"
            )
        lines = [f"[{toml_key(section)}]"]
        lines += [f"{toml_key(k)} = {toml_value(v)}" for k, v in keys.items() if v is not None]
        blocks.append("\n".join(lines) + "\n")
    return "\n".join(blocks)
