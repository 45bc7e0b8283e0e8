"""JSON and text outputs of the reports, written atomically (a temporary file in the same
folder, then a rename, so a reader never sees half a report). The encoding itself is
:mod:`dctval.core.encoding`, the one JSON encoder of dctval.
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path
from typing import Any

from dctval.core.atomic import write_bytes
from dctval.core.encoding import dumps, jsonable

__all__ = ["dumps", "jsonable", "write_bytes_atomic", "write_json", "write_text_atomic"]


def write_bytes_atomic(path: str | PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically with :func:`dctval.core.atomic.write_bytes` (a
    temporary in the same folder, flushed, then renamed; the file gets the permissions of a
    plain ``open(path, "w")``, so that a web server can serve a report)."""
    write_bytes(path, data)
    return Path(path)


def write_text_atomic(path: str | PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically (see :func:`write_bytes_atomic`)."""
    return write_bytes_atomic(path, text.encode("utf-8"))


def write_json(data: Any, path: str | PathLike[str]) -> Path:
    """Write ``data`` as indented JSON (atomically); returns the path."""
    return write_text_atomic(path, dumps(data) + "\n")
