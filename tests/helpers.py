"""What the tests share: the paper's model constants and one builder of sweep configs.

``config_text`` writes the TOML of a small sweep (a Fig 6 style slice unless told
otherwise); ``small_config`` parses it into a :class:`vhip_jax.SweepConfig`.
"""

import json
import os
import signal
import subprocess
import sys
import time
import tomllib

import h5py
import numpy as np

import vhip_jax
from vhip_jax.core.defaults import G, Z_FINAL
from vhip_jax.sweep import config_writer

__all__ = [
    "G",
    "Z_FINAL",
    "FIG6_GRID",
    "ALL_CONTROLLERS",
    "LANES",
    "config_text",
    "small_config",
    "kill_sweep_when",
]

#: The built-in controllers, in the order the tests name them.
ALL_CONTROLLERS = ("orbital_energy", "clipped", "lip")

#: Lanes per device of the tests' lane programs, in their configs (``config_text``) and in
#: their direct simulations (``simulate_states(..., lanes_per_device=LANES)``). A lane program
#: is compiled per controller, settings structure and lane count, and XLA's compile is most of
#: the suite's time: one lane count, shared by every test that does not test lane counts,
#: lets a program compiled by one test file be loaded by the others from the session's cache
#: (tests/conftest.py). Few lanes: on the CPU a small program compiles and runs faster than the
#: package's default of 256 lanes, and chunks of a few states still fill it.
LANES = 8

#: The grid's axes, in the order configs list them.
AXES = ("x0", "z0", "xd0", "zd0")

#: A small Fig 6 style slice: ``z0 = z_final``, ``zd0 = 0`` [m, m, m/s, m/s]. An axis is a
#: number (``{ value = v }``) or ``(start, stop, num)``.
FIG6_GRID = {"x0": (-0.5, 0.5, 5), "z0": Z_FINAL, "xd0": (-1.5, 1.5, 7), "zd0": 0.0}


def config_text(
    controllers=ALL_CONTROLLERS,
    *,
    grid=None,
    solver=None,
    allow_pulling=None,
    g=G,
    z_final=Z_FINAL,
    limits: str = "",
    lanes: int | None = LANES,
) -> str:
    """The TOML text of a sweep config (:mod:`vhip_jax.sweep.config_writer`).

    Args:
        controllers: controller names (built-in names or plug-in paths).
        grid: axes replacing those of ``FIG6_GRID``, by name.
        solver: ``[solver]`` keys and values (no section when empty).
        allow_pulling: written as ``allow_pulling = ...`` unless None (the default then).
        g, z_final: the ``[model]`` values [m/s^2, m].
        limits: the body of a ``[limits]`` section (TOML lines), none when empty.
        lanes: ``[solver] lanes_per_device`` unless ``solver`` sets it (:data:`LANES`); None:
            not written (the package's default).
    """
    axes = {**FIG6_GRID, **(grid or {})}
    if lanes is not None:
        solver = {"lanes_per_device": lanes, **(solver or {})}
    return config_writer.config_text(
        {
            "model": {"g": g, "z_final": z_final},
            "controllers": {"names": list(controllers), "allow_pulling": allow_pulling},
            "grid": {name: config_writer.grid_axis(axes[name]) for name in AXES},
            "solver": solver or None,
            "limits": tomllib.loads(limits) if limits else None,
        }
    )


def small_config(controllers=ALL_CONTROLLERS, **options) -> "vhip_jax.SweepConfig":
    """``config_text(controllers, **options)`` parsed and validated."""
    return vhip_jax.parse_config(config_text(controllers, **options))


def kill_sweep_when(config_path, output, ready, timeout_s: float = 240.0) -> None:
    """Run ``vhip-roa sweep CONFIG -o OUTPUT`` in a subprocess and ``kill -9`` it as soon as
    ``ready()`` holds; fails if the sweep finishes first."""
    process = subprocess.Popen(
        [sys.executable, "-m", "vhip_jax", "sweep", str(config_path), "-o", str(output), "-q"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + timeout_s
    while not ready() and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    assert process.poll() is None, "the sweep finished before it could be killed"
    os.kill(process.pid, signal.SIGKILL)
    process.wait()


def sweep_on_two_devices(config_path, output) -> None:
    """``vhip-roa sweep CONFIG -o OUTPUT`` in a new process with two CPU devices (the test
    process has one)."""
    code = (
        "import jax, sys; assert jax.local_device_count() == 2, jax.devices();"
        "from vhip_jax.cli import main; sys.exit(main(sys.argv[1:]))"
    )
    subprocess.run(
        [sys.executable, "-c", code, "sweep", str(config_path), "-o", str(output), "-q"],
        check=True,
        env=dict(
            os.environ,
            XLA_FLAGS=f"{os.environ.get('XLA_FLAGS', '')} --xla_force_host_platform_device_count=2",
        ),
    )


def states_toward_the_foot(rng, count):
    """Random states ``(x0, z0, xd0, zd0)`` with ``x0 < 0`` moving toward the foot, where the
    orbital energy law's ``u`` dips sharply near its singular surface."""
    import numpy as np

    return np.stack(
        [
            rng.uniform(-0.45, -0.1, count),
            rng.uniform(0.8, 1.1, count),
            rng.uniform(0.2, 2.0, count),
            rng.uniform(-0.2, 0.2, count),
        ],
        axis=1,
    )


def keep_drawn(monkeypatch, *modules, draw: bool = False, figures=None) -> list:
    """The figures the plotting ``modules`` save, kept as they are saved (in ``figures`` if
    given, a new list otherwise); ``draw``: drawn first, so that their texts are laid out."""
    from vhip_jax.plotting import style

    figures = [] if figures is None else figures
    save = style.save_figure

    def keep(fig, output):
        if draw:
            fig.canvas.draw()
        figures.append(fig)
        return save(fig, output)

    for module in modules:
        monkeypatch.setattr(module, "save_figure", keep)
    return figures


def assert_integrated_states_hold_the_full_sweeps_numbers(adaptive, full, law) -> None:
    """A refined file's integrated states are the ``simulated`` ones and hold the full
    sweep's numbers: the step (sample) counts exactly, the floats to the last digits (a
    state's lane differs between the two sweeps); its audit ended clean."""
    with h5py.File(adaptive, "r") as f, h5py.File(full, "r") as g:
        simulated = f[law]["simulated"][()].astype(bool)
        index = f[law]["integrated"]["index"][()]
        assert np.array_equal(np.sort(index), np.flatnonzero(simulated))
        np.testing.assert_array_equal(
            f[law]["integrated"]["num_steps"][()], g[law]["num_steps"][()].reshape(-1)[index]
        )
        for field in ("t_end", "min_u", "max_z"):
            np.testing.assert_allclose(
                f[law]["integrated"][field][()],
                g[law][field][()].reshape(-1)[index],
                rtol=1e-6,
                err_msg=field,
            )
        assert json.loads(f[law].attrs["refine_audit"])["verdict"] == "clean"
