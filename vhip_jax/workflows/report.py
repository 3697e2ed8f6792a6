"""``vhip-roa report``: a family of sweeps compared with each other and with the closed forms.

The first source is the family's reference. The report holds a summary (what varies, the
headline numbers), one cross-sweep table (per sweep and controller: what differs from the
reference, the balanced fraction, the boundary slope measured by bisection on simulated
outcomes beside the closed form's, the agreement with the closed form and the compute
time), per controller the overlay of every sweep's boundary (a limit family: its nested
regions), for each sweep of the reference's grid the states that changed, per sweep and
pair of its controllers the states whose outcome differs between the two (a table row and
a picture), and each sweep's comparison with its closed forms. It is written as
``index.html`` (self-contained, images beside it) and ``index.md``.
"""

import dataclasses
import itertools
import math
from pathlib import Path

import numpy as np

from vhip_jax.analysis.comparison import compare_result
from vhip_jax.analysis.file_comparison import compare_controllers
from vhip_jax.workflows.report_page import write_pages
from vhip_jax.closed_forms import REGION
from vhip_jax.core.errors import UsageError, VhipError
from vhip_jax.core.output_paths import check_writable_folder, writing_to
from vhip_jax.plotting.family_figures import (
    own_slice,
    plot_controller_pair,
    plot_overlay,
    plot_transitions,
)
from vhip_jax.sweep.config import load_config, parse_config
from vhip_jax.core.grid import AXIS_NAMES
from vhip_jax.sweep.result_reader import read_result_file
from vhip_jax.sweep.run import run_or_reuse

#: Rays of the bisection [m], as in the claims (both sides of the foot).
SLOPE_RAYS_X0 = (-0.4, -0.2, 0.2, 0.4)
#: Bisection steps in log(-a0): ~1e-9 relative.
SLOPE_ITERATIONS = 30
#: What a row of the controller pairs keeps of their comparison.
PAIR_KEYS = ("controller_a", "controller_b", "states", "changed", "balanced_a", "balanced_b", "iou")


@dataclasses.dataclass
class Member:
    """One sweep of the family.

    Attributes:
        name: the source's stem (``earth_nominal`` for ``earth_nominal.toml``).
        result: its :class:`vhip_jax.SweepResult`.
        comparison: its :func:`vhip_jax.compare_result`.
        differences: what differs from the reference, e.g. ``["g = 1.62"]`` (empty for the
            reference and for a sweep that differs in nothing shown).
        varies: the kinds of those differences, keys of :func:`differing` (``"limits"``,
            ``"foot"``, ...).
    """

    name: str
    result: object
    comparison: dict
    differences: list
    varies: tuple = ()

    @property
    def label(self) -> str:
        """What differs, e.g. ``"z0 = 0.9, zd0 = 0.3"`` (empty when nothing does)."""
        return ", ".join(self.differences)


def _result_path(source: Path, output_dir: Path, quiet: bool) -> Path:
    if source.suffix == ".toml":
        target = output_dir / "data" / f"{source.stem}.h5"
        with writing_to(target.parent):
            target.parent.mkdir(parents=True, exist_ok=True)
        done = run_or_reuse(load_config(source), target, progress=not quiet)
        if done.damage is not None and not quiet:
            print(f"[report] sweep {source}: {done.describe()} in {done.path}", flush=True)
        return done.path
    if source.suffix in (".h5", ".hdf5"):
        if not source.exists():
            raise UsageError(f"{source} does not exist")
        return source
    raise UsageError(f"{source}: give TOML configs or .h5 result files")


