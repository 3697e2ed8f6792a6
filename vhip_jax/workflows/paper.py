"""``vhip-roa paper``: reproduce the paper's figures and quantitative claims in one run.

Runs (or reuses) the Fig 6 and Fig 5 sweeps, renders Figs 3, 4, 5 and 6, and writes
``claims.md`` and ``claims.json`` with, for each claim, the paper's value, the closed-form
value and the value measured by simulation.
"""

import json
import tomllib
from pathlib import Path

from vhip_jax.analysis.claims import (
    claims_markdown,
    dilation_claims,
    figure_case_claims,
    slope_claims,
)
from vhip_jax.analysis.beyond_paper import (
    beyond_markdown,
    extreme_actions,
    finite_foot_markdown,
    finite_foot_rows,
    finite_foot_summary,
    limited_regions,
)
from vhip_jax.analysis.comparison import compare_result, comparison_markdown
from vhip_jax.analysis.digital_control import digital_markdown, sampled_rows
from vhip_jax.analysis.foot_regions import BAND_HEIGHT_RATIO
from vhip_jax.core.defaults import G, Z_FINAL
from vhip_jax.core.errors import UsageError
from vhip_jax.core.output_paths import check_writable_folder, writing_to
from vhip_jax.plotting.trajectory_figures import plot_trajectories
from vhip_jax.solve.trajectory import simulate_runs
from vhip_jax.sweep.config import SweepConfig, load_config, parse_config
from vhip_jax.sweep.config_writer import config_text
from vhip_jax.sweep.shipped_configs import resolve_config
from vhip_jax.sweep.result_reader import read_result_file
from vhip_jax.sweep.local_executor import sweeps_prepared
from vhip_jax.sweep.run import reusable, run_or_reuse
from vhip_jax.workflows.figure_worker import FigureWorker, draw_result

FIG3_STATES = ((-0.3, 1.0, 1.0, 0.0), (-0.3, 1.0, 0.9, 0.0), (-0.3, 1.0, 0.8, 0.0))
FIG4_STATES = ((-0.3, 1.0, 0.8, 0.0),)
#: The finite-foot sweeps of "Beyond the paper" as (name, config, title): each a Fig 6 plane
#: at every CoM height of its z0 axis (~40 k states, a few seconds each).
FOOT_CONFIGS = (
    ("foot_10cm", "configs/foot/z0_range_10cm.toml", "A 10 cm foot (heel = toe = 5 cm)"),
    ("foot_hrp4", "configs/foot/hrp4.toml", "HRP-4's sole (heel = toe = 11.2 cm), friction 0.7"),
)
#: The control rate [Hz] of "Beyond the paper: digital control": the Fig 6 sweep again with
#: every law sampled at it (for the shipped Fig 6, configs/digital/fig6_100hz.toml: at 100 Hz
#: a balanced state runs ~450 samples, so the sweep costs about what the continuous one does).
DIGITAL_RATE = 100.0


def _say(message: str, quiet: bool):
    if not quiet:
        print(message, flush=True)


