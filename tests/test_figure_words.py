"""Figures that explain themselves (issue 25 item 4): legends in words, no code keys;
counts with thousands separators; closed-form boundaries drawn from the formula."""

import re

import numpy as np
import pytest
from matplotlib.colors import to_rgba
from matplotlib.contour import ContourSet

import vhip_jax
from helpers import config_text, keep_drawn, small_config
from vhip_jax.closed_forms import CLOSED_FORMS
from vhip_jax.controllers import CONTROLLERS, Controller, lip_input
from vhip_jax.plotting import fig5_figure, fig6_figure, fig6_foot, roa_figures
from vhip_jax.plotting.ratio_lines import GID_PREFIX, clipped_segment
from vhip_jax.plotting.style import states_text

#: A Fig 6 plane, small: 9 x 11 states at z0 = zf, zd0 = 0.
PLANE = {"x0": (-0.4, 0.4, 9), "z0": 1.0, "xd0": (-1.5, 1.5, 11)}
#: Fig 5: the same plane at three z0.
VOLUME = {**PLANE, "z0": (0.9, 1.1, 3)}
#: Every underscore identifier of a built-in law, and every closed form's registry key.
CODE_KEYS = sorted({n for n in CONTROLLERS if "_" in n} | set(CLOSED_FORMS))


@pytest.fixture(scope="module")
def volume(tmp_path_factory):
    """Three z0 values, one of them zf: Fig 5, and Fig 6 at z0 = zf (one sweep for both)."""
    path = tmp_path_factory.mktemp("words") / "volume.h5"
    return vhip_jax.run_sweep(small_config(grid=VOLUME), path, progress=False)


@pytest.fixture(scope="module")
def plane(volume):
    return volume


@pytest.fixture(scope="module")
def foot_plane(tmp_path_factory):
    """The plane on a 20 cm foot, with the foot's laws."""
    text = config_text(["orbital_energy", "orbital_energy_cop", "lip_capture"], grid=PLANE)
    text = text.replace("[controllers]", "foot = { heel = 0.1, toe = 0.1 }\n[controllers]", 1)
    path = tmp_path_factory.mktemp("words") / "foot.h5"
    return vhip_jax.run_sweep(vhip_jax.parse_config(text), path, progress=False)


@pytest.fixture
def drawn(monkeypatch):
    """The figures drawn, kept as they are saved."""
    return keep_drawn(monkeypatch, fig6_figure, fig6_foot, fig5_figure)


def legend_texts(fig) -> list:
    legends = [*fig.legends, *(ax.get_legend() for ax in fig.axes if ax.get_legend())]
    return [t.get_text() for legend in legends for t in legend.get_texts()]


def draw(path, figure, tmp_path, drawn):
    roa_figures.plot_result(vhip_jax.read_result_file(path), figure, tmp_path / f"{figure}.png")
    return drawn[-1]


@pytest.mark.parametrize(
    "which, figure", [("plane", "fig6"), ("volume", "fig5"), ("foot_plane", "fig6")]
)
def test_legends_carry_no_code_keys(which, figure, request, tmp_path, drawn):
    fig = draw(request.getfixturevalue(which), figure, tmp_path, drawn)
    texts = legend_texts(fig)
    assert texts
    found = [(key, t) for t in texts for key in CODE_KEYS if key in t]
    assert not found, found


def test_fig6_legend_names_the_forms_by_equation_and_the_laws_in_words(plane, tmp_path, drawn):
    text = " | ".join(legend_texts(draw(plane, "fig6", tmp_path, drawn)))
    for words in (
        "(25): orbital energy's region",
        "(5), (7): necessary for any law",
        "(15): the LIP's line",
        "clipped orbital energy",
        "LIP, simulated: balanced (",
    ):
        assert words in text, text


def test_the_25_and_7_boundaries_are_lines_from_the_formula(plane, tmp_path, drawn):
    result = vhip_jax.read_result_file(plane)
    ax = draw(plane, "fig6", tmp_path, drawn).axes[0]
    lines = {
        ln.get_gid(): ln for ln in ax.get_lines() if (ln.get_gid() or "").startswith(GID_PREFIX)
    }
    assert set(lines) == {GID_PREFIX + "orbital_energy_25", GID_PREFIX + "necessary_7"}
    (x_low, x_high), (y_low, y_high) = ax.get_xlim(), ax.get_ylim()
    for name in ("orbital_energy_25", "necessary_7"):
        ratio = CLOSED_FORMS[name].ratio_threshold(1.0, 0.0, result.g, result.z_final)
        x, y = (np.asarray(v, float) for v in lines[GID_PREFIX + name].get_data())
        np.testing.assert_allclose(y, ratio * x, rtol=0, atol=1e-12)
        # Clipped to the window, and reaching its edge at both ends.
        assert np.all((x_low <= x) & (x <= x_high)) and np.all((y_low <= y) & (y <= y_high))
        on_edge = np.isclose(x, [x_low, x_high]).any() or np.isclose(y, [y_low, y_high]).any()
        assert on_edge
    # No contour of those forms' masks (the LIP's line (15) keeps its contour).
    colors = {to_rgba(CLOSED_FORMS[n].color) for n in ("orbital_energy_25", "necessary_7")}
    contours = [c for c in ax.collections if isinstance(c, ContourSet)]
    assert contours and not [c for c in contours if to_rgba(c.get_edgecolor()[0]) in colors]


def test_a_segment_outside_the_box_is_not_drawn():
    assert clipped_segment(-3.0, (1.0, 2.0), (0.0, 1.0)) is None
    x, y = clipped_segment(-3.0, (-1.0, 1.0), (-1.5, 1.5))
    np.testing.assert_allclose(x, [-0.5, 0.5])
    np.testing.assert_allclose(y, [1.5, -1.5])


def test_counts_carry_thousands_separators(plane, tmp_path, drawn):
    assert states_text(1) == "1 state"
    assert states_text(18020) == "18,020 states"
    assert states_text(1_234_567) == "1,234,567 states"
    for text in legend_texts(draw(plane, "fig6", tmp_path, drawn)):
        for number in re.findall(r"\d[\d,]*(?= states?\b)", text):
            assert number == f"{int(number.replace(',', '')):,}", text


def test_a_controller_has_a_display_name():
    assert CONTROLLERS["clipped"].display_name == "clipped orbital energy"
    assert CONTROLLERS["lip"].display_name == "LIP"
    assert all("_" not in c.display_name for c in CONTROLLERS.values())
    assert Controller(name="pd_height", command=lip_input).display_name == "pd height"
    assert Controller(name="pd", command=lip_input, display_name="PD").display_name == "PD"
