"""The one table of region-class colours: every figure that fills a class of balanced
states takes its colour from here, so that a colour means the same class in every figure.

A class is the set of laws that balance a cell, among the laws of its panel:

- one law alone: the law's own colour (:data:`LAW_COLORS`, by its name, never by its place
  in a file; a plug-in's from :data:`PLUGIN_COLORS`, chosen by its name);
- every law of a panel of two or more: :data:`BOTH_COLOR`;
- some laws of a panel of three or more: one of :data:`PARTIAL_COLORS`, chosen by the set.

A law beside a closed form (the foot family's plane: the band states a law keeps, adds and
loses) uses the same meanings: :data:`BOTH_COLOR` where both hold, the law's colour where
it alone does, :data:`CLOSED_FORM_ONLY_COLOR` where the closed form alone does. A law's
lines and markers take the strong shade of its fill (:func:`law_line_color`).
"""

import zlib

#: Balanced by every law of the panel (or by a law and the closed form it is set against).
BOTH_COLOR = "#a6d96a"
#: Held by the closed form only: states a law does not balance that the form holds.
CLOSED_FORM_ONLY_COLOR = "#d73027"
#: A built-in law's colour where it alone balances a cell.
LAW_COLORS = {
    "orbital_energy": "#fdb462",
    "clipped": "#80b1d3",
    "saturated": "#8dd3c7",
    "lip": "#fb8072",
    "orbital_energy_cop": "#bebada",
    "lip_capture": "#fccde5",
    "dcm_height": "#ffed6f",
}
#: A built-in law's line and marker colour: the strong shade of its fill.
LAW_LINE_COLORS = {
    "orbital_energy": "tab:orange",
    "clipped": "tab:blue",
    "saturated": "#1b9e77",
    "lip": "tab:red",
    "orbital_energy_cop": "tab:purple",
    "lip_capture": "tab:pink",
    "dcm_height": "#b8860b",
}
#: Line colours of plug-in laws, chosen by name.
PLUGIN_LINE_COLORS = ("tab:brown", "tab:olive", "tab:gray", "#17becf", "#6a3d9a")
#: Colours of plug-in laws, chosen by name (a plug-in keeps its colour in every figure).
PLUGIN_COLORS = ("#d9b38c", "#c994c7", "#9ebcda", "#e5c494", "#b3b3b3")
#: Colours of classes of some but not all laws of a panel of three or more, chosen by the set.
PARTIAL_COLORS = ("#ccebc5", "#e7d4e8", "#f6e8c3", "#c7eae5", "#fddbc7", "#d1e5f0")


def _chosen(palette, key: str) -> str:
    """A colour of ``palette`` chosen by ``key`` (CRC-32: the same in every process, unlike
    ``hash``)."""
    return palette[zlib.crc32(key.encode()) % len(palette)]


def law_color(name: str) -> str:
    """The colour of the class "balanced by law ``name`` alone"."""
    return LAW_COLORS.get(name) or _chosen(PLUGIN_COLORS, name)


def law_line_color(name: str) -> str:
    """The line and marker colour of law ``name`` in every figure."""
    return LAW_LINE_COLORS.get(name) or _chosen(PLUGIN_LINE_COLORS, name)


def class_color(members, panel) -> str:
    """The colour of the class of cells balanced by exactly ``members`` among the laws of
    ``panel`` (names)."""
    members, panel = set(members), set(panel)
    if len(members) == 1:
        return law_color(next(iter(members)))
    if members == panel:
        return BOTH_COLOR
    return _chosen(PARTIAL_COLORS, "|".join(sorted(members)))
