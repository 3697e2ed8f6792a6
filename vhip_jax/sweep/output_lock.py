"""One sweep at a time per result file: an advisory lock beside it.

Two sweeps writing the same ``OUT.h5`` (or one of them restarting it with ``--force``,
which empties the other's journal) would leave a file that matches neither. A sweep holds an
exclusive ``flock`` on ``OUT.h5.lock`` for as long as it runs; the operating system drops
the lock when the process ends, however it ends (Ctrl-C, ``kill -9``, a crash), so a lock
can never be left stale. The lock file is removed when the sweep leaves nothing to resume
(complete, or refused before it started). ``flock`` is local to one machine: it does not
guard a result file on a network file system against a sweep on another machine.
"""

import contextlib
import fcntl
import os
from pathlib import Path

from vhip_jax.core.errors import ResultFileError


def lock_path(result_path) -> Path:
    """The lock file of a result file: ``OUT.h5.lock``."""
    result_path = Path(result_path)
    return result_path.with_name(result_path.name + ".lock")


def is_same_file(handle, path: Path) -> bool:
    try:
        return os.fstat(handle.fileno()).st_ino == os.stat(path).st_ino
    except FileNotFoundError:
        return False


def _acquire(path: Path, result_path):
    """An open handle of ``path`` holding its lock; the file it locked is still ``path``
    (one removed by the sweep before, between our open and our lock, is retried)."""
    while True:
        try:
            handle = open(path, "a+")
        except OSError as error:
            raise ResultFileError(
                f"cannot create the lock file {str(path)!r} beside the output: "
                f"{error.strerror}; choose an output in a folder you can write to"
            ) from None
        try:
            fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "unknown"
            handle.close()
            raise ResultFileError(
                f"another sweep (process {holder}) is writing {str(result_path)!r}: wait for it "
                f"to finish or stop it, or choose another output file (lock: {str(path)!r})"
            ) from None
        except OSError as error:
            handle.close()
            raise ResultFileError(
                f"cannot lock {str(path)!r} ({error.strerror}): the file system may not "
                "support locks; write the result file to a local disk"
            ) from None
        if is_same_file(handle, path):
            return handle
        handle.close()


@contextlib.contextmanager
def output_lock(result_path):
    """Hold the lock of ``result_path`` for the ``with`` block; refuse at once (a
    :class:`ResultFileError`) if another process holds it.

    Yields ``remove_lock_file()``: called inside the block (the lock still held), it deletes
    the lock file, which the end of the block then releases.
    """
    path = lock_path(result_path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ResultFileError(
            f"cannot create the output folder {str(path.parent)!r}: {error.strerror}; "
            "choose an output in a folder you can write to"
        ) from None
    handle = _acquire(path, result_path)
    try:
        try:
            handle.seek(0)
            handle.truncate()
            handle.write(f"{os.getpid()}\n")
            handle.flush()
        except OSError as error:
            raise ResultFileError(
                f"writing the lock file {str(path)!r} failed: {error.strerror}; free space "
                "or choose another output folder"
            ) from None

        def remove_lock_file():
            # Unlinked while still held: a sweep that opened it meanwhile sees, once it gets
            # the lock, that the file it locked is gone, and starts again on a new one.
            path.unlink(missing_ok=True)

        yield remove_lock_file
    finally:
        handle.close()  # releases the lock


def running_sweep(result_path) -> str | None:
    """The process id of the sweep writing ``result_path`` now, or None (no sweep holds
    its lock). Only looks: a shared lock taken and dropped at once (a sweep starting in that
    very instant is refused as if another ran, and can simply be started again)."""
    path = lock_path(result_path)
    try:
        handle = open(path)
    except OSError:
        return None
    with handle:
        try:
            fcntl.flock(handle.fileno(), fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return handle.read().strip() or "unknown"
        except OSError:
            return None
        fcntl.flock(handle.fileno(), fcntl.LOCK_UN)
        return None
