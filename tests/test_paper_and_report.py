"""``vhip-roa paper`` and ``vhip-roa report`` end to end on small configs."""

import functools
import json

import h5py
import matplotlib.image
import numpy as np
import pytest

import vhip_jax
from helpers import G, config_text
from vhip_jax.workflows import paper
from vhip_jax.cli import main
from vhip_jax.sweep import local_executor

GRID = {"x0": (-0.5, 0.5, 9), "xd0": (-1.5, 1.5, 11)}
#: 256 states a chunk: Fig 5's 297 states fill two chunks, as a real sweep fills many.
SOLVER = {"chunk_size": 256}
#: Heel = toe [m] of the finite feet here.
FOOT = 0.1


def write(tmp_path, name, g=G, z0=1.0, zd0=0.0):
    path = tmp_path / f"{name}.toml"
    text = config_text(g=g, grid={**GRID, "z0": z0, "zd0": zd0}, solver=SOLVER)
    path.write_text(text)
    return path


def file_contents(path) -> dict:
    """Every dataset and attribute of an HDF5 file, by name."""
    contents = {}
    with h5py.File(path, "r") as f:
        contents.update({f"attrs/{k}": v for k, v in f.attrs.items()})

        def visit(name, item):
            if isinstance(item, h5py.Dataset):
                contents[name] = item[()]

        f.visititems(visit)
    return contents


def assert_same_contents(before: dict, after: dict):
    assert before.keys() == after.keys()
    for key, value in before.items():
        np.testing.assert_array_equal(after[key], value, err_msg=key)


def foot_text(text: str, half_length: float) -> str:
    """A config's text with ``[model] foot = { heel = h, toe = h }``."""
    foot = f"foot = {{ heel = {half_length!r}, toe = {half_length!r} }}\n"
    return text.replace("[controllers]", foot + "[controllers]", 1)


def band_by_hand(x0, z0, xd0, half_length):
    """The capture band at zd0 = 0: -h < x0 + sqrt(z0 / g) xd0 < h."""
    xi = x0 + np.sqrt(z0 / G) * xd0
    return (-half_length <= xi) & (xi <= half_length)


def recording(function, into: dict):
    """``function``, keeping what it returns in ``into`` under its name."""

    def recorded(*args, **kwargs):
        into[function.__name__] = function(*args, **kwargs)
        return into[function.__name__]

    return recorded


