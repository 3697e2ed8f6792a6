"""Region classes in figures (issue 25 item 4): at most five per panel, one colour per class
in every figure (one table, :mod:`vhip_jax.plotting.class_colors`), the foot bar on every
foot figure (under ``[limits]`` too) and titles in words."""

import re

import numpy as np
import pytest
from matplotlib.colors import to_hex
from matplotlib.patches import Patch

import vhip_jax
from helpers import config_text, keep_drawn
from vhip_jax.closed_forms import CLOSED_FORMS
from vhip_jax.controllers import CONTROLLERS
from vhip_jax.plotting import (
    family_figures,
    fig6_figure,
    fig6_foot,
    foot_figure,
    limits_panels,
    region_classes,
    roa_figures,
)
from vhip_jax.plotting.class_colors import (
    BOTH_COLOR,
    CLOSED_FORM_ONLY_COLOR,
    LAW_COLORS,
    LAW_LINE_COLORS,
    class_color,
    law_color,
    law_line_color,
)
from vhip_jax.plotting.plane_drawing import line_color
from vhip_jax.plotting.region_classes import MAX_CLASSES, panel_groups

PLANE = {"x0": (-0.4, 0.4, 9), "z0": 1.0, "xd0": (-1.5, 1.5, 11)}
FOOT_LAWS = ["orbital_energy", "orbital_energy_cop", "lip_capture", "dcm_height"]
#: Registry keys that must not reach a title: every underscore name of a law or a form.
CODE_KEYS = sorted({n for n in CONTROLLERS if "_" in n} | set(CLOSED_FORMS))


