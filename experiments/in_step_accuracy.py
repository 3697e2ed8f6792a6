"""Accuracy of the in-step extrema against the exact cubic path, by number of samples.

Under the orbital energy controller with pulling allowed every state follows its cubic (18)
to the foot, so the exact extrema of ``u``, the leg force and the height are known without
integrating (:func:`vhip_jax.closed_forms.cubic_height.extrema_along_cubic`). For random
states of the
region studied in the limits work (g = 9.81, zf = 0.95) this prints the largest relative
error of each extremum (``min_u`` relative to ``|u| + g / zf``) for each number of in-step
samples.

    python -m experiments in-step-accuracy [--samples 0 3 5 3v] [--states 600]

A variant ``N`` is ``in_step_samples = N`` with the samples alone, ``Nv`` the same with the
parabolas' vertices (``in_step_vertex``, the default's ``3v``).
"""

import argparse

import jax
import numpy as np

import vhip_jax
from experiments.builders import in_step_variant
from vhip_jax.closed_forms.cubic_height import extrema_along_cubic

G, Z_FINAL = 9.81, 0.95  # [m/s^2, m]
FIELDS = ("min_u", "max_leg_force", "min_leg_force", "max_z", "max_leg_length")


def main(argv=None, prog=None) -> int:
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument(
        "--samples",
        nargs="+",
        default=["0", "3", "5", "3v"],
        help="variants: N samples alone, Nv with the vertices",
    )
    parser.add_argument("--states", type=int, default=600, help="random states (600)")
    parser.add_argument("--path-samples", type=int, default=20001, help="points on each cubic")
    args = parser.parse_args(argv)
    with jax.enable_x64(True):  # the errors are of float64 fields
        report(args)
    return 0


def report(args) -> None:
    """Print the largest error of each field for each variant of ``args.samples``."""
    rng = np.random.default_rng(1)
    n = args.states
    states = np.stack(
        [
            rng.uniform(-0.45, -0.1, n),
            rng.uniform(0.8, 1.1, n),
            rng.uniform(0.2, 2.0, n),
            rng.uniform(-0.2, 0.2, n),
        ],
        axis=1,
    )
    exact = None
    for samples in args.samples:
        settings = in_step_variant(vhip_jax.SolverSettings(), samples)
        result = vhip_jax.simulate_states(
            states, G, Z_FINAL, controller="orbital_energy", allow_pulling=True, settings=settings
        )
        balanced = result["outcome"] == vhip_jax.Outcome.BALANCED
        if exact is None:
            kept = balanced
            exact = extrema_along_cubic(states[kept], G, Z_FINAL, args.path_samples)
        errors = []
        for name in FIELDS:
            scale = np.abs(exact["min_u"]) + G / Z_FINAL if name == "min_u" else np.abs(exact[name])
            error = np.abs(result[name][kept] - exact[name]) / scale
            errors.append(f"{name} {error.max():.2e}")
        print(
            f"in-step variant {samples}: {kept.sum()} states, largest error: " + ", ".join(errors)
        )
