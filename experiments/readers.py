"""What reading a big result file costs: wall time and peak memory of each reader.

Each case runs in a fresh Python process, which reports its own peak resident memory
(``ru_maxrss``) after its imports and after the reading, so that the figure is what the
reading adds above a process that has imported numpy, vhip_jax (and xarray where the case
needs it). The CLI cases run ``vhip-roa`` as a child process and count its whole peak.
Default file: the 4001^2 boundary-adaptive Fig 6 of ``configs/fig6_fine.toml``, swept into
``--file`` first when it does not exist.

    python -m experiments readers [--file /tmp/vhip_fig6_fine.h5] [--cases info fig6 ...]
"""

import argparse
import datetime
import json
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

#: Python run in a child process: imports, then one reading; prints JSON figures.
_CHILD = r"""
import json, resource, sys, time
import numpy as np
import vhip_jax
{imports}
path = sys.argv[1]
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
start = time.perf_counter()
{body}
seconds = time.perf_counter() - start
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({{"seconds": seconds, "above_imports_mib": (after - before) / 1024,
                   "peak_mib": after / 1024}}))
"""

#: Library cases: (imports, body) of the child.
LIBRARY_CASES = {
    "open_result": (
        "import xarray",
        "data = vhip_jax.open_result(path)",
    ),
    "open_result+outcome": (
        "import xarray",
        "data = vhip_jax.open_result(path)\n"
        "values = np.asarray(data.outcome.sel(controller='orbital_energy'))",
    ),
    "outcome_names": (
        "import xarray",
        "data = vhip_jax.open_result(path)\n"
        "names = vhip_jax.outcome_names(data.outcome.sel(controller='orbital_energy'))\n"
        "balanced = int((names == 'BALANCED').sum())",
    ),
    "notebook_recipe": (  # the README's notebook lines, on the whole file
        "import xarray, matplotlib\nmatplotlib.use('Agg')",
        "data = vhip_jax.open_result(path)\n"
        "first = str(data.controller.values[0])\n"
        "data['balanced'].sel(controller=first).isel(z0=0, zd0=0).plot(x='x0')\n"
        "vhip_jax.outcome_names(data.outcome)\n"
        "vhip_jax.plot_outcomes(data.outcome.sel(controller=first).isel(z0=0, zd0=0))",
    ),
    "read_result_file+outcome": (
        "",
        "result = vhip_jax.read_result_file(path)\n"
        "values = result.controller('orbital_energy')['outcome']",
    ),
}

#: CLI cases: the arguments of ``vhip-roa`` after the file.
CLI_CASES = {
    "info": ["info", "{path}"],
    "compare": ["compare", "{path}", "--json"],
    "fig6": ["plot", "{path}", "--figure", "fig6", "-o", "{out}/fig6.png"],
    "slice": ["plot", "{path}", "--figure", "slice", "-o", "{out}/slice.png"],
}


def library_case(name: str, path: Path) -> dict:
    imports, body = LIBRARY_CASES[name]
    code = _CHILD.format(imports=imports, body=body)
    run = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True)
    if run.returncode:
        return {"error": run.stderr.strip().splitlines()[-1]}
    return json.loads(run.stdout.strip().splitlines()[-1])


#: A CLI command run in a child process, which reports its own wall time (imports
#: included) and peak memory on its last line of stderr.
_CLI_CHILD = r"""
import json, resource, sys, time
start = time.perf_counter()
from vhip_jax.cli import main
code = main(sys.argv[1:])
print(json.dumps({"code": code, "seconds": time.perf_counter() - start,
                  "peak_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}),
      file=sys.stderr)
"""


def cli_case(name: str, path: Path, out: Path) -> dict:
    arguments = [a.format(path=path, out=out) for a in CLI_CASES[name]]
    run = subprocess.run(
        [sys.executable, "-c", _CLI_CHILD, *arguments], capture_output=True, text=True
    )
    lines = run.stderr.strip().splitlines()
    figures = json.loads(lines[-1]) if lines and lines[-1].startswith("{") else None
    if run.returncode or figures is None or figures["code"]:
        return {"error": (lines or ["no output"])[-1 if figures is None else -2]}
    return figures


def main(argv=None, prog=None) -> int:
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument("--file", type=Path, default=Path("/tmp/vhip_fig6_fine.h5"))
    parser.add_argument(
        "--config", default="configs/fig6_fine.toml", help="swept if --file is missing"
    )
    every = [*LIBRARY_CASES, *CLI_CASES]
    parser.add_argument(
        "--cases",
        nargs="+",
        choices=every,
        default=every,
        metavar="CASE",
        help=f"cases to run (default all: {', '.join(every)})",
    )
    args = parser.parse_args(argv)
    now = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    print(f"# python -m experiments readers, {now}")
    print(f"# machine: {platform.platform()}, python {platform.python_version()}")
    if not args.file.exists():
        print(f"# sweeping {args.config} into {args.file} first", flush=True)
        subprocess.run(
            [sys.executable, "-m", "vhip_jax", "sweep", args.config, "-o", str(args.file), "-q"],
            check=True,
        )
    print(f"# file: {args.file} ({args.file.stat().st_size / 2**20:,.1f} MiB)")
    print(f"{'case':<26} {'wall [s]':>9} {'peak [MiB]':>11} {'above imports [MiB]':>20}")
    with tempfile.TemporaryDirectory() as out:
        for name in args.cases:
            if name in CLI_CASES:
                figures = cli_case(name, args.file, Path(out))
            else:
                figures = library_case(name, args.file)
            if "error" in figures:
                print(f"{name:<26} failed: {figures['error']}")
                continue
            above = figures.get("above_imports_mib")
            above_text = f"{above:>20,.0f}" if above is not None else f"{'':>20}"
            print(
                f"{name:<26} {figures['seconds']:>9.1f} {figures['peak_mib']:>11,.0f}{above_text}",
                flush=True,
            )
    return 0
