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

What differs from the reference (:func:`differences`) is read from both files' fingerprints
(``resolved_config``) by the code that words a refused resume
(:func:`vhip_jax.sweep.fingerprint_changes.setting_changes`): every setting, the solver's,
the plug-ins' options and sources, ``[refine]``, ``[balance]``, ``[limits]``, the foot, the
model, the grid and the controllers. The chunk size and the executor change no outcome, nor
does the lane count of a full sweep (:func:`~vhip_jax.sweep.fingerprint_changes.result_neutral`):
they are listed apart, not as differences of the map.
"""

import dataclasses
import itertools
import json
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
from vhip_jax.sweep.fingerprint_changes import (
    ABSENT,
    controller_label,
    result_neutral,
    setting_changes,
)
from vhip_jax.sweep.settings_table import BY_PATH
from vhip_jax.sweep.result_reader import read_result_file
from vhip_jax.sweep.local_executor import sweeps_prepared
from vhip_jax.workflows.figure_worker import FigureWorker, ResultAt, draw_reading
from vhip_jax.sweep.run import reusable, run_or_reuse

#: Rays of the bisection [m], as in the claims (both sides of the foot).
SLOPE_RAYS_X0 = (-0.4, -0.2, 0.2, 0.4)
#: Bisection steps in log(-a0): ~1e-9 relative.
SLOPE_ITERATIONS = 30
#: Speeds -a0 scanned per ray under sampled control, 0.05 .. 50 sqrt(g / z0) evenly in
#: log(-a0) (a step of 0.11): the bracket of the lower end (:func:`simulated_slope`).
SLOPE_SCAN = 64
#: What a row of the controller pairs keeps of their comparison.
PAIR_KEYS = ("controller_a", "controller_b", "states", "changed", "balanced_a", "balanced_b", "iou")


#: The kinds of difference (keys of :func:`differing`, :attr:`Member.varies`) and what
#: each covers.
KINDS = {
    "g": "[model] g",
    "z_final": "[model] z_final",
    "pulling": "[controllers] allow_pulling",
    "z0": "the z0 of the sweep's own slice (nearest z_final)",
    "zd0": "the zd0 of the sweep's own slice (nearest 0)",
    "grid": "the grid's shape or an axis's points",
    "limits": "[limits]",
    "foot": "[model] foot",
    "solver": "[solver] settings but the result-neutral ones",
    "balance": "[balance] tolerances",
    "refine": "[refine], or a full sweep against a boundary-adaptive one",
    "controllers": "which controllers, in which order",
    "controller options": "a plug-in's options",
    "controller source": "a plug-in's source (the SHA-256 of its module)",
    "decision rule": "the version of the decision rule",
}


@dataclasses.dataclass(frozen=True)
class Difference:
    """One way a sweep differs from the reference.

    Attributes:
        kind: one of :data:`KINDS` (a key the fingerprint holds that this module does not
            know is its own kind, its key).
        name: what differs, as the summary lists it (``"rtol"``, ``"options of pd_height"``).
        words: what it is in the sweep (``"rtol = 1e-08"``, ``"g = 1.62"``, ``"options of
            pd_height: stiffness 40 -> 55"``).
    """

    kind: str
    name: str
    words: str


@dataclasses.dataclass(frozen=True)
class Differences:
    """What :func:`differences` finds.

    Attributes:
        found: every difference of the map, in the order shown.
        neutral: the result-neutral ones, in the words of a refused resume, reference ->
            sweep (``"[solver] chunk_size: 256 -> 512"``).
        fingerprinted: whether both files held a fingerprint (without one, the model, the
            slice, the grid's shape, the limits and the foot are compared, nothing else).
    """

    found: tuple = ()
    neutral: tuple = ()
    fingerprinted: bool = True


@dataclasses.dataclass
class Member:
    """One sweep of the family.

    Attributes:
        name: the source's stem (``earth_nominal`` for ``earth_nominal.toml``).
        result: its :class:`vhip_jax.SweepResult`.
        comparison: its :func:`vhip_jax.compare_result`.
        differences: what differs from the reference, e.g. ``["g = 1.62"]`` (empty for the
            reference and for a sweep that differs in nothing but its source).
        varies: the kinds of those differences, keys of :func:`differing` (``"limits"``,
            ``"foot"``, ``"solver"``, ...).
        what: the names of those differences, as the summary lists them (``"g"``, ``"rtol"``).
        neutral: the result-neutral differences (:attr:`Differences.neutral`).
        fingerprinted: :attr:`Differences.fingerprinted`.
        source: the source as given (a TOML config or a result file).
    """

    name: str
    result: object
    comparison: dict
    differences: list
    varies: tuple = ()
    what: tuple = ()
    neutral: tuple = ()
    fingerprinted: bool = True
    source: str = ""

    @classmethod
    def against(cls, name: str, result, reference, comparison: dict, source: str = ""):
        """The member ``name`` of ``result`` (its :func:`vhip_jax.compare_result` being
        ``comparison``), with what differs in it from ``reference``."""
        found = differences(result, reference)
        return cls(
            name,
            result,
            comparison,
            [d.words for d in found.found],
            tuple(dict.fromkeys(d.kind for d in found.found)),
            what=tuple(dict.fromkeys(d.name for d in found.found)),
            neutral=found.neutral,
            fingerprinted=found.fingerprinted,
            source=source,
        )

    @property
    def label(self) -> str:
        """What differs, e.g. ``"z0 = 0.9, zd0 = 0.3"`` (empty when nothing does)."""
        return ", ".join(self.differences)

    @property
    def differs(self) -> str:
        """What differs, or that nothing but the source does (or that nothing was found,
        where a file holds no fingerprint)."""
        if self.differences:
            return self.label
        return "nothing but the source" if self.fingerprinted else "nothing found (no fingerprint)"


def _target(source: Path, output_dir: Path) -> Path:
    """Where the sweep of the config ``source`` is kept."""
    return output_dir / "data" / f"{source.stem}.h5"


def _members_to_sweep(sources, output_dir: Path) -> list:
    """The configs of the members to sweep (not reused), in the family's order."""
    configs = []
    for source in sources:
        if source.suffix == ".toml" and source.exists():
            config = load_config(source)
            if not reusable(config, _target(source, output_dir)):
                configs.append(config)
    return configs


def _result_path(source: Path, output_dir: Path, quiet: bool) -> Path:
    if source.suffix == ".toml":
        target = _target(source, output_dir)
        with writing_to(target.parent):
            target.parent.mkdir(parents=True, exist_ok=True)
        done = run_or_reuse(load_config(source), target, progress=not quiet)
        if (done.damage is not None or done.stale_closed_forms) and not quiet:
            print(f"[report] sweep {source}: {done.describe()} in {done.path}", flush=True)
        return done.path
    if source.suffix in (".h5", ".hdf5"):
        if not source.exists():
            raise UsageError(f"{source} does not exist")
        return source
    raise UsageError(f"{source}: give TOML configs or .h5 result files")


def differing(result, reference) -> dict[str, str]:
    """What differs in ``result`` from ``reference``, in words, by kind (:data:`KINDS`):
    ``{"g": "g = 1.62", "limits": "limits: leg force <= 2", "solver": "rtol = 1e-08"}``
    (:func:`differences`, the words of one kind joined)."""
    found = {}
    for difference in differences(result, reference).found:
        if difference.kind in found:
            found[difference.kind] += ", " + difference.words
        else:
            found[difference.kind] = difference.words
    return found


def differences(result, reference) -> Differences:
    """Every difference of ``result`` from ``reference``: the model, the slice and the
    grid's shape, the limits and the foot as read from the files, then what else their
    fingerprints hold (solver, ``[balance]``, ``[refine]``, the controllers, their options
    and sources, the grid's points); the result-neutral ones apart."""
    found = _read_differences(result, reference)
    mine, theirs = _fingerprint(result), _fingerprint(reference)
    if mine is None or theirs is None:
        return Differences(tuple(found), (), False)
    refined = result.refined or reference.refined
    kinds = {difference.kind for difference in found}
    names = _controller_names(result, mine)
    neutral = []
    for change in setting_changes(theirs, mine):
        if result_neutral(change, refined):
            neutral.append(change.line)
            continue
        difference = _from_change(change, kinds, result, names)
        if difference is not None and difference not in found:
            found.append(difference)
    return Differences(tuple(found), tuple(neutral), True)


def _read_differences(result, reference) -> list[Difference]:
    """The differences in the words the report has always used, from the files' attributes
    and grids."""
    found = []
    for key in ("g", "z_final"):
        if not math.isclose(float(result.attrs[key]), float(reference.attrs[key])):
            found.append(Difference(key, key, f"{key} = {float(result.attrs[key]):g}"))
    if bool(result.attrs.get("allow_pulling")) != bool(reference.attrs.get("allow_pulling")):
        words = "pulling allowed" if result.attrs.get("allow_pulling") else "no pulling"
        found.append(Difference("pulling", "pulling", words))
    mine, theirs = own_slice(result).values, own_slice(reference).values
    for key in ("z0", "zd0"):
        if not math.isclose(mine[key], theirs[key], abs_tol=1e-12):
            found.append(Difference(key, key, f"{key} = {mine[key]:g}"))
    if result.grid.shape != reference.grid.shape:
        words = "grid " + " x ".join(map(str, result.grid.shape))
        found.append(Difference("grid", "grid", words))
    if result.limits != reference.limits:
        found.append(Difference("limits", "limits", f"limits: {result.limits.describe()}"))
    if result.foot != reference.foot:
        heel, toe = result.foot
        words = "foot = point" if result.foot.is_point else f"foot = [{-heel:g}, {toe:g}] m"
        found.append(Difference("foot", "foot", words))
    return found


def _fingerprint(result) -> dict | None:
    """The file's fingerprint (``resolved_config``) parsed; None where it has none."""
    text = result.attrs.get("resolved_config")
    if isinstance(text, bytes):
        text = text.decode()
    try:
        value = json.loads(text)
    except (TypeError, ValueError):
        return None
    return value if isinstance(value, dict) else None


def _controller_names(result, fingerprint: dict) -> dict:
    """The file's group name of each controller of the fingerprint (import path or
    built-in name), both in the config's order."""
    labels = [controller_label(c) for c in fingerprint.get("controllers", ())]
    groups = list(result.controllers)
    return dict(zip(labels, groups)) if len(labels) == len(groups) else {}


def _value(value) -> str:
    """A value of a fingerprint as a config writes it: ``1e-08``, ``true``, ``dopri5``."""
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        short = f"{value:g}"
        return short if float(short) == value else repr(value)
    if isinstance(value, (int, str)):
        return str(value)
    return json.dumps(value)


def _axis_words(axis: str, values) -> str:
    if len(values) == 1:
        return f"{axis} = {_value(float(values[0]))}"
    first, last = _value(float(values[0])), _value(float(values[-1]))
    return f"{axis} = {first} .. {last} ({len(values)} points)"


def _from_change(change, kinds: set, result, names: dict) -> Difference | None:
    """The difference a fingerprint change makes, in the report's words; None where the
    words read from the files (``kinds`` found) already say it."""
    key, part, detail, new = change.key, change.part, change.detail, change.new
    if key in ("g", "z_final", "allow_pulling"):
        kind = "pulling" if key == "allow_pulling" else key
        return None if kind in kinds else Difference(kind, kind, change.line)
    if key == "grid":
        if (part in ("z0", "zd0") and part in kinds) or (detail == "num" and "grid" in kinds):
            return None  # the slice's or the shape's words say it
        if detail is None or part not in AXIS_NAMES:  # an axis absent, or inner points
            return Difference("grid", "grid", change.line)
        return Difference("grid", "grid", _axis_words(part, result.grid.axes[part]))
    if key == "settings":
        if part in ("limits", "foot"):
            return None if part in kinds else Difference(part, part, change.line)
        if part == "tolerances":
            field = detail.split("] ", 1)[-1] if detail else "tolerances"
            words = change.line if detail is None else f"balance {field} = {_value(new)}"
            return Difference("balance", f"balance {field}", words)
        row = BY_PATH.get(("settings", part))
        setting = row.key if row is not None and row.key else part
        words = change.line if new is ABSENT else f"{setting} = {_value(new)}"
        return Difference("solver", setting, words)
    if key in ("chunk_size", "lanes_per_device"):  # one that is not result-neutral here
        return Difference("solver", key, change.line if new is ABSENT else f"{key} = {new}")
    if key == "refine":
        return Difference("refine", "refine", _refine_words(change))
    if key == "controllers":
        return _controller_difference(change, result, names)
    if key == "decision_rule":
        words = change.line if new is ABSENT else f"decision rule version {new}"
        return Difference("decision rule", "decision rule", words)
    return Difference(key, key, change.line)  # a key that a later version adds


def _refine_words(change) -> str:
    if change.detail is not None:
        return f"refine {change.detail} = {_value(change.new)}"
    if isinstance(change.new, dict):
        settings = ", ".join(f"{k} = {_value(v)}" for k, v in change.new.items())
        return f"boundary-adaptive ({settings})"
    return "full sweep (not boundary-adaptive)"


def _controller_difference(change, result, names: dict) -> Difference:
    if change.detail == "names":
        return Difference(
            "controllers", "controllers", "controllers: " + ", ".join(result.controllers)
        )
    name = names.get(change.part, change.part)
    old, new = change.old, change.new
    if change.detail == "options" and isinstance(old or {}, dict) and isinstance(new or {}, dict):
        old, new = old or {}, new or {}
        shown = [
            f"{key} {_option(old, key)} -> {_option(new, key)}"
            for key in sorted(old.keys() | new.keys())
            if old.get(key, ABSENT) != new.get(key, ABSENT)
        ]
        return Difference(
            "controller options", f"options of {name}", f"options of {name}: " + ", ".join(shown)
        )
    if change.detail == "source_sha256":
        words = f"source of {name}: sha256 {_sha(old)} -> {_sha(new)}"
        return Difference("controller source", f"source of {name}", words)
    return Difference("controllers", "controllers", change.line)


def _option(options: dict, key: str) -> str:
    return _value(options[key]) if key in options else "(default)"


def _sha(digest) -> str:
    return digest[:8] if isinstance(digest, str) and digest else "none"


@dataclasses.dataclass(frozen=True)
class Slope:
    """What :func:`simulated_slope` finds for one sweep and controller.

    Attributes:
        simulated: ``a0* / sqrt(g / z0)`` bisected on simulated outcomes, the mean over
            ``rays`` (None where none is measured).
        closed: the closed form's (None without a closed-form ratio threshold).
        sampled: the laws were sampled (``[controllers] rate``): ``simulated`` is the
            lower end of each ray's balanced set, bisected from a scan (:data:`SLOPE_SCAN`).
        rays: the ``x0`` of the rays the mean is over.
        fast_end: sampled, the fast end of the balanced sets to the scan's resolution:
            ``(low, high)`` in ``a0 / sqrt(g / z0)`` (``low < high < 0``), two scanned speeds
            it lies between on every ray of ``rays`` (None where the fastest balances).
        reason: why ``simulated`` is None, in words, where it is for a sampled sweep.
    """

    simulated: float | None = None
    closed: float | None = None
    sampled: bool = False
    rays: tuple = ()
    fast_end: tuple | None = None
    reason: str | None = None


def simulated_slope(member: Member, name: str) -> Slope:
    """The boundary slope ``a0* / sqrt(g / z0)`` at ``zd0 = 0`` and the sweep's own ``z0``
    slice, by bisection on simulated outcomes, beside the closed form's; no simulated one
    where it does not apply (limits, a line, a controller that cannot be loaded).

    Continuous control: bisected on the bracket of :func:`empirical_ratio_threshold` on
    every ray of :data:`SLOPE_RAYS_X0` (none if it fails on one). Sampled control: a held
    input loses the fast states of a ray, whose balanced set then has two ends, and that
    bracket's fast end balances on no ray for the shipped laws (50 Hz to 5 kHz): it is not
    simulated. Each ray is scanned at :data:`SLOPE_SCAN` speeds instead and the lower end
    (the one the closed forms predict) bisected on the rays where a scanned speed balances.
    """
    from vhip_jax.analysis.thresholds import empirical_ratio_threshold, scan_problem

    result = member.result
    pairing = result.paired_closed_form(name)
    if result.limits.any:
        return Slope()  # the balanced set of a ray can have two ends
    if not result.foot.is_point and (pairing is None or pairing[0].ratio_threshold is None):
        return Slope()  # a CoP that moves with the state: no cone, no single slope
    if pairing is not None and pairing[0].kind != REGION:
        return Slope()
    try:
        config = parse_config(str(result.attrs["config"]))
        controller = {c.name: c for c in config.resolve_controllers()}[name]
    except (VhipError, KeyError):
        return Slope()
    z0 = own_slice(result).values["z0"]
    g, z_final = result.g, result.z_final
    scale = math.sqrt(g / z0)
    closed = None
    if pairing is not None and pairing[0].ratio_threshold is not None:
        closed = float(pairing[0].ratio_threshold(z0, 0.0, g, z_final) / scale)
    sampled = result.control.rate is not None
    x0 = np.array(SLOPE_RAYS_X0)
    found = empirical_ratio_threshold(
        controller,
        x0,
        z0,
        0.0,
        g,
        z_final,
        allow_pulling=config.allow_pulling,
        settings=config.settings,
        iterations=SLOPE_ITERATIONS,
        scan=SLOPE_SCAN if sampled else 0,
        lanes_per_device=config.lanes_per_device,
    )
    if not sampled:
        simulated = float(np.mean(found.ratio) / scale) if found.bracket_ok.all() else None
        return Slope(simulated, closed, rays=SLOPE_RAYS_X0 if simulated is not None else ())
    used = found.bracket_ok
    if not used.any():
        problems = dict.fromkeys(scan_problem(found.scan, i) for i in range(len(x0)))
        return Slope(None, closed, True, reason="sampled: " + "; ".join(filter(None, problems)))
    speeds = found.scan.speeds
    fastest = found.scan.fastest[used]
    fast_end = None  # balanced at the fastest scanned speed: no fast end within the scan
    if np.all(fastest < speeds[-1]):
        after = speeds[np.searchsorted(speeds, fastest) + 1]
        fast_end = (-float(np.max(after)), -float(np.min(fastest)))
    return Slope(
        float(np.mean(found.ratio[used]) / scale),
        closed,
        True,
        rays=tuple(float(v) for v in x0[used]),
        fast_end=fast_end,
    )


def cross_rows(members) -> list[dict]:
    """One row per sweep and controller, the reference first, then sorted by what differs."""
    rows = []
    for index, member in enumerate(members):
        for name, entry in member.comparison["controllers"].items():
            data = member.result.controller(name)
            computed = int(data.computed.sum())
            slope = simulated_slope(member, name)
            rows.append(
                {
                    "sweep": member.name,
                    "reference": index == 0,
                    "differs": "reference" if index == 0 else member.differs,
                    "controller": name,
                    "balanced_fraction": int(data["balanced"].sum()) / computed
                    if computed
                    else None,
                    "slope_simulated": slope.simulated,
                    "slope_closed_form": slope.closed,
                    "slope": slope,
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
                    "differs": "reference" if index == 0 else member.differs,
                    **{key: entry[key] for key in PAIR_KEYS},
                }
            )
    return rows


def transitions_caption(member: Member) -> str:
    """The caption of ``member``'s states that changed against the reference."""
    return (
        f"{member.name} ({member.differs}) against the reference: the states whose outcome "
        "changed, by transition"
    )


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
    # The members' programs compile in the background, in the family's order: the later
    # members' compiles use the cores the first members leave idle.
    with sweeps_prepared(_members_to_sweep(sources, output_dir)):
        results = [read_result_file(_result_path(s, output_dir, quiet)) for s in sources]
    reference = results[0]
    members = [
        Member.against(name, result, reference, compare_result(result), str(source))
        for source, name, result in zip(sources, names, results)
    ]

    def at(chosen):  # the members' result files, read where the figures are drawn
        return [ResultAt(m.result.path) for m in chosen]

    # The figures are drawn in a second process while the tables are computed here.
    with FigureWorker() as worker:
        figures = []
        controllers = list(dict.fromkeys(n for m in members for n in m.result.controllers))
        limit_family = len(members) > 1 and _is_limit_family(members)
        for name in controllers:
            present = [m for m in members if name in m.result.controllers]
            if not present or name not in reference.controllers:
                continue
            if limit_family:
                from vhip_jax.plotting.limits_figure import plot_limits

                path = output_dir / f"limits_{name}.png"
                worker.draw(draw_reading, plot_limits, at(present), path, controller=name)
                caption = (
                    f"{name}: the nested balanced regions of the limit family and the "
                    "share of the closed-form region each keeps"
                )
            else:
                labels = [
                    "reference: " + m.name if i == 0 else m.label or m.name
                    for i, m in enumerate(present)
                ]
                path = output_dir / f"overlay_{name}.png"
                worker.draw(draw_reading, plot_overlay, list(zip(labels, at(present))), name, path)
                caption = (
                    f"{name}: every sweep's simulated boundary, each at its own slice "
                    "(z0 nearest z_final, zd0 nearest 0)"
                )
            figures.append({"file": path.name, "caption": caption, "kind": "overlay"})
        if len(members) > 1 and _differ_only_in(members, "foot"):
            from vhip_jax.plotting.foot_figure import plot_foot_family

            path = output_dir / "foot_family.png"
            worker.draw(draw_reading, plot_foot_family, at(members), path)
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
            path = output_dir / f"transitions_{member.name}.png"
            label = member.label or member.name
            worker.draw(draw_reading, plot_transitions, *at([members[0], member]), label, path)
            figures.append(
                {
                    "file": path.name,
                    "caption": transitions_caption(member),
                    "kind": "transitions",
                }
            )
        for member in members:
            for first, second in itertools.combinations(member.result.controllers, 2):
                path = output_dir / f"pair_{member.name}_{first}_{second}.png"
                worker.draw(
                    draw_reading,
                    plot_controller_pair,
                    *at([member]),
                    first,
                    second,
                    member.name,
                    path,
                )
                figures.append(
                    {
                        "file": path.name,
                        "caption": f"{member.name}: the states whose outcome under {first} differs "
                        f"from that under {second}, by transition",
                        "kind": "pair",
                    }
                )
        rows = cross_rows(members)
        with writing_to(output_dir / "index.md"):
            index = write_pages(output_dir, members, rows, figures, pair_rows(members))
    return index
