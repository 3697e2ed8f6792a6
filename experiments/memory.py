"""Bounded-memory benchmark: one large sweep through the real CLI, with its peak memory.

Runs ``vhip-roa sweep CONFIG -o OUT --force`` as a child process (progress bar included),
then prints the wall time, states per second, the child's peak resident memory and
``vhip-roa info``. Default: ``configs/bench_10M.toml`` (56^4 = 9.8 million states).

    python -m experiments memory [--config configs/bench_10M.toml] [--output /tmp/big.h5]
"""

import argparse
import datetime
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path


def main(argv=None, prog=None) -> int:
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="configs/bench_10M.toml", help="sweep config")
    parser.add_argument("--output", default="/tmp/vhip_bench_memory.h5", help="result file")
    args = parser.parse_args(argv)

    now = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    print(f"# python -m experiments memory, {now}")
    print(f"# machine: {platform.platform()}, python {platform.python_version()}")
    print(f"# config: {args.config}")
    command = [sys.executable, "-m", "vhip_jax", "sweep", args.config, "-o", args.output, "--force"]
    started = time.perf_counter()
    run = subprocess.run(command, stderr=subprocess.PIPE, text=True)
    seconds = time.perf_counter() - started
    peak_mib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    progress = [line for line in run.stderr.replace("\r", "\n").splitlines() if "state" in line]
    if progress:
        print("# progress bar, last update:", progress[-1].strip())
    if run.returncode:
        print(run.stderr[-2000:], file=sys.stderr)
        return run.returncode
    info = subprocess.run(
        [sys.executable, "-m", "vhip_jax", "info", args.output], capture_output=True, text=True
    )
    states = None
    for line in info.stdout.splitlines():
        if line.startswith("grid:"):
            states = int(line.split()[1])
    print(f"wall time: {seconds:.1f} s")
    if states:
        print(f"states: {states:,}, {states / seconds:,.0f} states/s (wall, compile included)")
    print(f"peak resident memory of the sweep process: {peak_mib:,.0f} MiB")
    print(f"result file: {Path(args.output).stat().st_size / 2**20:,.1f} MiB")
    print(info.stdout)
    return 0
