"""Whether an output can be written, asked before the work that produces it.

A command that computes for seconds or minutes and then fails to save is the worst kind of
failure: :func:`check_writable_file` and :func:`check_writable_folder` find the usual
causes first (a file that is a folder, a folder under a regular file, a read-only or full
file system, missing permissions) by creating and removing one empty probe file, and
leave nothing behind. :func:`writing_to` turns what fails later anyway (a disk that fills
meanwhile) into the same one-line :class:`~vhip_jax.core.errors.OutputPathError`.
"""

import contextlib
import errno
import os
import tempfile
from pathlib import Path

from vhip_jax.core.errors import OutputPathError

#: What to do about a folder that cannot be written.
ELSEWHERE = "choose an output in a folder you can write to"


def _reason(error: OSError) -> str:
    """The operating system's words for ``error`` (``"Read-only file system"``)."""
    return error.strerror or os.strerror(error.errno or errno.EIO)


def _nearest_existing(path: Path) -> Path:
    """``path`` or its closest ancestor that exists (a file or a folder)."""
    for candidate in (path, *path.parents):
        if candidate.exists() or candidate.is_symlink():
            return candidate
    return Path(".")


def _check_folder(folder: Path, output: Path) -> None:
    """Refuse ``output`` unless ``folder`` is, or can be made, a folder that files can be
    created in: its nearest existing ancestor is a folder that takes a probe file."""
    existing = _nearest_existing(folder)
    if not existing.is_dir():
        if existing == output:
            raise OutputPathError(output, f"it is a file, not a folder; {ELSEWHERE}")
        raise OutputPathError(
            output, f"cannot create a folder below the file {str(existing)!r}; {ELSEWHERE}"
        )
    try:
        handle, name = tempfile.mkstemp(prefix=".vhip_jax-probe-", dir=existing)
    except OSError as error:
        raise OutputPathError(
            output, f"no file can be created in {str(existing)!r} ({_reason(error)}); {ELSEWHERE}"
        ) from None
    os.close(handle)
    os.unlink(name)


def check_writable_folder(path) -> Path:
    """The folder ``path``, refused unless it is (or can be made) a folder to write into.
    A missing folder is checked at its nearest existing ancestor; nothing is created.

    Raises:
        OutputPathError: ``path`` or an ancestor is a file, or no file can be created.
    """
    path = Path(path)
    _check_folder(path, path)
    return path


def check_writable_file(path) -> Path:
    """The file ``path``, refused unless it can be written: it is not a folder, an existing
    file is writable, and its folder is (or can be made) one that files can be created in.
    Nothing is created.

    Raises:
        OutputPathError: ``path`` is a folder, an ancestor is a file, or no file can be
            created beside it.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputPathError(path, "it is a folder; give a file name")
    _check_folder(path.parent, path)
    if path.exists() and not os.access(path, os.W_OK):
        raise OutputPathError(path, f"it exists and is not writable; {ELSEWHERE}")
    return path


@contextlib.contextmanager
def writing_to(path):
    """Inside the block, an :class:`OSError` (a full disk, a lost permission) becomes one
    :class:`OutputPathError` naming ``path``."""
    try:
        yield
    except OSError as error:
        raise OutputPathError(path, f"{_reason(error)}; {ELSEWHERE}") from None
