"""``vhip-roa report`` names every difference of a sweep from the reference, from the
fingerprints that a refused resume reads; bookkeeping that changes no outcome is named
apart, not as a difference of the map."""

import json
import shutil
import sys
from pathlib import Path

import h5py
import pytest

import vhip_jax
from helpers import config_text
from vhip_jax.workflows import report
from vhip_jax.workflows.report_page import summary

#: A 5 x 5 Fig 6 plane: the differences are in the settings, not in the states.
GRID = {"x0": (-0.5, 0.5, 5), "xd0": (-1.5, 1.5, 5)}
#: One chunk; lanes fixed, so that another chunk size runs the same program; no in-step
#: samples, the smallest program to compile (compiling is most of these sweeps' time).
SOLVER = {"chunk_size": 25, "lanes_per_device": 8, "in_step_samples": 0}
PLUGINS = Path(__file__).resolve().parents[1] / "examples"
PD = "user_controllers:pd_height"
STIFFER = f'[controllers.options."{PD}"]\nstiffness = 55.0\n'
#: The module name of a copy of the examples' module, edited between two sweeps.
COPY = "report_differences_controllers"


def sweep(folder, name: str, text: str):
    """The swept file of the config ``text``, read back."""
    path = folder / f"{name}.h5"
    vhip_jax.run_sweep(vhip_jax.parse_config(text), path, progress=False)
    return vhip_jax.read_result_file(path)


def member(name, result, reference) -> report.Member:
    """The report's record of ``result`` against ``reference``, as write_report builds it
    (its comparison with the closed forms left out: the summary does not read it)."""
    return report.Member.against(name, result, reference, {"controllers": {}}, f"{name}.h5")


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory):
    """The PD height plug-in of the examples: as configured, at rtol = 1e-8, with another
    stiffness, with another chunk size; and a copy of its module swept before and after a
    comment-only edit (one program: the module is imported once)."""
    folder = tmp_path_factory.mktemp("sweeps")
    shutil.copy(PLUGINS / "user_controllers.py", folder / f"{COPY}.py")

    def text(controller=PD, **solver):
        return config_text([controller], grid=GRID, solver={**SOLVER, **solver})

    copied = text(f"{COPY}:pd_height")
    with pytest.MonkeyPatch.context() as patch:
        patch.syspath_prepend(str(PLUGINS))
        patch.syspath_prepend(str(folder))
        found = {
            "base": sweep(folder, "base", text()),
            "tight": sweep(folder, "tight", text(rtol=1e-8)),
            "stiffer": sweep(folder, "stiffer", text() + STIFFER),
            "rechunked": sweep(folder, "rechunked", text(chunk_size=20)),
            "before": sweep(folder, "before", copied),
        }
        with open(folder / f"{COPY}.py", "a") as module:
            module.write("# a comment-only edit\n")
        found["after"] = sweep(folder, "after", copied)
    sys.modules.pop(COPY, None)  # the edited copy is this module's alone
    return found


def test_a_sweep_that_differs_only_in_rtol_is_said_to(sweeps):
    base, tight = sweeps["base"], sweeps["tight"]
    assert report.differing(tight, base) == {"solver": "rtol = 1e-08"}
    found = report.differences(tight, base)
    assert found.found == (report.Difference("solver", "rtol", "rtol = 1e-08"),)
    assert found.neutral == () and found.fingerprinted
    members = [member("base", base, base), member("tight", tight, base)]
    assert members[1].varies == ("solver",)  # the kind the figures and the page select on
    assert members[1].differs == "rtol = 1e-08"
    assert summary(members, [])[0] == "2 sweeps; reference: base; what varies: rtol"
    assert report.transitions_caption(members[1]).startswith("tight (rtol = 1e-08) against")
    # The reference's value, the other way round.
    assert report.differing(base, tight) == {"solver": "rtol = 1e-06"}


def test_a_plugin_option_is_named_with_both_values(sweeps):
    base, stiffer = sweeps["base"], sweeps["stiffer"]
    words = "options of pd_height: stiffness (default) -> 55"
    assert report.differing(stiffer, base) == {"controller options": words}
    members = [member("base", base, base), member("stiffer", stiffer, base)]
    assert members[1].varies == ("controller options",)
    assert summary(members, [])[0].endswith("what varies: options of pd_height")
    assert report.transitions_caption(members[1]).startswith(f"stiffer ({words}) against")
    assert report.differing(base, stiffer) == {
        "controller options": "options of pd_height: stiffness 55 -> (default)"
    }


