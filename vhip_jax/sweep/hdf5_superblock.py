"""What an HDF5 file's superblock says about the file as a whole, read without the HDF5
library: where the file ends, and whether a writer still had it open.

A reader checks it before trusting a file. The HDF5 library does the same check when it
opens a file plainly (``truncated file: eof = ...``), but not in SWMR mode, where a
truncated file makes every metadata read retry for minutes. A writer in SWMR mode flushes
the superblock with the end-of-file address it has written up to, so a file that a sweep
is still writing is never shorter than its superblock says.

Layout (HDF5 File Format Specification, "Superblock"): the 8-byte signature at byte 0,
512, 1024, ... (after a user block); versions 0 and 1 keep the addresses after 16 (24 for
version 1) bytes of fixed fields, versions 2 and 3 after 12.
"""

import dataclasses
import os

SIGNATURE = b"\x89HDF\r\n\x1a\n"
#: Superblock version 2 or 3 consistency flags: the file is open for writing, in SWMR mode.
WRITE_ACCESS, SWMR_WRITE_ACCESS = 0x01, 0x04
_UNDEFINED = 0xFFFFFFFFFFFFFFFF


class NotHDF5(ValueError):
    """The file has no HDF5 signature where a superblock can start."""


@dataclasses.dataclass(frozen=True)
class Superblock:
    """The fields of a superblock that say whether a file is whole.

    Attributes:
        version: the superblock's version (0 to 3).
        end_of_file: where the file must end, base address included [bytes].
        size: the file's size on disk [bytes].
        open_for_writing: whether a writer had the file open and never closed it
            (version 2 or 3 only; False for the others).
    """

    version: int
    end_of_file: int
    size: int
    open_for_writing: bool

    @property
    def truncated(self) -> bool:
        return self.size < self.end_of_file


def read_superblock(path) -> Superblock:
    """The superblock of the HDF5 file at ``path`` (OSError if it cannot be read,
    :class:`NotHDF5` if it is not HDF5 or its superblock is cut off)."""
    with open(path, "rb") as handle:
        size = os.fstat(handle.fileno()).st_size
        offset = 0
        while offset + len(SIGNATURE) <= size:
            handle.seek(offset)
            if handle.read(len(SIGNATURE)) == SIGNATURE:
                return _parse(handle.read(96), offset, size)
            offset = 512 if offset == 0 else 2 * offset
    raise NotHDF5("no HDF5 signature")


def _parse(data: bytes, offset: int, size: int) -> Superblock:
    """Fields from the bytes after the signature of a superblock at ``offset``."""
    if not data:
        raise NotHDF5("the superblock is cut off")
    version = data[0]
    if version in (0, 1):
        sizes_at, flags, addresses_at = 5, 0, 16 if version == 0 else 20
    elif version in (2, 3):
        sizes_at, addresses_at = 1, 4
        flags = data[3] if len(data) > 3 else 0
    else:
        raise NotHDF5(f"superblock version {version} is unknown")
    if len(data) <= sizes_at:
        raise NotHDF5("the superblock is cut off")
    width = data[sizes_at]
    if width not in (2, 4, 8, 16):
        raise NotHDF5(f"superblock size of offsets {width} is invalid")
    # Versions 0, 1: base, free space, end of file; versions 2, 3: base, extension, end.
    fields = [
        int.from_bytes(data[addresses_at + i * width : addresses_at + (i + 1) * width], "little")
        for i in range(3)
    ]
    if len(data) < addresses_at + 3 * width:
        raise NotHDF5("the superblock is cut off")
    base, _, end = fields
    base = offset if base == _UNDEFINED else base
    return Superblock(
        version=version,
        end_of_file=base + end,
        size=size,
        open_for_writing=bool(flags & (WRITE_ACCESS | SWMR_WRITE_ACCESS)),
    )
