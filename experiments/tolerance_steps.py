"""Choosing solver and tolerances by measured step counts.

For each method and tolerance pair, sweeps a Fig 6 style slice (orbital energy and clipped
controllers), and prints states/s (warm), mean steps per undecided state and the number of
states whose simulated balance disagrees with the closed forms (25) and (7).

    python experiments/tolerance_steps.py [--size 101] [--methods tsit5,dopri5]
"""

import argparse
import tempfile
import time
from pathlib import Path

from vhip_jax import compare_result, parse_config, read_result_file, run_sweep

CONFIG = """
[model]
g = 9.8
z_final = 1.0
[controllers]
names = ["orbital_energy", "clipped"]
[grid]
x0  = {{ start = -0.5, stop = 0.5, num = {size} }}
z0  = {{ value = 1.0 }}
xd0 = {{ start = -1.5, stop = 1.5, num = {size} }}
zd0 = {{ value = 0.0 }}
[solver]
method = "{method}"
rtol = {rtol}
atol = {atol}
"""

TOLERANCES = ((1e-8, 1e-10), (1e-7, 1e-9), (1e-6, 1e-8), (1e-5, 1e-7))


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=101, help="points per axis (101)")
    parser.add_argument("--methods", default="tsit5,dopri5", help="comma-separated solvers")
    args = parser.parse_args(argv)
    out = Path(tempfile.mkdtemp()) / "tolerance.h5"
    print(f"{'method':>7} {'rtol':>6} {'states/s':>9}  per controller: mean steps, disagreements")
    for method in args.methods.split(","):
        for rtol, atol in TOLERANCES:
            config = parse_config(
                CONFIG.format(size=args.size, method=method, rtol=rtol, atol=atol)
            )
            run_sweep(config, out, force=True, progress=False)  # compile
            started = time.perf_counter()
            run_sweep(config, out, force=True, progress=False)
            seconds = time.perf_counter() - started
            result = read_result_file(out)
            report = compare_result(result)
            cells = []
            for name, entry in report["controllers"].items():
                steps = result.controllers[name]["num_steps"]
                cells.append(
                    f"{name} {steps[steps > 0].mean():.0f} steps, {entry['disagreements']} disagree"
                )
            rate = len(config.controllers) * config.grid.size / seconds
            print(f"{method:>7} {rtol:6.0e} {rate:9.0f}  " + "; ".join(cells), flush=True)


if __name__ == "__main__":
    main()
