"""The one JSON encoder of every dctval output (``report.json``, ``study.json``,
``diagnose --json``, ``scenarios --json``).

SI values exactly as the library returns them; numpy scalars and arrays become Python values;
NaN and ±infinity (a KPI that could not be computed) become ``null``, since JSON has no NaN;
dataclasses become dicts; paths become strings. Files are written atomically: a temporary
file in the same folder, then a rename, so a reader never sees half a report.
"""

from __future__ import annotations

import dataclasses
import json
import math
from os import PathLike
from pathlib import Path, PurePath
from typing import Any

import numpy as np

from dctval.core.atomic import write_bytes


def jsonable(x: Any) -> Any:
    """``x`` with numpy values as Python values, NaN/±inf as ``None``, paths as strings."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, PurePath):
        return str(x)
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        to_dict = getattr(x, "to_dict", None)
        return jsonable(to_dict() if callable(to_dict) else dataclasses.asdict(x))
    return x


def dumps(data: Any, indent: int | None = 1) -> str:
    """``data`` as JSON text (see :func:`jsonable`); raises on anything not encodable."""
    return json.dumps(jsonable(data), indent=indent, ensure_ascii=False, allow_nan=False)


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
