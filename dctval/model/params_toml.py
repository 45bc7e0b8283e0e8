"""Reading and checking the vehicle parameters from TOML (see :mod:`dctval.model.params`).

A preset must hold every table and key; a user file overrides any subset. Every problem is an
:class:`~dctval.core.errors.InputError` naming the file and the key (``key clutch.mu_kinetic``).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import fields, is_dataclass, replace
from os import PathLike
from pathlib import Path
from typing import Any, get_type_hints

from dctval.core.errors import InputError
from dctval.core.tomlfile import read_toml
from dctval.model.param_ranges import check_table
from dctval.model.params import (
    DEFAULT_PRESET,
    BodyParams,
    ClutchParams,
    DMFParams,
    EngineParams,
    GearParams,
    MeshParams,
    ShiftParams,
    VehicleParams,
)


def _tables() -> dict[str, type]:
    """The preset's tables: every dataclass-typed field of :class:`VehicleParams` (a new
    subsystem's table is its field there, nothing to register here)."""
    hints = get_type_hints(VehicleParams)
    return {f.name: hints[f.name] for f in fields(VehicleParams)
            if isinstance(hints[f.name], type) and is_dataclass(hints[f.name])}


_TABLES: dict[str, type] = _tables()
_MESHES = ("first", "second", "third", "final1", "final2")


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


def _build(cls: type, table: dict[str, Any], base: Any, prefix: str, path: str | None) -> Any:
    """Build dataclass ``cls`` from ``table``, taking unset fields from ``base``."""
    _reject_unknown_keys(cls, table, prefix, path)
    values: dict[str, Any] = {}
    for f in fields(cls):
        key = f"{prefix}{f.name}"
        if f.name in ("source", "sha256"):
            continue
        if f.name in table:
            raw = table[f.name]
            if cls is GearParams and f.name in _MESHES:
                if not isinstance(raw, dict):
                    raise InputError(path, "expected a table", f"key {key}")
                values[f.name] = _build(MeshParams, raw, getattr(base, f.name), f"{key}.", path)
                continue
            values[f.name] = _convert(raw, getattr(base, f.name), key, path,
                                      f.name in cls._signed)
        else:
            values[f.name] = getattr(base, f.name)
    obj = cls(**values)
    _check(obj, prefix, path)
    return obj


def _check(obj: Any, prefix: str, path: str | None) -> None:
    """Each key's physical range (:mod:`dctval.model.param_ranges`), then the cross-field
    checks that one key alone cannot express."""
    check_table(obj, prefix, path)
    if isinstance(obj, EngineParams):
        n = len(obj.map_speed)
        if n < 2 or len(obj.full_load_torque) != n or len(obj.drag_torque) != n:
            raise InputError(path, "map_speed, full_load_torque and drag_torque need the same "
                             "length ≥ 2", f"key {prefix}map_speed")
        if any(b <= a for a, b in zip(obj.map_speed, obj.map_speed[1:])):
            raise InputError(path, "map_speed must increase", f"key {prefix}map_speed")
        if not (len(obj.harmonic_orders) == len(obj.harmonic_amplitudes)
                == len(obj.harmonic_phases)):
            raise InputError(path, "harmonic_orders, harmonic_amplitudes and harmonic_phases "
                             "need the same length", f"key {prefix}harmonic_orders")
        if not obj.rod_ratio < 1.0:
            raise InputError(path, "rod_ratio r/l must be < 1", f"key {prefix}rod_ratio")
        if len(obj.force_point) != 3:
            raise InputError(path, "force_point needs (x, y, z)", f"key {prefix}force_point")
    if isinstance(obj, DMFParams):
        if len(obj.stiffness) != 3 or len(obj.stage_angles) != 2:
            raise InputError(path, "the DMF needs 3 stiffnesses and 2 stage angles",
                             f"key {prefix}stiffness")
        if not 0.0 < obj.stage_angles[0] < obj.stage_angles[1]:
            raise InputError(path, "stage angles must satisfy 0 < φ₁ < φ₂",
                             f"key {prefix}stage_angles")
    if isinstance(obj, ClutchParams):
        if not obj.inner_radius < obj.outer_radius:
            raise InputError(path, "inner_radius must be below outer_radius",
                             f"key {prefix}inner_radius")
        if obj.mu_static < obj.mu_kinetic:
            raise InputError(path, "mu_static must be ≥ mu_kinetic", f"key {prefix}mu_static")
    if isinstance(obj, MeshParams) and not 1.0 < obj.contact_ratio < 2.0:
        raise InputError(path, f"contact_ratio must lie in (1, 2), got {obj.contact_ratio}",
                         f"key {prefix}contact_ratio")
    if isinstance(obj, ShiftParams):
        n = len(obj.schedule_pedal)
        if not 1 <= obj.max_gear <= 3:
            raise InputError(path, f"max_gear must be 1, 2 or 3, got {obj.max_gear}",
                             f"key {prefix}max_gear")
        if n < 1 or any(b <= a for a, b in zip(obj.schedule_pedal, obj.schedule_pedal[1:])):
            raise InputError(path, "schedule_pedal must increase", f"key {prefix}schedule_pedal")
        for key in ("upshift_speed", "downshift_speed"):
            rows = getattr(obj, key)
            if len(rows) != 2 or any(len(r) != n for r in rows):
                raise InputError(path, f"{key} needs 2 rows (gears 1/2 and 2/3) of "
                                 f"{n} speeds, one per schedule_pedal", f"key {prefix}{key}")
        for k in range(2):
            if any(d >= u for d, u in zip(obj.downshift_speed[k], obj.upshift_speed[k])):
                raise InputError(path, "each downshift speed must lie below the upshift "
                                 "speed of the same gear pair (hysteresis)",
                                 f"key {prefix}downshift_speed")
    if isinstance(obj, BodyParams) and not 0.0 < obj.cg_to_front < obj.wheelbase:
        raise InputError(path, "cg_to_front must lie within the wheelbase",
                         f"key {prefix}cg_to_front")


