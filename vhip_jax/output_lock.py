"""One sweep at a time per result file: an advisory lock beside it.

Two sweeps writing the same ``OUT.h5`` (or one of them restarting it with ``--force``,
which empties the other's journal) would leave a file that matches neither. A sweep holds an
exclusive ``flock`` on ``OUT.h5.lock`` for as long as it runs; the operating system drops
the lock when the process ends, however it ends (Ctrl-C, ``kill -9``, a crash), so a lock
can never be left stale. The lock file is removed once the sweep is complete.
"""

import contextlib
import fcntl
import os
from pathlib import Path

from vhip_jax.errors import ResultFileError


def lock_path(result_path) -> Path:
    """The lock file of a result file: ``OUT.h5.lock``."""
    result_path = Path(result_path)
    return result_path.with_name(result_path.name + ".lock")


@contextlib.contextmanager
def output_lock(result_path):
    """Hold the lock of ``result_path`` for the ``with`` block; refuse at once (a
    :class:`ResultFileError`) if another process holds it.

    The block may call the yielded function ``release_and_remove()`` when the output is
    complete, to drop the lock file as well.
    """
    path = lock_path(result_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle = open(path, "a+")
    try:
        try:
            fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "unknown"
            raise ResultFileError(
                f"another sweep (process {holder}) is writing {str(result_path)!r}: wait for it "
                f"to finish or stop it, or choose another output file (lock: {str(path)!r})"
            ) from None
        handle.seek(0)
        handle.truncate()
        handle.write(f"{os.getpid()}\n")
        handle.flush()

        def release_and_remove():
            # Unlinked while still held, so that no other sweep can have locked it since.
            path.unlink(missing_ok=True)

        yield release_and_remove
    finally:
        handle.close()  # releases the lock
