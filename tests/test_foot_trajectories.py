"""Single trajectories on a finite foot (issue 17, item 6): ``simulate --config`` and
``plot-trajectory --config`` take the config's foot, and the time series carry the CoP
``r`` (0 for a point foot or a law without a CoP)."""

import h5py
import numpy as np
import pytest

import vhip_jax
from helpers import config_text
from vhip_jax import Outcome
from vhip_jax.cli import main
from vhip_jax.core.control_timing import ControlTiming
from vhip_jax.core.foot import Foot
from vhip_jax.solve.trajectory_file import COLUMNS

#: lip_capture balances it on the foot [-0.1, 0.1] (capture point 0.052 m) and not without.
STATE = ("0.02", "1", "0.1", "0")


def foot_config(tmp_path, controllers=("lip_capture", "dcm_height"), heel=0.1, toe=0.1):
    text = config_text(controllers)
    path = tmp_path / "foot.toml"
    path.write_text(
        text.replace("[controllers]", f"foot = {{ heel = {heel}, toe = {toe} }}\n[controllers]")
    )
    return path


def simulate(argv, out, state=STATE):
    x0, z0, xd0, zd0 = state
    command = ["simulate", "--x0", x0, "--z0", z0, "--xd0", xd0, "--zd0", zd0, "-o", str(out)]
    assert main(command + argv) == 0


def test_the_trajectory_carries_the_cop_held_inside_the_foot():
    state = [-0.2, 1.0, 1.0, 0.0]  # dcm_height pushes with its CoP on the toe, then returns
    settings = vhip_jax.SolverSettings(foot=Foot(0.1, 0.1))
    run = vhip_jax.simulate_trajectory(state, 9.8, 1.0, controller="dcm_height", settings=settings)
    assert run.r.shape == run.t.shape and run.outcome == Outcome.BALANCED
    assert run.r.max() == pytest.approx(0.1) and run.r.min() >= -0.1
    assert abs(run.r[-1]) < 1e-3  # at rest above the ankle
    # A law without a CoP keeps the ankle, a point foot has nothing else.
    plain = vhip_jax.simulate_trajectory(state, 9.8, 1.0, controller="clipped", settings=settings)
    point = vhip_jax.simulate_trajectory(state, 9.8, 1.0, controller="dcm_height")
    assert (plain.r == 0).all() and (point.r == 0).all()


def test_simulate_takes_the_foot_from_the_config(tmp_path, capsys):
    config = foot_config(tmp_path)
    simulate(["-c", "lip_capture"], tmp_path / "point.csv")
    assert "DIVERGED" in capsys.readouterr().out
    simulate(["-c", "lip_capture", "--config", str(config)], tmp_path / "foot.csv")
    printed = capsys.readouterr().out
    assert "BALANCED" in printed and "foot [-0.1, 0.1] m: CoP r in [" in printed
    header = [line for line in (tmp_path / "foot.csv").read_text().splitlines() if "[" in line]
    assert header[-1].startswith("# t [s],") and header[-1].endswith(",r [m]")
    table = np.loadtxt(tmp_path / "foot.csv", delimiter=",")
    assert table.shape[1] == len(COLUMNS) == 8
    r = table[:, 7]
    # lip_capture's CoP (1 + k) xi: 0.104 m at the start, held on the toe, then back in.
    assert 2 * (0.02 + 0.1 / np.sqrt(9.8)) > 0.1 and r[0] == 0.1
    assert (np.abs(r) <= 0.1).all() and (r < 0.1).any() and abs(r[-1]) < 1e-3


def test_the_hdf5_series_has_r_and_the_foot_only_where_there_is_one(tmp_path, capsys):
    config = foot_config(tmp_path, controllers=("clipped",))
    simulate(["-c", "dcm_height", "--config", str(config)], tmp_path / "foot.h5")
    assert "CoP r in" in capsys.readouterr().out
    simulate(["-c", "clipped"], tmp_path / "point.h5")
    assert "CoP r in" not in capsys.readouterr().out
    with h5py.File(tmp_path / "foot.h5") as f:
        assert list(f) == sorted(COLUMNS) and f["r"].attrs["units"] == "m"
        assert (f.attrs["heel"], f.attrs["toe"]) == (0.1, 0.1)
        assert f.attrs["outcome"] == "BALANCED" and np.ptp(f["r"][()]) > 0
    with h5py.File(tmp_path / "point.h5") as f:
        assert "heel" not in f.attrs and "toe" not in f.attrs
        assert (f["r"][()] == 0).all()


def test_a_point_foot_series_is_as_before_with_r_zero(tmp_path):
    state = ("-0.3", "1", "0.8", "0")  # Fig 4: balanced after a ballistic phase
    simulate(["-c", "clipped"], tmp_path / "point.csv", state)
    table = np.loadtxt(tmp_path / "point.csv", delimiter=",")
    run = vhip_jax.simulate_trajectory([float(v) for v in state], 9.8, 1.0, controller="clipped")
    assert run.outcome == Outcome.BALANCED and len(run.t) > 10
    before = np.column_stack([run.t, run.state, run.u, run.leg_force])
    np.testing.assert_array_equal(table[:, :7], before)
    assert (table[:, 7] == 0).all()


def test_plot_trajectory_takes_the_foot_from_the_config(tmp_path, monkeypatch):
    import vhip_jax.plotting.trajectory_figures as figures

    drawn = []

    def keep(runs, output, **options):
        drawn.append((runs, options))
        return output

    monkeypatch.setattr(figures, "plot_trajectories", keep)
    config = foot_config(tmp_path)
    argv = ["plot-trajectory", "--state", ",".join(STATE), "--controller", "lip_capture"]
    assert main(argv + ["-o", str(tmp_path / "point.png")]) == 0
    assert main(argv + ["--config", str(config), "-o", str(tmp_path / "foot.png")]) == 0
    (point, _), (foot, options) = drawn
    assert point[0].trajectory.outcome == Outcome.DIVERGED and (point[0].trajectory.r == 0).all()
    assert foot[0].trajectory.outcome == Outcome.BALANCED and foot[0].trajectory.r.max() > 0
    continuous = ControlTiming()
    assert options == {"g": 9.8, "z_final": 1.0, "allow_pulling": False, "control": continuous}