def test_paper_writes_figures_and_claims(tmp_path, capsys, monkeypatch):
    # A 20 cm foot on the Fig 6 plane at z0 = 0.6, 0.8, 1, 1.2 (x0 off the foot edges): rows
    # on both sides of 0.75 zf, below which the union over constant CoPs exceeds (25) shifted.
    foot = tmp_path / "foot.toml"
    grid = {**GRID, "z0": (0.6, 1.2, 4)}
    foot.write_text(foot_text(config_text(["orbital_energy_cop", "lip_capture"], grid=grid), FOOT))
    monkeypatch.setattr(paper, "FOOT_CONFIGS", (("foot_small", str(foot), "A small foot"),))
    fig6 = write(tmp_path, "fig6")
    fig5 = write(tmp_path, "fig5", z0=(0.8, 1.2, 3))
    limits = tmp_path / "limits.toml"
    grid = {**GRID, "z0": (0.8, 1.2, 3)}
    limits.write_text(
        config_text(["orbital_energy", "saturated"], grid=grid, limits="leg_force = { max = 2.0 }")
    )
    out = tmp_path / "paper"
    argv = [
        "paper",
        "-o",
        str(out),
        "--fig6-config",
        str(fig6),
        "--fig5-config",
        str(fig5),
        "--limits-config",
        str(limits),
        "--dilation-rays",
        "64",
        "-q",
    ]
    first_claims = {}
    for name in ("slope_claims", "figure_case_claims", "dilation_claims"):
        monkeypatch.setattr(paper, name, recording(getattr(paper, name), first_claims))

    def same_claims(name, *args, **kwargs):
        return first_claims[name]

    assert main(argv) == 0
    for name in ("fig3", "fig4", "fig5", "fig6"):
        assert np.var(matplotlib.image.imread(out / f"{name}.png")) > 1e-3
    claims = json.loads((out / "claims.json").read_text())["claims"]
    by_name = {c["claim"]: c for c in claims}
    slope = by_name["(26) slope a0*/sqrt(g/z0), orbital energy controller, z0 = zf, zd0 = 0"]
    assert abs(slope["simulated"] - slope["closed_form"]) < 1e-3 * abs(slope["closed_form"])
    assert by_name["Fig 3: orbital energy, xd0 = 0.8, unilateral"]["simulated"] == "PULLED"
    assert all(c["simulated"] == 0 for c in claims if c["claim"].startswith(("dilation", "double")))
    text = (out / "claims.md").read_text()
    assert "| claim | paper | closed form | simulated |" in text
    assert "## Beyond the paper" in text and "leg force <= 2" in text
    beyond = json.loads((out / "claims.json").read_text())["beyond_the_paper"]
    saturated = {r["controller"]: r for r in beyond["limited_regions"]}["saturated"]
    assert saturated["outside_closed_form"] == 0 and saturated["limit_outcomes"]["FORCE_LIMIT"] == 0
    peaks = {(r["controller"], r["quantity"]): r for r in beyond["extreme_actions"]}
    assert peaks[("orbital_energy", "peak leg force u |q| / g")]["p50"] >= 1.0
    assert np.var(matplotlib.image.imread(out / "beyond_limits.png")) > 1e-3

    # Beyond the paper on a finite foot: (20) about r* beside the band at each z0.
    assert "## Beyond the paper: a finite foot" in text and "### A small foot" in text
    (sweep,) = beyond["finite_foot"]
    result = vhip_jax.read_result_file(out / "data" / "foot_small.h5")
    x0, z0, xd0, _ = np.meshgrid(*result.grid.axes.values(), indexing="ij")
    band = band_by_hand(x0, z0, xd0, FOOT)[..., 0]
    balanced = result.controller("orbital_energy_cop")["balanced"][..., 0] == 1
    at_rest = xd0[..., 0] == 0
    assert [r["z0"] for r in sweep["rows"]] == pytest.approx([0.6, 0.8, 1.0, 1.2])
    for k, row in enumerate(sweep["rows"]):
        b, o, rest = band[:, k], balanced[:, k], at_rest[:, k]
        assert (row["band"], row["balanced"]) == (int(b.sum()), int(o.sum())) and b.sum() > 1
        assert (row["kept"], row["added"]) == (int((b & o).sum()), int((o & ~b).sum()))
        assert row["lost"] == int((b & ~o).sum())
        assert row["lost_at_rest"] == int((b & ~o & rest).sum())
        if row["ratio"] < 0.75:  # (25) about r* holds none of the band there
            assert row["kept"] == 0 and row["closed_form_kept"] == 0
        else:  # ... and every moving state of it from 0.75 zf up
            assert row["lost"] == row["lost_at_rest"] == (0 if row["z0"] == 1.0 else 1)
        cells = [f"{row['z0']:.4g}", f"{row['ratio']:.3f}", row["band"]]
        assert "| " + " | ".join(map(str, cells)) + " | " in text
    summary = sweep["summary"]
    assert summary["below"]["kept"] == 0 and summary["above"]["lost_moving"] == 0
    assert summary["below"]["band"] == int(band[:, 0].sum())
    assert f"balances 0 of the band's {summary['below']['band']} states" in text
    for name in ("beyond_foot_small.png", "beyond_foot_small_lowest.png"):
        assert np.var(matplotlib.image.imread(out / name)) > 1e-3
        assert f"]({name})" in text

    # A second run reuses the complete sweeps: no chunk is computed again ...
    names = ("fig6.h5", "fig5.h5", "limits.h5", "foot_small.h5")
    sweeps = [out / "data" / name for name in names]
    before = {path: file_contents(path) for path in sweeps}
    modified = {path: path.stat().st_mtime_ns for path in sweeps}
    for path in sweeps:
        assert vhip_jax.read_result_file(path).complete

    def no_chunk(*task):
        raise AssertionError(f"a complete sweep was computed again: chunk {task[1:3]}")

    monkeypatch.setattr(local_executor, "start_chunks", no_chunk)
    # The claims' own simulations (bisections, the figure cases, the dilation rays) use no
    # sweep: the second run takes the first run's, which is half this test's time.
    for name in ("slope_claims", "figure_case_claims", "dilation_claims"):
        monkeypatch.setattr(paper, name, functools.partial(same_claims, name))
    (out / "claims.md").unlink()
    assert main(argv) == 0
    assert (out / "claims.md").exists()
    # ... and the files hold the same results, compute times and config as before.
    for path in sweeps:
        assert_same_contents(before[path], file_contents(path))
        assert path.stat().st_mtime_ns == modified[path]  # not even opened for writing
        assert not path.with_name(path.name + ".journal").exists()
        assert not path.with_name(path.name + ".lock").exists()


