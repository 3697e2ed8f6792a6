"""Where the wall time of a refined sweep goes, by phase, warm.

The sweep of a config (``configs/fig6_fine.toml`` by default) is run twice in this process
with one XLA device per core, as ``vhip-roa sweep`` runs it: the first run pays the
compiles (or loads them), the second is timed by phase. Each phase is the wall time spent
in the functions named beside it (wrapped here, nothing else changes):

- ``closed forms``: the closed-form regions on the grid, computed and written
  (``RefinedStore.write_closed_forms``);
- ``lattice and painting``: the refinement's rounds chosen and its outcomes painted
  (``Refinement.__init__``, ``first_round``, ``next_round``, ``final_outcome``);
- ``integration``: waiting for the executor's chunks (the lane programs running, the
  lanes' tails, loading the programs);
- ``journal``: each finished chunk journaled (``journal_chunk``);
- ``rounds written``: each round's arrays into the file (``write_round``, ``write_audit``);
- ``finish``: the file's dense arrays and summaries (``finish_refined``, without the
  painting counted above);
- ``other``: the rest of ``run_sweep`` (the lock, the journal's creation and removal, the
  file's creation).

It prints each phase's seconds and share, the integrated states and their rate per
executor call (one per controller and round), and, for reference, the wall time of a warm
``vhip-roa sweep`` in a new process (its import and the executables' loading included)::

    python -m experiments sweep-phases [CONFIG ...] [--json PATH]
"""

import argparse
import collections
import contextlib
import functools
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from vhip_jax import parse_config, run_sweep
from vhip_jax.sweep import refined_store, refinement
from vhip_jax.sweep.local_executor import LocalExecutor

#: Phase of each wrapped function, by ``(owner, attribute)``.
PHASES = {
    (refined_store.RefinedStore, "write_closed_forms"): "closed forms",
    (refinement.Refinement, "__init__"): "lattice and painting",
    (refinement.Refinement, "first_round"): "lattice and painting",
    (refinement.Refinement, "next_round"): "lattice and painting",
    (refinement.Refinement, "final_outcome"): "lattice and painting",
    (refined_store.RefinedStore, "journal_chunk"): "journal",
    (refined_store.RefinedStore, "write_round"): "rounds written",
    (refined_store.RefinedStore, "write_audit"): "rounds written",
    (refined_store.RefinedStore, "finish_refined"): "finish",
}


class PhaseClock:
    """Seconds per phase; a phase entered inside another is charged to itself only."""

    def __init__(self):
        self.seconds = collections.Counter()
        self.stack = []
        self.rounds = []

    @contextlib.contextmanager
    def phase(self, name: str):
        start = time.perf_counter()
        self.stack.append([name, 0.0])
        try:
            yield
        finally:
            _, inner = self.stack.pop()
            spent = time.perf_counter() - start
            self.seconds[name] += spent - inner
            if self.stack:
                self.stack[-1][1] += spent

    def wrap(self, function, name: str):
        @functools.wraps(function)
        def timed(*args, **kwargs):
            with self.phase(name):
                return function(*args, **kwargs)

        return timed


def timed_executor_run(clock: PhaseClock, run):
    """``LocalExecutor.run`` whose waits for chunks are charged to ``integration``, with
    the states and seconds of each call (one per controller and round: the rounds of
    the controllers are pipelined, so a call's seconds are its waits) kept."""

    @functools.wraps(run)
    def wrapped(self, config_text, tasks):
        tasks = list(tasks)
        states = sum(len(chunk.indices) for _, chunk in tasks)
        with clock.phase("integration"):
            start = time.perf_counter()
            iterator = run(self, config_text, tasks)
        spent = time.perf_counter() - start

        def results():
            nonlocal spent
            while True:
                with clock.phase("integration"):
                    start = time.perf_counter()
                    try:
                        item = next(iterator)
                    except StopIteration:
                        spent += time.perf_counter() - start
                        clock.rounds.append({"states": states, "seconds": spent})
                        return
                    spent += time.perf_counter() - start
                yield item

        return results()

    return wrapped


def profile(config_path: Path, workdir: Path) -> dict:
    """The phases of the second of two sweeps of ``config_path`` in this process."""
    config = parse_config(config_path.read_text())
    output = workdir / "phases.h5"
    run_sweep(config, output, force=True, progress=False)  # compiles or loads the programs
    clock = PhaseClock()
    originals = {key: getattr(*key) for key in PHASES}
    original_run = LocalExecutor.run
    try:
        for (owner, attribute), name in PHASES.items():
            setattr(owner, attribute, clock.wrap(originals[(owner, attribute)], name))
        LocalExecutor.run = timed_executor_run(clock, original_run)
        with clock.phase("other"):
            start = time.perf_counter()
            run_sweep(config, output, force=True, progress=False)
            total = time.perf_counter() - start
    finally:
        for (owner, attribute), function in originals.items():
            setattr(owner, attribute, function)
        LocalExecutor.run = original_run
    size_mib = output.stat().st_size / 2**20
    cli = cli_wall(config_path, workdir / "cli.h5")
    return {
        "config": str(config_path),
        "states": config.grid.size * len(config.controllers),
        "refined": config.refine is not None,
        "wall_s": total,
        "phases_s": dict(clock.seconds),
        "rounds": clock.rounds,
        "file_mib": size_mib,
        "cli_warm_wall_s": cli,
    }


def cli_wall(config_path: Path, output: Path) -> float:
    """Wall time [s] of ``vhip-roa sweep CONFIG`` in a new process (warm caches)."""
    command = [sys.executable, "-m", "vhip_jax", "sweep", str(config_path), "-o", str(output)]
    command += ["-q", "--force"]
    subprocess.run(command, check=True, capture_output=True)  # the executables stored
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True)
    return time.perf_counter() - start


def print_profile(report: dict) -> None:
    total = report["wall_s"]
    print(
        f"{report['config']}: {report['states']:,} states (grid x laws), "
        f"{'refined' if report['refined'] else 'full grid'}, file {report['file_mib']:.0f} MiB"
    )
    print(f"  run_sweep, warm, in process: {total:.2f} s")
    for name, seconds in sorted(report["phases_s"].items(), key=lambda kv: -kv[1]):
        print(f"    {name:22s} {seconds:7.2f} s  {seconds / total:6.1%}")
    integrated = sum(r["states"] for r in report["rounds"])
    calls = len(report["rounds"])
    print(f"  integrated {integrated:,} states in {calls} calls (a controller's round each):")
    for number, row in enumerate(report["rounds"]):
        rate = row["states"] / row["seconds"] if row["seconds"] else float("nan")
        print(
            f"    call {number:2d}: {row['states']:9,} states {row['seconds']:6.2f} s waited "
            f"{rate:10,.0f} states/s"
        )
    print(f"  vhip-roa sweep, warm, new process: {report['cli_warm_wall_s']:.2f} s")


def main(argv=None, prog=None) -> int:
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "configs",
        nargs="*",
        type=Path,
        default=[Path("configs/fig6_fine.toml")],
        help="sweep configs to profile (default: configs/fig6_fine.toml)",
    )
    parser.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    args = parser.parse_args(argv)
    reports = []
    with tempfile.TemporaryDirectory() as folder:
        for config_path in args.configs:
            report = profile(config_path, Path(folder))
            print_profile(report)
            reports.append(report)
    if args.json:
        args.json.write_text(json.dumps(reports, indent=2))
    return 0
