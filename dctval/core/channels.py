"""Canonical quantities, their SI units, the TOML channel map and unit conversion.

A channel map names which DBC signal is which physical quantity::

    [channels]
    engine_speed = "ENG_Speed"            # signal name, or "Message.Signal"
    vehicle_speed = "ESP_VehicleSpeed"

Everything inside dctval is SI; this module is the one edge where the units written in a DBC
(``rpm``, ``km/h``, ``g``, ``%`` …) are converted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path

import numpy as np

from dctval.core.errors import InputError
from dctval.core.tomlfile import read_toml

#: Every canonical quantity and its SI unit.
QUANTITIES: dict[str, str] = {
    "engine_speed": "rad/s",
    "clutch1_speed": "rad/s",
    "clutch2_speed": "rad/s",
    "engine_torque": "N·m",
    "clutch1_torque": "N·m",
    "clutch2_torque": "N·m",
    "clutch1_pressure": "Pa",
    "clutch2_pressure": "Pa",
    "accel_x": "m/s²",
    "accel_y": "m/s²",
    "accel_z": "m/s²",
    "vehicle_speed": "m/s",
    "wheel_speed_fl": "m/s",
    "wheel_speed_fr": "m/s",
    "wheel_speed_rl": "m/s",
    "wheel_speed_rr": "m/s",
    "accelerator_pedal": "1",
    "brake": "1",
    "gear": "1",
    "clutch_slipping": "1",         # the TCU's "clutch slipping" flag (1 slipping, 0 closed)
    "input_shaft_speed": "rad/s",   # input shaft of the launch clutch (= its slave speed)
    "output_shaft_speed": "rad/s",  # output shaft of the engaged gear
}

_G0 = 9.80665  # standard gravity [m/s²]

#: Unit strings as written in DBCs → (SI unit, factor, offset): si = factor * value + offset.
UNIT_CONVERSIONS: dict[str, tuple[str, float, float]] = {
    # angular speed
    "rad/s": ("rad/s", 1.0, 0.0),
    "rpm": ("rad/s", 2.0 * math.pi / 60.0, 0.0),
    "1/min": ("rad/s", 2.0 * math.pi / 60.0, 0.0),
    "min-1": ("rad/s", 2.0 * math.pi / 60.0, 0.0),
    "U/min": ("rad/s", 2.0 * math.pi / 60.0, 0.0),
    "deg/s": ("rad/s", math.pi / 180.0, 0.0),
    # torque
    "N·m": ("N·m", 1.0, 0.0),
    "Nm": ("N·m", 1.0, 0.0),
    "N.m": ("N·m", 1.0, 0.0),
    "N*m": ("N·m", 1.0, 0.0),
    # pressure
    "Pa": ("Pa", 1.0, 0.0),
    "kPa": ("Pa", 1e3, 0.0),
    "bar": ("Pa", 1e5, 0.0),
    "mbar": ("Pa", 1e2, 0.0),
    "MPa": ("Pa", 1e6, 0.0),
    # acceleration
    "m/s²": ("m/s²", 1.0, 0.0),
    "m/s^2": ("m/s²", 1.0, 0.0),
    "m/s2": ("m/s²", 1.0, 0.0),
    "g": ("m/s²", _G0, 0.0),
    "mg": ("m/s²", _G0 * 1e-3, 0.0),
    # speed
    "m/s": ("m/s", 1.0, 0.0),
    "km/h": ("m/s", 1.0 / 3.6, 0.0),
    "kph": ("m/s", 1.0 / 3.6, 0.0),
    "mph": ("m/s", 0.44704, 0.0),
    # fractions and counts
    "%": ("1", 0.01, 0.0),
    "1": ("1", 1.0, 0.0),
    "-": ("1", 1.0, 0.0),
    "": ("1", 1.0, 0.0),
    # others seen in rig DBCs
    "s": ("s", 1.0, 0.0),
    "ms": ("s", 1e-3, 0.0),
    "N": ("N", 1.0, 0.0),
    "kN": ("N", 1e3, 0.0),
    "W": ("W", 1.0, 0.0),
    "kW": ("W", 1e3, 0.0),
    "J": ("J", 1.0, 0.0),
    "kJ": ("J", 1e3, 0.0),
    "m": ("m", 1.0, 0.0),
    "mm": ("m", 1e-3, 0.0),
    "rad": ("rad", 1.0, 0.0),
    "deg": ("rad", math.pi / 180.0, 0.0),
    "°": ("rad", math.pi / 180.0, 0.0),
    "m/s³": ("m/s³", 1.0, 0.0),
    "m/s^3": ("m/s³", 1.0, 0.0),
    "degC": ("K", 1.0, 273.15),
    "°C": ("K", 1.0, 273.15),
    "K": ("K", 1.0, 0.0),
    "V": ("V", 1.0, 0.0),
    "A": ("A", 1.0, 0.0),
}


def si_conversion(unit: str | None, what: str = "") -> tuple[str, float, float]:
    """Return ``(si_unit, factor, offset)`` for a unit string, ``si = factor·x + offset``.

    Parameters
    ----------
    unit
        The unit as written in a DBC or a file (``"rpm"``, ``"km/h"``, ``"g"`` …).
    what
        The signal this unit belongs to, named in the error message.

    Raises
    ------
    InputError
        The unit is not known; the message names the signal and the unit.
    """
    key = (unit or "").strip()
    if key in UNIT_CONVERSIONS:
        return UNIT_CONVERSIONS[key]
    lowered = {k.lower(): v for k, v in UNIT_CONVERSIONS.items()}
    if key.lower() in lowered:
        return lowered[key.lower()]
    raise InputError(None, f"signal {what!r} has unknown unit {unit!r}; known units: "
                     + ", ".join(repr(u) for u in UNIT_CONVERSIONS if u))


def to_si(values: np.ndarray, unit: str | None, what: str = "") -> tuple[np.ndarray, str]:
    """Convert ``values`` in ``unit`` to SI; returns ``(si_values, si_unit)``."""
    si_unit, factor, offset = si_conversion(unit, what)
    if factor == 1.0 and offset == 0.0:
        return np.asarray(values, dtype=np.float64), si_unit
    return np.asarray(values, dtype=np.float64) * factor + offset, si_unit


@dataclass(frozen=True)
class ChannelMap:
    """Which recorded signal is which canonical quantity.

    Attributes
    ----------
    channels
        Quantity name (a key of :data:`QUANTITIES`) → signal name (``"Signal"`` or
        ``"Message.Signal"``).
    source
        The TOML file the map came from, if any.
    """

    channels: dict[str, str] = field(default_factory=dict)
    source: str | None = None

    def __post_init__(self) -> None:
        for quantity in self.channels:
            if quantity not in QUANTITIES:
                raise InputError(
                    self.source,
                    f"unknown quantity {quantity!r}; known: {', '.join(QUANTITIES)}",
                    f"key channels.{quantity}",
                )


def load_channel_map(path: str | PathLike[str]) -> ChannelMap:
    """Read a channel map from a TOML file with a ``[channels]`` table."""
    path = Path(path)
    data = read_toml(path, "channel map")
    table = data.get("channels")
    if not isinstance(table, dict):
        raise InputError(path, "missing [channels] table")
    for key, value in table.items():
        if not isinstance(value, str):
            raise InputError(path, "signal name must be a string", f"key channels.{key}")
    return ChannelMap(dict(table), source=str(path))