def test_report_over_a_family(tmp_path, capsys):
    from html.parser import HTMLParser

    a = write(tmp_path, "earth")
    b = write(tmp_path, "rising", z0=0.9, zd0=0.3)
    c = write(tmp_path, "moon", g=1.62)
    out = tmp_path / "report"
    assert main(["report", str(a), str(b), str(c), "-o", str(out), "-q"]) == 0
    index = (out / "index.md").read_text()
    assert "what varies: g, z0, zd0" in index
    assert "| earth | reference | clipped |" in index
    assert "| moon | g = 1.62 | orbital_energy |" in index
    assert "| rising | z0 = 0.9, zd0 = 0.3 | clipped |" in index
    # The closed-form slope of (27) beside the one bisected on simulated outcomes.
    row = next(
        line for line in index.splitlines() if line.startswith("| moon | g = 1.62 | clipped")
    )
    simulated, closed = (float(v) for v in row.split(" | ")[4:6])
    assert abs(simulated - closed) < 1e-6 and abs(closed + 0.5**0.5) < 1e-6
    # One row per sweep and pair of its controllers, counted as compare --controllers does.
    assert "## Controllers compared with each other" in index
    pairs = [("orbital_energy", "clipped"), ("orbital_energy", "lip"), ("clipped", "lip")]
    for sweep, differs in (("earth", "reference"), ("moon", "g = 1.62")):
        result = vhip_jax.read_result_file(out / "data" / f"{sweep}.h5")
        for first, second in pairs:
            a, b = result.controller(first), result.controller(second)
            changed = int(np.sum(a["outcome"] != b["outcome"]))
            balanced_a, balanced_b = a["balanced"].astype(bool), b["balanced"].astype(bool)
            iou = np.sum(balanced_a & balanced_b) / np.sum(balanced_a | balanced_b)
            cells = [sweep, differs, first, second, changed, a["outcome"].size]
            cells += [int(balanced_a.sum()), int(balanced_b.sum()), f"{iou:.4f}"]
            assert "| " + " | ".join(map(str, cells)) + " |" in index, (sweep, first, second)
    assert index.count("| rising | z0 = 0.9, zd0 = 0.3 | ") == 3 + len(pairs)

    class Page(HTMLParser):
        def __init__(self):
            super().__init__()
            self.tags, self.images, self.captions, self.inside = [], [], 0, None

        def handle_starttag(self, tag, attrs):
            self.tags.append((tag, dict(attrs)))
            if tag == "img":
                self.images.append(dict(attrs))
            self.inside = tag

        def handle_data(self, data):
            if self.inside == "figcaption" and data.strip():
                self.captions += 1

    page = Page()
    page.feed((out / "index.html").read_text())
    tags = [tag for tag, _ in page.tags]
    assert ("section", {"class": "summary", "id": "summary"}) in page.tags
    assert "style" in tags and tags.count("table") == 5  # cross-sweep, pairs, one per sweep
    assert tags.count("figure") == len(page.images) == page.captions
    files = {image["src"] for image in page.images}
    assert {"overlay_orbital_energy.png", "overlay_clipped.png", "overlay_lip.png"} <= files
    assert "transitions_moon.png" in files  # the Moon's grid is the reference's
    assert "transitions_rising.png" not in files  # another slice: no state-by-state picture
    # Each pair of controllers within each sweep, the rising one included (its own slice).
    for sweep in ("earth", "rising", "moon"):
        assert {f"pair_{sweep}_{first}_{second}.png" for first, second in pairs} <= files
    for name in files:
        assert np.var(matplotlib.image.imread(out / name)) > 1e-3, name
    # Reusing the swept file directly.
    assert main(["report", str(out / "data" / "earth.h5"), "-o", str(tmp_path / "r2"), "-q"]) == 0
    assert main(["report", str(tmp_path / "nope.h5"), "-o", str(tmp_path / "r3")]) == 2


def test_report_over_a_foot_family(tmp_path):
    """A point foot and a foot: the foot is what varies, the family gets its figure, and
    a CoP that moves with the state gets no boundary slope (no cone)."""
    names = ["orbital_energy", "orbital_energy_cop"]
    sources = []
    for label, half_length in (("point", 0.0), ("foot_20cm", FOOT)):
        path = tmp_path / f"{label}.toml"
        text = config_text(names, grid={**GRID, "z0": 1.0}, solver=SOLVER)
        path.write_text(foot_text(text, half_length) if half_length else text)
        sources.append(str(path))
    out = tmp_path / "report"
    assert main(["report", *sources, "-o", str(out), "-q"]) == 0
    index = (out / "index.md").read_text()
    assert "what varies: foot" in index
    table = [[c.strip() for c in line.strip("|").split("|")] for line in index.splitlines()]
    # The cross-sweep table (the pairs' table names a second controller in column 4).
    rows = {
        tuple(cells[:3]): cells[4:6]
        for cells in table
        if len(cells) == 9 and cells[2] in names and cells[3] not in names
    }
    for label, foot in (("foot_20cm", "[-0.1, 0.1]"),):
        for name in names:
            slopes = rows[(label, f"foot = {foot} m", name)]
            if name == "orbital_energy":  # its CoP stays at the ankle: the paper's cone
                assert abs(float(slopes[0]) - float(slopes[1])) < 1e-6
            else:
                assert slopes == ["-", "-"]
    assert "](foot_family.png)" in index
    assert np.var(matplotlib.image.imread(out / "foot_family.png")) > 1e-3
    assert "foot_family.png" in (out / "index.html").read_text()
