"""DBC unit strings → SI, through one pint registry with the automotive spellings pint lacks.

Unit strings in vehicle makers' and community DBCs are free text: ``RPM``, ``m/s/s``, ``kph``,
``C`` (meaning °C), ``kpa``, ``Nm`` … but also ``-``, ``x``, ``flag``, ``gear``, ``M/D``,
``ON/OFF`` and whole value tables written in the unit field
(``1-TCL,3-ASC,4-Requested,5-Hold and L/U``). :func:`parse_unit` turns such a string into a
:class:`UnitConversion`: either a physical unit with its SI unit, factor and offset
(``si = factor·x + offset``), or *no unit* — a raw signal whose values are kept as they are
and whose text is shown as written.

Spellings fixed here before pint sees them (pint's own reading is wrong for an automotive DBC):

============================================  =================================================
written                                       meaning
============================================  =================================================
``rpm RPM 1/min U/min min-1 min^-1``          revolutions per minute (pint: ``1/min`` would be
                                              1/60 Hz, dropping the 2π of a revolution)
``kph km/h kmh``                              kilometre per hour
``m/s/s m/s2 m/s^2 m/s²``                     metre per second squared
``C degC °C deg C ℃``                         degree Celsius, a temperature (pint: ``C`` is the
                                              coulomb)
``kpa KPA``                                   kilopascal
``Nm N.m N*m N·m``                            newton metre (pint: ``Nm`` is the "number metre")
``g G``                                       standard gravity 9.80665 m/s² (see below)
``%``                                         percent: a fraction, 0.01
``deg °``                                     degree of angle
============================================  =================================================

**What** ``g`` **means.** A bare ``g`` on a CAN bus is an accelerometer's or ESP's reading in
units of standard gravity; masses travel as flows or per stroke (``g/s``, ``mg/stroke``,
``kg/h``), where ``g`` stays the gram. So a bare ``g`` is standard gravity; inside a compound
unit it is the gram. A bare ``mg`` is ambiguous (an IMU's milli-g, or milligrams of injected
fuel): it is a milligram unless the signal is mapped to an acceleration quantity, which makes
it milli-g.

Anything else pint reads is accepted only when every unit in it is one a vehicle bus carries
(:data:`PLAUSIBLE_UNITS`): pint reads ``M/D`` as molar per debye and ``PS`` as petasiemens,
which are no DBC's meaning. Such strings, and anything pint cannot parse, are *no unit*.

pint is imported on the first call, never at import time: ``dctval --help`` stays fast.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cache
from typing import Any

from dctval.core.errors import InputError

#: Spellings replaced before pint parses the string (exact match, then case-insensitive).
ALIASES: dict[str, str] = {
    "rpm": "revolution / minute", "RPM": "revolution / minute", "Rpm": "revolution / minute",
    "1/min": "revolution / minute", "U/min": "revolution / minute",
    "min-1": "revolution / minute", "min^-1": "revolution / minute",
    "1/min.": "revolution / minute", "r/min": "revolution / minute",
    "kph": "kilometer / hour", "km/h": "kilometer / hour", "kmh": "kilometer / hour",
    "km/hr": "kilometer / hour",
    "mph": "mile / hour",
    "m/s/s": "meter / second ** 2", "m/s2": "meter / second ** 2",
    "m/s^2": "meter / second ** 2", "m/s²": "meter / second ** 2",
    "m/sec^2": "meter / second ** 2", "m/s**2": "meter / second ** 2",
    "m/s^3": "meter / second ** 3", "m/s³": "meter / second ** 3",
    "m/s/s/s": "meter / second ** 3",
    "C": "degree_Celsius", "degC": "degree_Celsius", "°C": "degree_Celsius",
    "deg C": "degree_Celsius", "℃": "degree_Celsius", "deg_C": "degree_Celsius",
    "degF": "degree_Fahrenheit", "°F": "degree_Fahrenheit",
    "kpa": "kilopascal", "hpa": "hectopascal", "mpa": "megapascal",
    "Nm": "newton * meter", "N.m": "newton * meter", "N*m": "newton * meter",
    "N·m": "newton * meter", "N m": "newton * meter",
    "g": "standard_gravity", "G": "standard_gravity",
    "%": "percent",
    "deg": "degree", "°": "degree", "deg/s": "degree / second", "°/s": "degree / second",
    "rad/s^2": "radian / second ** 2", "rad/s²": "radian / second ** 2",
    "PS": "metric_horsepower",
    "kw": "kilowatt", "KW": "kilowatt",     # German DBCs: "KW" (pint reads neither)
    "sec": "second",
}

#: Unit names (pint's, without prefix) that a vehicle bus carries; a parse using any other
#: unit is taken as text, not a unit.
PLAUSIBLE_UNITS = frozenset({
    "meter", "second", "minute", "hour", "gram", "metric_ton", "newton", "pascal", "bar",
    "pound_force_per_square_inch", "atmosphere", "joule", "watt", "watt_hour", "volt",
    "ampere", "ampere_hour", "ohm", "kelvin", "degree_Celsius", "degree_Fahrenheit", "radian",
    "degree", "turn", "revolution", "revolutions_per_minute", "hertz", "liter",
    "cubic_centimeter", "percent", "permille", "ppm", "standard_gravity", "mile", "foot",
    "inch", "kilometer_per_hour", "mile_per_hour", "knot", "horsepower", "metric_horsepower",
    "pound", "pound_force", "dimensionless",
})

#: Unit strings that are no unit, whatever pint makes of them (compared case-insensitively).
NOT_UNITS = frozenset({
    "-", "--", "x", "flag", "flags", "gear", "m/d", "on/off", "bit", "bits", "bool",
    "boolean", "count", "counts", "cnt", "enum", "state", "status", "mode", "code", "nr",
    "no", "#", "?", "n/a", "na", "none", "unitless", "step", "steps", "level", "idx",
    "index", "id", "hex", "raw", "ascii", "text", "char",
})

#: A string of these characters only can be a unit; anything else is text.
_UNIT_CHARS = re.compile(r"^[A-Za-z0-9µ°²³/*^.·_ ()%-]+$")

#: SI base-unit signature (sorted (name, exponent) pairs) → the SI unit dctval writes.
SI_NAMES: dict[tuple[tuple[str, int], ...], str] = {
    (): "1",
    (("radian", 1),): "rad",
    (("radian", 1), ("second", -1)): "rad/s",
    (("radian", 1), ("second", -2)): "rad/s²",
    (("second", -1),): "Hz",
    (("second", 1),): "s",
    (("meter", 1),): "m",
    (("meter", 1), ("second", -1)): "m/s",
    (("meter", 1), ("second", -2)): "m/s²",
    (("meter", 1), ("second", -3)): "m/s³",
    (("kilogram", 1),): "kg",
    (("kilogram", 1), ("second", -1)): "kg/s",
    (("kilogram", 1), ("meter", 1), ("second", -2)): "N",
    (("kilogram", 1), ("meter", 2), ("second", -2)): "N·m",
    (("kilogram", 1), ("meter", -1), ("second", -2)): "Pa",
    (("kilogram", 1), ("meter", 2), ("second", -3)): "W",
    (("ampere", -1), ("kilogram", 1), ("meter", 2), ("second", -3)): "V",
    (("ampere", 1),): "A",
    (("ampere", 1), ("second", 1)): "C",
    (("ampere", -2), ("kilogram", 1), ("meter", 2), ("second", -3)): "Ω",
    (("kelvin", 1),): "K",
    (("meter", 3),): "m³",
    (("meter", 3), ("second", -1)): "m³/s",
}

#: Energy units: their SI unit is ``J``, not the torque's ``N·m`` of the same dimension.
_ENERGY_UNITS = ("joule", "watt_hour", "calorie", "electron_volt")

#: The expected dimension of each SI unit a quantity needs, in words for error messages.
DIMENSION_WORDS: dict[str, str] = {
    "rad/s": "an angular speed", "N·m": "a torque", "Pa": "a pressure",
    "m/s²": "an acceleration", "m/s": "a speed", "1": "a dimensionless number",
    "s": "a time", "m": "a length", "K": "a temperature", "W": "a power", "N": "a force",
}


#: Conversions of the unit strings met most (dctval's own SI spellings and the common DBC
#: spellings: rpm, km/h, degC, bar, Nm, % …) as ``text: (si_unit, factor, offset, dimension)``,
#: so that decoding a log whose DBC uses only these never imports pint (its registry costs
#: 0.6 s of every command's start-up). Each entry is what pint gives, checked entry by entry
#: in ``tests/test_units_si_table.py``; any other text goes through pint.
#: Texts read differently for a mapped acceleration (a bare ``mg`` is milli-g there).
_ACCELERATION_READINGS = frozenset({"mg", "milli-g", "mG"})

COMMON_UNITS: dict[str, tuple[str, float, float, str]] = {
    "1": ("1", 1.0, 0.0, "dimensionless"),
    "rad": ("rad", 1.0, 0.0, "dimensionless"),
    "rad/s": ("rad/s", 1.0, 0.0, "1 / [time]"),
    "rad/s²": ("rad/s²", 1.0, 0.0, "1 / [time] ** 2"),
    "Hz": ("Hz", 1.0, 0.0, "1 / [time]"),
    "s": ("s", 1.0, 0.0, "[time]"),
    "m": ("m", 1.0, 0.0, "[length]"),
    "m/s": ("m/s", 1.0, 0.0, "[length] / [time]"),
    "m/s²": ("m/s²", 1.0, 0.0, "[length] / [time] ** 2"),
    "m/s³": ("m/s³", 1.0, 0.0, "[length] / [time] ** 3"),
    "kg": ("kg", 1.0, 0.0, "[mass]"),
    "kg/s": ("kg/s", 1.0, 0.0, "[mass] / [time]"),
    "N": ("N", 1.0, 0.0, "[mass] * [length] / [time] ** 2"),
    "N·m": ("N·m", 1.0, 0.0, "[mass] * [length] ** 2 / [time] ** 2"),
    "J": ("J", 1.0, 0.0, "[mass] * [length] ** 2 / [time] ** 2"),
    "Pa": ("Pa", 1.0, 0.0, "[mass] / [length] / [time] ** 2"),
    "W": ("W", 1.0, 0.0, "[mass] * [length] ** 2 / [time] ** 3"),
    "K": ("K", 1.0, 0.0, "[temperature]"),
    "rpm": ("rad/s", 0.10471975511965977, 0.0, "1 / [time]"),
    "RPM": ("rad/s", 0.10471975511965977, 0.0, "1 / [time]"),
    "1/min": ("rad/s", 0.10471975511965977, 0.0, "1 / [time]"),
    "U/min": ("rad/s", 0.10471975511965977, 0.0, "1 / [time]"),
    "km/h": ("m/s", 0.2777777777777778, 0.0, "[length] / [time]"),
    "kph": ("m/s", 0.2777777777777778, 0.0, "[length] / [time]"),
    "kmh": ("m/s", 0.2777777777777778, 0.0, "[length] / [time]"),
    "m/s/s": ("m/s²", 1.0, 0.0, "[length] / [time] ** 2"),
    "m/s^2": ("m/s²", 1.0, 0.0, "[length] / [time] ** 2"),
    "m/s2": ("m/s²", 1.0, 0.0, "[length] / [time] ** 2"),
    "degC": ("K", 1.0, 273.15, "[temperature]"),
    "C": ("K", 1.0, 273.15, "[temperature]"),
    "°C": ("K", 1.0, 273.15, "[temperature]"),
    "bar": ("Pa", 100000.0, 0.0, "[mass] / [length] / [time] ** 2"),
    "kPa": ("Pa", 1000.0, 0.0, "[mass] / [length] / [time] ** 2"),
    "kpa": ("Pa", 1000.0, 0.0, "[mass] / [length] / [time] ** 2"),
    "hPa": ("Pa", 100.0, 0.0, "[mass] / [length] / [time] ** 2"),
    "mbar": ("Pa", 100.0, 0.0, "[mass] / [length] / [time] ** 2"),
    "Nm": ("N·m", 1.0, 0.0, "[mass] * [length] ** 2 / [time] ** 2"),
    "N.m": ("N·m", 1.0, 0.0, "[mass] * [length] ** 2 / [time] ** 2"),
    "%": ("1", 0.01, 0.0, "dimensionless"),
    "deg": ("rad", 0.017453292519943295, 0.0, "dimensionless"),
    "°": ("rad", 0.017453292519943295, 0.0, "dimensionless"),
    "deg/s": ("rad/s", 0.017453292519943295, 0.0, "1 / [time]"),
    "g": ("m/s²", 9.80665, 0.0, "[length] / [time] ** 2"),
    "V": ("V", 1.0, 0.0, "[mass] * [length] ** 2 / [time] ** 3 / [current]"),
    "mV": ("V", 0.001, 0.0, "[mass] * [length] ** 2 / [time] ** 3 / [current]"),
    "A": ("A", 1.0, 0.0, "[current]"),
    "mA": ("A", 0.001, 0.0, "[current]"),
    "mm": ("m", 0.001, 0.0, "[length]"),
    "cm": ("m", 0.01, 0.0, "[length]"),
    "km": ("m", 1000.0, 0.0, "[length]"),
    "ms": ("s", 0.001, 0.0, "[time]"),
    "us": ("s", 1e-06, 0.0, "[time]"),
    "min": ("s", 60.0, 0.0, "[time]"),
    "h": ("s", 3600.0, 0.0, "[time]"),
    "kW": ("W", 1000.0, 0.0, "[mass] * [length] ** 2 / [time] ** 3"),
    "kg/h": ("kg/s", 0.0002777777777777778, 0.0, "[mass] / [time]"),
    "g/s": ("kg/s", 0.001, 0.0, "[mass] / [time]"),
    "l": ("m³", 0.0010000000000000002, 0.0, "[length] ** 3"),
    "l/h": ("m³/s", 2.7777777777777787e-07, 0.0, "[length] ** 3 / [time]"),
    "kHz": ("Hz", 1000.0, 0.0, "1 / [time]"),
    "mm/s": ("m/s", 0.001, 0.0, "[length] / [time]"),
    "kN": ("N", 1000.0, 0.0, "[mass] * [length] / [time] ** 2"),
}


@dataclass(frozen=True)
class UnitConversion:
    """How to bring values written in one unit string to SI: ``si = factor·x + offset``.

    Attributes
    ----------
    text
        The unit as written (in the DBC or the channel map).
    si_unit
        The SI unit the values convert to (``"rad/s"``, ``"m/s²"``, ``"1"`` …); for no unit,
        ``text`` itself.
    factor
        Multiplier [SI unit per written unit].
    offset
        Added after the factor [SI unit] (temperatures: 273.15 K for °C).
    is_unit
        False for text that is no unit (``-``, ``flag``, a value table): values stay raw.
    dimension
        pint's dimensionality in words (``"[length] / [time] ** 2"``); ``""`` for no unit.
    """

    text: str
    si_unit: str
    factor: float = 1.0
    offset: float = 0.0
    is_unit: bool = True
    dimension: str = ""


@cache
def registry() -> Any:
    """The one pint ``UnitRegistry`` of dctval (created on the first call)."""
    import pint

    ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=False)
    return ureg


def _no_unit(text: str) -> UnitConversion:
    return UnitConversion(text=text, si_unit=text, is_unit=False)


def _pint_unit(expr: str) -> Any | None:
    """pint's unit for ``expr``, or ``None`` when pint cannot read it or reads it as units
    no vehicle bus carries."""
    import pint

    ureg = registry()
    try:
        unit = ureg.parse_units(expr)
    except (pint.errors.PintError, AssertionError, TypeError, ValueError, AttributeError,
            SyntaxError, KeyError, IndexError):
        return None
    for name, _ in ureg.Quantity(1.0, unit).unit_items():
        try:
            parsed = ureg.parse_unit_name(name)
        except (pint.errors.PintError, ValueError):
            return None
        if not parsed or parsed[0][1] not in PLAUSIBLE_UNITS:
            return None
    return unit


def _si_name(base: Any, unit: Any) -> str:
    """The SI unit dctval writes for pint base units ``base`` of the original ``unit``."""
    signature = tuple(sorted((str(k), int(v)) for k, v in base.unit_items()))
    name = SI_NAMES.get(signature)
    if name == "N·m" and any(e in str(u) for u, _ in unit.unit_items() for e in _ENERGY_UNITS):
        return "J"
    if name is not None:
        return name
    return format(base.units, "~P") or "1"


@cache
def parse_unit(text: str | None, acceleration: bool = False) -> UnitConversion:
    """The SI conversion of a unit string as written in a DBC or a channel map.

    Parameters
    ----------
    text
        The unit string (``"rpm"``, ``"m/s/s"``, ``"C"``, ``"flag"`` …); ``None`` or ``""``
        is a dimensionless number (SI unit ``"1"``).
    acceleration
        The signal is mapped to an acceleration quantity: a bare ``mg`` is then milli-g, not
        milligram (see the module docstring).

    Returns
    -------
    UnitConversion
        ``is_unit`` False when the text is no unit (values stay raw, the text is kept).
    """
    raw = "" if text is None else str(text)
    key = raw.strip()
    if not key:
        return UnitConversion(text=raw, si_unit="1", dimension="dimensionless")
    if key.lower() in NOT_UNITS or not _UNIT_CHARS.match(key):
        return _no_unit(raw)
    known = COMMON_UNITS.get(raw)
    if known is not None and not (acceleration and raw in _ACCELERATION_READINGS):
        si_unit, factor, offset, dimension = known
        return UnitConversion(raw, si_unit, factor, offset, True, dimension)
    if acceleration and key in _ACCELERATION_READINGS:
        key = "millistandard_gravity"
    lowered = {k.lower(): v for k, v in ALIASES.items()}
    expr = ALIASES.get(key) or lowered.get(key.lower()) or key
    unit = _pint_unit(expr)
    if unit is None and expr == key and key != key.lower():
        unit = _pint_unit(key.lower())          # KM/H, MS, KW, BAR, Kpa …
    if unit is None:
        return _no_unit(raw)
    ureg = registry()
    quantity = ureg.Quantity(1.0, unit)
    dimension = str(quantity.dimensionality)
    zero = ureg.Quantity(0.0, unit).to_base_units()
    if zero.magnitude != 0.0:                    # °C, °F: factor of the difference + offset
        delta = ureg.Quantity(1.0, _delta(unit)).to_base_units()
        return UnitConversion(raw, _si_name(zero, quantity), float(delta.magnitude),
                              float(zero.magnitude), True, dimension)
    base = quantity.to_base_units()
    return UnitConversion(raw, _si_name(base, quantity), float(base.magnitude), 0.0, True,
                          dimension)


def _delta(unit: Any) -> str:
    """The difference unit of an offset unit (``degree_Celsius`` → ``delta_degree_Celsius``)."""
    return " * ".join(f"delta_{name}" + (f" ** {exp}" if exp != 1 else "")
                      for name, exp in registry().Quantity(1.0, unit).unit_items())


def conversion_for(text: str | None, quantity: str | None = None, *,
                   expected: str | None = None, what: str = "",
                   where: tuple[str | None, str | None] = (None, None)) -> UnitConversion:
    """The conversion of ``text`` for a signal that is (optionally) a mapped quantity.

    Parameters
    ----------
    text
        The unit string.
    quantity
        The canonical quantity the signal is mapped to, if any (named in errors).
    expected
        The SI unit that quantity needs (``"m/s²"``); ``None`` for an unmapped signal.
    what
        The signal's name, for the error message.
    where
        ``(file, position)`` of the mapping, for the error message.

    Raises
    ------
    InputError
        Only for a mapped quantity whose unit converts to another dimension than the one it
        needs (a dimensionless quantity accepts text that is no unit: a gear code in
        ``gear``).
    """
    conv = parse_unit(text, acceleration=expected == "m/s²")
    if expected is None:
        return conv
    if not conv.is_unit:
        if expected == "1":
            return UnitConversion(conv.text, "1", 1.0, 0.0, True, "dimensionless")
    elif conv.si_unit == expected:
        return conv
    got = (f"unit {conv.text!r} ({conv.si_unit}, {conv.dimension})" if conv.is_unit
           else f"unit {conv.text!r}, which is no physical unit")
    need = DIMENSION_WORDS.get(expected, "its dimension")
    raise InputError(where[0], f"signal {what!r} has {got} but quantity {quantity!r} needs "
                     f"{expected} ({need}); give the right unit in the map "
                     f"({quantity} = {{ signal = \"{what}\", unit = \"…\" }})", where[1])
