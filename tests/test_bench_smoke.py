"""The benchmarks' entry point, ``python -m experiments NAME``: it lists every benchmark,
each one parses its options, and the throughput benchmark runs on a tiny problem."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import vhip_jax
from helpers import LANES
from experiments import commands, throughput
from vhip_jax.solve.settings import FLOAT32_TOLERANCES

ROOT = Path(__file__).resolve().parents[1]


def test_help_lists_every_benchmark_and_what_it_measures():
    done = subprocess.run(
        [sys.executable, "-m", "experiments", "--help"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    )
    for name, benchmark in commands.BENCHMARKS.items():
        assert f"  {name}  " in done.stdout, name
        assert benchmark.measures.split()[0] in done.stdout


@pytest.mark.parametrize("name", commands.BENCHMARKS)
def test_each_benchmark_gives_its_options(name, capsys):
    with pytest.raises(SystemExit) as exit_info:
        commands.main([name, "--help"])
    assert exit_info.value.code == 0
    assert f"usage: python -m experiments {name}" in capsys.readouterr().out


def test_an_unknown_benchmark_is_refused_with_the_list(capsys):
    with pytest.raises(SystemExit):
        commands.main(["thruput"])
    assert "invalid choice: 'thruput'" in capsys.readouterr().err


def test_the_commands_the_docs_name_exist():
    texts = [ROOT / "README.md", ROOT / "results" / "bench" / "README.md"]
    texts += sorted((ROOT / "docs").glob("*.md"))
    named = set()
    for path in texts:
        for line in path.read_text().splitlines():
            named.update(part.split()[0] for part in line.split("python -m experiments ")[1:])
    named = {word.strip("`(),.;") for word in named} - {"NAME", "--help"}
    assert named and named <= set(commands.BENCHMARKS), named - set(commands.BENCHMARKS)


def check_rate(method):
    assert method["states"] > 0
    assert method["run_s"] > 0
    assert math.isfinite(method["states_per_s"]) and method["states_per_s"] > 0
    assert sum(method["outcome"].values()) == method["states"]


def test_throughput_on_a_tiny_problem(tmp_path, capsys):
    out = tmp_path / "bench.json"
    options = ["--problems", "fig6", "--controllers", "clipped", "--fig6-size", "5"]
    options += ["--scipy-states", "8", "--chunk-size", "32", "--lanes-per-device", str(LANES)]
    options += ["--scaling", "--scaling-sizes"]
    options += ["16", "--json", str(out)]
    assert commands.main(["throughput", *options]) == 0
    printed = capsys.readouterr().out
    assert "states/s" in printed and "sweep/scipy" in printed and "sweep/naive" in printed
    assert "4 numba peer" in printed and "sweep (best)/numba" in printed
    report = json.loads(out.read_text())
    assert report["header"]["cpu_count"] >= 1 and report["header"]["versions"]["jax"]

    (result,) = report["results"]
    assert result["states"] == 25
    # The sweep ran with the sizes given.
    assert result["sweep_sizes"] == {"chunk_size": 32, "lanes_per_device": LANES}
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
    # The peer solves the same problem with the same stopping rule.
    assert result["agreement"]["sweep_vs_numba_all"]["balanced"] == 1.0

    (row,) = report["scaling"]
    assert row["states"] == 16 and row["states_per_s"] > 0


def test_agreement_fractions():
    a = np.array([0, 0, 2, 5])
    b = np.array([0, 2, 5, 5])
    figures = throughput.agreement(a, b)
    assert figures == {"states": 4, "balanced": 0.75, "exact": 0.5}


@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_the_sweep_configs_it_writes_are_valid(precision):
    argv = ["--chunk-size", "32", "--lanes-per-device", "16", "--precision", precision]
    args = throughput.parse_args(argv)
    # Tolerances default to the config's for the precision, as the help says.
    defaults = vhip_jax.SolverSettings()
    expected = FLOAT32_TOLERANCES if precision == "float32" else (defaults.rtol, defaults.atol)
    assert (args.rtol, args.atol) == expected
    axes = throughput.builders.fig6_axes(3)
    config = vhip_jax.parse_config(throughput.config_text(axes, "clipped", args))
    assert (config.chunk_size, config.lanes_per_device) == (32, 16)
    assert config.settings.precision == precision
    assert (config.settings.rtol, config.settings.atol) == expected
    assert [reference.path for reference in config.controllers] == ["clipped"]
    assert config.grid.shape == (3, 1, 3, 1)
    # An explicit tolerance wins over the precision's default.
    assert throughput.parse_args([*argv, "--rtol", "1e-7"]).rtol == 1e-7