def apply_tables(base: VehicleParams, data: dict[str, Any], path: str | None) -> VehicleParams:
    """Override ``base`` with the tables of ``data``."""
    for name in data:
        if name not in _TABLES:
            raise InputError(path, f"unknown table [{name}]; known: {', '.join(_TABLES)}",
                             f"key {name}")
    changes = {}
    for name, table in data.items():
        if not isinstance(table, dict):
            raise InputError(path, "expected a table", f"key {name}")
        changes[name] = _build(_TABLES[name], table, getattr(base, name), f"{name}.", path)
    return replace(base, **changes)


def _read_toml(path: Path) -> dict[str, Any]:
    return read_toml(path, "parameter")


def _from_preset(path: Path) -> VehicleParams:
    """Read a complete preset (every table and key required)."""
    data = _read_toml(path)
    values = {}
    for name, cls in _TABLES.items():
        if name not in data:
            raise InputError(path, f"missing table [{name}]", f"key {name}")
        if not isinstance(data[name], dict):
            raise InputError(path, "expected a table", f"key {name}")
        values[name] = _build_loose(cls, data[name], f"{name}.", str(path))
    for name in data:
        if name not in _TABLES:
            raise InputError(path, f"unknown table [{name}]; known: {', '.join(_TABLES)}",
                             f"key {name}")
    return VehicleParams(**values)


def _build_loose(cls: type, table: dict[str, Any], prefix: str, path: str) -> Any:
    """Build from a complete table: shapes come from the TOML values themselves."""
    _reject_unknown_keys(cls, table, prefix, path)
    values: dict[str, Any] = {}
    for f in fields(cls):
        key = f"{prefix}{f.name}"
        if f.name not in table:
            raise InputError(path, "missing key", f"key {key}")
        raw = table[f.name]
        if cls is GearParams and f.name in _MESHES:
            if not isinstance(raw, dict):
                raise InputError(path, "expected a table", f"key {key}")
            values[f.name] = _build_loose(MeshParams, raw, f"{key}.", path)
            continue
        values[f.name] = _convert(raw, _shape_of(raw, f.type), key, path,
                                  f.name in cls._signed)
    obj = cls(**values)
    _check(obj, prefix, path)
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
                preset: str | PathLike[str] | None = None) -> VehicleParams:
    """The implementation of :func:`load_params` (see there)."""
    preset_path = Path(preset) if preset is not None else DEFAULT_PRESET
    params = _from_preset(preset_path)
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
