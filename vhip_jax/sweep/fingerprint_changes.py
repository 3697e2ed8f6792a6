"""What differs between two sweep fingerprints, in the words of the config.

A fingerprint (:meth:`vhip_jax.sweep.config.SweepConfig.fingerprint`) is canonical JSON of
every resolved setting. When a resume is refused, :func:`fingerprint_changes` names each
key that differs with its old and new value (``[solver] rtol: 1e-06 -> 1e-07``,
``[grid] x0.num: 61 -> 81``, ``the source of plug-in 'ctrl:law' changed``), reading the
stored side from the result file or, where that is unreadable, from its journal.
A key this module does not know (one a later version adds) is still named, by its path
in the fingerprint.
"""

import json

from vhip_jax.sweep.settings_table import BY_PATH, DERIVED_LABELS

_ABSENT = "(absent)"


def fingerprint_changes(stored: str, current: str) -> list[str]:
    """One line per setting that differs from the ``stored`` fingerprint to the
    ``current`` one, ``"KEY: OLD -> NEW"``; empty when they are equal. A ``stored`` text
    that is not a fingerprint gives one line saying so."""
    try:
        old = json.loads(stored)
        if not isinstance(old, dict):
            raise ValueError
    except ValueError:
        return ["the stored fingerprint is not readable JSON"]
    new = json.loads(current)
    changes = []
    for key in sorted(old.keys() | new.keys(), key=_key_order):
        a, b = old.get(key, _ABSENT), new.get(key, _ABSENT)
        if a == b:
            continue
        if key == "grid" and isinstance(a, dict) and isinstance(b, dict):
            changes += _grid_changes(a, b)
        elif key == "controllers" and isinstance(a, list) and isinstance(b, list):
            changes += _controller_changes(a, b)
        elif key == "settings" and isinstance(a, dict) and isinstance(b, dict):
            changes += _settings_changes(a, b)
        elif (key,) in BY_PATH:
            changes += _setting_changes(BY_PATH[(key,)], a, b)
        else:
            changes.append(_line(DERIVED_LABELS.get(key, key), a, b))
    return changes


def _key_order(key):
    order = ["g", "z_final", "controllers", "allow_pulling", "grid", "settings"]
    return (order.index(key) if key in order else len(order), key)


def _show(value) -> str:
    if value is _ABSENT:
        return _ABSENT
    if value is None:
        return "none"
    if isinstance(value, float):
        return repr(value)
    return json.dumps(value)


def _line(name: str, old, new) -> str:
    return f"{name}: {_show(old)} -> {_show(new)}"


def _grid_changes(old: dict, new: dict) -> list[str]:
    changes = []
    for axis in sorted(old.keys() | new.keys()):
        a, b = old.get(axis), new.get(axis)
        if a == b:
            continue
        if a is None or b is None:
            changes.append(_line(f"[grid] {axis}", _ABSENT if a is None else a, b or _ABSENT))
        elif len(a) == len(b) == 1:
            changes.append(_line(f"[grid] {axis}.value", a[0], b[0]))
        else:
            parts = [
                _line(f"[grid] {axis}.{name}", x, y)
                for name, x, y in (("start", a[0], b[0]), ("stop", a[-1], b[-1]))
                if x != y
            ]
            if len(a) != len(b):
                parts.append(_line(f"[grid] {axis}.num", len(a), len(b)))
            changes += parts or [f"[grid] {axis}: the points differ inside [start, stop]"]
    return changes


def _controller_label(identity) -> str:
    if isinstance(identity, dict):
        return str(identity.get("path", identity.get("name", identity)))
    return str(identity)


def _controller_changes(old: list, new: list) -> list[str]:
    labels_old = [_controller_label(c) for c in old]
    labels_new = [_controller_label(c) for c in new]
    if labels_old != labels_new:
        return [_line("[controllers] names", labels_old, labels_new)]
    changes = []
    for label, a, b in zip(labels_old, old, new):
        if a == b or not (isinstance(a, dict) and isinstance(b, dict)):
            if a != b:
                changes.append(_line(f"controller {label!r}", a, b))
            continue
        if a.get("options") != b.get("options"):
            changes.append(
                _line(f'[controllers.options."{label}"]', a.get("options"), b.get("options"))
            )
        if a.get("source_sha256") != b.get("source_sha256"):
            changes.append(f"the source of plug-in {label!r} changed")
        for key in sorted((a.keys() | b.keys()) - {"path", "name", "options", "source_sha256"}):
            if a.get(key, _ABSENT) != b.get(key, _ABSENT):
                changes.append(
                    _line(f"controller {label!r} {key}", a.get(key, _ABSENT), b.get(key, _ABSENT))
                )
    return changes


def _section_changes(section: str, old, new) -> list[str]:
    """A config section held as a table (absent: the section was not given)."""
    if not (isinstance(old, dict) and isinstance(new, dict)):
        shown = [_ABSENT if v is _ABSENT else "given" for v in (old, new)]
        return [f"{section}: {shown[0]} -> {shown[1]}"]
    return [
        _line(f"{section} {key}", old.get(key, _ABSENT), new.get(key, _ABSENT))
        for key in sorted(old.keys() | new.keys())
        if old.get(key, _ABSENT) != new.get(key, _ABSENT)
    ]


def _setting_changes(row, old, new) -> list[str]:
    """The lines of one setting (:mod:`.settings_table`): one per part of a named tuple,
    one per key of a section held as a table, else one."""
    if isinstance(old, dict) or isinstance(new, dict):
        return _section_changes(row.name, old, new)
    if row.parts and isinstance(old, list) and isinstance(new, list) and len(old) == len(new):
        return [_line(n, x, y) for n, x, y in zip(row.parts, old, new) if x != y]
    return [_line(row.name, old, new)]


def _settings_changes(old: dict, new: dict) -> list[str]:
    changes = []
    for key in sorted(old.keys() | new.keys()):
        a, b = old.get(key, _ABSENT), new.get(key, _ABSENT)
        if a == b:
            continue
        row = BY_PATH.get(("settings", key))
        if row is None:  # one a later version adds
            changes.append(_line(f"[solver] {key}", a, b))
        else:
            changes += _setting_changes(row, a, b)
    return changes
