"""The physical range of every vehicle parameter (issue 11 item 6).

:data:`RANGES` maps each key of a parameter TOML (``table.key``; the gear meshes as
``gears.*.key``) to the closed interval a real passenger car or light commercial vehicle can
have, its unit and why the limits are where they are. A value outside is an
:class:`~dctval.core.errors.InputError` naming the file and the key, raised when the file is
read (:mod:`dctval.model.params_toml`), before anything is simulated: a zero mass, inertia,
friction coefficient or step divides by zero; a zero stiffness leaves a body unsupported; a
step of 1e-12 s or 1e8 tyre elements runs for hours; a mass of 1e30 kg turns the energies
into NaN. The limits are generous (they reject what is impossible or absurd, not what is
unusual); a study that needs more can build :class:`~dctval.model.params.VehicleParams` in
code, which is not checked here.

The ranges are declared with their table (issue 13): each subsystem's
:class:`~dctval.model.declare.ParamTable` carries its ``RANGES`` (``clutch.RANGES``,
``body.BODY_RANGES`` …) and this module collects them (:func:`collect`) from the tables of
:class:`~dctval.model.params.VehicleParams`; nothing is listed here.

Lists are checked element by element (``mounts.inertia[3]``); a :class:`Range` tuple gives
each element its own range. A key without a range keeps the reader's generic checks (type,
finite, sign); ``tests/model/test_param_ranges.py`` fails until every parameter has one.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import fields, is_dataclass
from typing import Any

from dctval.core.errors import InputError
from dctval.model.declare import ParamTable, Range
from dctval.model.params import TABLES

__all__ = ["RANGES", "Range", "check_table", "collect", "range_of", "ranges_of",
           "unranged_keys"]

Ranges = Mapping[str, "Range | tuple[Range, ...]"]


def collect(tables: Iterable[ParamTable]) -> dict[str, Range | tuple[Range, ...]]:
    """The ranges of ``tables``, merged. Raises :class:`ValueError` for a key declared twice
    or one outside its table (``"body.mass"`` in the ranges of ``[clutch]``)."""
    out: dict[str, Range | tuple[Range, ...]] = {}
    for table in tables:
        for key, rng in table.ranges.items():
            if key.split(".")[0] != table.name:
                raise ValueError(f"range {key!r} is declared with table [{table.name}]")
            if key in out:
                raise ValueError(f"range {key!r} is declared twice")
            out[key] = rng
    return out


#: Every parameter's physical range (collected from the declared tables). Keys of the gear
#: meshes use ``*`` for the mesh name.
RANGES: dict[str, Range | tuple[Range, ...]] = collect(TABLES)


def ranges_of(params: Any) -> Ranges:
    """The ranges of the tables of ``params``' class (a ``VehicleParams`` made by
    :func:`~dctval.model.params.vehicle_params_class`), or :data:`RANGES`."""
    tables = getattr(type(params), "TABLES", None)
    return RANGES if tables is None or tables is TABLES else collect(tables)


def range_of(key: str, ranges: Ranges | None = None) -> Range | tuple[Range, ...] | None:
    """The range of ``table.key`` (``gears.first.phase`` finds ``gears.*.phase``) in ``ranges``
    (default :data:`RANGES`), or ``None`` when the key has none."""
    ranges = RANGES if ranges is None else ranges
    if key in ranges:
        return ranges[key]
    parts = key.split(".")
    if len(parts) == 3:
        return ranges.get(f"{parts[0]}.*.{parts[2]}")
    return None


def _check_value(key: str, value: Any, rng: Range | tuple[Range, ...],
                 path: str | None) -> None:
    if isinstance(value, tuple):
        for i, v in enumerate(value):
            element = rng[i] if isinstance(rng, tuple) and i < len(rng) else rng
            if isinstance(element, tuple):       # more values than per-element ranges
                element = element[-1]
            _check_value(f"{key}[{i}]", v, element, path)
        return
    if isinstance(rng, tuple):
        rng = rng[0]
    if not (isinstance(value, (int, float)) and value in rng):
        raise InputError(path, f"{value!r} is outside the physical range {rng.text()} "
                         f"({rng.why})", f"key {key}")


def check_table(obj: Any, prefix: str, path: str | None, ranges: Ranges | None = None
                ) -> None:
    """Raise an :class:`InputError` for the first field of the parameter dataclass ``obj``
    (read under ``prefix``, e.g. ``"body."``) outside its range.

    Generic over the dataclass's fields; nested parameter tables (the gear meshes) are
    checked where they are built. Fields without a range are left to the reader's checks.
    ``ranges``: default :data:`RANGES`.
    """
    for f in fields(obj):
        value = getattr(obj, f.name)
        if f.name in ("source", "sha256") or is_dataclass(value):
            continue
        rng = range_of(f"{prefix}{f.name}", ranges)
        if rng is not None:
            _check_value(f"{prefix}{f.name}", value, rng, path)


def unranged_keys(params: Any, prefix: str = "", ranges: Ranges | None = None) -> list[str]:
    """Keys of ``params`` (a ``VehicleParams`` or one of its tables) without a range (in
    ``ranges``; default: the ranges of ``params``' tables, :func:`ranges_of`)."""
    ranges = ranges_of(params) if ranges is None else ranges
    out = []
    for f in fields(params):
        if f.name in ("source", "sha256"):
            continue
        value = getattr(params, f.name)
        if is_dataclass(value):
            out.extend(unranged_keys(value, f"{prefix}{f.name}.", ranges))
        elif range_of(f"{prefix}{f.name}", ranges) is None:
            out.append(f"{prefix}{f.name}")
    return out
