"""What differs between two sweep fingerprints, in the words of the config.

A fingerprint (:meth:`vhip_jax.sweep.config.SweepConfig.fingerprint`) is canonical JSON of
every resolved setting. When a resume is refused, :func:`fingerprint_changes` names each
key that differs with its old and new value (``[solver] rtol: 1e-06 -> 1e-07``,
``[grid] x0.num: 61 -> 81``, ``the source of plug-in 'ctrl:law' changed``), reading the
stored side from the result file or, where that is unreadable, from its journal.
A key this module does not know (one a later version adds) is still named, by its path
in the fingerprint.

:func:`setting_changes` gives the same differences as :class:`Change` records (where in the
fingerprint, both values, the line), for ``vhip-roa report``; :func:`result_neutral` says
which of them change no outcome.
"""

import dataclasses
import json
from typing import Any

from vhip_jax.sweep.settings_table import BY_PATH, DERIVED_LABELS

#: The value of a key that one fingerprint lacks.
ABSENT = "(absent)"

#: Fingerprint keys that change no outcome of a sweep: outcomes and step counts are the same
#: whatever the chunk size, and the executor (local or Dask) changes the last bits of the
#: float fields only (docs/devices.md); neither enters a boundary-adaptive sweep's audit
#: seed (:mod:`.refined_sweep`). They stay in the fingerprint so that a file never mixes two.
RESULT_NEUTRAL_KEYS = ("chunk_size", "executor")
#: The lane count changes the last bits of the float fields only, but it is in a
#: boundary-adaptive sweep's audit seed, so there it may change which states are inferred.
LANE_COUNT_KEY = "lanes_per_device"


@dataclasses.dataclass(frozen=True)
class Change:
    """One difference between two fingerprints.

    Attributes:
        key: its top-level key in the fingerprint (``"settings"``, ``"grid"``,
            ``"controllers"``, ``"refine"``, ``"g"``, ...).
        part: within ``key``: a solver setting's key (``"rtol"``, ``"tolerances"``,
            ``"limits"``, ``"foot"``), an axis (``"x0"``), a controller's import path or
            name; None for the whole value.
        detail: within ``part``: the label of a named tuple's part (``"[balance]
            position"``), a table's key (``"coarse"``), an axis's ``"value"``, ``"start"``,
            ``"stop"`` or ``"num"``, a controller's ``"options"``, ``"source_sha256"`` or
            other key; ``"names"`` when the controllers themselves differ; None otherwise.
        old, new: the stored and the current value (:data:`ABSENT` where one lacks it).
        line: the words of a refused resume (``"[solver] rtol: 1e-06 -> 1e-07"``).
    """

    key: str
    part: str | None
    detail: str | None
    old: Any
    new: Any
    line: str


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
    return [change.line for change in setting_changes(old, json.loads(current))]


def setting_changes(old: dict, new: dict) -> list[Change]:
    """Every difference from the parsed fingerprint ``old`` to ``new``, in the order of
    :func:`fingerprint_changes`'s lines."""
    changes = []
    for key in sorted(old.keys() | new.keys(), key=_key_order):
        a, b = old.get(key, ABSENT), new.get(key, ABSENT)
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
            changes.append(Change(key, None, None, a, b, _line(DERIVED_LABELS.get(key, key), a, b)))
    return changes


def result_neutral(change: Change, refined: bool) -> bool:
    """Whether ``change`` changes no outcome of the map: the chunk size and the executor
    always, the lane count unless either sweep is boundary-adaptive (``refined``)."""
    if change.key in RESULT_NEUTRAL_KEYS:
        return True
    return change.key == LANE_COUNT_KEY and not refined


def controller_label(identity) -> str:
    """How a controller of the fingerprint is named: its import path, or its name."""
    if isinstance(identity, dict):
        return str(identity.get("path", identity.get("name", identity)))
    return str(identity)


def _key_order(key):
    order = ["g", "z_final", "controllers", "allow_pulling", "grid", "settings"]
    return (order.index(key) if key in order else len(order), key)


def _show(value) -> str:
    if value is ABSENT:
        return ABSENT
    if value is None:
        return "none"
    if isinstance(value, float):
        return repr(value)
    return json.dumps(value)


def _line(name: str, old, new) -> str:
    return f"{name}: {_show(old)} -> {_show(new)}"


