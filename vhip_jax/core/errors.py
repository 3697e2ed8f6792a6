"""Exceptions raised by vhip_jax. Every message says what was wrong and how to fix it."""


class VhipError(Exception):
    """Base class of every error vhip_jax raises on purpose.

    Errors pickle whole (a figure drawn in another process raises its own): rebuilt without
    calling ``__init__``, whose arguments are not the message the error was raised with."""

    def __reduce__(self):
        return _rebuilt, (type(self), self.args, self.__dict__)


def _rebuilt(kind, args, state):
    """The :class:`VhipError` ``kind`` with the message arguments ``args`` and the
    attributes ``state``."""
    error = Exception.__new__(kind)
    error.args = args
    error.__dict__.update(state)
    return error


class ConfigError(VhipError):
    """A sweep configuration (TOML) is invalid."""


class ResultFileError(VhipError):
    """A result file is missing, unreadable, or lacks what was asked of it."""


class DamagedResultFile(ResultFileError):
    """A result file is not whole (truncated, not HDF5, or unreadable inside), so that
    nothing in it can be trusted.

    Attributes:
        path: the file.
        problem: what is wrong, e.g. ``"truncated at 3,000 of 2,893,535 bytes (HDF5 end
            of file)"``.
        journal: the journal beside it, from which resuming the same sweep rebuilds it;
            None where there is none.
    """

    def __init__(self, path, problem: str, journal=None):
        self.path, self.problem = str(path), problem
        self.journal = None if journal is None else str(journal)
        if self.journal is None:
            fix = "sweep it again"
        else:
            fix = f"resume the same sweep, which rebuilds it from its journal {self.journal!r}"
        super().__init__(f"{self.path!r} is damaged: {problem}; {fix}")


class ResultFileBusy(ResultFileError):
    """A result file that a running sweep holds could not be read at this instant (the
    sweep was creating or reopening it); reading it again a moment later succeeds.

    Attributes:
        path: the file.
        pid: the process id of the sweep.
    """

    def __init__(self, path, pid: str, problem: str):
        self.path, self.pid = str(path), pid
        super().__init__(
            f"{self.path!r} is being written by a running sweep (process {pid}) and could not "
            f"be read at this instant ({problem}); read it again in a moment"
        )


class SweepOutputError(ResultFileError):
    """A sweep stopped at its output file. It carries what a caller needs to say how to go
    on in its own words: ``str()`` names :func:`vhip_jax.run_sweep`'s arguments
    (``resume=True``, ``force=True``), :meth:`worded` any others (the CLI's flags).

    Attributes:
        path: the output file.
    """

    def __init__(self, path):
        self.path = str(path)
        super().__init__(self.worded(resume="resume=True", force="force=True"))

    def worded(self, *, resume: str, force: str) -> str:
        """The message, naming the way to continue the sweep ``resume`` and the way to
        start it again ``force``."""
        raise NotImplementedError


class OutputExists(SweepOutputError):
    """The output exists, and neither overwriting nor continuing it was asked for.

    Attributes:
        resumable: whether it (or its journal) holds this very sweep, so that a resume
            would be accepted.
    """

    def __init__(self, path, *, resumable: bool):
        self.resumable = resumable
        super().__init__(path)

    def worded(self, *, resume: str, force: str) -> str:
        if self.resumable:
            return f"{self.path!r} exists: use {force} to overwrite it, or {resume} to continue it"
        return (
            f"{self.path!r} exists and holds another sweep (a resume would be refused): use "
            f"{force} to overwrite it, or write elsewhere"
        )


class ResumeRefused(SweepOutputError):
    """A resume was asked for, and the output cannot be continued.

    Attributes:
        reason: why, e.g. ``"it is unreadable and has no journal"``.
        changes: the settings that differ from the stored sweep's, one line each
            (``"[solver] rtol: 1e-06 -> 1e-07"``); empty unless it was made from another
            config.
    """

    def __init__(self, path, reason: str, changes=()):
        self.reason, self.changes = reason, tuple(changes)
        super().__init__(path)

    def worded(self, *, resume: str, force: str) -> str:
        if self.changes:
            return (
                f"cannot resume {self.path!r}: {self.reason}: {'; '.join(self.changes)}; use "
                f"the same config, or {force} to start again"
            )
        return f"cannot resume {self.path!r}: {self.reason}; use {force} to start again"


class ChunksKept(SweepOutputError):
    """Reading or writing the output failed; the finished chunks are kept in the journal,
    so that the same sweep resumed after the cause is fixed continues.

    Attributes:
        problem: what failed, e.g. ``"writing 'out.h5' failed: No space left on device"``.
        fix: what to do first, e.g. ``"free space"``.
        journal: the journal holding the finished chunks, or None where the sweep failed
            before its first chunk and left nothing behind (then it is run again as it was).
    """

    def __init__(self, path, problem: str, fix: str, journal):
        self.problem, self.fix = problem, fix
        self.journal = None if journal is None else str(journal)
        super().__init__(path)

    def worded(self, *, resume: str, force: str) -> str:
        if self.journal is None:
            return f"{self.problem}. Nothing was kept: {self.fix}, then run the sweep again"
        return (
            f"{self.problem}. Finished chunks are kept in {self.journal!r}: {self.fix}, then "
            f"run the same sweep with {resume}"
        )


class ResultFileBroken(ChunksKept):
    """An HDF5 write failed: the file is abandoned, and the HDF5 library may no longer shut
    down cleanly in this process (the CLI exits at once after saying so)."""


class UsageError(VhipError):
    """A command-line argument is invalid."""


class UnknownNameError(VhipError):
    """A controller or closed form that no registry knows was asked for."""


class OutputPathError(VhipError):
    """An output (a file or a folder) cannot be written where it was asked for.

    Attributes:
        path: the output asked for.
        reason: why, with what to do, e.g. ``"it is a folder: give a file name"``.
    """

    def __init__(self, path, reason: str):
        self.path, self.reason = str(path), reason
        super().__init__(f"cannot write {self.path!r}: {reason}")
