"""The one JSON encoder of every dctval output (``report.json``, ``study.json``,
``calibration.json``, ``diagnose --json``, export metadata, the run marker).

SI values exactly as the library returns them; numpy scalars and arrays become Python values;
NaN and ±infinity (a KPI that could not be computed) become ``null``, since JSON has no NaN;
dataclasses become dicts; paths become strings. The report layer's
:mod:`dctval.report.encoding` adds the atomic file writers.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import PurePath
from typing import Any

import numpy as np

__all__ = ["dumps", "dumps_cache", "jsonable"]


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


def dumps_cache(data: Any) -> str:
    """Compact JSON of plain Python data for dctval's own caches, not an output.

    NaN and ±infinity stay as Python's ``NaN``/``Infinity`` literals, which
    :func:`json.loads` reads back exactly: a cache entry must round-trip bit for bit.
    """
    return json.dumps(data, separators=(",", ":"), allow_nan=True)
