"""Controllers defined outside the package, named by import path, run through every command."""

import json
import os
import subprocess
import sys
from pathlib import Path

import h5py
import matplotlib.image
import numpy as np
import pytest

import vhip_jax
from helpers import LANES
from vhip_jax.cli import main

PLUGINS = Path(__file__).resolve().parents[1] / "examples"
PD = "user_controllers:pd_height"
COPY = "user_controllers:orbital_energy_copy"

CONFIG = f"""
[model]
g = 9.8
z_final = 1.0

[controllers]
names = ["orbital_energy", "{COPY}", "{PD}"]

[controllers.options."{PD}"]
stiffness = 55.0

[grid]
x0  = {{ start = -0.5, stop = 0.5, num = 21 }}
z0  = {{ start = 0.9, stop = 1.1, num = 3 }}
xd0 = {{ start = -1.5, stop = 1.5, num = 21 }}
zd0 = {{ value = 0.0 }}

[solver]
lanes_per_device = {LANES}
"""


@pytest.fixture
def plugins_on_path(monkeypatch):
    monkeypatch.syspath_prepend(str(PLUGINS))


@pytest.fixture
def plugin_sweep(tmp_path, plugins_on_path):
    config_path = tmp_path / "plugins.toml"
    config_path.write_text(CONFIG)
    output = tmp_path / "plugins.h5"
    assert main(["sweep", str(config_path), "-o", str(output), "-q"]) == 0
    return config_path, output


def test_keyword_controller_has_documented_defaults():
    controller = vhip_jax.Controller(name="mine", command=lambda state, params: params.g)
    assert controller.description == ""
    assert controller.closed_form is None
    assert controller.may_pull and controller.foot_guard
    assert controller.singularity_margin is None
    params = vhip_jax.ControlParameters(9.8, 1.2, 0.9)
    assert controller.balance_height(params) == 1.2