def reproduce_paper(
    output_dir,
    *,
    fig6_config="configs/fig6.toml",
    fig5_config="configs/fig5.toml",
    limits_config="configs/limits/realistic.toml",
    dilation_rays: int = 2048,
    digital_rate: float = DIGITAL_RATE,
    quiet: bool = False,
) -> Path:
    """Write the paper's figures and claims under ``output_dir``; returns ``claims.md``.

    Beyond the paper, the claims end with the peaks of the balancing actions in the Fig 5
    sweep, the regions left under the limits of ``limits_config`` (same grid) and, on the
    finite feet of ``FOOT_CONFIGS``, what (20) about a constant CoP keeps of the LIP's
    capture band and adds to it at each CoM height, and what the Fig 6 sweep's laws keep of
    (25) and (7) when they are sampled at ``digital_rate`` [Hz] and held in between.
    """
    output_dir = check_writable_folder(output_dir)
    data_dir = output_dir / "data"
    with writing_to(data_dir):
        data_dir.mkdir(parents=True, exist_ok=True)
    sweeps = {  # name: (config, where it comes from)
        name: (load_config(_config_file(name, path)), path)
        for name, path in (("fig6", fig6_config), ("fig5", fig5_config), ("limits", limits_config))
    }
    sweeps["digital"] = (
        sampled_config(_config_file("fig6", fig6_config), digital_rate),
        f"{fig6_config} at {digital_rate:g} Hz",
    )
    for name, path, _ in FOOT_CONFIGS:
        sweeps[name] = (load_config(_config_file(name, path)), path)
    # The programs of the sweeps to compute compile in the background, in the sweeps'
    # order, while the first ones run (a cold start is mostly XLA compiling); each sweep's
    # figures are drawn in a second process as soon as it is done.
    to_compute = [c for name, (c, _) in sweeps.items() if not reusable(c, data_dir / f"{name}.h5")]
    with FigureWorker() as figures:
        with sweeps_prepared(to_compute):
            done = {}
            for name, (config, words) in sweeps.items():
                done[name] = _run(name, config, words, data_dir, quiet)
                for output, (figure, options) in _figures_of(name, done[name]).items():
                    figures.draw(draw_result, done[name], figure, output_dir / output, **options)
        _say("[paper] figures", quiet)
        fig3 = simulate_runs(FIG3_STATES, ["orbital_energy"], G, Z_FINAL, allow_pulling=True)
        figures.draw(plot_trajectories, fig3, output_dir / "fig3.png", allow_pulling=True)
        fig4 = simulate_runs(FIG4_STATES, ["clipped"], G, Z_FINAL, allow_pulling=False)
        figures.draw(plot_trajectories, fig4, output_dir / "fig4.png")
        results = {name: done[name] for name in ("fig6", "fig5", "limits", "digital")}
        limited = read_result_file(results["limits"])
        sampled = read_result_file(results["digital"])
        foot_sweeps = []
        for name, config_path, title in FOOT_CONFIGS:
            result = read_result_file(done[name])
            rows = finite_foot_rows(result)
            foot_sweeps.append(
                {
                    "name": name,
                    "title": title,
                    "config": str(config_path),
                    "figures": foot_figures(name, result),
                    "summary": finite_foot_summary(result, rows),
                    "rows": rows,
                }
            )
        _say(
            "[paper] claims: bisection on simulated outcomes, Fig 3/4 cases, dilation, double cone",
            quiet,
        )
        claims = slope_claims() + figure_case_claims() + dilation_claims(dilation_rays)
        comparisons = {name: compare_result(read_result_file(p)) for name, p in results.items()}
        fig5 = read_result_file(results["fig5"])
        beyond = {
            "limits": limited.limits.describe(),
            "extreme_actions": extreme_actions(fig5),
            "limited_regions": limited_regions(limited, fig5),
            "finite_foot": foot_sweeps,
            "digital": {
                "control": sampled.control.describe(),
                "config": f"{fig6_config} with [controllers] rate = {digital_rate:g}",
                "rows": sampled_rows(sampled, read_result_file(results["fig6"])),
            },
        }
        text = claims_markdown(claims)
        text += "\n## Simulated maps against the closed forms\n"
        for name, report in comparisons.items():
            text += f"\n### {name}\n\n{comparison_markdown(report)}\n"
        text += "\n" + beyond_markdown(
            beyond["extreme_actions"], beyond["limited_regions"], beyond["limits"]
        )
        text += "\n![Regions under the realistic limits](beyond_limits.png)\n"
        text += "\n" + finite_foot_markdown(foot_sweeps)
        for sweep in foot_sweeps:
            for figure, z0 in sweep["figures"].items():
                text += f"\n![{sweep['title']}, z0 = {z0:g} m]({figure})\n"
        digital = beyond["digital"]
        text += "\n" + digital_markdown(digital["rows"], digital["control"], "beyond_digital.png")
        text += (
            "\n## Figures\n\n![Fig 3](fig3.png)\n![Fig 4](fig4.png)\n![Fig 5](fig5.png)\n"
            "![Fig 6](fig6.png)\n"
        )
        claims_path = output_dir / "claims.md"
        with writing_to(claims_path):
            claims_path.write_text(text)
        with writing_to(output_dir / "claims.json"):
            (output_dir / "claims.json").write_text(
                json.dumps(
                    {"claims": claims, "comparisons": comparisons, "beyond_the_paper": beyond},
                    indent=2,
                )
                + "\n"
            )
    _say(f"[paper] wrote {claims_path} and {output_dir / 'claims.json'}", quiet)
    return claims_path


def _figures_of(name: str, path: Path) -> dict:
    """The figures of the paper's sweep ``name`` (its result file ``path``): per output
    file, the figure kind and the options of
    :func:`~vhip_jax.plotting.roa_figures.plot_result`."""
    if name in ("fig6", "fig5"):
        return {f"{name}.png": (name, {})}
    if name in ("limits", "digital"):
        return {f"beyond_{name}.png": ("fig6", {})}
    figures = foot_figures(name, read_result_file(path))
    return {output: ("fig6", {"fixed": {"z0": z0}}) for output, z0 in figures.items()}


def foot_figures(name: str, result) -> dict:
    """The figures of the finite-foot sweep ``name``: per output file, the CoM height ``z0``
    [m] of its plane: the final height, and the lowest of the grid where (20) about the CoP
    held still loses the capture band there."""
    figures = {f"beyond_{name}.png": result.z_final}
    lowest = float(result.grid.axes["z0"][0])
    if lowest < BAND_HEIGHT_RATIO * result.z_final:
        figures[f"beyond_{name}_lowest.png"] = lowest
    return figures


def _run(name: str, config: SweepConfig, words, data_dir: Path, quiet: bool) -> Path:
    """Sweep ``config`` (``words``: where it comes from) into ``data_dir/name.h5``, saying
    whether it was reused, resumed or computed."""
    done = run_or_reuse(config, data_dir / f"{name}.h5", progress=not quiet)
    _say(f"[paper] sweep {words}: {done.describe()} in {done.path}", quiet)
    return done.path


def sampled_config(config_path: Path, rate: float) -> SweepConfig:
    """The sweep of the config file ``config_path`` with every law sampled at ``rate``
    [Hz], without delay (``[controllers] rate``; docs/digital.md)."""
    tables = tomllib.loads(Path(config_path).read_text())
    tables["controllers"] = {**tables["controllers"], "rate": rate}
    tables["controllers"].pop("delay", None)
    return parse_config(config_text(tables))


def _config_file(name: str, config_path) -> Path:
    """The config of sweep ``name``: ``config_path`` as given, or the shipped config of that
    name (so that the paper runs from any folder after ``pip install``)."""
    found = resolve_config(config_path)
    if found is None:
        raise UsageError(
            f"the {name} sweep's config {str(config_path)!r} is neither a file nor a shipped "
            "config (configs/...): give the path of an existing TOML file"
        )
    return found
