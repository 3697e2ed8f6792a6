"""Grid sweeps: every controller over every initial state, chunk by chunk, into HDF5.

Each chunk is a fixed-size vmapped batch (the last one padded), so memory stays bounded
whatever the grid size and every chunk reuses one compiled function. A chunk is written
and its done flag set before the next one starts: an interrupted sweep keeps its finished
chunks and ``resume=True`` recomputes only the others.
"""

import time
from pathlib import Path

import h5py
import jax.numpy as jnp
import numpy as np
from tqdm import tqdm

from vhip_jax import closed_forms
from vhip_jax.config import SweepConfig
from vhip_jax.errors import ResultFileError
from vhip_jax.grid import padded_chunk
from vhip_jax.outcomes import Outcome
from vhip_jax.results_file import PROGRESS_GROUP, create_result_file, write_flat_range
from vhip_jax.simulation import simulate_batch


def closed_form_chunk(states: np.ndarray, g: float, z_final: float) -> dict:
    """Closed-form conditions at the given initial states (for comparison only)."""
    x0, z0, xd0, zd0 = states.T
    return {
        "necessary_7": closed_forms.necessary_condition(x0, z0, xd0, zd0, g).astype("u1"),
        "orbital_energy_25": closed_forms.orbital_energy_condition(
            x0, z0, xd0, zd0, g, z_final
        ).astype("u1"),
        "capture_point_offset": closed_forms.capture_point_offset(x0, z0, xd0, g),
    }


def simulate_chunk(config: SweepConfig, controller_name: str, states: np.ndarray) -> dict:
    """Simulate one (padded) chunk; returns the per-state arrays of a controller group."""
    result = simulate_batch(
        jnp.asarray(states),
        jnp.asarray(config.g),
        jnp.asarray(config.z_final),
        controller_name=controller_name,
        allow_pulling=config.allow_pulling,
        settings=config.settings,
    )
    outcome = np.asarray(result.outcome)
    return {
        "outcome": outcome,
        "balanced": (outcome == Outcome.BALANCED).astype("u1"),
        "min_u": np.asarray(result.min_u),
        "max_leg_force": np.asarray(result.max_leg_force),
        "max_z": np.asarray(result.max_z),
        "t_end": np.asarray(result.t_end),
        "num_steps": np.asarray(result.num_steps),
    }


def _check_resumable(f, config: SweepConfig, path: Path):
    stored = f.attrs.get("config")
    if stored != config.text:
        raise ResultFileError(
            f"cannot resume {str(path)!r}: it was made from a different config; use the "
            "same config, or --force to start again"
        )
    if int(f.attrs["chunk_size"]) != config.chunk_size:
        raise ResultFileError(f"cannot resume {str(path)!r}: its chunk size differs")


def run_sweep(
    config: SweepConfig,
    path,
    *,
    force: bool = False,
    resume: bool = False,
    progress: bool = True,
) -> Path:
    """Run a sweep into the HDF5 file ``path``; returns the path.

    Args:
        config: the validated sweep configuration.
        path: output file; an existing one is refused unless ``force`` or ``resume``.
        force: overwrite an existing file.
        resume: continue an interrupted sweep of the same config (finished chunks kept).
        progress: show a progress bar (states done, states per second, ETA).
    """
    path = Path(path)
    grid, chunk_size = config.grid, config.chunk_size
    num_chunks = grid.num_chunks(chunk_size)
    if path.exists() and resume:
        try:
            with h5py.File(path, "r") as f:
                _check_resumable(f, config, path)
        except OSError as error:
            raise ResultFileError(
                f"cannot resume {str(path)!r}: unreadable ({error}); use --force to start again"
            ) from None
    elif path.exists() and not force:
        raise ResultFileError(
            f"{str(path)!r} exists: use --force to overwrite it, or --resume to continue it"
        )
    else:
        path.parent.mkdir(parents=True, exist_ok=True)
        create_result_file(path, config, num_chunks)

    with h5py.File(path, "r+") as f:
        done = {name: f[PROGRESS_GROUP][name][()] for name in f[PROGRESS_GROUP]}
        todo = sum(
            grid.chunk_bounds(int(k), chunk_size)[1] - grid.chunk_bounds(int(k), chunk_size)[0]
            for c in config.controllers
            for k in np.flatnonzero(done[c] == 0)
        )
        bar = tqdm(
            total=todo,
            unit="state",
            unit_scale=True,
            disable=not progress,
            desc="sweep",
            dynamic_ncols=True,
        )
        with bar:
            for chunk in np.flatnonzero(done["closed_form"] == 0):
                states, count = padded_chunk(grid, int(chunk), chunk_size)
                start, _ = grid.chunk_bounds(int(chunk), chunk_size)
                for name, values in closed_form_chunk(states[:count], config.g, config.z_final).items():
                    write_flat_range(f["closed_form"][name], start, values)
                f[PROGRESS_GROUP]["closed_form"][chunk] = 1
            f.flush()
            for controller_name in config.controllers:
                group = f[controller_name]
                bar.set_description(controller_name)
                started = time.perf_counter()
                for chunk in np.flatnonzero(done[controller_name] == 0):
                    states, count = padded_chunk(grid, int(chunk), chunk_size)
                    start, _ = grid.chunk_bounds(int(chunk), chunk_size)
                    for name, values in simulate_chunk(config, controller_name, states).items():
                        write_flat_range(group[name], start, values[:count])
                    f[PROGRESS_GROUP][controller_name][chunk] = 1
                    f.flush()
                    bar.update(count)
                seconds = time.perf_counter() - started
                group.attrs["seconds"] = seconds + float(group.attrs.get("seconds", 0.0))
            complete = all(f[PROGRESS_GROUP][n][()].all() for n in f[PROGRESS_GROUP])
            f.attrs["complete"] = bool(complete)
    return path
