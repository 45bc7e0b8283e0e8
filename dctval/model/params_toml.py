"""Reading and checking the vehicle parameters from TOML (see :mod:`dctval.model.params`).

A preset must hold every table and key; a user file overrides any subset. Every problem is an
:class:`~dctval.core.errors.InputError` naming the file and the key (``key clutch.mu_kinetic``).
"""

from __future__ import annotations

import functools
import hashlib
import math
from dataclasses import fields, is_dataclass, replace
from os import PathLike
from pathlib import Path
from typing import Any, get_type_hints

from dctval.core.errors import InputError
from dctval.core.tomlfile import read_toml
from dctval.model.param_ranges import Ranges, check_table, collect
from dctval.model.params import DEFAULT_PRESET, VehicleParams


@functools.cache
def _tables(params_class: type) -> dict[str, type]:
    """The preset's tables: ``params_class.TABLES`` (the tables the subsystems declare, see
    :func:`dctval.model.params.vehicle_params_class`; nothing to register here)."""
    return {t.name: t.cls for t in params_class.TABLES}


@functools.cache
def _ranges(params_class: type) -> Ranges:
    """The physical ranges of the tables of ``params_class``."""
    return collect(params_class.TABLES)


@functools.cache
def _subtables(cls: type) -> dict[str, type]:
    """Fields of the table dataclass ``cls`` that are tables themselves (``[gears.first]``)."""
    hints = get_type_hints(cls)
    return {f.name: hints[f.name] for f in fields(cls)
            if isinstance(hints[f.name], type) and is_dataclass(hints[f.name])}


def _convert(value: Any, default: Any, key: str, path: str | None, signed: bool) -> Any:
    """Check ``value`` against the type of ``default`` and the sign rule; return it converted."""
    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)) or len(value) != len(default):
            raise InputError(path, f"expected a list of {len(default)} values, got {value!r}",
                             f"key {key}")
        return tuple(_convert(v, d, f"{key}[{i}]", path, signed)
                     for i, (v, d) in enumerate(zip(value, default)))
    if isinstance(default, bool) or isinstance(value, bool):
        raise InputError(path, f"expected a number, got {value!r}", f"key {key}")
    if isinstance(default, int):
        if not isinstance(value, int):
            raise InputError(path, f"expected an integer, got {value!r}", f"key {key}")
        if value < 1:
            raise InputError(path, f"must be a positive integer, got {value}", f"key {key}")
        return value
    if not isinstance(value, (int, float)):
        raise InputError(path, f"expected a number, got {value!r}", f"key {key}")
    value = float(value)
    if not math.isfinite(value):
        raise InputError(path, f"must be finite, got {value}", f"key {key}")
    if not signed and value < 0.0:
        raise InputError(path, f"must not be negative, got {value}", f"key {key}")
    return value


def _reject_unknown_keys(cls: type, table: dict[str, Any], prefix: str,
                         path: str | None) -> None:
    """An InputError naming the first key of ``table`` that ``cls`` has no field for."""
    names = {f.name for f in fields(cls)}
    for key in table:
        if key not in names:
            raise InputError(path, f"unknown key; known: {', '.join(sorted(names))}",
                             f"key {prefix}{key}")


def _build(cls: type, table: dict[str, Any], base: Any, prefix: str, path: str | None,
           ranges: Ranges) -> Any:
    """Build dataclass ``cls`` from ``table``, taking unset fields from ``base``."""
    _reject_unknown_keys(cls, table, prefix, path)
    values: dict[str, Any] = {}
    for f in fields(cls):
        key = f"{prefix}{f.name}"
        if f.name in ("source", "sha256"):
            continue
        if f.name in table:
            raw = table[f.name]
            sub = _subtables(cls).get(f.name)
            if sub is not None:
                if not isinstance(raw, dict):
                    raise InputError(path, "expected a table", f"key {key}")
                values[f.name] = _build(sub, raw, getattr(base, f.name), f"{key}.", path,
                                        ranges)
                continue
            values[f.name] = _convert(raw, getattr(base, f.name), key, path,
                                      f.name in cls._signed)
        else:
            values[f.name] = getattr(base, f.name)
    obj = cls(**values)
    _check(obj, prefix, path, ranges)
    return obj


def _check(obj: Any, prefix: str, path: str | None, ranges: Ranges) -> None:
    """Each key's physical range (:mod:`dctval.model.param_ranges`), then the cross-field
    checks that one key alone cannot express (the table dataclass's ``validate``, declared
    with it in its subsystem's module)."""
    check_table(obj, prefix, path, ranges)
    validate = getattr(obj, "validate", None)
    if validate is not None:
        validate(prefix, path)


