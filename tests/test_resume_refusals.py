"""A refused resume names each setting that differs, with its old and new value."""

import json

import h5py
import pytest

import vhip_jax
from helpers import config_text, small_config
from vhip_jax.cli import main
from vhip_jax.core.errors import OutputExists
from vhip_jax.sweep.fingerprint_changes import fingerprint_changes
from vhip_jax.sweep.journal import Journal

GRID = {"x0": (-0.5, 0.5, 5), "xd0": (-1.5, 1.5, 5)}
SOLVER = {"chunk_size": 25}
MODULE = """
import vhip_jax


def constant(scale=1.0):
    def law(state, params):
        return scale * params.g / state[1] + 0.0 * state[0]

    return vhip_jax.Controller(name="constant", command=law, may_pull=False)
"""


def plugin_text(scale: float, grid=None, **options) -> str:
    grid = {**GRID, **(grid or {})}
    text = config_text(["lab_law:constant"], grid=grid, solver=SOLVER, **options)
    return text + f'[controllers.options."lab_law:constant"]\nscale = {scale!r}\n'


@pytest.fixture
def lab_module(tmp_path, monkeypatch):
    module = tmp_path / "lab_law.py"
    module.write_text(MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    return module


def changes(before: str, after: str) -> list[str]:
    return fingerprint_changes(
        vhip_jax.parse_config(before).fingerprint(), vhip_jax.parse_config(after).fingerprint()
    )


def test_each_kind_of_edit_is_named_with_both_values(lab_module):
    base = plugin_text(1.0)
    assert changes(base, base) == []
    assert changes(base, plugin_text(1.5)) == [
        '[controllers.options."lab_law:constant"]: {"scale": 1.0} -> {"scale": 1.5}'
    ]
    grid = {"x0": (-0.5, 0.5, 7), "z0": 0.9}
    assert changes(base, plugin_text(1.0, grid=grid)) == [
        "[grid] x0.num: 5 -> 7",
        "[grid] z0.value: 1.0 -> 0.9",
    ]
    rtol = plugin_text(1.0).replace("[solver]\n", "[solver]\nrtol = 1e-07\n")
    assert changes(base, rtol) == ["[solver] rtol: 1e-06 -> 1e-07"]
    limited = plugin_text(1.0, limits="friction = 0.5")
    assert changes(base, limited) == ["[limits] friction: none -> 0.5"]
    before = vhip_jax.parse_config(base).fingerprint()
    lab_module.write_text(MODULE + "# a comment-only edit\n")
    after = vhip_jax.parse_config(base).fingerprint()
    assert fingerprint_changes(before, after) == [
        "the source of plug-in 'lab_law:constant' changed"
    ]


def test_keys_it_does_not_know_are_named_by_their_path():
    fingerprint = small_config().fingerprint()
    older = json.loads(fingerprint)
    del older["decision_rule"]
    older["settings"]["retired"] = 3
    assert fingerprint_changes(json.dumps(older), fingerprint) == [
        "[solver] retired: 3 -> (absent)",
        "the decision rule's version (outcomes of this version of vhip_jax): (absent) -> 2",
    ]
    assert fingerprint_changes("not json", fingerprint) == [
        "the stored fingerprint is not readable JSON"
    ]


def test_a_refused_resume_names_the_change(lab_module, tmp_path):
    output = tmp_path / "mine.h5"
    vhip_jax.run_sweep(vhip_jax.parse_config(plugin_text(1.0)), output, progress=False)
    with pytest.raises(vhip_jax.ResultFileError) as refusal:
        vhip_jax.run_sweep(
            vhip_jax.parse_config(plugin_text(1.25)), output, resume=True, progress=False
        )
    message = str(refusal.value)
    assert message.startswith(f"cannot resume {str(output)!r}: it was made from a different")
    assert '{"scale": 1.0} -> {"scale": 1.25}' in message and "force=True" in message
    assert refusal.value.changes == (
        '[controllers.options."lab_law:constant"]: {"scale": 1.0} -> {"scale": 1.25}',
    )


def test_the_library_names_its_arguments_and_the_cli_its_flags(tmp_path, capsys):
    config = tmp_path / "small.toml"
    config.write_text(config_text(["clipped"], grid=GRID, solver=SOLVER))
    output = tmp_path / "small.h5"
    assert main(["sweep", str(config), "-o", str(output), "-q"]) == 0
    with pytest.raises(OutputExists) as refusal:
        vhip_jax.run_sweep(vhip_jax.load_config(config), output, progress=False)
    assert refusal.value.path == str(output) and refusal.value.resumable
    assert "use force=True to overwrite it, or resume=True to continue it" in str(refusal.value)
    capsys.readouterr()
    assert main(["sweep", str(config), "-o", str(output), "-q"]) == 2
    assert "use --force to overwrite it, or --resume to continue it" in capsys.readouterr().err
    other = tmp_path / "other.toml"
    other.write_text(config_text(["clipped"], grid={**GRID, "x0": (-0.5, 0.5, 7)}, solver=SOLVER))
    assert main(["sweep", str(other), "-o", str(output), "-q"]) == 2
    err = capsys.readouterr().err
    assert "holds another sweep" in err and "--force" in err and "--resume" not in err
    assert main(["sweep", str(other), "-o", str(output), "-q", "--resume"]) == 2
    err = capsys.readouterr().err
    assert "[grid] x0.num: 5 -> 7" in err and "or --force to start again" in err


def test_an_unreadable_file_is_compared_through_its_journal(tmp_path):
    output = tmp_path / "broken.h5"
    stored = small_config(grid=GRID, solver=SOLVER)
    Journal(output).start(stored.fingerprint())
    output.write_bytes(b"not an HDF5 file")
    with pytest.raises(OSError):
        h5py.File(output, "r")
    other = small_config(grid={**GRID, "xd0": (-1.5, 1.5, 9)}, solver=SOLVER)
    with pytest.raises(vhip_jax.ResultFileError, match=r"\[grid\] xd0.num: 5 -> 9"):
        vhip_jax.run_sweep(other, output, resume=True, progress=False)
