"""How much of each law's continuous region sampled control keeps, against the rate.

On a Fig 6 slice (``z0 = zf = 1 m``, ``zd0 = 0``, ``x0`` in ``[-0.5, 0.5]`` m, ``xd0`` in
``[-1.5, 1.5]`` m/s, ``size x size`` states), each law is swept at every rate [Hz] and
delay [samples] of the run, and the share of its continuous reference that it balances is
counted:

- ``orbital_energy`` against (25), ``clipped`` against (7), on the point foot;
- ``lip_capture`` against its capture band, on a foot of ``+-foot`` m;
- ``dcm_height`` on the same foot against its own continuous map (it has no closed form).

It writes the figure (one panel per law, a line per delay), the rows as JSON beside it and
a record with the table and, for ``orbital_energy`` without delay, the paper's critical
velocity at ``x0 = -0.4 m`` against the rate (:mod:`experiments.digital_critical`) and the
lowest rate of the run from which it stays within 1 % of the continuous one::

    python -m experiments digital-share [--size 41] [--top-size 41] [--rates ...] \
        [--delays 0 1 2] [--record results/bench/digital_share_DATE.txt]

A sampled sweep costs about ``rate x`` (balanced duration, ~4 s) samples a balanced state:
``--top-size`` sweeps the rates of 10 kHz and up on a coarser slice, against a continuous
reference on that slice.
"""

import argparse
import datetime
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from experiments import builders
from experiments.digital_critical import critical_velocity, lowest_rate_within

RATES = (20, 50, 100, 200, 500, 1000, 2000, 5000, 10000, 20000)
#: Rates [Hz] of the critical-velocity scan (denser where it settles).
CRITICAL_RATES = (20, 30, 50, 70, 100, 150, 200, 300, 500, 700, 1000, 2000, 5000, 20000)
TOP_RATE = 10_000  # [Hz] from here on the slice is --top-size
#: Each family: the laws, the [model] keys beyond g and zf (the foot: filled in by main).
FAMILIES = {"point": ("orbital_energy", "clipped"), "foot": ("lip_capture", "dcm_height")}
REFERENCE_WORDS = {
    "orbital_energy": "(25)",
    "clipped": "(7)",
    "lip_capture": "the capture band",
    "dcm_height": "its continuous map",
}


def sweep(laws, axes: dict, model: dict, rate, delay: int, path: Path, t_max: float):
    """Sweep ``laws`` over ``axes`` at ``rate`` [Hz] (None: continuous) and ``delay``
    [samples] to ``t_max`` [s]; the result and its wall time [s]."""
    from vhip_jax import parse_config, read_result_file, run_sweep

    text = builders.sweep_text(axes, laws, model=model, solver={"t_max": t_max})
    if rate is not None:
        timing = f"rate = {rate!r}\n" + (f"delay = {delay}\n" if delay else "")
        text = text.replace("[grid]", timing + "\n[grid]", 1)
    seconds, _ = builders.timed(run_sweep, parse_config(text), path, force=True, progress=False)
    return read_result_file(path), seconds


def reference_masks(result) -> dict:
    """Each law's reference set of a continuous sweep: its closed-form region, else its
    balanced states."""
    masks = {}
    for name, data in result.controllers.items():
        pairing = result.paired_closed_form(name)
        if pairing is not None and pairing[0].kind == "region":
            masks[name] = pairing[1].astype(bool)
        else:
            masks[name] = data["balanced"].astype(bool)
    return masks