def differing(result, reference) -> dict[str, str]:
    """What differs in ``result`` from ``reference`` (model, slice, grid, limits, foot), in
    words, by kind: ``{"g": "g = 1.62", "limits": "limits: leg force <= 2"}``."""
    found = {}
    for key in ("g", "z_final"):
        if not math.isclose(float(result.attrs[key]), float(reference.attrs[key])):
            found[key] = f"{key} = {float(result.attrs[key]):g}"
    if bool(result.attrs.get("allow_pulling")) != bool(reference.attrs.get("allow_pulling")):
        found["pulling"] = "pulling allowed" if result.attrs.get("allow_pulling") else "no pulling"
    mine, theirs = own_slice(result).values, own_slice(reference).values
    for key in ("z0", "zd0"):
        if not math.isclose(mine[key], theirs[key], abs_tol=1e-12):
            found[key] = f"{key} = {mine[key]:g}"
    if result.grid.shape != reference.grid.shape:
        found["grid"] = "grid " + " x ".join(map(str, result.grid.shape))
    if result.limits != reference.limits:
        found["limits"] = f"limits: {result.limits.describe()}"
    if result.foot != reference.foot:
        heel, toe = result.foot
        found["foot"] = "foot = point" if result.foot.is_point else f"foot = [{-heel:g}, {toe:g}] m"
    return found


def simulated_slope(member: Member, name: str):
    """``(simulated, closed form)`` boundary slope ``a0* / sqrt(g / z0)`` at ``zd0 = 0`` and
    the sweep's own ``z0`` slice, by bisection on simulated outcomes; None where it does
    not apply (limits, a line, a controller that cannot be loaded)."""
    from vhip_jax.analysis.thresholds import empirical_ratio_threshold

    result = member.result
    pairing = result.paired_closed_form(name)
    if result.limits.any:
        return None, None  # the balanced set of a ray can have two ends
    if not result.foot.is_point and (pairing is None or pairing[0].ratio_threshold is None):
        return None, None  # a CoP that moves with the state: no cone, no single slope
    if pairing is not None and pairing[0].kind != REGION:
        return None, None
    try:
        config = parse_config(str(result.attrs["config"]))
        controller = {c.name: c for c in config.resolve_controllers()}[name]
    except (VhipError, KeyError):
        return None, None
    z0 = own_slice(result).values["z0"]
    g, z_final = result.g, result.z_final
    scale = math.sqrt(g / z0)
    found = empirical_ratio_threshold(
        controller,
        np.array(SLOPE_RAYS_X0),
        z0,
        0.0,
        g,
        z_final,
        allow_pulling=config.allow_pulling,
        settings=config.settings,
        iterations=SLOPE_ITERATIONS,
    )
    simulated = float(np.mean(found.ratio) / scale) if found.bracket_ok.all() else None
    closed = None
    if pairing is not None and pairing[0].ratio_threshold is not None:
        closed = float(pairing[0].ratio_threshold(z0, 0.0, g, z_final) / scale)
    return simulated, closed


def cross_rows(members) -> list[dict]:
    """One row per sweep and controller, the reference first, then sorted by what differs."""
    rows = []
    for index, member in enumerate(members):
        for name, entry in member.comparison["controllers"].items():
            data = member.result.controller(name)
            computed = int(data.computed.sum())
            slope, closed = simulated_slope(member, name)
            rows.append(
                {
                    "sweep": member.name,
                    "reference": index == 0,
                    "differs": "reference" if index == 0 else (member.label or "nothing shown"),
                    "controller": name,
                    "balanced_fraction": int(data["balanced"].sum()) / computed
                    if computed
                    else None,
                    "slope_simulated": slope,
                    "slope_closed_form": closed,
                    "closed_form": entry["closed_form"],
                    "agreement": entry.get("agreement"),
                    "seconds": data.seconds,
                }
            )
    return sorted(rows, key=lambda r: (not r["reference"], r["differs"], r["controller"]))


def pair_rows(members) -> list[dict]:
    """One row per sweep and pair of its controllers (in the file's order), the two
    compared state by state (:func:`vhip_jax.analysis.file_comparison.compare_controllers`),
    the sweeps in the order given."""
    rows = []
    for index, member in enumerate(members):
        for first, second in itertools.combinations(member.result.controllers, 2):
            entry = compare_controllers(member.result, first, second)
            rows.append(
                {
                    "sweep": member.name,
                    "reference": index == 0,
                    "differs": "reference" if index == 0 else (member.label or "nothing shown"),
                    **{key: entry[key] for key in PAIR_KEYS},
                }
            )
    return rows


