"""A result file says which code computed the closed forms it stores, and info and compare
say whether they are this code's."""

import json

import h5py
import pytest

import vhip_jax
from helpers import config_text
from vhip_jax.cli import main
from vhip_jax.core.code_digest import closed_forms_digest

GRID = {"x0": (-0.2, 0.2, 5), "xd0": (-0.6, 0.6, 5)}


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    path = tmp_path_factory.mktemp("closed_forms") / "small.h5"
    config = vhip_jax.parse_config(config_text(["clipped"], grid=GRID))
    return vhip_jax.run_sweep(config, path, progress=False)


def edited(source, target, edit):
    target.write_bytes(source.read_bytes())
    with h5py.File(target, "r+") as f:
        edit(f.attrs)
    return target


def said(path, capsys):
    assert main(["info", str(path)]) == 0
    info = [line for line in capsys.readouterr().out.splitlines() if line.startswith("closed")]
    assert main(["compare", str(path), "--json"]) == 0
    return info, json.loads(capsys.readouterr().out)["closed_forms_current"]


def test_a_fresh_file_holds_this_codes_closed_forms(swept, capsys):
    with h5py.File(swept, "r") as f:
        assert f.attrs["closed_forms_digest"] == closed_forms_digest()
    assert vhip_jax.read_result_file(swept).closed_forms_current is True
    assert said(swept, capsys) == (["closed forms: as this code computes them"], True)


def test_closed_forms_of_other_code_are_said_to_differ(swept, tmp_path, capsys):
    def other(attrs):
        attrs["closed_forms_digest"] = "0" * 64

    info, current = said(edited(swept, tmp_path / "old.h5", other), capsys)
    assert current is False
    assert "earlier version of the code" in info[0] and "sweep again with --force" in info[0]


def test_a_file_that_does_not_record_it_says_so(swept, tmp_path, capsys):
    def unrecorded(attrs):
        del attrs["closed_forms_digest"]

    info, current = said(edited(swept, tmp_path / "older.h5", unrecorded), capsys)
    assert current is None and "does not record which code" in info[0]


def test_the_digest_ignores_docstrings_and_follows_the_code(tmp_path):
    from vhip_jax.core.code_digest import code_digest

    module = tmp_path / "forms" / "region.py"
    module.parent.mkdir()
    module.write_text('"""A region."""\n\ndef inside(x):\n    return x < 1\n')
    digest = code_digest([module.parent])
    module.write_text('"""The region, reworded."""\n\ndef inside(x):\n    return x < 1\n')
    assert code_digest([module.parent]) == digest
    module.write_text('"""A region."""\n\ndef inside(x):\n    return x < 2\n')
    assert code_digest([module.parent]) != digest


def test_a_cached_sweep_with_other_codes_closed_forms_is_swept_again(tmp_path):
    from vhip_jax.sweep.run import run_or_reuse

    config = vhip_jax.parse_config(config_text(["clipped"], grid=GRID))
    path = tmp_path / "cached.h5"
    assert run_or_reuse(config, path, progress=False).how == "computed"
    assert run_or_reuse(config, path, progress=False).how == "reused"
    with h5py.File(path, "r+") as f:
        f.attrs["closed_forms_digest"] = "0" * 64  # as an earlier code wrote it
    again = run_or_reuse(config, path, progress=False)
    assert again.how == "computed" and again.stale_closed_forms
    assert "closed forms as another version of the code computed them" in again.describe()
    assert vhip_jax.read_result_file(path).closed_forms_current is True
    assert run_or_reuse(config, path, progress=False).how == "reused"
