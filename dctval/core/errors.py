"""Errors that end a command with one clear line.

Every problem with a user's input is raised as :class:`InputError` naming the file, the
position in it (frame index, byte offset, line number, TOML key …) and the problem. The CLI
prints ``error: <file>:<position>: <problem>`` and exits with code 2; ``--debug`` shows the
traceback instead.
"""

from __future__ import annotations

from os import PathLike


class DctvalError(Exception):
    """Base class of every error dctval reports to a user as one line."""


class InputError(DctvalError):
    """A problem with an input file or value.

    Parameters
    ----------
    path
        The file the problem is in (or ``None`` for a value given on the command line).
    problem
        What is wrong, in the user's words.
    position
        Where in the file: ``"line 12"``, ``"byte 4096"``, ``"frame 17"``, ``"key clutch.mu"``.
    """

    def __init__(
        self,
        path: str | PathLike[str] | None,
        problem: str,
        position: str | None = None,
    ) -> None:
        self.path = None if path is None else str(path)
        self.problem = problem
        self.position = position
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = [part for part in (self.path, self.position) if part]
        return ": ".join([":".join(where), self.problem]) if where else self.problem