def sweep(tmp_path_factory, name, controllers, foot=None, limits=""):
    text = config_text(controllers, grid=PLANE, limits=limits)
    if foot:
        text = text.replace("[controllers]", f"foot = {foot}\n[controllers]", 1)
    path = tmp_path_factory.mktemp("classes") / f"{name}.h5"
    return vhip_jax.run_sweep(vhip_jax.parse_config(text), path, progress=False)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A point foot, a 20 cm foot with four laws, a 10 cm foot with two, a 20 cm foot
    under a leg-force limit."""
    return {
        "point": sweep(tmp_path_factory, "point", ["orbital_energy", "clipped", "lip"]),
        "foot4": sweep(tmp_path_factory, "foot4", FOOT_LAWS, "{ heel = 0.1, toe = 0.1 }"),
        "foot2": sweep(
            tmp_path_factory,
            "foot2",
            ["orbital_energy_cop", "lip_capture"],
            "{ heel = 0.05, toe = 0.05 }",
        ),
        "limited": sweep(
            tmp_path_factory,
            "limited",
            ["orbital_energy", "lip_capture"],
            "{ heel = 0.1, toe = 0.1 }",
            "leg_force = { max = 2 }",
        ),
    }


@pytest.fixture(scope="module")
def figures(files, tmp_path_factory):
    """Every figure that fills region classes, drawn from the small files."""
    out = tmp_path_factory.mktemp("classes_png")
    drawn = {}
    with pytest.MonkeyPatch.context() as patch:
        kept = keep_drawn(patch, fig6_figure, fig6_foot, limits_panels, foot_figure)
        for name in ("point", "foot4", "foot2", "limited"):
            result = vhip_jax.read_result_file(files[name])
            roa_figures.plot_result(result, "fig6", out / f"{name}.png")
            drawn[name] = kept[-1]
        family = [vhip_jax.read_result_file(files[n]) for n in ("foot4", "foot2")]
        foot_figure.plot_foot_family(family, out / "family.png")
        drawn["family"] = kept[-1]
    return drawn


def class_patches(fig):
    """``(axes or None, class name, colour)`` of every filled legend patch of ``fig``: the
    name is the label without its count."""
    found = []
    legends = [(None, legend) for legend in fig.legends]
    legends += [(ax, ax.get_legend()) for ax in fig.axes if ax.get_legend() is not None]
    for ax, legend in legends:
        for handle, text in zip(legend.legend_handles, legend.get_texts()):
            if not isinstance(handle, Patch) or handle.get_fill() is False:
                continue
            if handle.get_facecolor()[3] == 0:
                continue  # an empty region's outline
            name = re.sub(r"\s*\(\d[\d,]* states?\)$|: \d[\d,]* states?$", "", text.get_text())
            found.append((ax, name, to_hex(handle.get_facecolor())))
    return found


def test_a_class_name_never_gets_two_colours(figures):
    colours = {}
    for figure, fig in figures.items():
        for _, name, colour in class_patches(fig):
            colours.setdefault(name, set()).add((colour, figure))
    assert len(colours) > 8
    twice = {n: c for n, c in colours.items() if len({colour for colour, _ in c}) > 1}
    assert not twice, twice


def test_a_law_alone_keeps_its_colour_and_both_laws_one_colour(figures, files):
    """The colour names the class's meaning, not a place in a file: the constant-CoP law
    alone is lavender beside the LIP's capture law and beside the ankle's law alike."""
    for figure in ("foot4", "foot2"):
        for _, name, colour in class_patches(figures[figure]):
            if name.startswith("simulated: balanced by orbital energy about r*, not by"):
                assert colour == LAW_COLORS["orbital_energy_cop"]
            if " and " in name and ", not by" not in name:
                assert colour == BOTH_COLOR
    assert len(set(LAW_COLORS.values())) == len(LAW_COLORS)
    assert BOTH_COLOR not in LAW_COLORS.values()
    assert CLOSED_FORM_ONLY_COLOR not in LAW_COLORS.values()
    assert class_color(["lip"], ["lip", "clipped"]) == law_color("lip")
    assert class_color(["lip", "clipped"], ["lip", "clipped"]) == BOTH_COLOR
    assert law_color("my_plugin") == law_color("my_plugin")  # chosen by name, stable
    # Lines and markers: one strong shade per law, by name, whatever its place in a file.
    assert set(LAW_LINE_COLORS) == set(LAW_COLORS)
    assert len(set(LAW_LINE_COLORS.values())) == len(LAW_LINE_COLORS)
    for figure in ("foot4", "foot2"):
        result = vhip_jax.read_result_file(files[figure])
        for name in result.controllers:
            assert line_color(result, name) == law_line_color(name)


def panel_class_counts(fig) -> dict:
    """Filled classes in each axes' legend (the disagreement classes are markers)."""
    per_axes = {}
    for ax, _, _ in class_patches(fig):
        per_axes[ax] = per_axes.get(ax, 0) + 1
    return per_axes


def test_at_most_five_classes_per_panel(figures):
    for figure in figures.values():
        per_axes = panel_class_counts(figure)
        assert per_axes and max(per_axes.values()) <= MAX_CLASSES, per_axes


def test_more_classes_than_a_panel_holds_give_a_panel_per_law(files, tmp_path, monkeypatch):
    """Four laws whose classes exceed the most a panel shows (two here, so that the small
    plane's classes exceed it): one panel per law against the capture law, in words."""
    monkeypatch.setattr(region_classes, "MAX_CLASSES", 2)
    drawn = keep_drawn(monkeypatch, fig6_foot)
    roa_figures.plot_result(vhip_jax.read_result_file(files["foot4"]), "fig6", tmp_path / "f.png")
    (fig,) = drawn
    panels = [ax for ax in fig.axes if ax.get_legend() is not None]
    assert len(panels) == len(FOOT_LAWS) - 1
    assert max(panel_class_counts(fig).values()) <= 3  # two laws: both, either alone
    assert [ax.get_title() for ax in panels] == [
        "orbital energy against capture-point LIP",
        "orbital energy about r* against capture-point LIP",
        "DCM and height against capture-point LIP",
    ]
    assert "States from which balance is achieved" in fig.get_suptitle()
    for ax in panels:  # the foot bar and the bound in every panel
        assert len([line for line in ax.get_lines() if line.get_linewidth() == 5]) == 1


