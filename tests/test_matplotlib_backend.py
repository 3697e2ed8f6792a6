"""Importing the figures and the workflows leaves matplotlib's backend as the user set it and
imports no pyplot; only the command line selects a backend (Agg), and building its parser
imports no matplotlib."""

import json
import os
import subprocess
import sys

import pytest

#: Imports every module of the plotting and workflows packages after matplotlib, and
#: prints the backend entry of rcParams before and after (read without resolving it).
IMPORT_EVERYTHING = """
import importlib, json, pkgutil, sys
import matplotlib
from matplotlib import rcsetup

def backend():
    value = dict.__getitem__(matplotlib.rcParams, "backend")
    return "<auto>" if value is rcsetup._auto_backend_sentinel else value

before = backend()
import vhip_jax.plotting, vhip_jax.workflows
for package in (vhip_jax.plotting, vhip_jax.workflows):
    for module in pkgutil.iter_modules(package.__path__, package.__name__ + "."):
        importlib.import_module(module.name)
pyplot = "matplotlib.pyplot" in sys.modules
print(json.dumps({"before": before, "after": backend(), "pyplot": pyplot,
                  "chosen": matplotlib.get_backend()}))
"""


def run_python(code: str, **environment) -> str:
    """Run ``code`` in a fresh interpreter with ``environment`` (None: unset); its stdout."""
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    env.update({k: v for k, v in environment.items() if v is not None})
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_importing_the_figures_chooses_no_backend():
    seen = json.loads(run_python(IMPORT_EVERYTHING))
    assert seen["before"] == seen["after"] == "<auto>"  # still matplotlib's to resolve
    assert not seen["pyplot"]  # figures are matplotlib.figure.Figure, made without pyplot


@pytest.mark.parametrize("backend", ["svg", "pdf"])
def test_importing_the_figures_keeps_the_users_backend(backend):
    seen = json.loads(run_python(IMPORT_EVERYTHING, MPLBACKEND=backend))
    assert seen["chosen"] == backend


def test_the_command_line_selects_agg_without_importing_matplotlib():
    code = (
        "import os, sys\n"
        "from vhip_jax import cli\n"
        "cli.build_parser()\n"
        "assert 'matplotlib' not in sys.modules, 'building the parser imported matplotlib'\n"
        "cli.draw_into_files()\n"
        "import matplotlib\n"
        "print(matplotlib.get_backend())\n"
    )
    assert run_python(code, MPLBACKEND="svg").strip().lower() == "agg"
