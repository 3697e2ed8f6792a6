"""Exact references of sampled control on the point foot, counted state by state.

1. At ``rate`` (20 kHz) without delay, the balanced sets of the orbital energy law (20) and
   the clipped one (22) against their closed forms (25) and (7), for ``|xd0 / x0| <= 25``:
   states ``x0 = +-0.05 .. +-0.5 m`` times ``a = xd0 / x0`` in ``[-25, 25]`` 1/s at
   ``z0 = zf = 1 m``, ``zd0 = 0``. Counted outside the 1 % band: the states whose closed-form
   answer changes when ``xd0`` is scaled by ``1 -/+ 0.01``.
2. The point-foot LIP (``u = g / z0``, constant: holding it changes nothing) on a Fig 6
   slice at 20 Hz, 200 Hz and 2 kHz against its continuous map, outcome by outcome, outside
   the 1 % band around its line (15), ``|a + sqrt(g / z0)| <= 0.01 sqrt(g / z0)``.

It prints the counts and writes them to a record::

    python -m experiments digital-checks [--rate 20000] [--x0-num 10] [--a-num 51] \
        [--size 41] [--record results/bench/digital_checks_DATE.txt]
"""

import argparse
import datetime
import json
import time
from pathlib import Path

import numpy as np

from experiments import builders

BAND = 0.01
LAWS = {"orbital_energy": "orbital_energy_25", "clipped": "necessary_7"}
LIP_RATES = (20.0, 200.0, 2000.0)


def simulate(states, law: str, rate=None) -> np.ndarray:
    """The outcomes of ``states`` under ``law`` at ``rate`` [Hz] (None: continuous)."""
    from vhip_jax.solve.dispatch import simulate_states
    from vhip_jax.solve.settings import SolverSettings

    settings = SolverSettings(control_rate=rate)
    out = simulate_states(states, builders.G, builders.Z_FINAL, controller=law, settings=settings)
    return out["outcome"]


def region(form: str, states) -> np.ndarray:
    """The closed form ``form``'s mask on ``states``."""
    from vhip_jax.closed_forms import get_closed_form

    x0, z0, xd0, zd0 = states.T
    values = get_closed_form(form).evaluate(x0, z0, xd0, zd0, builders.G, builders.Z_FINAL)
    return np.asarray(values).astype(bool)


def outside_band(answer, states) -> np.ndarray:
    """The states whose ``answer(states)`` is the same with ``xd0`` scaled by ``1 -/+ BAND``."""
    base = answer(states)
    kept = np.ones(len(states), bool)
    for scale in (1 - BAND, 1 + BAND):
        scaled = states.copy()
        scaled[:, 2] *= scale
        kept &= answer(scaled) == base
    return kept


def ratio_states(x0_num: int, a_num: int, a_max: float = 25.0) -> np.ndarray:
    """``(x0, zf, a x0, 0)`` for ``x0 = +-0.05 .. +-0.5`` [m], ``a`` in ``[-a_max, a_max]``."""
    side = np.linspace(0.05, 0.5, x0_num)
    x0 = np.concatenate([-side[::-1], side])
    x, a = np.meshgrid(x0, np.linspace(-a_max, a_max, a_num), indexing="ij")
    x, a = x.ravel(), a.ravel()
    return np.stack([x, np.full(x.size, builders.Z_FINAL), a * x, 0 * x], 1)


def closed_form_lines(rate: float, x0_num: int, a_num: int) -> list[str]:
    from vhip_jax.core.outcomes import Outcome

    states = ratio_states(x0_num, a_num)
    lines = [
        f"1. at {rate:g} Hz, delay 0, |xd0/x0| <= 25: {len(states)} states "
        f"({2 * x0_num} x0 times {a_num} ratios), z0 = zf = 1 m, zd0 = 0, g = 9.8"
    ]
    for law, form in LAWS.items():
        started = time.perf_counter()
        balanced = simulate(states, law, rate) == Outcome.BALANCED
        seconds = time.perf_counter() - started
        inside = region(form, states)
        kept = outside_band(lambda s: region(form, s), states)
        lost = int((inside & ~balanced & kept).sum())
        added = int((~inside & balanced & kept).sum())
        lines.append(
            f"   {law} vs {form}: {int(kept.sum())} states outside the band "
            f"({int((inside & kept).sum())} in the closed form, "
            f"{int((balanced & kept).sum())} balanced): {lost} of the closed form lost, "
            f"{added} balanced outside it; in the band {int((~kept).sum())} "
            f"({int((inside & ~kept & ~balanced).sum())} of its closed-form states lost) "
            f"[{seconds:.0f} s]"
        )
        print(lines[-1], flush=True)
    return lines


def lip_lines(size: int) -> list[str]:
    axes = builders.fig6_axes(size)
    states = builders.states_of(axes)
    w = np.sqrt(builders.G / states[:, 1])
    a = states[:, 2] / np.where(states[:, 0] == 0, np.nan, states[:, 0])
    kept = ~(np.abs(a + w) <= BAND * w)
    continuous = simulate(states, "lip")
    lines = [
        f"2. the point-foot LIP on the Fig 6 slice, {size} x {size}: {int(kept.sum())} states "
        f"outside the 1 % band around (15) ({int((~kept).sum())} in it)"
    ]
    for rate in LIP_RATES:
        started = time.perf_counter()
        sampled = simulate(states, "lip", rate)
        differ = sampled != continuous
        lines.append(
            f"   {rate:g} Hz, delay 0: {int((differ & kept).sum())} outcomes differ from the "
            f"continuous map outside the band, {int((differ & ~kept).sum())} in it "
            f"[{time.perf_counter() - started:.0f} s]"
        )
        print(lines[-1], flush=True)
    return lines


def main(argv=None, prog=None) -> int:
    today = datetime.date.today().isoformat()
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n")[0])
    parser.add_argument("--rate", type=float, default=20000.0, help="[Hz] (20000)")
    parser.add_argument("--x0-num", type=int, default=10, help="x0 values a side (10)")
    parser.add_argument("--a-num", type=int, default=51, help="ratios xd0/x0 (51)")
    parser.add_argument("--size", type=int, default=41, help="the LIP's slice (41 x 41)")
    parser.add_argument(
        "--record", type=Path, default=Path(f"results/bench/digital_checks_{today}.txt")
    )
    args = parser.parse_args(argv)
    header = json.dumps(builders.machine_header())
    print(header, flush=True)
    started = time.perf_counter()
    lines = closed_form_lines(args.rate, args.x0_num, args.a_num) + lip_lines(args.size)
    lines.append(f"total {time.perf_counter() - started:.0f} s (compiles included)")
    command = f"# python -m experiments digital-checks {' '.join(argv or [])}".rstrip()
    args.record.parent.mkdir(parents=True, exist_ok=True)
    args.record.write_text("\n".join([command, header, *lines]) + "\n")
    print(lines[-1])
    print(f"wrote {args.record}")
    return 0
