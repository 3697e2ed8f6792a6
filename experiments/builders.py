"""What the benchmarks share: the problems and their configs, timing, the machine, the peer.

Problems: ``fig6``, the paper's Fig 6 slice (``z0 = zf``, ``zd0 = 0``, ``x0`` in
[-0.5, 0.5] m, ``xd0`` in [-1.5, 1.5] m/s), and ``grid4d``, a 4D grid with ``zd0 != 0`` and
``z0 != zf`` (``z0`` in [0.8, 1.2] m, ``zd0`` in [-0.3, 0.3] m/s). An axis is given as the
config writer's short spec: a number or ``(start, stop, num)``.
"""

import dataclasses
import datetime
import importlib.util
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from vhip_jax.sweep.config_writer import config_text, grid_axis

G = 9.8  # [m/s^2]
Z_FINAL = 1.0  # [m]
AXES = ("x0", "z0", "xd0", "zd0")
#: The two laws every peer has.
LAWS = ("orbital_energy", "clipped")
RANGES = {
    "x0": (-0.5, 0.5),  # [m]
    "z0": (0.8, 1.2),  # [m], grid4d
    "xd0": (-1.5, 1.5),  # [m/s]
    "zd0": (-0.3, 0.3),  # [m/s], grid4d
}
#: A 9 x 9 Fig 6 slice: a sweep's fixed costs (file, journal, dispatch) with little work.
TINY_AXES = {"x0": (-0.5, 0.5, 9), "z0": Z_FINAL, "xd0": (-1.5, 1.5, 9), "zd0": 0.0}
#: Two states that balance under both laws (Fig 3 of the paper), so that they are
#: integrated and not decided at t = 0: a sweep of them pays the compile.
WARMUP_AXES = {"x0": -0.3, "z0": Z_FINAL, "xd0": (1.0, 1.2, 2), "zd0": 0.0}
#: The shared peer, where the team's shared folder sits beside the checkout.
SHARED_PEER = Path(__file__).resolve().parents[2] / "shared" / "tools" / "numba_peer.py"


# ---------------------------------------------------------------------------------------
# Problems and configs
# ---------------------------------------------------------------------------------------


def axis(name: str, num: int):
    """``num`` points over the range of axis ``name``; one point is the range's middle."""
    start, stop = RANGES[name]
    return 0.5 * (start + stop) if num == 1 else (start, stop, num)


def fig6_axes(size: int) -> dict:
    """The Fig 6 slice of ``size`` x ``size`` states in (x0 [m], xd0 [m/s])."""
    return {"x0": axis("x0", size), "z0": Z_FINAL, "xd0": axis("xd0", size), "zd0": 0.0}


def grid4d_axes(shape) -> dict:
    """The 4D grid of ``shape`` points along (x0, z0, xd0, zd0)."""
    return {name: axis(name, num) for name, num in zip(AXES, shape)}


def problem_axes(problem: str, *, fig6_size: int, grid4d_shape) -> dict:
    """The axes of problem ``"fig6"`` or ``"grid4d"``."""
    return fig6_axes(fig6_size) if problem == "fig6" else grid4d_axes(grid4d_shape)


def sweep_text(
    axes: dict, laws=LAWS, *, allow_pulling=None, solver=None, refine=None, model=None
) -> str:
    """The TOML of a sweep over ``axes`` (``g = 9.8``, ``zf = 1.0`` unless ``model``
    says otherwise); ``solver`` and ``refine``: those sections' keys (None: none)."""
    return config_text(
        {
            "model": {"g": G, "z_final": Z_FINAL, **(model or {})},
            "controllers": {"names": list(laws), "allow_pulling": allow_pulling},
            "grid": {name: grid_axis(axes[name]) for name in AXES},
            "solver": solver or None,
            "refine": refine,
        }
    )


def states_of(axes: dict) -> np.ndarray:
    """Every state of the grid ``axes``, ``(N, 4)`` in the grid's C order."""
    from vhip_jax import parse_config

    grid = parse_config(sweep_text(axes)).grid
    return np.ascontiguousarray(grid.states(0, grid.size))


# ---------------------------------------------------------------------------------------
# Timing, memory, the machine
# ---------------------------------------------------------------------------------------


