"""The readers of a boundary-adaptive sweep's file (``[refine]``): dense outcomes, the
other fields at the integrated states only (NaN elsewhere), read field by field when
asked for; info, compare, open_result and the paper's statistics say what was inferred.
A full sweep of the same grid is the reference, and its old layout still reads."""

import json

import h5py
import numpy as np
import pytest

import vhip_jax
from helpers import config_text, keep_drawn
from vhip_jax.analysis.beyond_paper import beyond_markdown, extreme_actions
from vhip_jax.workflows.report import Member
from vhip_jax.workflows.report_page import refine_note
from vhip_jax.cli import main
from vhip_jax.core.outcomes import NOT_COMPUTED
from vhip_jax.core.result_fields import FIELDS_BY_NAME

CONTROLLERS = ("orbital_energy", "clipped")
GRID = {"x0": (-0.5, 0.5, 41), "xd0": (-1.5, 1.5, 41)}
STATES = 41 * 41
REFINE = "[refine]\ncoarse = 8\n"
#: The fields stored at the integrated states only.
SPARSE = [f.name for f in vhip_jax.RESULT_FIELDS if f.name not in ("outcome", "balanced")]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """``(refined, full)``: the same grid swept boundary-adaptively and in full."""
    folder = tmp_path_factory.mktemp("refined")
    text = config_text(CONTROLLERS, grid=GRID)
    refined = vhip_jax.run_sweep(
        vhip_jax.parse_config(text + REFINE), folder / "refined.h5", progress=False
    )
    full = vhip_jax.run_sweep(vhip_jax.parse_config(text), folder / "full.h5", progress=False)
    return refined, full


def stored_mask(path, name):
    """The file's own dense ``simulated`` dataset, as booleans."""
    with h5py.File(path, "r") as f:
        return f[name]["simulated"][()].astype(bool)


def test_a_refined_file_reads_as_dense_arrays_nan_where_inferred(files):
    refined, full = files
    result, reference = vhip_jax.read_result_file(refined), vhip_jax.read_result_file(full)
    checks = dict(closed_form_check=True, follow_errors=True, mirror_check=True, zero_lines=True)
    assert result.refined
    settings = {"coarse": 8, "audit": 0.002, "audit_rounds": 3, "boundaries": "outcome"}
    assert result.refine == {**settings, **checks}
    for name in CONTROLLERS:
        data, want = result.controller(name), reference.controller(name)
        assert data.refined and list(data.fields) == list(want.fields)
        outcome = data["outcome"]
        assert outcome.shape == result.grid.shape and not np.any(outcome == NOT_COMPUTED)
        simulated = data.simulated
        np.testing.assert_array_equal(simulated, stored_mask(refined, name))
        assert 0 < simulated.sum() < STATES  # some integrated, some inferred
        with h5py.File(refined, "r") as f:
            assert data.integrated == int(simulated.sum()) == f[name].attrs["refine_integrated"]
        np.testing.assert_array_equal(outcome[simulated], want["outcome"][simulated])
        for field in SPARSE:
            values, expected = data[field], want[field]
            assert values.shape == result.grid.shape and values.dtype == expected.dtype
            if values.dtype.kind == "f":
                # Not bit for bit (t_end differs by up to ~5e-8 relative, the others less):
                # a round's scattered states run in chunks of other sizes. A state's value
                # put at another state would be far off.
                np.testing.assert_allclose(
                    values[simulated], expected[simulated], rtol=1e-6, atol=0, err_msg=field
                )
                assert np.isnan(values[~simulated]).all(), field
            else:
                np.testing.assert_array_equal(values[simulated], expected[simulated], field)
                assert (values[~simulated] == FIELDS_BY_NAME[field].fill).all(), field
        # Exactly the stored values, each at its own state.
        with h5py.File(refined, "r") as f:
            sparse = f[name]["integrated"]
            index = sparse["index"][()]
            for field in SPARSE:
                np.testing.assert_array_equal(data[field].ravel()[index], sparse[field][()])
        # t_end is finite at every integrated state: its NaNs are exactly the inferred ones.
        np.testing.assert_array_equal(np.isnan(data["t_end"]), ~simulated)
        assert data.refine["verdict"] in ("clean", "rounds exhausted")
        assert [r["phase"] for r in data.rounds][0] == "lattice"
        assert sum(r["states"] for r in data.rounds) == data.integrated
        assert data.seconds > 0  # from the round table
        with pytest.raises(vhip_jax.ResultFileError, match="has no field 'nope'"):
            data["nope"]