def run_family(family: str, model: dict, sizes: dict, rates, delays, folder: Path, t_max):
    """Rows ``(law, reference, delay, rate, share, kept, of, seconds)`` of one family."""
    laws = FAMILIES[family]
    references = {}
    for size in set(sizes.values()):
        axes = builders.fig6_axes(size)
        result, seconds = sweep(laws, axes, model, None, 0, folder / "continuous.h5", t_max)
        references[size] = reference_masks(result)
        print(f"[{family}] continuous {size} x {size}: {seconds:.1f} s", flush=True)
    rows = []
    for delay in delays:
        for rate in rates:
            size = sizes[rate]
            result, seconds = sweep(
                laws, builders.fig6_axes(size), model, float(rate), delay, folder / "s.h5", t_max
            )
            for law in laws:
                reference = references[size][law]
                data = result.controller(law)
                kept = int((data["balanced"].astype(bool) & reference).sum())
                timeout = [c for c, name in data.outcome_names.items() if name == "TIMEOUT"]
                undecided = int((np.isin(data["outcome"], timeout) & reference).sum())
                row = {
                    "law": law,
                    "reference": REFERENCE_WORDS[law],
                    "delay": delay,
                    "rate": rate,
                    "share": kept / max(int(reference.sum()), 1),
                    "kept": kept,
                    "of": int(reference.sum()),
                    "undecided": undecided,
                    "size": size,
                    "seconds": seconds,
                }
                rows.append(row)
            shares = ", ".join(f"{r['law']} {100 * r['share']:.1f} %" for r in rows[-len(laws) :])
            print(f"[{family}] {rate} Hz delay {delay}: {shares} ({seconds:.1f} s)", flush=True)
    return rows


def table(rows) -> list[str]:
    """The rows as a table: one line per law and delay, a column per rate [%]."""
    rates = sorted({r["rate"] for r in rows})
    lines = ["law | reference | delay | " + " | ".join(f"{r:g} Hz" for r in rates)]
    for law in dict.fromkeys(r["law"] for r in rows):
        for delay in sorted({r["delay"] for r in rows}):
            mine = {r["rate"]: r for r in rows if r["law"] == law and r["delay"] == delay}
            cells = [f"{100 * mine[r]['share']:.1f}" if r in mine else "-" for r in rates]
            lines.append(f"{law} | {REFERENCE_WORDS[law]} | {delay} | " + " | ".join(cells))
    return lines


def undecided_line(rows, t_max: float) -> str:
    """Where states of the reference were still undecided at ``t_max`` (not kept)."""
    cells = [
        f"{r['law']} delay {r['delay']} at {r['rate']:g} Hz: {r['undecided']} of {r['of']}"
        for r in rows
        if r.get("undecided")
    ]
    return f"undecided at t_max = {t_max:g} s (not kept), of the reference: " + (
        "; ".join(cells) or "none"
    )


def critical_lines(rates, t_max: float) -> list[str]:
    """The critical velocity of ``orbital_energy`` at every rate, delay 0, and the lowest
    rate from which it stays within 1 % of the continuous one."""
    started = time.perf_counter()
    continuous = critical_velocity(None, t_max=t_max)
    values = []
    lines = [
        "critical velocity xd0* at x0 = -0.4 m, z0 = zf, zd0 = 0, orbital_energy, delay 0",
        f"continuous: {continuous:.6f} m/s (multisection on simulated outcomes); sampled: "
        "in 0.9 .. 1.1 times it (NaN: no boundary there)",
    ]
    for rate in rates:
        # Near the continuous one: at low rates the ray's balanced states end below the
        # default bracket's fast end (a = xd0 / x0 = 5 is lost at 100 Hz).
        bracket = (0.9 * continuous, 1.1 * continuous)
        values.append(critical_velocity(float(rate), bracket=bracket, t_max=t_max))
        change = values[-1] / continuous - 1
        lines.append(f"{rate:g} Hz: {values[-1]:.6f} m/s ({100 * change:+.3f} %)")
        print(lines[-1], flush=True)
    lowest = lowest_rate_within(list(rates), values, continuous)
    lines.append(
        f"lowest rate of the scan from which xd0* stays within 1 % of the continuous: "
        f"{lowest if lowest is None else f'{lowest:g} Hz'} "
        f"({time.perf_counter() - started:.0f} s)"
    )
    return lines