def test_a_plugin_source_is_named_by_its_hash(sweeps):
    before, after = sweeps["before"], sweeps["after"]
    (difference,) = report.differences(after, before).found
    assert difference.kind == "controller source" and difference.name == "source of pd_height"
    assert difference.words.startswith("source of pd_height: sha256 ")
    old, new = difference.words.rsplit(" ", 3)[1::2]
    assert len(old) == len(new) == 8 and old != new


def test_identical_sweeps_differ_in_nothing_but_their_sources(sweeps):
    base, rechunked = sweeps["base"], sweeps["rechunked"]
    assert report.differing(base, base) == {}
    # The chunk size changes no outcome: bookkeeping, named apart, not a difference.
    found = report.differences(rechunked, base)
    assert found.found == () and found.fingerprinted
    assert found.neutral == ("[solver] chunk_size: 25 -> 20",)
    members = [member("base", base, base), member("rechunked", rechunked, base)]
    lines = summary(members, [])
    assert lines[0].endswith("what varies: nothing but the sources (base.h5, rechunked.h5)")
    assert "rechunked: [solver] chunk_size: 25 -> 20" in lines[1]
    assert members[1].differs == "nothing but the source"
    assert report.transitions_caption(members[1]).startswith(
        "rechunked (nothing but the source) against"
    )


def edited(result, folder, name: str, edit, **attributes):
    """A copy of ``result``'s file whose fingerprint ``edit`` changed in place (and root
    ``attributes`` set), read back: the words of each kind without a sweep of each."""
    path = folder / f"{name}.h5"
    shutil.copy(result.path, path)
    with h5py.File(path, "r+") as f:
        fingerprint = json.loads(f.attrs["resolved_config"])
        edit(fingerprint)
        f.attrs["resolved_config"] = json.dumps(fingerprint, sort_keys=True)
        f.attrs.update(attributes)
    return vhip_jax.read_result_file(path)


def test_every_kind_of_setting_is_named(sweeps, tmp_path):
    base = sweeps["base"]

    def settings(**values):
        return lambda fingerprint: fingerprint["settings"].update(values)

    refine = {"coarse": 4, "audit": 0.1, "audit_rounds": 2}
    cases = {
        "method": (settings(solver="dopri5"), {"solver": "method = dopri5"}),
        "t_max": (settings(t_max=50.0), {"solver": "t_max = 50"}),
        "vertex": (settings(in_step_vertex=False), {"solver": "in_step_vertex = false"}),
        "balance": (
            settings(tolerances=[1e-4, 2e-3, 1e-12, 10.0, 1e-6]),
            {"balance": "balance velocity = 0.002"},
        ),
        "refine": (
            lambda f: f.update(refine=refine),
            {"refine": "boundary-adaptive (audit = 0.1, audit_rounds = 2, coarse = 4)"},
        ),
        "rule": (lambda f: f.update(decision_rule=1), {"decision rule": "decision rule version 1"}),
        "later": (lambda f: f.update(novelty=3), {"novelty": "novelty: (absent) -> 3"}),
    }
    for name, (edit, words) in cases.items():
        assert report.differing(edited(base, tmp_path, name, edit), base) == words, name
    # Bookkeeping: the executor always; the lane count of a full sweep only, since a
    # boundary-adaptive sweep's audit seed holds it.
    dask = edited(base, tmp_path, "dask", lambda f: f.update(executor="dask"))
    assert report.differing(dask, base) == {}
    assert report.differences(dask, base).neutral == (
        'executor (local or Dask): "local" -> "dask"',
    )
    lanes = edited(base, tmp_path, "lanes", lambda f: f.update(lanes_per_device=4))
    assert report.differing(lanes, base) == {}

    def refined_lanes(fingerprint):
        fingerprint.update(refine=refine, lanes_per_device=4)

    refined = edited(base, tmp_path, "refined", refined_lanes, refine=json.dumps(refine))
    assert report.differing(refined, base)["solver"] == "lanes_per_device = 4"
