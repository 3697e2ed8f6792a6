"""The solver's diffrax and equinox window: refused outside it in one line, the same bounds
as ``pyproject.toml``."""

import tomllib
from pathlib import Path

import pytest

import vhip_jax
from vhip_jax.solve import solver_adapter

PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"


@pytest.mark.parametrize(
    "package, version", [("diffrax", "0.8.0"), ("diffrax", "0.6.3"), ("equinox", "0.14.0rc1")]
)
def test_a_version_outside_the_window_is_refused_in_one_line(monkeypatch, package, version):
    installed = solver_adapter.installed_version
    monkeypatch.setattr(
        solver_adapter,
        "installed_version",
        lambda name: version if name == package else installed(name),
    )
    with pytest.raises(solver_adapter.SolverVersionError) as error:
        solver_adapter.check_versions()
    message = str(error.value)
    assert isinstance(error.value, vhip_jax.VhipError)
    assert "\n" not in message
    assert f"{package} {version} is installed" in message
    assert f"pip install '{solver_adapter.requirement(package)}'" in message


def test_the_installed_versions_and_the_window_edges_are_accepted(monkeypatch):
    solver_adapter.check_versions()  # the installed diffrax and equinox
    edges = {"diffrax": "0.7.0", "equinox": "0.13.99.post1"}
    monkeypatch.setattr(solver_adapter, "installed_version", lambda name: edges[name])
    solver_adapter.check_versions()


def test_pyproject_bounds_diffrax_and_equinox_by_the_window():
    dependencies = tomllib.loads(PYPROJECT.read_text())["project"]["dependencies"]
    for package in solver_adapter.SUPPORTED:
        assert solver_adapter.requirement(package) in dependencies