def test_an_old_layout_full_sweep_still_reads(files):
    result = vhip_jax.read_result_file(files[1])
    assert not result.refined and result.refine is None
    for name in CONTROLLERS:
        data = result.controller(name)
        assert not data.refined and data.refine is None and data.rounds is None
        assert list(data.fields) == [f.name for f in vhip_jax.RESULT_FIELDS]
        assert data.simulated.all() and data.simulated.shape == result.grid.shape
        assert data.integrated == STATES
        assert data["outcome"] is data.fields["outcome"]  # kept once read
        assert np.isfinite(data["t_end"]).all()
    assert set(result.closed_form) == {
        name for name, form in vhip_jax.CLOSED_FORMS.items() if not form.needs_foot
    }


@pytest.mark.parametrize("layout", [0, 1], ids=["refined", "full"])
def test_fields_are_read_from_the_file_when_first_asked_for(files, layout, monkeypatch):
    read = []
    original = h5py.Dataset.__getitem__

    def counting(self, selection):
        read.append(self.name)
        return original(self, selection)

    monkeypatch.setattr(h5py.Dataset, "__getitem__", counting)
    result = vhip_jax.read_result_file(files[layout])
    data = result.controller("clipped")
    assert "min_u" in data.fields and len(data.fields) == len(vhip_jax.RESULT_FIELDS)
    assert not any(name.startswith("/clipped/") for name in read), read  # nothing read yet
    data["outcome"]
    assert any(name == "/clipped/outcome" for name in read)
    assert not any(name.endswith("min_u") for name in read), read
    assert data.fields.loaded == ("outcome",)
    data["min_u"]
    assert any(name in ("/clipped/min_u", "/clipped/integrated/min_u") for name in read), read
    assert data.fields.loaded == ("outcome", "min_u")
    assert not any(name.startswith("/closed_form/") for name in read)
    # read() gives a field without keeping it.
    data.fields.read("max_z")
    assert "max_z" not in data.fields.loaded


def test_a_field_is_read_from_the_file_as_it_is_then(files, tmp_path):
    copy = tmp_path / "copy.h5"
    copy.write_bytes(files[0].read_bytes())
    result = vhip_jax.read_result_file(copy)
    data = result.controller("orbital_energy")
    data["outcome"]
    with h5py.File(copy, "r+") as f:
        column = f["orbital_energy"]["integrated"]["max_z"]
        column[...] = 7.0
    assert np.all(data["max_z"][data.simulated] == 7.0)
    copy.unlink()
    with pytest.raises(vhip_jax.ResultFileError, match="copy.h5"):
        data["min_u"]


def test_info_gives_the_integrated_share_and_the_audit(files, capsys):
    refined, full = files
    result = vhip_jax.read_result_file(refined)
    assert main(["info", str(refined)]) == 0
    text = capsys.readouterr().out
    assert "boundary-adaptive ([refine] coarse = 8" in text
    for name in CONTROLLERS:
        data = result.controller(name)
        share = f"{100 * data.integrated / STATES:.1f} % ({data.integrated:,} of {STATES:,})"
        assert f"{name}: integrated {share}" in text
    audits = [line for line in text.splitlines() if line.strip().startswith("audit ")]
    assert len(audits) == 2
    for line in audits:
        assert line.strip().startswith(("audit clean", "audit rounds exhausted"))
        assert "inferred states are wrong (95 % confidence" in line
    assert "over the integrated states: min_u" in text and "chunks" not in text
    assert main(["info", str(full)]) == 0
    text = capsys.readouterr().out
    assert "chunks" in text and "integrated" not in text and "audit" not in text


def stopped_copy(source, target, rounds=3, columns=True):
    """``source`` as a refined sweep's file is while it runs, after ``rounds`` rounds: the
    dense outcome and balanced not written yet, the chunks not done, the integrated columns
    and the round table holding those rounds only (``columns`` False: as files of versions
    that did not repeat outcome and balanced in the columns)."""
    target.write_bytes(source.read_bytes())
    with h5py.File(target, "r+") as f:
        f.attrs["complete"] = False
        for name in CONTROLLERS:
            f[name]["outcome"][...] = NOT_COMPUTED
            f[name]["balanced"][...] = 0
            f["sweep_progress"][name][...] = 0
            for key in ("refine_audit", "refine_integrated"):
                del f[name].attrs[key]
            table = f["sweep_progress/refine"][name]["rounds"]
            table.resize((rounds, 4))
            states = int(table[:, 2].sum())
            integrated = f[name]["integrated"]
            for key in list(integrated):
                if not columns and key in ("outcome", "balanced"):
                    del integrated[key]
                else:
                    integrated[key].resize((states,))
    return target