def _grid_changes(old: dict, new: dict) -> list[Change]:
    changes = []
    for axis in sorted(old.keys() | new.keys()):
        a, b = old.get(axis), new.get(axis)
        if a == b:
            continue
        if a is None or b is None:
            a, b = ABSENT if a is None else a, b or ABSENT
            changes.append(Change("grid", axis, None, a, b, _line(f"[grid] {axis}", a, b)))
        elif len(a) == len(b) == 1:
            line = _line(f"[grid] {axis}.value", a[0], b[0])
            changes.append(Change("grid", axis, "value", a[0], b[0], line))
        else:
            parts = [
                Change("grid", axis, name, x, y, _line(f"[grid] {axis}.{name}", x, y))
                for name, x, y in (("start", a[0], b[0]), ("stop", a[-1], b[-1]))
                if x != y
            ]
            if len(a) != len(b):
                line = _line(f"[grid] {axis}.num", len(a), len(b))
                parts.append(Change("grid", axis, "num", len(a), len(b), line))
            inside = f"[grid] {axis}: the points differ inside [start, stop]"
            changes += parts or [Change("grid", axis, None, a, b, inside)]
    return changes


def _controller_changes(old: list, new: list) -> list[Change]:
    labels_old = [controller_label(c) for c in old]
    labels_new = [controller_label(c) for c in new]
    if labels_old != labels_new:
        line = _line("[controllers] names", labels_old, labels_new)
        return [Change("controllers", None, "names", labels_old, labels_new, line)]
    changes = []
    for label, a, b in zip(labels_old, old, new):
        if a == b or not (isinstance(a, dict) and isinstance(b, dict)):
            if a != b:
                changes.append(
                    Change("controllers", label, None, a, b, _line(f"controller {label!r}", a, b))
                )
            continue
        if a.get("options") != b.get("options"):
            line = _line(f'[controllers.options."{label}"]', a.get("options"), b.get("options"))
            changes.append(
                Change("controllers", label, "options", a.get("options"), b.get("options"), line)
            )
        if a.get("source_sha256") != b.get("source_sha256"):
            line = f"the source of plug-in {label!r} changed"
            changes.append(
                Change(
                    "controllers",
                    label,
                    "source_sha256",
                    a.get("source_sha256"),
                    b.get("source_sha256"),
                    line,
                )
            )
        for key in sorted((a.keys() | b.keys()) - {"path", "name", "options", "source_sha256"}):
            x, y = a.get(key, ABSENT), b.get(key, ABSENT)
            if x != y:
                line = _line(f"controller {label!r} {key}", x, y)
                changes.append(Change("controllers", label, key, x, y, line))
    return changes


def _section_changes(where: tuple, section: str, old, new) -> list[Change]:
    """A config section held as a table (absent: the section was not given)."""
    if not (isinstance(old, dict) and isinstance(new, dict)):
        shown = [ABSENT if v is ABSENT else "given" for v in (old, new)]
        return [Change(*where, None, old, new, f"{section}: {shown[0]} -> {shown[1]}")]
    return [
        Change(
            *where,
            key,
            old.get(key, ABSENT),
            new.get(key, ABSENT),
            _line(f"{section} {key}", old.get(key, ABSENT), new.get(key, ABSENT)),
        )
        for key in sorted(old.keys() | new.keys())
        if old.get(key, ABSENT) != new.get(key, ABSENT)
    ]


def _setting_changes(row, old, new) -> list[Change]:
    """The changes of one setting (:mod:`.settings_table`): one per part of a named tuple,
    one per key of a section held as a table, else one."""
    where = (row.path[0], row.path[1] if len(row.path) > 1 else None)
    if isinstance(old, dict) or isinstance(new, dict):
        return _section_changes(where, row.name, old, new)
    if row.parts and isinstance(old, list) and isinstance(new, list) and len(old) == len(new):
        return [
            Change(*where, n, x, y, _line(n, x, y))
            for n, x, y in zip(row.parts, old, new)
            if x != y
        ]
    return [Change(*where, None, old, new, _line(row.name, old, new))]


def _settings_changes(old: dict, new: dict) -> list[Change]:
    changes = []
    for key in sorted(old.keys() | new.keys()):
        a, b = old.get(key, ABSENT), new.get(key, ABSENT)
        if a == b:
            continue
        row = BY_PATH.get(("settings", key))
        if row is None:  # one a later version adds
            changes.append(Change("settings", key, None, a, b, _line(f"[solver] {key}", a, b)))
        else:
            changes += _setting_changes(row, a, b)
    return changes
