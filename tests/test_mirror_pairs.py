"""``vhip-roa compare FILE --mirror``: the mirror pairs ``(x0, z0, xd0, zd0)`` and
``(-x0, z0, -xd0, zd0)`` whose outcomes differ, for full and refined files; where it applies
(a symmetric grid and foot, a law marked mirror-symmetric) and the one line where not."""

import json

import h5py
import numpy as np
import pytest

import vhip_jax
from vhip_jax.analysis.mirror_pairs import (
    count_pairs,
    mirror_report,
    pair_counts,
)
from vhip_jax.cli import main
from vhip_jax.controllers import CONTROLLERS, saturated_controller
from vhip_jax.core.errors import ConfigError
from vhip_jax.core.limits import Limits
from vhip_jax.core.mirror import axis_mirror_problem
from vhip_jax.core.outcomes import NOT_COMPUTED, Outcome

from helpers import config_text

#: A 21 x 21 Fig 6 plane, symmetric in x0 and xd0 (x0 = 0 and xd0 = 0 included).
PLANE = {"x0": (-0.5, 0.5, 21), "xd0": (-1.5, 1.5, 21)}
LAW = "orbital_energy"
NAMES = {int(o): o.name for o in Outcome}
KEYS = {"pairs", "pairs_off", "pairs_off_inferred", "balanced_off", "transitions"}


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """``(full, refined)``: the plane swept in full and boundary-adaptively."""
    folder = tmp_path_factory.mktemp("mirror")
    text = config_text([LAW], grid=PLANE)
    full = vhip_jax.run_sweep(vhip_jax.parse_config(text), folder / "full.h5", progress=False)
    refined = vhip_jax.run_sweep(
        vhip_jax.parse_config(text + "[refine]\ncoarse = 4\n"),
        folder / "refined.h5",
        progress=False,
    )
    return full, refined


def edited_copy(source, target, edit):
    """A copy of the result file ``source`` at ``target``, changed by ``edit(h5py.File)``."""
    target.write_bytes(source.read_bytes())
    with h5py.File(target, "r+") as f:
        edit(f)
    return target


def compare_mirror(path, capsys, *flags):
    code = main(["compare", str(path), "--mirror", *flags])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_every_built_in_law_is_marked_mirror_symmetric():
    assert all(c.mirror_symmetric for c in CONTROLLERS.values()), [
        name for name, c in CONTROLLERS.items() if not c.mirror_symmetric
    ]
    # The limits' own saturated law, rebuilt for a sweep's [limits], keeps the flag.
    assert saturated_controller(Limits(leg_force_min=0.2, leg_force_max=2.0)).mirror_symmetric
    # A user's law is not known to be until its author says so.
    law = vhip_jax.Controller(name="mine", command=lambda state, params: 9.8 + 0 * state[0])
    assert not law.mirror_symmetric
    with pytest.raises(ConfigError, match="mirror_symmetric must be True or False"):
        vhip_jax.Controller(name="mine", command=law.command, mirror_symmetric="yes")


def test_an_axis_is_symmetric_by_index_to_rounding():
    assert axis_mirror_problem("x0", np.linspace(-0.5, 0.5, 4001)) is None
    # A zero that linspace leaves at 1e-17: absolute tolerance at 0.
    assert axis_mirror_problem("x0", [-0.3, 1e-17, 0.3]) is None
    assert axis_mirror_problem("xd0", [0.0]) is None
    assert axis_mirror_problem("x0", [-0.3, 0.0, 0.3 * (1 + 1e-9)]) is not None
    problem = axis_mirror_problem("x0", [0.1])
    assert "x0[0] = 0.10000000000000001 but x0[0]" in problem
    assert "not symmetric" in axis_mirror_problem("xd0", np.linspace(-1.5, 1.0, 5))


def test_pairs_are_counted_once_by_transition_inferred_side_and_balance():
    """A 5 x 1 x 3 x 1 grid by hand: pairs (i, k) ~ (4 - i, 2 - k); (2, 1) its own mirror."""
    outcome = np.full((5, 1, 3, 1), int(Outcome.SINGULAR), np.int8)
    outcome[0, 0, 0] = Outcome.BALANCED  # mirror (4, 2): SINGULAR -> balanced on one side
    outcome[1, 0, 2] = Outcome.TIMEOUT  # mirror (3, 0)
    outcome[3, 0, 0] = Outcome.TIMEOUT  # the same pair, its mirror: equal, not off
    outcome[2, 0, 0] = Outcome.PULLED  # mirror (2, 2): on the middle row
    outcome[2, 0, 1] = Outcome.BALANCED  # its own mirror: never a pair
    outcome[4, 0, 1] = NOT_COMPUTED  # mirror (0, 1): not compared
    simulated = np.ones(outcome.shape, bool)
    simulated[4, 0, 2] = False  # the BALANCED pair's SINGULAR side was inferred
    x0 = np.linspace(-0.5, 0.5, 5)
    assert pair_counts(outcome.shape) == (7, 1)
    counts = count_pairs(outcome, NAMES, simulated, x0)
    assert counts == {
        "pairs": 6,
        "pairs_off": 2,
        "pairs_off_inferred": 1,
        "balanced_off": 1,
        "transitions": {"BALANCED <-> SINGULAR": 1, "PULLED <-> SINGULAR": 1},
        "x0_max_off": 0.5,
    }
    # The middle pair alone: it lies at x0 = 0.
    outcome[0, 0, 0] = Outcome.SINGULAR
    counts = count_pairs(outcome, NAMES, None, x0)
    assert counts["pairs_off"] == 1 and counts["x0_max_off"] == 0.0
    assert counts["pairs_off_inferred"] == 0