def main(argv=None, prog=None) -> int:
    from vhip_jax.plotting.digital_share import share_figure
    from vhip_jax.plotting.style import save_figure

    today = datetime.date.today().isoformat()
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n")[0])
    parser.add_argument("--size", type=int, default=41, help="points per axis (default 41)")
    parser.add_argument(
        "--top-size", type=int, help=f"points per axis from {TOP_RATE} Hz (default --size)"
    )
    parser.add_argument("--rates", type=float, nargs="+", default=list(RATES), help="[Hz]")
    parser.add_argument("--delays", type=int, nargs="+", default=[0, 1, 2], help="[samples]")
    parser.add_argument("--foot", type=float, default=0.1, help="heel = toe [m] (0.1)")
    parser.add_argument("--laws", nargs="+", choices=list(REFERENCE_WORDS), help="(all)")
    parser.add_argument(
        "--t-max",
        type=float,
        default=20.0,
        help="horizon [s] (20: a balanced state settles in ~5 s; a delayed law's undecided "
        "oscillation would run t_max x rate samples)",
    )
    parser.add_argument(
        "--rows-from",
        type=Path,
        nargs="+",
        default=[],
        help="rows of earlier runs (their JSON): a family whose laws they hold is not swept",
    )
    parser.add_argument(
        "--critical-from", type=Path, help="the critical-velocity lines of an earlier record"
    )
    parser.add_argument("--no-critical", action="store_true", help="skip the critical velocity")
    parser.add_argument(
        "--figure", type=Path, default=Path("results/digital/share_vs_rate.png"), help="PNG"
    )
    parser.add_argument(
        "--record", type=Path, default=Path(f"results/bench/digital_share_{today}.txt")
    )
    args = parser.parse_args(argv)
    rates = [int(r) if float(r).is_integer() else r for r in args.rates]
    sizes = {r: (args.top_size or args.size) if r >= TOP_RATE else args.size for r in rates}
    models = {"point": {}, "foot": {"foot": {"heel": args.foot, "toe": args.foot}}}
    header = json.dumps(builders.machine_header())
    print(header, flush=True)
    started = time.perf_counter()
    rows = [row for path in args.rows_from for row in json.loads(path.read_text())]
    done = {row["law"] for row in rows}
    with tempfile.TemporaryDirectory() as folder:
        for family, laws in FAMILIES.items():
            if args.laws and not set(laws) & set(args.laws) or set(laws) <= done:
                continue
            rows += run_family(
                family, models[family], sizes, rates, args.delays, Path(folder), args.t_max
            )
    if args.laws:
        rows = [r for r in rows if r["law"] in args.laws]
    sweeps = time.perf_counter() - started
    figure = share_figure(
        rows,
        title=f"Sampled control: the share of each law's continuous region kept "
        f"(Fig 6 slice, {args.size} x {args.size}; lip_capture, dcm_height on a "
        f"+-{args.foot:g} m foot)",
    )
    save_figure(figure, args.figure)
    args.figure.with_suffix(".json").write_text(json.dumps(rows, indent=1) + "\n")
    lines = [
        f"# python -m experiments digital-share {' '.join(argv or [])}".rstrip(),
        header,
        f"Fig 6 slice, z0 = zf = 1 m, zd0 = 0, g = 9.8: {args.size} x {args.size} states"
        + (f" ({args.top_size} x {args.top_size} from {TOP_RATE} Hz)" if args.top_size else "")
        + f"; lip_capture and dcm_height on a foot of +-{args.foot:g} m; t_max = "
        f"{args.t_max:g} s (a state undecided then is not kept)",
        "share [%] of the reference balanced by the sampled law",
        *table(rows),
        undecided_line(rows, args.t_max),
        f"sweeps: {sweeps:.0f} s (compiles included)",
        "",
    ]
    if args.critical_from:
        text = args.critical_from.read_text().splitlines()
        lines += text[next(k for k, line in enumerate(text) if line.startswith("critical")) :]
    elif not args.no_critical:
        lines += critical_lines(CRITICAL_RATES, args.t_max)
    args.record.parent.mkdir(parents=True, exist_ok=True)
    args.record.write_text("\n".join(lines) + "\n")
    print("\n".join(lines[2:]))
    print(f"wrote {args.figure}, {args.figure.with_suffix('.json')} and {args.record}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
