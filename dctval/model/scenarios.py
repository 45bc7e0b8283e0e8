"""Driving scenarios: road class, surface and slope, by name, combined, or from TOML.

A :class:`Scenario` fixes the driving environment of one launch. Named scenarios each set only
the fields they are about, so they combine: ``["road-B", "wet"]`` is a class-B road with a wet
surface, ``["road-C", "slope-10"]`` a class-C road onto a 10 % ramp. Two names that set the same
field to different values (``road-B`` + ``road-C``, ``flat`` + ``slope-8``, ``wet`` + ``ice``)
are an :class:`~dctval.core.errors.InputError`.

========================= ==================================================================
name                      sets
========================= ==================================================================
``flat``                  smooth road ("I") and no slope (surface stays dry asphalt)
``road-A`` … ``road-H``   ISO 8608 / GB 7031 road class; ``road-I`` is the smooth road
``dry-asphalt`` ``wet``   the surface (:data:`~dctval.model.surfaces.SURFACES`)
``gravel`` ``snow`` ``ice``
``slope-<N>``             ramp grade N % (any number: ``slope-10``, ``slope-2.5``, ``slope--5``)
========================= ==================================================================

A scenario file is TOML with a ``[scenario]`` table holding any of the fields of
:class:`Scenario` and/or ``names = [...]``; explicit fields override what the names set::

    [scenario]
    names = ["road-B", "wet"]
    seed = 7
    description = "B road, wet, as on the test track"
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from os import PathLike
from pathlib import Path
from typing import Any

from dctval.core.errors import InputError
from dctval.core.resources import scenario_examples_dir
from dctval.core.tomlfile import parse_toml
from dctval.model.road import ROAD_CLASSES, RoadProfile, make_road
from dctval.model.surfaces import SURFACES, Surface


@dataclass(frozen=True)
class Scenario:
    """The driving environment of one launch.

    Attributes
    ----------
    name
        Name, ``"+"``-joined for combinations (``"road-B+wet"``).
    road_class
        ISO 8608 road class ``"A"`` … ``"H"``, or ``"I"`` for a smooth road.
    surface
        Key of :data:`~dctval.model.surfaces.SURFACES`.
    grade
        Ramp grade [1] (rise/run, 0.10 = 10 %); 0 for a level road.
    ramp_start
        Distance [m] from the front axle's start position to the start of the ramp's vertical
        curve. The paper's 10 % ramp is hit by the front wheels at 0.9 s, the rear at 2.4 s;
        the default 0.10 m puts the front hit of the default launch at 0.90 s (the car has
        crept 0.10 m by then; its rear axle follows at 2.14 s: the preset's launch covers the
        wheelbase faster than the paper's car);
        negative (≥ −9 m) when the car already stands on the ramp (a hill start; below
        −wheelbase − 0.5 m both axles are on it).
    seed
        Seed of the road's random phases.
    description
        One line for listings and reports.
    """

    name: str
    road_class: str = "I"
    surface: str = "dry-asphalt"
    grade: float = 0.0
    ramp_start: float = 0.10
    seed: int = 0
    description: str = ""

    def __post_init__(self) -> None:
        _check_field("road_class", self.road_class)
        _check_field("surface", self.surface)
        _check_field("grade", self.grade)
        _check_field("ramp_start", self.ramp_start)
        _check_field("seed", self.seed)

    @property
    def surface_params(self) -> Surface:
        """The :class:`~dctval.model.surfaces.Surface` of this scenario."""
        return SURFACES[self.surface]

    def road(self, length: float = 100.0, *, dx: float = 0.01, ramp_transition: float = 0.5,
             x0: float = -10.0) -> RoadProfile:
        """The road of this scenario (:func:`~dctval.model.road.make_road`), lengths in [m]."""
        return make_road(self.road_class, length, grade=self.grade, ramp_start=self.ramp_start,
                         ramp_transition=ramp_transition, dx=dx, seed=self.seed, x0=x0)

    def to_dict(self) -> dict[str, Any]:
        """The fields as a plain dict (for metadata and reports)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


_FIELDS = ("name", "road_class", "surface", "grade", "ramp_start", "seed", "description")
#: Fields a named scenario or a file may set (``name``/``description`` are not settings).
_SETTINGS = ("road_class", "surface", "grade", "ramp_start", "seed")


def _check_field(key: str, value: Any, path: str | None = None,
                 position: str | None = None) -> None:
    """Raise an InputError when ``value`` is not valid for the field ``key``."""
    position = position or f"key {key}"
    if key == "road_class":
        if not isinstance(value, str) or value not in ROAD_CLASSES:
            raise InputError(path, f"road_class must be one of {', '.join(ROAD_CLASSES)}, "
                             f"got {value!r}", position)
    elif key == "surface":
        if not isinstance(value, str) or value not in SURFACES:
            raise InputError(path, f"surface must be one of {', '.join(SURFACES)}, "
                             f"got {value!r}", position)
    elif key in ("grade", "ramp_start"):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(path, f"{key} must be a number, got {value!r}", position)
        if key == "grade" and not abs(value) <= 1.0:
            raise InputError(path, f"grade is rise/run and must be within -1…1 (0.10 = 10 %), "
                             f"got {value!r}", position)
        if key == "ramp_start" and not -9.0 <= value < 1e4:
            raise InputError(path, f"ramp_start must be ≥ −9 m (negative: the car stands on "
                             f"the ramp; the road begins 10 m behind the front axle), "
                             f"got {value!r}", position)
    elif key == "seed":
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise InputError(path, f"seed must be a non-negative integer, got {value!r}",
                             position)
    elif key in ("name", "description"):
        if not isinstance(value, str):
            raise InputError(path, f"{key} must be a string, got {value!r}", position)
        if key == "name" and not value.strip():
            raise InputError(path, "name must not be empty (leave it out to name the "
                             "scenario after the file)", position)


def _entry(description: str, **settings: Any) -> tuple[dict[str, Any], str]:
    return settings, description


def _registry() -> dict[str, tuple[dict[str, Any], str]]:
    entries: dict[str, tuple[dict[str, Any], str]] = {
        "flat": _entry("level smooth road (class I), dry asphalt unless combined with a surface",
                       road_class="I", grade=0.0),
    }
    for cls in "ABCDEFGH":
        gq = ROAD_CLASSES[cls] * 1e6
        entries[f"road-{cls}"] = _entry(
            f"ISO 8608 / GB 7031 class-{cls} random road, Gq(n0) = {gq:g}e-6 m^3", road_class=cls)
    for name, surface in SURFACES.items():
        entries[name] = _entry(surface.description, surface=name)
    for pct in (3, 8, 10, 15):
        entries[f"slope-{pct}"] = _slope_entry(float(pct))
    return entries


def _slope_entry(percent: float) -> tuple[dict[str, Any], str]:
    kind = "uphill" if percent >= 0 else "downhill"
    return _entry(f"flat start onto a ramp of {abs(percent):g} % {kind} (front and rear wheels "
                  "reach it one wheelbase apart)", grade=percent / 100.0)


_ENTRIES = _registry()
_SLOPE = re.compile(r"^slope-(-?\d+(?:\.\d*)?)$")
_ROAD = re.compile(r"^road-([a-iA-I])$")


def _lookup(name: str) -> tuple[dict[str, Any], str]:
    """Settings and description of one scenario name (registry, ``slope-<N>``, ``road-<X>``)."""
    if name in _ENTRIES:
        return _ENTRIES[name]
    match = _SLOPE.match(name)
    if match:
        percent = float(match.group(1))
        if abs(percent) > 100.0:
            raise InputError(None, f"scenario {name!r}: grade {percent:g} % is beyond ±100 %",
                             "--scenario")
        return _slope_entry(percent)
    match = _ROAD.match(name)
    if match:
        cls = match.group(1).upper()
        if cls == "I":
            return _entry("smooth road (class I)", road_class="I")
        return _ENTRIES[f"road-{cls}"]
    raise InputError(None, f"unknown scenario {name!r}; known: {', '.join(_ENTRIES)}, "
                     "slope-<N> (any grade in %) or a .toml scenario file", "--scenario")


#: The named scenarios, each alone (``slope-<N>`` for other grades is resolved on demand).
SCENARIOS: dict[str, Scenario] = {
    name: Scenario(name=name, description=desc, **settings)
    for name, (settings, desc) in _ENTRIES.items()
}


def _combine(parts: Sequence[tuple[str, Mapping[str, Any]]]) -> dict[str, Any]:
    """Merge the settings of several named parts; a field set differently twice is an error."""
    merged: dict[str, Any] = {}
    setter: dict[str, str] = {}
    for part, settings in parts:
        for key, value in settings.items():
            if key in merged and merged[key] != value:
                raise InputError(None, f"scenarios {setter[key]!r} and {part!r} conflict: both "
                                 f"set {key} ({merged[key]!r} vs {value!r})", "--scenario")
            merged[key] = value
            setter[key] = part
    return merged


def resolve_scenario(names: str | Sequence[str], seed: int = 0) -> Scenario:
    """The scenario named by one name or the combination of several.

    Parameters
    ----------
    names
        A name (``"road-B"``), a sequence of names (``["road-B", "wet"]``), or path(s) of TOML
        scenario files (ending in ``.toml``), combinable with names.
    seed
        Seed of the road's random phases; a file's own ``seed`` wins over this default.

    Returns
    -------
    Scenario

    Raises
    ------
    InputError
        Unknown name, or two names setting the same field to different values.
    """
    if isinstance(names, str):
        names = [names]
    names = [str(n) for n in names]
    if not names:
        raise InputError(None, "no scenario given", "--scenario")
    parts: list[tuple[str, Mapping[str, Any]]] = []
    descriptions: list[str] = []
    labels: list[str] = []
    for name in names:
        if name.endswith(".toml"):
            label, settings, desc = _read_scenario_file(name)
            parts.append((name, settings))
            descriptions.append(desc)
            labels.append(label)
        else:
            settings, desc = _lookup(name)
            parts.append((name, settings))
            descriptions.append(desc)
            labels.append(name)
    merged = _combine(parts)
    merged.setdefault("seed", seed)
    description = "; ".join(d for d in descriptions if d)
    return Scenario(name="+".join(labels), description=description, **merged)


def _key_line(text: str, key: str) -> str | None:
    """``"line N"`` of the first line assigning ``key`` in a TOML text, if found."""
    pattern = re.compile(rf"^\s*{re.escape(key)}\s*=")
    for number, line in enumerate(text.splitlines(), start=1):
        if pattern.match(line):
            return f"line {number}"
    return None


def load_scenario(path: str | PathLike[str]) -> Scenario:
    """Read a scenario from a TOML file.

    The file holds a ``[scenario]`` table (or the same keys at top level) with any of
    ``name, road_class, surface, grade, ramp_start, seed, description`` and optionally
    ``names = [...]`` of named scenarios to combine; explicit keys override the names.

    Raises
    ------
    InputError
        Unreadable or malformed TOML (naming the line), an unknown key (naming the key and its
        line), or an invalid value.
    """
    name, settings, description = _read_scenario_file(path)
    return Scenario(name=name, description=description, **settings)


def _read_scenario_file(path: str | PathLike[str]) -> tuple[str, dict[str, Any], str]:
    """Name, explicit settings (names merged, keys on top) and description of a file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(path, f"cannot read scenario file: {exc.strerror or exc}") from None
    data = parse_toml(text, path)
    # a sidecar's [test] table (test and vehicle identifiers) is for the report, not the model
    if isinstance(data.get("test"), dict):
        data = {k: v for k, v in data.items() if k != "test"}
    if "scenario" in data:
        table = data["scenario"]
        if not isinstance(table, dict):
            raise InputError(path, "scenario must be a table: [scenario]",
                             "key scenario" + _at(text, "scenario"))
        prefix = "scenario."
        for key in data:
            if key != "scenario":
                raise InputError(path, f"unknown top-level key {key!r}; put the settings in "
                                 "the [scenario] table", f"key {key}" + _at(text, key))
    else:
        table = data
        prefix = ""
    if not table:
        raise InputError(path, "the scenario file sets nothing: give names = [...] of named "
                         "scenarios and/or road_class, surface, grade, ramp_start, seed "
                         "(dctval scenarios lists the names)",
                         "key scenario" if prefix else None)
    allowed = set(_FIELDS) | {"names"}
    for key, value in table.items():
        where = f"key {prefix}{key}" + _at(text, key)
        if key not in allowed:
            raise InputError(path, f"unknown key {key!r}; known: {', '.join(sorted(allowed))}",
                             where)
        if key != "names":
            _check_field(key, value, str(path), where)
    names = table.get("names", [])
    if isinstance(names, str):
        names = [names]
    where = f"key {prefix}names" + _at(text, "names")
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise InputError(path, "names must be a list of scenario names", where)
    if any(n.endswith(".toml") for n in names):
        raise InputError(path, "names must name built-in scenarios, not files", where)
    if not names and not any(key in table for key in _SETTINGS):
        raise InputError(path, "the scenario file sets no scenario: names is empty and none "
                         f"of {', '.join(_SETTINGS)} is given", where)
    settings: dict[str, Any] = {}
    descriptions: list[str] = []
    if names:
        try:
            parts = [(n, _lookup(n)[0]) for n in names]
            settings = _combine(parts)
        except InputError as exc:
            raise InputError(path, exc.problem, where) from None
        descriptions = [_lookup(n)[1] for n in names]
    for key in _SETTINGS:
        if key in table:
            value = table[key]
            settings[key] = float(value) if key in ("grade", "ramp_start") else value
    name = table.get("name", path.stem)
    description = table.get("description", "; ".join(descriptions))
    return name, settings, description


def _at(text: str, key: str) -> str:
    line = _key_line(text, key)
    return f" ({line})" if line else ""


#: Example scenario files shipped with dctval (``dctval/model/scenarios/*.toml``).
EXAMPLES_DIR = scenario_examples_dir()


def example_scenario_files() -> list[Path]:
    """The bundled example scenario files, sorted by name."""
    return sorted(EXAMPLES_DIR.glob("*.toml"))


def describe_scenarios() -> list[tuple[str, str]]:
    """(name, one-line description) of every named scenario, plus the ``slope-<N>`` pattern."""
    rows = [(name, desc) for name, (_, desc) in _ENTRIES.items()]
    rows.append(("slope-<N>", "flat start onto an N % ramp, any N (slope-5, slope-2.5, slope--4 "
                 "downhill)"))
    return rows