def apply_tables(base: VehicleParams, data: dict[str, Any], path: str | None) -> VehicleParams:
    """Override ``base`` with the tables of ``data`` (the tables of ``base``'s class)."""
    tables, ranges = _tables(type(base)), _ranges(type(base))
    for name in data:
        if name not in tables:
            raise InputError(path, f"unknown table [{name}]; known: {', '.join(tables)}",
                             f"key {name}")
    changes = {}
    for name, table in data.items():
        if not isinstance(table, dict):
            raise InputError(path, "expected a table", f"key {name}")
        changes[name] = _build(tables[name], table, getattr(base, name), f"{name}.", path,
                               ranges)
    return replace(base, **changes)


def _read_toml(path: Path) -> dict[str, Any]:
    return read_toml(path, "parameter")


def _from_preset(path: Path, params_class: type) -> Any:
    """Read a complete preset (every table and key required)."""
    data = _read_toml(path)
    tables, ranges = _tables(params_class), _ranges(params_class)
    values = {}
    for name, cls in tables.items():
        if name not in data:
            raise InputError(path, f"missing table [{name}]", f"key {name}")
        if not isinstance(data[name], dict):
            raise InputError(path, "expected a table", f"key {name}")
        values[name] = _build_loose(cls, data[name], f"{name}.", str(path), ranges)
    for name in data:
        if name not in tables:
            raise InputError(path, f"unknown table [{name}]; known: {', '.join(tables)}",
                             f"key {name}")
    return params_class(**values)


def _build_loose(cls: type, table: dict[str, Any], prefix: str, path: str,
                 ranges: Ranges) -> Any:
    """Build from a complete table: shapes come from the TOML values themselves."""
    _reject_unknown_keys(cls, table, prefix, path)
    values: dict[str, Any] = {}
    for f in fields(cls):
        key = f"{prefix}{f.name}"
        if f.name not in table:
            raise InputError(path, "missing key", f"key {key}")
        raw = table[f.name]
        sub = _subtables(cls).get(f.name)
        if sub is not None:
            if not isinstance(raw, dict):
                raise InputError(path, "expected a table", f"key {key}")
            values[f.name] = _build_loose(sub, raw, f"{key}.", path, ranges)
            continue
        values[f.name] = _convert(raw, _shape_of(raw, f.type), key, path,
                                  f.name in cls._signed)
    obj = cls(**values)
    _check(obj, prefix, path, ranges)
    return obj


def _shape_of(raw: Any, annotation: Any) -> Any:
    """A default with the shape of ``raw`` and the type the annotation asks for."""
    text = str(annotation)
    if "tuple" in text:
        if not isinstance(raw, (list, tuple)):
            return (0.0,)  # forces the "expected a list" error
        inner = "tuple[tuple" in text
        return tuple(_shape_of(v, "tuple" if inner else "float") for v in raw)
    if text == "int":
        return 1
    return 0.0


def load_params_toml(path: str | PathLike[str] | None = None, *,
                     preset: str | PathLike[str] | None = None,
                     params_class: type = VehicleParams) -> Any:
    """The implementation of :func:`load_params` (see there); ``params_class`` is the
    parameter class to read (default :class:`VehicleParams`; a class made by
    :func:`~dctval.model.params.vehicle_params_class` for other declarations has their
    tables)."""
    preset_path = Path(preset) if preset is not None else DEFAULT_PRESET
    params = _from_preset(preset_path, params_class)
    sources = [str(preset_path)]
    digest = hashlib.sha256(preset_path.read_bytes())
    if path is not None:
        user = Path(path)
        data = _read_toml(user)
        params = apply_tables(params, data, str(user))
        sources.append(str(user))
        digest.update(user.read_bytes())
    return replace(params, source=tuple(sources), sha256=digest.hexdigest())


def load_params(path: str | PathLike[str] | None = None, *,
                preset: str | PathLike[str] | None = None) -> VehicleParams:
    """Load the vehicle parameters: the bundled preset, overridden by ``path`` if given.

    Parameters
    ----------
    path
        A user TOML overriding any subset of the preset's tables and keys.
    preset
        A complete preset to start from (default: ``presets/compact_dct.toml``).

    Returns
    -------
    VehicleParams

    Raises
    ------
    InputError
        Unknown table or key, wrong type or shape, a value outside its physical range
        (:data:`dctval.model.param_ranges.RANGES`: a zero mass, inertia, friction
        coefficient, stiffness or step, an absurd size), a missing table or key in a
        preset; the message names the file and the key.
    """
    return load_params_toml(path, preset=preset)
