"""Smoke test of the throughput benchmark on a tiny problem."""

import importlib.util
import json
import math
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "experiments" / "bench_throughput.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("bench_throughput", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _check_rate(method):
    assert method["states"] > 0
    assert method["run_s"] > 0
    assert math.isfinite(method["states_per_s"]) and method["states_per_s"] > 0
    assert sum(method["outcome"].values()) == method["states"]


def test_benchmark_main_on_a_tiny_problem(bench, tmp_path, capsys):
    out = tmp_path / "bench.json"
    report = bench.main(
        [
            "--problems",
            "fig6",
            "--controllers",
            "clipped",
            "--fig6-size",
            "5",
            "--scipy-states",
            "8",
            "--chunk-size",
            "32",
            "--scaling",
            "--scaling-sizes",
            "16",
            "--json",
            str(out),
        ]
    )
    printed = capsys.readouterr().out
    assert "states/s" in printed and "sweep/scipy" in printed and "sweep/naive" in printed
    assert json.loads(out.read_text()) == json.loads(json.dumps(report))
    assert report["header"]["cpu_count"] >= 1 and report["header"]["versions"]["jax"]

    (result,) = report["results"]
    assert result["states"] == 25
    methods = result["methods"]
    for name in ("sweep", "scipy", "naive"):
        _check_rate(methods[name])
    assert methods["scipy"]["states"] == 8
    assert methods["sweep"]["compile_s"] > 0 and methods["naive"]["compile_s"] > 0
    assert methods["sweep"]["memory"]["peak_rss_mib"] > 0
    for ratio in result["ratios"].values():
        assert ratio > 0
    for pair, figures in result["agreement"].items():
        assert 0.0 <= figures["exact"] <= figures["balanced"] <= 1.0, pair
    assert result["agreement"]["sweep_vs_naive_all"]["states"] == 25

    (row,) = report["scaling"]
    assert row["states"] == 16 and row["states_per_s"] > 0


def test_agreement_fractions(bench):
    import numpy as np

    a = np.array([0, 0, 2, 5])
    b = np.array([0, 2, 5, 5])
    figures = bench.agreement(a, b)
    assert figures == {"states": 4, "balanced": 0.75, "exact": 0.5}


def test_help_runs(bench, capsys):
    with pytest.raises(SystemExit) as exit_info:
        bench.main(["--help"])
    assert exit_info.value.code == 0
    assert "--scaling" in capsys.readouterr().out