def test_panel_groups_split_only_past_five_classes():
    a = np.array([1, 1, 0, 0, 0, 0, 0, 1], bool)
    b = np.array([0, 1, 1, 0, 0, 0, 1, 1], bool)
    c = np.array([0, 0, 1, 1, 0, 1, 1, 1], bool)
    d = np.array([0, 0, 0, 1, 1, 1, 0, 0], bool)
    assert panel_groups({"a": a, "b": b}) == [["a", "b"]]
    assert panel_groups({"a": a, "b": b, "c": c, "d": d}, "c") == [
        ["c", "a"],
        ["c", "b"],
        ["c", "d"],
    ]


def test_the_foot_bar_is_on_every_foot_figure_under_limits_too(figures):
    for figure in ("foot4", "foot2", "limited", "family"):
        fig = figures[figure]
        planes = [ax for ax in fig.axes if ax.get_xlabel().startswith("$x_0$")]
        assert planes, figure
        for ax in planes:
            bars = [line for line in ax.get_lines() if line.get_linewidth() == 5]
            assert len(bars) == 1, figure
            assert bars[0].get_xdata().tolist() == [-0.1 if figure != "foot2" else -0.05] + [
                0.1 if figure != "foot2" else 0.05
            ]
    labels = [t.get_text() for ax in figures["limited"].axes for t in ax.get_legend().get_texts()]
    assert any(label.startswith("the foot [-0.1, 0.1] m") for label in labels)
    assert any(label.startswith("capture band:") for label in labels)  # its band edges


def test_titles_carry_no_registry_keys(figures):
    for figure, fig in figures.items():
        titles = [fig.get_suptitle(), *(ax.get_title() for ax in fig.axes)]
        found = [(key, t) for t in titles for key in CODE_KEYS if key in t]
        assert not found, (figure, found)


def test_the_report_figures_of_a_foot_file_draw_the_foot(files, tmp_path, monkeypatch):
    """The controller pairs and the transitions of a report, on a foot file, and titles in
    words."""
    drawn = keep_drawn(monkeypatch, family_figures)
    result = vhip_jax.read_result_file(files["foot4"])
    family_figures.plot_controller_pair(
        result, "orbital_energy", "lip_capture", "foot4", tmp_path / "pair.png"
    )
    family_figures.plot_transitions(result, result, "itself", tmp_path / "transitions.png")
    for fig in drawn:
        for ax in fig.axes:
            bars = [line for line in ax.get_lines() if line.get_linewidth() == 5]
            assert len(bars) == 1 and bars[0].get_xdata().tolist() == [-0.1, 0.1]
    assert "under orbital energy -> under capture-point LIP" in drawn[0].axes[0].get_title()
    assert drawn[1].axes[0].get_title() == "orbital energy: 0 states changed"


def test_a_point_foot_fig6_of_many_classes_gets_panels_too(tmp_path_factory, monkeypatch):
    """Three laws compared with regions on a point foot, past a panel's classes (one here):
    one panel per law against the first, each in words, with every closed form."""
    path = sweep(tmp_path_factory, "three", ["orbital_energy", "clipped", "saturated", "lip"])
    monkeypatch.setattr(region_classes, "MAX_CLASSES", 1)
    drawn = keep_drawn(monkeypatch, fig6_figure)
    out = tmp_path_factory.mktemp("three_png") / "f.png"
    roa_figures.plot_result(vhip_jax.read_result_file(path), "fig6", out)
    (fig,) = drawn
    panels = [ax for ax in fig.axes if ax.get_legend() is not None]
    assert [ax.get_title() for ax in panels] == [
        "clipped orbital energy against orbital energy",
        "saturated orbital energy against orbital energy",
    ]
    for ax in panels:
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert any(label.startswith("(25): orbital energy's region") for label in labels)
        assert any(label.startswith("LIP, simulated: balanced") for label in labels)
