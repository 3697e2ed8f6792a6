"""``vhip-roa report``: several sweeps side by side in one Markdown (and HTML) page."""

import html
from pathlib import Path

from vhip_jax.analysis.comparison import compare_result
from vhip_jax.errors import UsageError
from vhip_jax.plotting.roa_figures import plot_slice
from vhip_jax.sweep.config import load_config
from vhip_jax.sweep.grid import AXIS_NAMES
from vhip_jax.sweep.result_file import read_result_file
from vhip_jax.sweep.run import run_or_reuse

COLUMNS = (
    "controller",
    "closed form",
    "agreement",
    "IoU",
    "disagreeing",
    "max boundary dist",
    "median boundary dist",
    "time [s]",
    "states/s",
)


def _fmt(value, spec=".3g"):
    return "-" if value is None else format(value, spec)


def _result_path(source: Path, output_dir: Path, quiet: bool) -> Path:
    if source.suffix == ".toml":
        target = output_dir / "data" / f"{source.stem}.h5"
        target.parent.mkdir(parents=True, exist_ok=True)
        return run_or_reuse(load_config(source), target, progress=not quiet)
    if source.suffix in (".h5", ".hdf5"):
        if not source.exists():
            raise UsageError(f"{source} does not exist")
        return source
    raise UsageError(f"{source}: give TOML configs or .h5 result files")


def _slice_values(result) -> dict:
    """z0 and zd0 at z_final and 0 where the grid holds them, else at a grid value [m, m/s]."""
    wanted = {"z0": result.z_final, "zd0": 0.0}
    values = {}
    for name in ("z0", "zd0"):
        axis = result.grid.axes[name]
        inside = axis[0] <= wanted[name] <= axis[-1]
        values[name] = wanted[name] if inside else float(axis[len(axis) // 2])
    return values


def _rows(result, report) -> list[list[str]]:
    rows = []
    for name, entry in report["controllers"].items():
        seconds = result.controller(name).seconds
        rate = entry["states"] / seconds if seconds else None
        compared = "confusion" in entry
        cf = entry["closed_form"] or "none"
        if entry["closed_form"] and not compared:
            cf += " (a line)"
        distance = entry.get("boundary_distance", {})
        rows.append(
            [
                name,
                cf,
                _fmt(entry.get("agreement"), ".4%") if compared else "-",
                _fmt(entry.get("iou"), ".4f") if compared else "-",
                str(entry.get("disagreements", "-")),
                _fmt(distance.get("max")),
                _fmt(distance.get("median")),
                _fmt(seconds, ".1f"),
                _fmt(rate, ",.0f"),
            ]
        )
    return rows


def write_report(sources, output_dir, *, quiet: bool = False) -> Path:
    """Run (or reuse) each sweep and write ``index.md`` and ``index.html``; returns index.md."""
    output_dir = Path(output_dir)
    output_dir.mkdir(parents=True, exist_ok=True)
    sections = []
    for source in map(Path, sources):
        path = _result_path(source, output_dir, quiet)
        result = read_result_file(path)
        report = compare_result(result)
        figure = output_dir / f"{path.stem}.png"
        plot_slice(result, figure, fixed=_slice_values(result))
        grid = ", ".join(
            f"{n} {result.grid.axes[n][0]:g}"
            + (
                f"..{result.grid.axes[n][-1]:g} ({len(result.grid.axes[n])})"
                if len(result.grid.axes[n]) > 1
                else ""
            )
            for n in AXIS_NAMES
        )
        title = (
            f"{source.name}: g = {report['g']} m/s^2, z_final = {report['z_final']} m"
            f"{', pulling allowed' if report['allow_pulling'] else ''}"
        )
        sections.append((title, grid, _rows(result, report), figure.name, result.complete))
    md = [
        "# Sweep report",
        "",
        "Simulated regions of attraction against their closed forms. Agreement and IoU",
        "count grid states; boundary distance is |xd0 - xd0*| / |xd0*| along each",
        "disagreeing state's xd0 ray. Time is the compute time of the chunks (the first",
        "sweep of a process includes the JIT compile).",
        "",
    ]
    for title, grid, rows, figure, complete in sections:
        md += [
            f"## {title}",
            "",
            f"Grid: {grid}{'' if complete else ' (INCOMPLETE)'}",
            "",
            "| " + " | ".join(COLUMNS) + " |",
            "|" + "---|" * len(COLUMNS),
        ]
        md += ["| " + " | ".join(r) + " |" for r in rows]
        md += ["", f"![{title}]({figure})", ""]
    index = output_dir / "index.md"
    index.write_text("\n".join(md))
    body = ["<h1>Sweep report</h1>"]
    for title, grid, rows, figure, complete in sections:
        body.append(
            f"<h2>{html.escape(title)}</h2><p>Grid: {html.escape(grid)}</p><table border=1>"
        )
        body.append("<tr>" + "".join(f"<th>{html.escape(c)}</th>" for c in COLUMNS) + "</tr>")
        body += ["<tr>" + "".join(f"<td>{html.escape(v)}</td>" for v in r) + "</tr>" for r in rows]
        body.append(f"</table><img src='{html.escape(figure)}' width=640>")
    (output_dir / "index.html").write_text(
        "<!doctype html><meta charset=utf-8><title>Sweep report</title>" + "".join(body)
    )
    return index
