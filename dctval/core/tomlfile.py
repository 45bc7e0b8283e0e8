"""Reading the TOML files users hand to dctval (maps, parameters, scenarios, tolerances).

One place turns a missing file or a syntax error into an :class:`~dctval.core.errors.InputError`
naming the file and the line, so every TOML input fails the same clear way.
"""

from __future__ import annotations

import re
import tomllib
from os import PathLike
from pathlib import Path
from typing import Any

from dctval.core.errors import InputError

_LINE = re.compile(r"\(at line (\d+), column (\d+)\)")


def read_toml(path: str | PathLike[str], what: str = "TOML") -> dict[str, Any]:
    """Parse the TOML file ``path``.

    Parameters
    ----------
    path
        The file.
    what
        What the file is, for the messages (``"channel map"``, ``"tolerance"`` …).

    Raises
    ------
    InputError
        The file does not exist, cannot be read, or is not valid TOML (the position names the
        line and column).
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(path, f"{what} file not found")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(path, f"cannot read {what} file: {exc}") from None
    return parse_toml(text, path)


def parse_toml(text: str, path: str | PathLike[str] | None = None) -> dict[str, Any]:
    """Parse TOML ``text``; a syntax error names ``path`` and the line."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        message = str(exc)
        match = _LINE.search(message)
        position = f"line {match.group(1)}, column {match.group(2)}" if match else None
        problem = _LINE.sub("", message).strip()
        raise InputError(path, f"TOML syntax error: {problem}", position) from None