def test_info_on_an_unfinished_refined_sweep_gives_its_round(files, tmp_path, capsys):
    """A refined sweep stopped after its third round."""
    copy = stopped_copy(files[0], tmp_path / "stopped.h5")
    result = vhip_jax.read_result_file(copy)
    assert result.controller("clipped").refine is None
    assert main(["info", str(copy)]) == 0
    text = capsys.readouterr().out
    assert "INCOMPLETE, refinement round 3 under way (round 2 written last: " in text
    assert "clipped: round 2 (refine) written last, integrated " in text
    assert "outcomes of the integrated states so far:" in text and "chunks" not in text
    old = stopped_copy(files[0], tmp_path / "old.h5", columns=False)
    assert main(["info", str(old)]) == 0
    assert "outcomes: written when the refinement ends" in capsys.readouterr().out


def test_compare_on_a_running_refined_sweep_counts_its_integrated_states(files, tmp_path, capsys):
    copy = stopped_copy(files[0], tmp_path / "running.h5")
    result = vhip_jax.read_result_file(copy)
    assert main(["compare", str(copy), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["complete"] is False
    finished = vhip_jax.read_result_file(files[0])
    for name, entry in report["controllers"].items():
        data = result.controller(name)
        assert 0 < entry["computed"] == entry["integrated"] == data.integrated < STATES
        assert entry["inferred"] == 0 and np.isfinite(entry["agreement"])
        # The states integrated so far hold the outcomes the finished sweep gives them.
        mask = data.simulated
        np.testing.assert_array_equal(
            data["outcome"][mask], finished.controller(name)["outcome"][mask]
        )
        assert (data["outcome"][~mask] == NOT_COMPUTED).all()
    assert main(["compare", str(copy)]) == 0
    text = capsys.readouterr().out
    assert "The sweep is running: counts over the states integrated so far" in text


def test_compare_counts_every_state_and_says_how_many_were_inferred(files, capsys):
    refined, full = files
    result = vhip_jax.read_result_file(refined)
    assert main(["compare", str(refined), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    for name, entry in report["controllers"].items():
        data = result.controller(name)
        assert entry["states"] == entry["computed"] == STATES
        assert sum(entry["outcome_counts"].values()) == STATES
        assert entry["integrated"] == data.integrated
        assert entry["inferred"] == STATES - data.integrated > 0
        assert 0 <= entry["disagreements_inferred"] <= entry["disagreements"]
    assert main(["compare", str(refined)]) == 0
    text = capsys.readouterr().out
    entry = report["controllers"]["clipped"]
    assert (
        f"clipped: {entry['integrated']:,} of {STATES:,} states integrated, "
        f"{entry['inferred']:,} inferred" in text
    )
    assert main(["compare", str(full), "--json"]) == 0
    for entry in json.loads(capsys.readouterr().out)["controllers"].values():
        assert entry["inferred"] == 0 and entry["integrated"] == STATES
    assert main(["compare", str(full)]) == 0
    assert "inferred" not in capsys.readouterr().out


def test_two_files_and_two_controllers_say_what_was_inferred(files, capsys):
    refined, full = files
    result = vhip_jax.read_result_file(refined)
    assert main(["compare", str(refined), str(full), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    for name, entry in report["controllers"].items():
        assert entry["states"] == STATES
        assert entry["inferred_a"] == STATES - result.controller(name).integrated
        assert entry["inferred_b"] == 0
        assert 0 <= entry["changed_inferred"] <= entry["changed"]
    assert main(["compare", str(refined), "--controllers", *CONTROLLERS, "--json"]) == 0
    pair = json.loads(capsys.readouterr().out)
    inferred = [STATES - result.controller(n).integrated for n in CONTROLLERS]
    assert [pair["inferred_a"], pair["inferred_b"]] == inferred
    assert main(["compare", str(refined), "--controllers", *CONTROLLERS]) == 0
    text = capsys.readouterr().out
    assert f"{inferred[0]:,} states inferred in A, {inferred[1]:,} in B" in text
    assert main(["compare", str(full), "--controllers", *CONTROLLERS]) == 0
    assert "inferred" not in capsys.readouterr().out


def test_open_result_has_a_simulated_variable(files):
    pytest.importorskip("xarray")
    refined, full = files
    data = vhip_jax.open_result(refined)
    result = vhip_jax.read_result_file(refined)
    for name in CONTROLLERS:
        mask = data["simulated"].sel(controller=name).values.astype(bool)
        np.testing.assert_array_equal(mask, stored_mask(refined, name))
        min_u = data["min_u"].sel(controller=name).values
        assert np.isnan(min_u[~mask]).all()
        np.testing.assert_array_equal(min_u, result.controller(name)["min_u"])
    assert data["simulated"].attrs["flag_meanings"] == "inferred integrated"
    assert int(vhip_jax.open_result(full)["simulated"].sum()) == 2 * STATES


def test_the_paper_statistics_use_the_integrated_states_and_say_so(files):
    refined, full = files
    result = vhip_jax.read_result_file(refined)
    rows = extreme_actions(result)
    for row in rows:
        data = result.controller(row["controller"])
        integrated = data["balanced"].astype(bool) & data.simulated
        assert row["integrated_only"] and row["balanced"] == int(data["balanced"].sum())
        assert row["states"] == int(integrated.sum()) < row["balanced"]
    assert "The sweep is boundary-adaptive: the peaks are over its integrated" in (
        beyond_markdown(rows, [], "none")
    )
    plain = extreme_actions(vhip_jax.read_result_file(full))
    assert not any(row["integrated_only"] for row in plain)
    assert "boundary-adaptive" not in beyond_markdown(plain, [], "none")


def test_the_report_notes_a_refined_sweep(files):
    refined, full = files
    members = [
        Member(path.stem, result, vhip_jax.compare_result(result), [])
        for path, result in ((p, vhip_jax.read_result_file(p)) for p in files)
    ]
    note = refine_note(members[0])
    integrated = members[0].result.controller("clipped").integrated
    assert note.startswith("Boundary-adaptive sweep: ")
    assert f"clipped integrated {integrated:,} of {STATES:,} states" in note
    assert refine_note(members[1]) is None


@pytest.fixture
def drawn(monkeypatch):
    """The slice figures drawn, kept as they are saved."""
    from vhip_jax.plotting import slice_figure

    return keep_drawn(monkeypatch, slice_figure)


def dots(fig) -> list:
    """The lines of the slice drawn with the integrated states' marker."""
    from vhip_jax.plotting.slice_figure import SIMULATED_MARKER

    (ax,) = [ax for ax in fig.axes if ax.get_legend() is not None]
    return [
        line
        for line in ax.get_lines()
        if line.get_marker() == SIMULATED_MARKER["marker"] and line.get_linestyle() == "None"
    ]


def test_plot_slice_marks_the_integrated_states(files, tmp_path, drawn, capsys):
    refined, full = files
    result = vhip_jax.read_result_file(refined)
    out = tmp_path / "slice.png"
    argv = ["plot", str(refined), "--figure", "slice", "--controller", "clipped", "-o", str(out)]
    assert main([*argv, "--show-simulated"]) == 0
    assert out.stat().st_size > 1000
    (line,) = dots(drawn[-1])
    mask = result.controller("clipped").simulated[:, 0, :, 0]  # (x0, xd0)
    x0, xd0 = result.grid.axes["x0"], result.grid.axes["xd0"]
    i, j = np.nonzero(mask)
    np.testing.assert_array_equal(line.get_xdata(), x0[i])
    np.testing.assert_array_equal(line.get_ydata(), xd0[j])
    labels = [t.get_text() for t in drawn[-1].axes[0].get_legend().get_texts()]
    assert f"integrated ({int(mask.sum()):,} of {STATES:,}; others inferred)" in labels
    assert main(argv) == 0
    assert dots(drawn[-1]) == []  # only when asked for
    full_out = ["plot", str(full), "--figure", "slice", "-o", str(out), "--show-simulated"]
    assert main(full_out) == 0
    (line,) = dots(drawn[-1])
    assert len(line.get_xdata()) == STATES
    capsys.readouterr()
    assert main(["plot", str(refined), "--figure", "fig6", "-o", str(out), "--show-simulated"]) == 2
    assert "--show-simulated applies to --figure slice only" in capsys.readouterr().err
