"""Smoke test of the throughput benchmark script (experiments/bench_throughput.py) on a
tiny problem."""

import json
import math

import numpy as np
import pytest

import vhip_jax
from helpers import load_experiment
from vhip_jax.solve.settings import FLOAT32_TOLERANCES


@pytest.fixture(scope="module")
def bench():
    return load_experiment("bench_throughput")


def check_rate(method):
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
    assert "4 numba loop" in printed and "sweep (best)/numba" in printed
    assert json.loads(out.read_text()) == json.loads(json.dumps(report))
    assert report["header"]["cpu_count"] >= 1 and report["header"]["versions"]["jax"]

    (result,) = report["results"]
    assert result["states"] == 25
    # The sweep ran with the sizes given (lanes per device capped at the chunk size).
    assert result["sweep_sizes"] == {"chunk_size": 32, "lanes_per_device": 32}
    methods = result["methods"]
    for name in ("sweep", "scipy", "naive", "numba"):
        check_rate(methods[name])
    assert methods["scipy"]["states"] == 8
    assert methods["sweep"]["compile_s"] > 0 and methods["naive"]["compile_s"] > 0
    assert methods["sweep"]["memory"]["peak_rss_mib"] > 0
    for ratio in result["ratios"].values():
        assert ratio > 0
    for pair, figures in result["agreement"].items():
        assert 0.0 <= figures["exact"] <= figures["balanced"] <= 1.0, pair
    assert result["agreement"]["sweep_vs_naive_all"]["states"] == 25
    # The compiled loop solves the same problem with the same rules, step for step.
    assert result["agreement"]["sweep_vs_numba_all"] == {
        "states": 25,
        "balanced": 1.0,
        "exact": 1.0,
    }
    assert methods["numba"]["mean_steps"] == methods["sweep"]["mean_steps"]

    (row,) = report["scaling"]
    assert row["states"] == 16 and row["states_per_s"] > 0


def test_agreement_fractions(bench):
    a = np.array([0, 0, 2, 5])
    b = np.array([0, 2, 5, 5])
    figures = bench.agreement(a, b)
    assert figures == {"states": 4, "balanced": 0.75, "exact": 0.5}


def test_help_lists_the_sweep_options(bench, capsys):
    with pytest.raises(SystemExit) as exit_info:
        bench.main(["--help"])
    assert exit_info.value.code == 0
    text = capsys.readouterr().out
    for option in ("--scaling", "--chunk-size", "--lanes-per-device", "--precision", "--json"):
        assert option in text, option
    assert "--batch-size" not in text  # renamed lanes_per_device, as in the configs


@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_the_sweep_configs_it_writes_are_valid(bench, precision):
    argv = ["--chunk-size", "32", "--lanes-per-device", "16", "--precision", precision]
    args = bench.parse_args(argv)
    # Tolerances default to the config's for the precision, as the help says.
    defaults = vhip_jax.SolverSettings()
    expected = FLOAT32_TOLERANCES if precision == "float32" else (defaults.rtol, defaults.atol)
    assert (args.rtol, args.atol) == expected
    config = vhip_jax.parse_config(bench.config_text(bench.fig6_axes(3), "clipped", args))
    assert (config.chunk_size, config.lanes_per_device) == (32, 16)
    assert config.settings.precision == precision
    assert (config.settings.rtol, config.settings.atol) == expected
    assert [reference.path for reference in config.controllers] == ["clipped"]
    assert config.grid.shape == (3, 1, 3, 1)
    # An explicit tolerance wins over the precision's default.
    assert bench.parse_args([*argv, "--rtol", "1e-7"]).rtol == 1e-7
