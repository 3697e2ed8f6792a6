"""How long the first sweep of a config takes, cold and warm, against the import time.

Each figure is the wall time of a new process, the median of ``--repeats`` runs:

- ``import vhip_jax``: the package alone (it loads JAX lazily);
- ``import compute stack``: ``import vhip_jax.solve.dispatch``, which loads JAX, diffrax and
  the solver: what any sweep must import;
- ``cold sweep``: ``vhip-roa sweep CONFIG`` with a new, empty HOME, so no compile cache of
  any kind (the CLI keeps its XLA cache under ``~/.cache/vhip_jax``);
- ``warm sweep``: the same command again with that HOME, its compile cache now filled.

With ``--paper`` the command is ``vhip-roa paper -o DIR`` (every figure and claim of the
paper and the pages beyond it) instead of the sweep: its cold run compiles every lane
program the paper needs.

Usage::

    python -m experiments first-sweep [--config configs/fig6.toml] [--paper] [--repeats 3]
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


#: ``vhip-roa`` itself, run by this interpreter.
CLI = "import sys; from vhip_jax.cli import main; sys.exit(main(sys.argv[1:]))"


def timed(command: list[str], home: Path) -> float:
    """Wall time [s] of ``command`` in a new process with ``HOME=home``."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("JAX_", "VHIP_JAX_"))}
    env["HOME"] = str(home)
    started = time.perf_counter()
    subprocess.run(command, env=env, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - started


def main(argv=None, prog=None) -> int:
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="configs/fig6.toml", help="sweep config")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each (median kept)")
    parser.add_argument(
        "--paper", action="store_true", help="time 'vhip-roa paper' instead of the sweep"
    )
    args = parser.parse_args(argv)
    word = "paper" if args.paper else "sweep"
    figures = {
        "import vhip_jax": [],
        "import compute stack": [],
        f"cold {word}": [],
        f"warm {word}": [],
    }
    with tempfile.TemporaryDirectory(prefix="vhip_first_sweep_") as tmp:
        for k in range(args.repeats):
            home = Path(tmp) / f"home{k}"
            home.mkdir()
            out = str(Path(tmp) / f"out{k}.h5")
            sweep = [sys.executable, "-c", CLI, "sweep", args.config, "-o", out]
            sweep += ["--force", "--quiet"]
            if args.paper:
                sweep = [sys.executable, "-c", CLI, "paper", "-o", str(Path(tmp) / f"paper{k}")]
                sweep += ["--quiet"]
            figures["import vhip_jax"].append(
                timed([sys.executable, "-c", "import vhip_jax"], home)
            )
            figures["import compute stack"].append(
                timed([sys.executable, "-c", "import vhip_jax.solve.dispatch"], home)
            )
            figures[f"cold {word}"].append(timed(sweep, home))
            figures[f"warm {word}"].append(timed(sweep, home))
    median = {name: statistics.median(values) for name, values in figures.items()}
    stack = median["import compute stack"]
    what = "vhip-roa paper" if args.paper else f"the first sweep of {args.config}"
    print(f"# {what}, median of {args.repeats} runs, new processes")
    for name, values in figures.items():
        runs = ", ".join(f"{v:.2f}" for v in values)
        print(
            f"{name:<22} {median[name]:6.2f} s  ({median[name] / stack:4.2f}x the stack)  [{runs}]"
        )

    return 0
