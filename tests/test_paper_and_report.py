"""``vhip-roa paper`` and ``vhip-roa report`` end to end on small configs."""

import json

import matplotlib.image
import numpy as np

from vhip_jax.cli import main

SMALL = """
[model]
g = {g}
z_final = 1.0
[controllers]
names = ["orbital_energy", "clipped", "lip"]
[grid]
x0  = {{ start = -0.5, stop = 0.5, num = 9 }}
z0  = {z0}
xd0 = {{ start = -1.5, stop = 1.5, num = 11 }}
zd0 = {{ value = {zd0} }}
[solver]
chunk_size = 128
"""


def write(tmp_path, name, g=9.8, z0="{ value = 1.0 }", zd0=0.0):
    path = tmp_path / f"{name}.toml"
    path.write_text(SMALL.format(g=g, z0=z0, zd0=zd0))
    return path


def test_paper_writes_figures_and_claims(tmp_path, capsys):
    fig6 = write(tmp_path, "fig6")
    fig5 = write(tmp_path, "fig5", z0="{ start = 0.8, stop = 1.2, num = 3 }")
    out = tmp_path / "paper"
    argv = [
        "paper",
        "-o",
        str(out),
        "--fig6-config",
        str(fig6),
        "--fig5-config",
        str(fig5),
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
    assert "| claim | paper | closed form | simulated |" in (out / "claims.md").read_text()
    # A second run reuses the complete sweeps.
    assert main(argv) == 0


def test_report_over_a_family(tmp_path, capsys):
    a = write(tmp_path, "earth")
    b = write(tmp_path, "rising", z0="{ value = 0.9 }", zd0=0.3)
    out = tmp_path / "report"
    assert main(["report", str(a), str(b), "-o", str(out), "-q"]) == 0
    index = (out / "index.md").read_text()
    assert "## earth.toml" in index and "## rising.toml" in index
    assert "| clipped | necessary_7 |" in index
    assert (out / "index.html").exists()
    assert np.var(matplotlib.image.imread(out / "rising.png")) > 1e-3
    # Reusing the swept file directly.
    assert main(["report", str(out / "data" / "earth.h5"), "-o", str(tmp_path / "r2"), "-q"]) == 0
    assert main(["report", str(tmp_path / "nope.h5"), "-o", str(tmp_path / "r3")]) == 2
