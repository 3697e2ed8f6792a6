"""``vhip-roa report``'s simulated slope under sampled control (``[controllers] rate``).

A held input loses the fast states of a ray (the law's input grows without bound along it),
so a ray's balanced set has two ends and the continuous bracket (balanced at 50 sqrt(g/z0))
holds on no ray. The report then gives the slope of the lower end, bisected from a scan, with
the rays it holds on, or says why there is none; the bisection that would fail is not run.
"""

import math

import numpy as np

from helpers import LANES, G, config_text
from vhip_jax.analysis import thresholds
from vhip_jax.cli import main
from vhip_jax.core.outcomes import Outcome
from vhip_jax.solve.dispatch import simulate_states
from vhip_jax.solve.settings import SolverSettings
from vhip_jax.workflows.report import SLOPE_RAYS_X0

GRID = {"x0": (-0.5, 0.5, 5), "xd0": (-1.5, 1.5, 5), "z0": 1.0, "zd0": 0.0}
#: The necessary condition (7)'s slope, -1/sqrt(2): the clipped law's continuous boundary.
SLOPE_7 = -(0.5**0.5)


def write(tmp_path, name, rate=None):
    text = config_text(["clipped"], grid=GRID)
    if rate is not None:
        text = text.replace("[controllers]\n", f"[controllers]\nrate = {rate}\n", 1)
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return str(path)


def test_sampled_rows_give_the_lower_end_or_a_reason(tmp_path, monkeypatch):
    """At 20 Hz the lower end moves off (7) (-0.838 against -0.707), on all four rays, and the
    balanced set ends near -a0 = 1.1 sqrt(g/z0); at 10 Hz no scanned speed balances and the
    cell says so, after one scan and no bisection."""
    calls = {}
    balanced = thresholds._balanced

    def counted(*args):
        rate = args[-2].control_rate  # (..., allow_pulling, settings, lanes)
        calls[rate] = calls.get(rate, 0) + 1
        return balanced(*args)

    monkeypatch.setattr(thresholds, "_balanced", counted)
    sources = [write(tmp_path, "continuous"), write(tmp_path, "at_20hz", 20)]
    sources.append(write(tmp_path, "at_10hz", 10))
    out = tmp_path / "report"
    assert main(["report", *sources, "-o", str(out), "-q"]) == 0
    index = (out / "index.md").read_text()
    rows = {
        cells[0]: cells[4:6]
        for cells in (
            [c.strip() for c in line.strip("|").split("|")] for line in index.splitlines()
        )
        if len(cells) == 9 and cells[2] == "clipped"
    }
    continuous, at_20hz, at_10hz = rows["continuous"], rows["at_20hz"], rows["at_10hz"]
    assert abs(float(continuous[0]) - SLOPE_7) < 1e-6 and abs(float(continuous[1]) - SLOPE_7) < 1e-6
    # 20 Hz: the lower end, with its rays and the fast end between two scanned speeds.
    value, words = at_20hz[0].split(" ", 1)
    assert float(at_20hz[1]) == float(continuous[1])  # the closed form is the continuous one
    lower = float(value)
    assert -0.85 < lower < -0.83
    assert words.startswith("(lower end, all 4 rays; fast end -")
    fast_slow, fast_fast = (float(v) for v in words.split("fast end ")[1].rstrip(")").split(" .. "))
    assert fast_slow < fast_fast < lower
    # Checked apart: on a ray, just slower than the lower end falls, just faster balances.
    w = math.sqrt(G)
    speeds = np.array([0.999, 1.001]) * -lower * w
    states = np.stack([np.full(2, 0.3), np.ones(2), -0.3 * speeds, np.zeros(2)], axis=1)
    settings = SolverSettings(control_rate=20.0)
    outcome = simulate_states(
        states, G, 1.0, controller="clipped", settings=settings, lanes_per_device=LANES
    )["outcome"]
    assert list(outcome == Outcome.BALANCED) == [False, True]
    # 10 Hz: a reason, one scan and no bisection.
    assert at_10hz[0] == "- (sampled: balanced at no scanned speed)"
    assert calls[10.0] == 1 and calls[20.0] == 1 + 30  # the scan, then 30 bisection steps
    # The summary keeps continuous and sampled apart; the note says what a sampled cell is.
    summary = next(line for line in index.splitlines() if line.startswith("- clipped:"))
    assert "simulated slope within" in summary and "under continuous control" in summary
    error = abs(lower - SLOPE_7) / abs(SLOPE_7)
    assert (
        f"the lower end under sampled control within {error:.1e} of it (farthest: at_20hz; "
        "none found: at_10hz)"
    ) in summary
    rays = ", ".join(f"{x:g}" for x in SLOPE_RAYS_X0)
    assert "Under sampled control a ray's balanced set has two ends" in index
    assert f"(x0 = {rays} m)" in index
    assert "Under sampled control a ray&#x27;s balanced set" in (out / "index.html").read_text()