def test_full_and_refined_files_record_the_flag_and_have_no_pair_off(files, capsys):
    for path in files:
        with h5py.File(path, "r") as f:
            assert f[LAW].attrs["mirror_symmetric"]
        assert vhip_jax.read_result_file(path).controller(LAW).mirror_symmetric is True
        code, out, _ = compare_mirror(path, capsys, "--json")
        report = json.loads(out)
        entry = report["mirror"][LAW]
        assert code == 0 and KEYS <= set(entry) and entry["applies"]
        assert report["pairs_total"] == 220 and report["own_mirror"] == 1
        assert entry["pairs"] == 220 and entry["pairs_off"] == 0 and entry["transitions"] == {}
        code, out, _ = compare_mirror(path, capsys)
        assert code == 0 and f"{LAW}: 0 of 220 pairs off" in out
        assert len(out.splitlines()) == 2  # a header and one line per controller
    # The refined file did infer states: its count is not of integrated states only.
    refined = vhip_jax.read_result_file(files[1]).controller(LAW)
    assert refined.refined and not refined.simulated.all()


def test_a_pair_made_to_differ_is_counted(files, tmp_path, capsys):
    full, refined = files
    data = vhip_jax.read_result_file(full).controller(LAW)
    outcome = data["outcome"]
    # The state at x0 = -0.45, xd0 = 0.6 and its mirror agree; give the state another outcome.
    i, k = 1, 14
    assert outcome[i, 0, k, 0] == outcome[19, 0, 6, 0]
    other = Outcome.TIMEOUT if outcome[i, 0, k, 0] != Outcome.TIMEOUT else Outcome.SINGULAR
    was = Outcome(int(outcome[i, 0, k, 0])).name

    def edit(f):
        f[LAW]["outcome"][i, 0, k, 0] = other

    copy = edited_copy(full, tmp_path / "edited.h5", edit)
    code, out, _ = compare_mirror(copy, capsys, "--json")
    entry = json.loads(out)["mirror"][LAW]
    pair = " <-> ".join(sorted([was, other.name], key=lambda name: Outcome[name]))
    assert code == 0 and entry["pairs_off"] == 1 and entry["transitions"] == {pair: 1}
    assert entry["pairs_off_inferred"] == 0 and entry["x0_max_off"] == pytest.approx(0.45)
    assert entry["balanced_off"] == int(Outcome.BALANCED.name in pair)
    code, out, _ = compare_mirror(copy, capsys)
    assert f"{LAW}: 1 of 220 pairs off ({pair} 1; balanced on one side only" in out

    # A refined file: an inferred state given another outcome is a pair off with a side
    # inferred.
    result = vhip_jax.read_result_file(refined)
    simulated = result.controller(LAW).simulated
    outcome = result.controller(LAW)["outcome"]
    i, _, k, _ = np.argwhere(~simulated & (outcome == Outcome.BALANCED))[0]

    def edit_inferred(f):
        f[LAW]["outcome"][i, 0, k, 0] = Outcome.SINGULAR

    copy = edited_copy(refined, tmp_path / "edited_refined.h5", edit_inferred)
    code, out, _ = compare_mirror(copy, capsys, "--json")
    entry = json.loads(out)["mirror"][LAW]
    assert entry["pairs_off"] == 1 and entry["pairs_off_inferred"] == 1
    assert entry["balanced_off"] == 1 and entry["transitions"] == {"BALANCED <-> SINGULAR": 1}
    code, out, _ = compare_mirror(copy, capsys)
    assert "1 with a side inferred" in out


def test_a_law_not_known_to_be_symmetric_gets_a_notice(files, tmp_path, capsys):
    def forget(f):
        del f[LAW].attrs["mirror_symmetric"]

    old = edited_copy(files[0], tmp_path / "old.h5", forget)
    assert vhip_jax.read_result_file(old).controller(LAW).mirror_symmetric is None
    code, out, _ = compare_mirror(old, capsys)
    assert code == 0 and f"{LAW}: not compared: the file does not record whether" in out
    report = mirror_report(vhip_jax.read_result_file(old))
    assert report["mirror"][LAW]["applies"] is False and report["mirror"][LAW]["pairs"] is None

    def unmark(f):
        f[LAW].attrs["mirror_symmetric"] = False

    plain = edited_copy(files[0], tmp_path / "plain.h5", unmark)
    code, out, _ = compare_mirror(plain, capsys)
    assert f"{LAW}: not compared: its law is not marked mirror-symmetric" in out


def test_an_asymmetric_grid_or_foot_is_refused_in_one_line(files, tmp_path, capsys):
    def shift(f):
        f["x0"][-1] = 0.55

    shifted = edited_copy(files[0], tmp_path / "shifted.h5", shift)
    code, out, err = compare_mirror(shifted, capsys)
    assert code == 2 and not out and len(err.strip().splitlines()) == 1
    assert "the x0 axis is not symmetric: x0[0] = -0.5 but x0[20] = 0.55" in err

    def lopsided(f):
        f.attrs["foot_heel"], f.attrs["foot_toe"] = 0.05, 0.1

    foot = edited_copy(files[0], tmp_path / "foot.h5", lopsided)
    code, _, err = compare_mirror(foot, capsys)
    assert code == 2 and "heel = 0.05 m, toe = 0.1 m (mirror pairs need heel == toe)" in err
    code, _, err = compare_mirror(files[0], capsys, "--controllers", LAW, LAW)
    assert code == 2 and "--mirror counts the mirror pairs of one result file" in err