def test_plugin_runs_through_sweep_info_compare_plots_report_threshold(
    plugin_sweep, tmp_path, capsys
):
    config_path, output = plugin_sweep
    with h5py.File(output, "r") as f:
        group = f["pd_height"]
        assert group.attrs["reference"] == PD
        assert json.loads(group.attrs["options"]) == {"stiffness": 55.0}
        assert group.attrs["closed_form"] == ""
        assert "stiffness" in json.loads(f.attrs["resolved_config"])["controllers"][2]["options"]
    capsys.readouterr()

    assert main(["info", str(output)]) == 0
    assert f"pd_height (plug-in {PD})" in capsys.readouterr().out

    assert main(["compare", str(output), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    entry = report["controllers"]["pd_height"]
    assert entry["reference"] == PD and entry["closed_form"] is None
    assert sum(entry["outcome_counts"].values()) == 21 * 3 * 21
    assert report["controllers"]["orbital_energy_copy"]["closed_form"] == "orbital_energy_25"

    for figure in ("fig6", "fig5", "slice"):
        image = tmp_path / f"{figure}.png"
        argv = ["plot", str(output), "--figure", figure, "-o", str(image)]
        assert main([*argv, "--controller", "pd_height"]) == 0, figure
        assert matplotlib.image.imread(image).shape[0] > 100

    report_dir = tmp_path / "report"
    assert main(["report", str(output), "-o", str(report_dir), "-q"]) == 0
    assert "pd_height" in (report_dir / "index.md").read_text()

    capsys.readouterr()
    threshold = ["threshold", "-c", PD, "--option", "stiffness=55.0", "--x0=-0.3", "--json"]
    assert main([*threshold, "--iterations", "4"]) == 0
    rays = json.loads(capsys.readouterr().out)
    assert rays["controller"] == "pd_height" and rays["rays"][0]["closed_form"] is None


def test_a_users_copy_of_20_balances_where_the_builtin_does(plugin_sweep):
    _, output = plugin_sweep
    result = vhip_jax.read_result_file(output)
    builtin = result.controller("orbital_energy")
    copy = result.controller("orbital_energy_copy")
    np.testing.assert_array_equal(copy["balanced"], builtin["balanced"])
    assert builtin["balanced"].sum() > 50
    # Without the singularity margin only the kind of failure may change.
    failed = {int(vhip_jax.Outcome.SINGULAR), int(vhip_jax.Outcome.DIVERGED)}
    changed = copy["outcome"] != builtin["outcome"]
    assert set(np.unique(copy["outcome"][changed])) <= failed
    assert set(np.unique(builtin["outcome"][changed])) <= failed


def test_the_copy_balances_where_the_builtin_does_off_the_slice(plugins_on_path, rng):
    states = np.stack(
        [
            rng.uniform(-0.5, 0.5, 400),
            rng.uniform(0.8, 1.2, 400),
            rng.uniform(-1.5, 1.5, 400),
            rng.uniform(-0.4, 0.4, 400),
        ],
        axis=1,
    )
    builtin = vhip_jax.simulate_states(
        states, 9.8, 1.0, controller="orbital_energy", lanes_per_device=LANES
    )
    copy = vhip_jax.simulate_states(states, 9.8, 1.0, controller=COPY, lanes_per_device=LANES)
    balanced = builtin["outcome"] == vhip_jax.Outcome.BALANCED
    np.testing.assert_array_equal(copy["outcome"] == vhip_jax.Outcome.BALANCED, balanced)
    assert balanced.sum() > 40


def test_readers_never_import_the_plugin(plugin_sweep, tmp_path):
    _, output = plugin_sweep
    environment = {**os.environ, "VHIP_JAX_COMPILE_CACHE": "off"}
    environment.pop("PYTHONPATH", None)
    for command in (["info", str(output)], ["compare", str(output), "--json"]):
        done = subprocess.run(
            [sys.executable, "-m", "vhip_jax", *command],
            capture_output=True,
            text=True,
            env=environment,
            cwd=tmp_path,
        )
        assert done.returncode == 0, done.stderr
        assert "pd_height" in done.stdout


def test_resume_after_the_plugin_module_changed_is_refused(tmp_path, monkeypatch):
    module = tmp_path / "lab_controllers.py"
    module.write_text(
        "import vhip_jax\n"
        "def law(state, params):\n"
        "    return params.g / state[1] + 0.0 * state[0]\n"
        "constant = vhip_jax.Controller(name='constant', command=law, may_pull=False)\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    text = CONFIG.replace(f'"orbital_energy", "{COPY}", "{PD}"', '"lab_controllers:constant"')
    text = text.replace(f'[controllers.options."{PD}"]\nstiffness = 55.0\n', "")
    before = vhip_jax.parse_config(text)
    output = tmp_path / "out.h5"
    vhip_jax.run_sweep(before, output, progress=False)
    vhip_jax.run_sweep(before, output, resume=True, progress=False)  # unchanged: accepted

    module.write_text(module.read_text() + "# tuned\n")
    with pytest.raises(vhip_jax.ResultFileError, match="source of plug-in 'lab_controllers:"):
        vhip_jax.run_sweep(vhip_jax.parse_config(text), output, resume=True, progress=False)


BAD_MODULE = """
import vhip_jax

not_a_controller = 3

def returns_a_number(**options):
    return 4

def fails_to_trace(state, params):
    if state[0] > 0:  # Python control flow on a traced value
        return params.g
    return 0.0 * params.g

untraceable = vhip_jax.Controller(name="untraceable", command=fails_to_trace)
complex_command = vhip_jax.Controller(name="complex_command", command=lambda s, p: 1j * p.g)
vector_cop = vhip_jax.Controller(
    name="vector_cop", command=lambda s, p: p.g, cop=lambda s, p: s[:2]
)
"""


@pytest.mark.parametrize(
    "name, expected",
    [
        ("no such:thing", "is not an import path"),
        ("orbital_energie", "unknown controller 'orbital_energie'"),
        ("nowhere_module_xyz:thing", "no module 'nowhere_module_xyz'"),
        ("bad_plugins:missing", "has no attribute 'missing'"),
        ("bad_plugins:not_a_controller", "must be a vhip_jax.Controller or a function"),
        ("bad_plugins:returns_a_number", "returned int, not a vhip_jax.Controller"),
        ("bad_plugins:untraceable", "fail to trace under jax.vmap in float64"),
        ("bad_plugins:complex_command", "command returned complex128 values; it must return"),
        ("bad_plugins:vector_cop", "cop must return one number per state (a centre of"),
    ],
)
def test_bad_plugins_get_one_line_errors(tmp_path, monkeypatch, capsys, name, expected):
    (tmp_path / "bad_plugins.py").write_text(BAD_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    config = tmp_path / "bad.toml"
    config.write_text(
        CONFIG.replace(f'"orbital_energy", "{COPY}", "{PD}"', f'"{name}"').replace(
            f'[controllers.options."{PD}"]\nstiffness = 55.0\n', ""
        )
    )
    assert main(["sweep", str(config), "-o", str(tmp_path / "out.h5"), "-q"]) == 2
    error = capsys.readouterr().err.strip()
    assert len(error.splitlines()) == 1 and expected in error, error
    assert not (tmp_path / "out.h5").exists()


def test_options_for_a_builtin_are_refused():
    text = CONFIG.replace(f'[controllers.options."{PD}"]', '[controllers.options."orbital_energy"]')
    with pytest.raises(vhip_jax.ConfigError, match="take no options"):
        vhip_jax.parse_config(text.replace(f', "{COPY}", "{PD}"', ""))


def test_reading_a_config_does_not_start_jax(tmp_path):
    config = tmp_path / "plain.toml"
    config.write_text(
        CONFIG.replace(f', "{COPY}", "{PD}"', "").replace(
            f'[controllers.options."{PD}"]\nstiffness = 55.0\n', ""
        )
    )
    code = (
        "import sys, vhip_jax\n"
        f"config = vhip_jax.load_config({str(config)!r})\n"
        "config.fingerprint()\n"
        "assert config.resolve_controllers()[0].name == 'orbital_energy'\n"
        "assert 'jax' not in sys.modules, 'jax was imported'\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


INT_MODULE = """
import numpy as np
import vhip_jax

# Outputs of every type but the sweep's float: each is cast, and sweeps as the float law does.
one = vhip_jax.Controller(name="one", command=lambda state, params: 1)
one_float = vhip_jax.Controller(name="one_float", command=lambda state, params: 1.0)
one_bool = vhip_jax.Controller(name="one_bool", command=lambda state, params: state[1] > -1)
one_0d = vhip_jax.Controller(name="one_0d", command=lambda state, params: np.array(1))
one_f32 = vhip_jax.Controller(name="one_f32", command=lambda state, params: np.float32(1))
"""


def test_a_plugin_returning_an_int_or_a_bool_sweeps_as_its_float_twin(tmp_path, monkeypatch):
    (tmp_path / "int_plugins.py").write_text(INT_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    names = ", ".join(f'"int_plugins:{n}"' for n in ("one_float", "one", "one_bool", "one_0d"))
    config = tmp_path / "ints.toml"
    config.write_text(
        CONFIG.replace(f'"orbital_energy", "{COPY}", "{PD}"', names)
        .replace(f'[controllers.options."{PD}"]\nstiffness = 55.0\n', "")
        .replace("num = 21", "num = 5")
    )
    output = tmp_path / "ints.h5"
    assert main(["sweep", str(config), "-o", str(output), "-q"]) == 0
    result = vhip_jax.read_result_file(output)
    want = result.controller("one_float")
    for name in ("one", "one_bool", "one_0d"):
        for field in ("outcome", "t_end", "min_u"):
            np.testing.assert_array_equal(result.controller(name)[field], want[field], name)
    left = sorted(p.name for p in tmp_path.iterdir() if p.name != "__pycache__")
    assert left == ["int_plugins.py", "ints.h5", "ints.toml"], left  # no lock, no journal
    # In float64, a float32 output is cast up like the others.
    states = np.array([[0.1, 1.0, -0.3, 0.0]])
    got = vhip_jax.simulate_states(
        states, 9.8, 1.0, controller="int_plugins:one_f32", lanes_per_device=LANES
    )
    ref = vhip_jax.simulate_states(
        states, 9.8, 1.0, controller="int_plugins:one_float", lanes_per_device=LANES
    )
    np.testing.assert_array_equal(got["final_state"], ref["final_state"])