def timed(function, *args, **kwargs) -> tuple[float, object]:
    """``(wall time [s], result)`` of one call."""
    started = time.perf_counter()
    result = function(*args, **kwargs)
    return time.perf_counter() - started, result


def memory_mib() -> dict:
    """Peak resident memory of the process so far and the current one [MiB]."""
    kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    scale = 1 / 1024**2 if sys.platform == "darwin" else 1 / 1024  # bytes on macOS
    info = {"peak_rss_mib": kib * scale}
    try:
        import psutil

        info["rss_mib"] = psutil.Process().memory_info().rss / 1024**2
    except ImportError:  # optional
        pass
    return info


def cpu_model() -> str:
    """CPU model name from ``lscpu`` (or /proc/cpuinfo), or the platform's processor."""
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, timeout=10).stdout
        for line in out.splitlines():
            if line.strip().startswith("Model name:"):
                return line.split(":", 1)[1].strip()
    except (OSError, subprocess.SubprocessError):
        pass
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def machine_header() -> dict:
    """Date, machine, devices and library versions of this run."""
    import diffrax
    import jax
    import jaxlib

    import vhip_jax

    versions = {"jax": jax.__version__, "jaxlib": jaxlib.__version__}
    versions.update(diffrax=diffrax.__version__, numpy=np.__version__)
    for optional in ("scipy", "numba"):
        try:
            versions[optional] = importlib.import_module(optional).__version__
        except ImportError:
            versions[optional] = None
    versions["vhip_jax"] = vhip_jax.__version__
    return {
        "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cpu_count": os.cpu_count(),
        "cpu_model": cpu_model(),
        "jax_backend": jax.default_backend(),
        "jax_devices": len(jax.devices()),
        "xla_flags": os.environ.get("XLA_FLAGS", ""),
        "versions": versions,
    }


# ---------------------------------------------------------------------------------------
# The peer
# ---------------------------------------------------------------------------------------


def add_peer_option(parser) -> None:
    """``--peer PATH``: time another peer's file (one with the same ``solve_all``)."""
    parser.add_argument(
        "--peer",
        type=Path,
        default=None,
        metavar="PATH",
        help="a numba peer's .py file with the same solve_all(states, g, zf, clipped, rtol, "
        f"atol, t_max, max_steps), e.g. the shared one, {SHARED_PEER} (default: this "
        "project's, experiments/numba_peer.py)",
    )


def load_peer(path: Path | None = None):
    """The peer module: this project's (``experiments/numba_peer.py``) or the file at
    ``path``."""
    if path is None:
        from experiments import numba_peer

        return numba_peer
    path = Path(path)
    if not path.is_file():
        raise SystemExit(f"no peer at {path}: give the path of a numba peer's .py file")
    spec = importlib.util.spec_from_file_location(f"peer_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def compile_peer(peer) -> float:
    """Compile both laws of ``peer`` on a tiny input [s] (paid once per process)."""
    tiny = np.array([[-0.3, 1.0, 1.1, 0.0]])
    seconds, _ = timed(
        lambda: [peer.solve_all(tiny, G, Z_FINAL, c, 1e-6, 1e-8, 200.0, 100) for c in (False, True)]
    )
    return seconds


def run_peer(peer, states, law: str, settings, *, g: float = G, z_final: float = Z_FINAL):
    """``(outcome codes, steps)`` of ``peer`` on ``states`` ``(N, 4)`` for ``law`` (one of
    :data:`LAWS`), at the tolerances, horizon and step bound of ``settings``
    (:class:`vhip_jax.SolverSettings`)."""
    if law not in LAWS:
        raise ValueError(f"the numba peer has {' and '.join(LAWS)}, not {law!r}")
    states = np.ascontiguousarray(states, dtype=np.float64)
    return peer.solve_all(
        states,
        g,
        z_final,
        law == "clipped",
        settings.rtol,
        settings.atol,
        settings.t_max,
        settings.max_steps,
    )


def in_step_variant(settings, name: str):
    """``settings`` with the in-step variant ``name``: ``"N"``, ``in_step_samples = N``
    with the samples alone; ``"Nv"``, the same with the parabolas' vertices
    (``in_step_vertex``)."""
    return dataclasses.replace(
        settings, in_step_samples=int(name.removesuffix("v")), in_step_vertex=name.endswith("v")
    )
