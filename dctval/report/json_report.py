"""``report.json``: every number of a comparison, exactly as the library returns it.

NaN and infinities (a KPI that could not be computed) are written as ``null``, since JSON has
no NaN.
"""

from __future__ import annotations

import json
import math
from os import PathLike
from typing import Any

import numpy as np


def jsonable(x: Any) -> Any:
    """``x`` with numpy scalars/arrays as Python values and NaN/±inf as ``None``."""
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
    return x


def write_json(data: dict[str, Any], path: str | PathLike[str]) -> None:
    """Write ``data`` (e.g. ``CompareResult.to_dict()``) as indented JSON, atomically."""
    from dctval.core.atomic import write_text

    write_text(path, json.dumps(jsonable(data), indent=1, ensure_ascii=False,
                                allow_nan=False) + "\n")
