"""The one number formatter of dctval's text, HTML, Markdown and criterion messages."""

from __future__ import annotations

import math
from typing import Any

__all__ = ["format_number"]


def format_number(x: Any, digits: int = 4, *, missing: str = "–",
                  limit: float | None = None) -> str:
    """``x`` as text with ``digits`` significant digits.

    ``None`` and NaN are ``missing``; ±infinity ``∞`` / ``−∞``; booleans ``yes`` / ``no``;
    anything that is not a number its ``str``. With ``limit`` (a criterion's pass limit) more
    digits are used, up to 12, until the text no longer reads equal to the limit, so that a
    miss is never printed as its limit (``0.50004`` against ``≤ 0.5``).
    """
    if x is None:
        return missing
    if isinstance(x, bool):
        return "yes" if x else "no"
    if hasattr(x, "item") and not isinstance(x, (int, float)):
        try:
            x = x.item()                      # numpy scalar
        except (TypeError, ValueError):
            return str(x)
    if not isinstance(x, (int, float)):
        return str(x)
    if isinstance(x, float):
        if math.isnan(x):
            return missing
        if math.isinf(x):
            return "∞" if x > 0 else "−∞"
    while limit is not None and x != limit and digits < 12 and (
            f"{x:.{digits}g}" == f"{limit:.{digits}g}" or f"{x:.{digits}g}" == f"{limit:g}"):
        digits += 1
    return f"{x:.{digits}g}"
