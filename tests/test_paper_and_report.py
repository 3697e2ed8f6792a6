"""``vhip-roa paper`` and ``vhip-roa report`` end to end on small configs."""

import json

import h5py
import matplotlib.image
import numpy as np

import vhip_jax
from helpers import G, config_text
from vhip_jax.cli import main
from vhip_jax.sweep import local_executor

GRID = {"x0": (-0.5, 0.5, 9), "xd0": (-1.5, 1.5, 11)}


def write(tmp_path, name, g=G, z0=1.0, zd0=0.0):
    path = tmp_path / f"{name}.toml"
    text = config_text(g=g, grid={**GRID, "z0": z0, "zd0": zd0}, solver={"chunk_size": 128})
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


def test_paper_writes_figures_and_claims(tmp_path, capsys, monkeypatch):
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

    # A second run reuses the complete sweeps: no chunk is computed again ...
    sweeps = [out / "data" / name for name in ("fig6.h5", "fig5.h5", "limits.h5")]
    before = {path: file_contents(path) for path in sweeps}
    modified = {path: path.stat().st_mtime_ns for path in sweeps}
    for path in sweeps:
        assert vhip_jax.read_result_file(path).complete

    def no_chunk(*task):
        raise AssertionError(f"a complete sweep was computed again: chunk {task[1:3]}")

    monkeypatch.setattr(local_executor, "start_chunk", no_chunk)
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
