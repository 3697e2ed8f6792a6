"""A crash-safe record of finished chunks, beside the HDF5 result file.

HDF5 files can be left unreadable by a process killed mid-write. Each finished chunk is
therefore also saved as its own small file, written to a temporary name and renamed into
place (atomic on POSIX), so a chunk is either fully recorded or absent. ``--resume``
rebuilds the HDF5 file from the journal; a completed sweep deletes it.
"""

import os
import shutil
from pathlib import Path

import numpy as np

from vhip_jax.core.errors import ResultFileError


def journal_dir(result_path) -> Path:
    """The journal folder of a result file: ``OUT.h5.journal/``."""
    result_path = Path(result_path)
    return result_path.with_name(result_path.name + ".journal")


class Journal:
    """Finished chunks of one sweep, one ``.npz`` file each."""

    def __init__(self, result_path):
        self.path = journal_dir(result_path)

    def start(self, fingerprint: str) -> None:
        """Start an empty journal for a new sweep (an old one is removed).

        Args:
            fingerprint: the sweep's resolved configuration (``SweepConfig.fingerprint``).
        """
        if self.path.exists():
            shutil.rmtree(self.path)
        self.path.mkdir(parents=True)
        self._atomic_write(self.path / "config.json", fingerprint.encode())

    def exists(self) -> bool:
        return (self.path / "config.json").exists()

    def fingerprint(self) -> str:
        return (self.path / "config.json").read_text()

    def record(self, controller: str, chunk: int, arrays: dict) -> None:
        """Save one finished chunk's arrays (atomically)."""
        target = self._chunk_path(controller, chunk)
        temporary = target.with_name(target.name + ".tmp")
        try:
            with open(temporary, "wb") as handle:
                np.savez(handle, **arrays)
                handle.flush()
                os.fsync(handle.fileno())
            os.replace(temporary, target)
        except BaseException:
            temporary.unlink(missing_ok=True)  # a half-written entry would only take space
            raise

    def chunks(self, controller: str) -> list[int]:
        """Chunk numbers recorded for ``controller`` (a full sweep's)."""
        prefix = f"{controller}-"
        stems = (p.stem[len(prefix) :] for p in self.path.glob(f"{prefix}*.npz"))
        return sorted(int(stem) for stem in stems if stem.isdigit())

    def has(self, controller: str, chunk) -> bool:
        """Whether the chunk (a number or a round chunk) of ``controller`` is recorded."""
        return self._chunk_path(controller, chunk).exists()

    def load(self, controller: str, chunk: int) -> dict:
        try:
            with np.load(self._chunk_path(controller, chunk)) as data:
                return {k: data[k] for k in data.files}
        except (OSError, ValueError) as error:
            raise ResultFileError(
                f"journal entry {controller} chunk {chunk} is unreadable: {error}"
            ) from None

    def remove(self) -> None:
        shutil.rmtree(self.path, ignore_errors=True)

    def _chunk_path(self, controller: str, chunk) -> Path:
        name = chunk.key if hasattr(chunk, "key") else f"{chunk:07d}"
        return self.path / f"{controller}-{name}.npz"

    @staticmethod
    def _atomic_write(target: Path, data: bytes) -> None:
        temporary = target.with_name(target.name + ".tmp")
        temporary.write_bytes(data)
        os.replace(temporary, target)