def _is_limit_family(members) -> bool:
    return _differ_only_in(members, "limits")


def _differ_only_in(members, what: str) -> bool:
    """Whether every member but the reference differs from it, and in ``what`` only (a
    key of :func:`differing`)."""
    return all(m.varies and set(m.varies) == {what} for m in members[1:])


def write_report(sources, output_dir, *, quiet: bool = False) -> Path:
    """Run (or reuse) each sweep and write ``index.html`` and ``index.md`` under
    ``output_dir``, the first source being the reference; returns ``index.md``."""
    output_dir = check_writable_folder(output_dir)
    with writing_to(output_dir):
        output_dir.mkdir(parents=True, exist_ok=True)
    sources = [Path(s) for s in sources]
    names = [s.stem for s in sources]
    if len(set(names)) != len(names):
        raise UsageError(f"two sources share a name ({', '.join(names)}): rename one")
    results = [read_result_file(_result_path(s, output_dir, quiet)) for s in sources]
    reference = results[0]
    members = []
    for name, result in zip(names, results):
        found = differing(result, reference)
        members.append(
            Member(name, result, compare_result(result), list(found.values()), tuple(found))
        )
    figures = []
    controllers = list(dict.fromkeys(n for m in members for n in m.result.controllers))
    limit_family = len(members) > 1 and _is_limit_family(members)
    for name in controllers:
        present = [m for m in members if name in m.result.controllers]
        if not present or name not in reference.controllers:
            continue
        if limit_family:
            from vhip_jax.plotting.limits_figure import plot_limits

            path = plot_limits(
                [m.result for m in present], output_dir / f"limits_{name}.png", controller=name
            )
            caption = (
                f"{name}: the nested balanced regions of the limit family and the "
                "share of the closed-form region each keeps"
            )
        else:
            labelled = [
                ("reference: " + m.name if i == 0 else m.label or m.name, m.result)
                for i, m in enumerate(present)
            ]
            path = plot_overlay(labelled, name, output_dir / f"overlay_{name}.png")
            caption = (
                f"{name}: every sweep's simulated boundary, each at its own slice "
                "(z0 nearest z_final, zd0 nearest 0)"
            )
        figures.append({"file": path.name, "caption": caption, "kind": "overlay"})
    if len(members) > 1 and _differ_only_in(members, "foot"):
        from vhip_jax.plotting.foot_figure import plot_foot_family

        path = plot_foot_family([m.result for m in members], output_dir / "foot_family.png")
        figures.append(
            {
                "file": path.name,
                "caption": "the foot family: balanced share of the plane against foot length "
                "(heel + toe) per controller, and what height variation adds to the LIP's "
                "capture band and takes from it",
                "kind": "overlay",
            }
        )
    for member in members[1:]:
        if member.result.grid.shape != reference.grid.shape:
            continue
        if any(
            not np.array_equal(member.result.grid.axes[a], reference.grid.axes[a])
            for a in AXIS_NAMES
        ):
            continue
        path = plot_transitions(
            reference,
            member.result,
            member.label or member.name,
            output_dir / f"transitions_{member.name}.png",
        )
        figures.append(
            {
                "file": path.name,
                "caption": f"{member.name} ({member.label}) against the reference: the states "
                "whose outcome changed, by transition",
                "kind": "transitions",
            }
        )
    for member in members:
        for first, second in itertools.combinations(member.result.controllers, 2):
            path = plot_controller_pair(
                member.result,
                first,
                second,
                member.name,
                output_dir / f"pair_{member.name}_{first}_{second}.png",
            )
            figures.append(
                {
                    "file": path.name,
                    "caption": f"{member.name}: the states whose outcome under {first} differs "
                    f"from that under {second}, by transition",
                    "kind": "pair",
                }
            )
    with writing_to(output_dir / "index.md"):
        return write_pages(output_dir, members, cross_rows(members), figures, pair_rows(members))
