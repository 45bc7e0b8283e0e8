"""Dotted paths into the nested, frozen parameter dataclasses (``"mounts.stiffness"``), and
scaling of their values: shared by the virtual test vehicle's scatter, calibration's scale
factors and the data-sheet scaling rules."""

from __future__ import annotations

import dataclasses
from typing import Any

__all__ = ["get_path", "scaled", "set_path"]


def get_path(obj: Any, path: str) -> Any:
    """The value at ``group.field`` (or deeper) of nested dataclasses."""
    for part in path.split("."):
        obj = getattr(obj, part)
    return obj


def set_path(obj: Any, path: str, value: Any) -> Any:
    """A copy of the nested frozen dataclasses with ``path`` set to ``value``."""
    head, _, rest = path.partition(".")
    if not rest:
        return dataclasses.replace(obj, **{head: value})
    return dataclasses.replace(obj, **{head: set_path(getattr(obj, head), rest, value)})


def scaled(value: Any, factor: float) -> Any:
    """``value`` (a number or nested tuple of numbers) times ``factor``, as floats."""
    if isinstance(value, tuple):
        return tuple(scaled(v, factor) for v in value)
    return float(value) * factor
