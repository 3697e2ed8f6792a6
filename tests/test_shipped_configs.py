"""The configs ship with the package: a command that names ``configs/...`` finds them from
any folder, and a path that exists is taken as given."""

from pathlib import Path

from vhip_jax.sweep.shipped_configs import resolve_config, shipped_config

ROOT = Path(__file__).resolve().parent.parent


def test_every_repository_config_is_shipped():
    configs = sorted(p.relative_to(ROOT) for p in (ROOT / "configs").rglob("*.toml"))
    assert configs
    for relative in configs:
        shipped = shipped_config(relative)
        assert shipped is not None, relative
        assert shipped.read_text() == (ROOT / relative).read_text()


def test_resolution_from_another_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert (
        resolve_config("configs/fig6.toml").read_text() == (ROOT / "configs/fig6.toml").read_text()
    )
    own = tmp_path / "configs" / "fig6.toml"
    own.parent.mkdir()
    own.write_text("# a user's own\n")
    assert resolve_config("configs/fig6.toml") == Path("configs/fig6.toml")  # as given
    assert resolve_config("configs/missing.toml") is None
    assert resolve_config("elsewhere/fig6.toml") is None
    assert shipped_config("configs/../pyproject.toml") is None
