"""Figures drawn in a second process while this one goes on computing.

Drawing is matplotlib on one core (``vhip-roa paper``: about 10 s of its 20 s warm, while
the sweeps and claims around it leave a core idle; a report's figures, beside its tables).
A :class:`FigureWorker` hands each figure to one spawned process, which imports the
plotting layer (JAX only to take trajectories) and draws from the result files, in the order
given; the figures
are the same files as drawn here. A figure's error comes back when the worker is waited
for. ``VHIP_JAX_FIGURE_WORKER=1`` turns it on; the ``vhip-roa`` command does where it has
more than one core (:func:`vhip_jax.cli.use_figure_worker`). Elsewhere, as in a script that
calls the library, figures are drawn in the calling process, at once: a spawned process
imports the caller's main script again, which a script without an
``if __name__ == "__main__":`` guard would run a second time.
"""

import concurrent.futures
import dataclasses
import multiprocessing
import os
from pathlib import Path

from vhip_jax.core.errors import UsageError
from vhip_jax.plotting.roa_figures import plot_result
from vhip_jax.sweep.result_reader import read_result_file


def draw_result(path, figure: str, output, **options) -> None:
    """:func:`~vhip_jax.plotting.roa_figures.plot_result` of the result file ``path``."""
    plot_result(read_result_file(path), figure, output, **options)


@dataclasses.dataclass(frozen=True)
class ResultAt:
    """A result file given to :func:`draw_reading`, read where the figure is drawn."""

    path: Path


def draw_reading(function, *args, **kwargs) -> None:
    """``function(*args, **kwargs)`` with every :class:`ResultAt` among the arguments (also
    inside lists and tuples) replaced by its result file, read."""
    read = {}

    def resolved(value):
        if isinstance(value, ResultAt):
            if value.path not in read:
                read[value.path] = read_result_file(value.path)
            return read[value.path]
        if isinstance(value, (list, tuple)):
            return type(value)(resolved(item) for item in value)
        return value

    function(*resolved(args), **{key: resolved(value) for key, value in kwargs.items()})


def worker_wanted() -> bool:
    """Whether figures go to a second process: ``$VHIP_JAX_FIGURE_WORKER`` is 1 (0 or
    unset: drawn in this one)."""
    text = os.environ.get("VHIP_JAX_FIGURE_WORKER", "").strip()
    if text not in ("", "0", "1"):
        raise UsageError(
            f"VHIP_JAX_FIGURE_WORKER={text!r}: give 1 (figures drawn in a second process) "
            "or 0 (drawn in this one)"
        )
    return text == "1"


def _draw_into_files() -> None:
    import matplotlib

    matplotlib.use("Agg")


class FigureWorker:
    """A context of figures drawn in a second process (:func:`worker_wanted`), in the order
    given; leaving it waits for them and raises the first figure's error. Leaving it on an
    error drops the figures not started."""

    def __init__(self):
        self._pool = None
        if worker_wanted():
            self._pool = concurrent.futures.ProcessPoolExecutor(
                1, mp_context=multiprocessing.get_context("spawn"), initializer=_draw_into_files
            )
        self._pending = []

    def draw(self, function, *args, **kwargs) -> None:
        """Draw ``function(*args, **kwargs)`` (a module-level function and picklable
        arguments: result file paths, not open files)."""
        if self._pool is None:
            function(*args, **kwargs)
        else:
            self._pending.append(self._pool.submit(function, *args, **kwargs))

    def wait(self) -> None:
        """Wait for every figure handed over so far; the first error is raised."""
        pending, self._pending = self._pending, []
        for future in pending:
            future.result()

    def __enter__(self):
        return self

    def __exit__(self, kind, error, traceback):
        if self._pool is None:
            return
        failed = kind is not None
        try:
            if not failed:
                self.wait()
        except BaseException:  # a figure's error, Ctrl-C while waiting: draw no more
            failed = True
            raise
        finally:
            self._pool.shutdown(wait=not failed, cancel_futures=failed)
