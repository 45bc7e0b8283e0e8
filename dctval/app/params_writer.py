"""Writing vehicle parameters as a TOML params file (``--params``), with comments.

The model's reader (:func:`dctval.model.params_toml.load_params`) takes any subset of the
preset's tables and keys; :func:`params_toml_text` writes either every key (a complete vehicle)
or only the keys that differ from a reference, each with an optional end-of-line comment.
Floats are written with ``repr`` (shortest round-trip form), so reading the file back gives
the same numbers bit for bit. Files are written atomically (:func:`write_text_atomic`).
"""

from __future__ import annotations

import dataclasses
from os import PathLike
from pathlib import Path
from typing import Any


def write_text_atomic(path: str | PathLike[str], text: str) -> Path:
    """Write ``text`` to ``path`` atomically (:func:`dctval.core.atomic.write_text`), creating
    its folder; returns the path."""
    from dctval.core.atomic import write_text

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text(path, text)
    return path


def toml_value(value: Any) -> str:
    """A TOML literal of a float, int, or (nested) tuple of them."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(float(value))            # np.float64's repr is "np.float64(…)"
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    raise TypeError(f"no TOML form for {type(value).__name__}")


def _tables(params: Any, prefix: str = "") -> list[tuple[str, dict[str, Any]]]:
    """``[(table name, {key: value})]`` of nested dataclasses, sub-tables after their table."""
    out: list[tuple[str, dict[str, Any]]] = []
    for f in dataclasses.fields(params):
        if f.name in ("source", "sha256"):
            continue
        group = getattr(params, f.name)
        name = f"{prefix}{f.name}"
        values, subs = {}, []
        for g in dataclasses.fields(group):
            v = getattr(group, g.name)
            if dataclasses.is_dataclass(v):
                subs.append((f"{name}.{g.name}",
                             {h.name: getattr(v, h.name) for h in dataclasses.fields(v)}))
            else:
                values[g.name] = v
        out.append((name, values))
        out.extend(subs)
    return out


def params_toml_text(params: Any, *, header: list[str] | None = None,
                     comments: dict[str, str] | None = None, reference: Any = None) -> str:
    """The TOML text of ``params``.

    Parameters
    ----------
    params
        :class:`~dctval.model.params.VehicleParams`.
    header
        Comment lines at the top (without ``#``).
    comments
        ``"table.key"`` → end-of-line comment.
    reference
        When given, only keys whose value differs from it (or that have a comment) are written.
    """
    comments = comments or {}
    ref = dict(_tables(reference)) if reference is not None else None
    lines = [f"# {h}" if h else "#" for h in header or []]
    for table, values in _tables(params):
        rows = []
        for key, value in values.items():
            full = f"{table}.{key}"
            if ref is not None and full not in comments and ref.get(table, {}).get(key) == value:
                continue
            text = f"{key} = {toml_value(value)}"
            if full in comments:
                text += f"  # {comments[full]}"
            rows.append(text)
        if rows:
            lines += ["", f"[{table}]", *rows]
    return "\n".join(lines) + "\n"
