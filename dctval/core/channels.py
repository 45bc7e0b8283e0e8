"""Canonical quantities, their SI units, the TOML channel map and unit conversion.

A channel map names which DBC signal is which physical quantity, as a signal name or as a
table that also fixes the signal::

    [channels]
    engine_speed = "ENG_Speed"            # signal name, or "Message.Signal"
    accel_x = { signal = "ESP_2.LongAccel", scale = -1.0 }       # reads negative forward
    wheel_speed_fl = { signal = "WheelSpeed_FL", unit = "km/h", channel = "CAN2" }

Everything inside dctval is SI; this module (with :mod:`dctval.core.units`, which reads the
unit strings through pint) is the one edge where the units written in a DBC (``rpm``,
``m/s/s``, ``g``, ``%`` …) are converted. It also names CAN channels as the log's own tool
does (:func:`bus_label`, :func:`parse_bus`).
"""

from __future__ import annotations

import re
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


def si_conversion(unit: str | None, what: str = "", quantity: str | None = None
                  ) -> tuple[str, float, float]:
    """Return ``(si_unit, factor, offset)`` for a unit string, ``si = factor·x + offset``.

    Parameters
    ----------
    unit
        The unit as written in a DBC or a file (``"rpm"``, ``"m/s/s"``, ``"C"``, ``"flag"`` …;
        see :mod:`dctval.core.units`). Text that is no unit gives ``(unit, 1.0, 0.0)``: the
        values stay raw.
    what
        The signal this unit belongs to, named in the error message.
    quantity
        The canonical quantity the signal is mapped to: its SI unit must come out.

    Raises
    ------
    InputError
        Only with ``quantity``: the unit does not give the quantity's dimension.
    """
    from dctval.core.units import conversion_for

    conv = conversion_for(unit, quantity, expected=QUANTITIES.get(quantity or ""), what=what)
    return conv.si_unit, conv.factor, conv.offset


def to_si(values: np.ndarray, unit: str | None, what: str = "",
          quantity: str | None = None) -> tuple[np.ndarray, str]:
    """Convert ``values`` in ``unit`` to SI; returns ``(si_values [float64], si_unit)``.

    Text that is no unit keeps the values and returns the text as the unit.
    """
    si_unit, factor, offset = si_conversion(unit, what, quantity)
    if factor == 1.0 and offset == 0.0:
        return np.asarray(values, dtype=np.float64), si_unit
    return np.asarray(values, dtype=np.float64) * factor + offset, si_unit


# -- channel naming --------------------------------------------------------------------------
#: Log format → (prefix of its channel names, number of its first channel minus dctval's).
#: dctval numbers channels as python-can reads them; Vector's BLF and ASC store CAN1 as 0.
BUS_NAMING: dict[str, tuple[str, int]] = {
    "blf": ("CAN", 1),
    "asc": ("CAN", 1),
    "mf4": ("CAN", 0),        # the MDF bus channel as stored (Vector writes CAN1 as 1)
    "candump": ("can", 0),
    "gvret": ("bus ", 0),
}

_BUS_TEXT = re.compile(r"^\s*(?:can|bus|ch|chn|channel)?\s*[ _#:-]?\s*(\d+)\s*$", re.IGNORECASE)


def bus_label(channel: int | None, fmt: str | None = None) -> str:
    """A channel as the log's own tool names it: ``CAN1`` (Vector), ``can0``, ``bus 0``.

    Parameters
    ----------
    channel
        dctval's channel number (``FrameTable.channel``); ``None`` or -1: no channel.
    fmt
        The log format (``ReadReport.format``).
    """
    if channel is None or channel < 0:
        return "(no channel)"
    prefix, first = BUS_NAMING.get(fmt or "", ("", 0))
    return f"{prefix}{channel + first}" if prefix else str(channel)


def parse_bus(text: str | int, fmt: str | None = None, *, what: str = "channel",
              path: str | None = None, position: str | None = None) -> int:
    """dctval's channel number of a channel named as a user writes it.

    ``CAN1``, ``can0``, ``bus 1``, ``ch 2`` and a bare ``1`` are all read in the log's own
    numbering (:data:`BUS_NAMING`): for a Vector log (BLF, ASC), which counts from 1, ``1`` and
    ``CAN1`` are its first channel; for candump ``0`` and ``can0``; for SavvyCAN ``bus 0``.

    Raises
    ------
    InputError
        Not a channel name, or a number below the log's first channel.
    """
    match = _BUS_TEXT.match(str(text))
    if match is None or isinstance(text, bool):
        raise InputError(path, f"{what} {text!r} is not a channel name (write e.g. CAN1, "
                         "can0, bus 0 or a number)", position)
    prefix, first = BUS_NAMING.get(fmt or "", ("", 0))
    number = int(match.group(1)) - first
    if number < 0:
        raise InputError(path, f"{what} {text!r}: this {fmt} log counts its channels from "
                         f"{prefix}{first}", position)
    return number


# -- the channel map -------------------------------------------------------------------------
@dataclass(frozen=True)
class ChannelEntry:
    """How one canonical quantity is made from a recorded signal.

    The quantity is ``to_si(scale·x + offset, unit)``: ``scale`` and ``offset`` act on the
    signal's value ``x`` in its own unit (the DBC's, or ``unit`` when given), before the unit
    conversion to SI.

    Attributes
    ----------
    signal
        ``"Signal"`` or ``"Message.Signal"``.
    scale
        Multiplier [1]; ``-1.0`` flips a sign convention.
    offset
        Added after ``scale`` [the signal's unit].
    unit
        Replaces the DBC's unit string (a DBC that writes ``x`` where it means ``m/s^2``).
    channel
        Take the signal from this CAN channel, named as the log names it (``CAN2``, ``can1``,
        ``bus 0``, ``1``; see :func:`parse_bus`).
    line
        Line of the entry in the map file, for messages.
    """

    signal: str
    scale: float = 1.0
    offset: float = 0.0
    unit: str | None = None
    channel: str | None = None
    line: int | None = None

    @property
    def is_plain(self) -> bool:
        """True when the entry only names a signal (the string form)."""
        return (self.scale == 1.0 and self.offset == 0.0 and self.unit is None
                and self.channel is None)


@dataclass(frozen=True)
class ChannelMap:
    """Which recorded signal is which canonical quantity.

    Attributes
    ----------
    channels
        Quantity name (a key of :data:`QUANTITIES`) → signal name (``"Signal"`` or
        ``"Message.Signal"``). May be given with :class:`ChannelEntry` values (or their
        fields as dicts); it then holds their signal names.
    source
        The TOML file the map came from, if any.
    entries
        Quantity name → :class:`ChannelEntry` (scale, offset, unit, channel).
    """

    channels: dict[str, str] = field(default_factory=dict)
    source: str | None = None
    entries: dict[str, ChannelEntry] = field(default_factory=dict, init=False, compare=False)

    def __post_init__(self) -> None:
        entries: dict[str, ChannelEntry] = {}
        for quantity, value in self.channels.items():
            if quantity not in QUANTITIES:
                raise InputError(
                    self.source,
                    f"unknown quantity {quantity!r}; known: {', '.join(QUANTITIES)}",
                    f"key channels.{quantity}",
                )
            if isinstance(value, ChannelEntry):
                entries[quantity] = value
            elif isinstance(value, dict):
                entries[quantity] = ChannelEntry(**value)
            else:
                entries[quantity] = ChannelEntry(str(value))
        object.__setattr__(self, "entries", entries)
        object.__setattr__(self, "channels", {q: e.signal for q, e in entries.items()})

    def where(self, quantity: str) -> tuple[str | None, str]:
        """``(file, position)`` of a quantity's entry for messages: ``line 7, key …``."""
        entry = self.entries.get(quantity)
        key = f"key channels.{quantity}"
        if entry is not None and entry.line is not None:
            return self.source, f"line {entry.line}, {key}"
        return self.source, key


#: Keys of a channel map's table form.
ENTRY_KEYS = {"signal": str, "scale": (int, float), "offset": (int, float), "unit": str,
              "channel": (str, int)}


def _key_lines(text: str, table: str) -> dict[str, int]:
    """Line number (1-based) of each ``key = …`` directly inside ``[table]`` of TOML text."""
    lines: dict[str, int] = {}
    current = None
    key = re.compile(r'^\s*("?)([A-Za-z0-9_-]+)\1\s*=')
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if stripped.startswith("["):
            current = stripped.split("#")[0].strip().strip("[] \t")
            if current.startswith(table + "."):
                lines.setdefault(current[len(table) + 1:].strip('"'), number)
            continue
        match = key.match(line)
        if match and current == table:
            lines.setdefault(match.group(2), number)
    return lines


def load_channel_map(path: str | PathLike[str]) -> ChannelMap:
    """Read a channel map from a TOML file with a ``[channels]`` table.

    Each entry is a signal name, or a table (TOML inline or ``[channels.QUANTITY]``)::

        [channels]
        engine_speed = "EMS_1.EngineSpeed"
        accel_x = { signal = "ESP_2.LongAccel", scale = -1.0 }   # reads negative forward
        wheel_speed_fl = { signal = "WheelSpeed_FL", unit = "rpm", channel = "CAN2" }

    Raises
    ------
    InputError
        Naming the file, the line and the key: an unknown quantity or key, a value of the
        wrong type, a missing ``signal``.
    """
    path = Path(path)
    data = read_toml(path, "channel map")
    table = data.get("channels")
    if not isinstance(table, dict):
        raise InputError(path, "missing [channels] table")
    lines = _key_lines(path.read_text(encoding="utf-8"), "channels")
    entries: dict[str, ChannelEntry] = {}
    for quantity, value in table.items():
        line = lines.get(quantity)
        where = (f"line {line}, " if line else "") + f"key channels.{quantity}"
        if quantity not in QUANTITIES:
            raise InputError(path, f"unknown quantity {quantity!r}; known: "
                             + ", ".join(QUANTITIES), where)
        if isinstance(value, str):
            entries[quantity] = ChannelEntry(value, line=line)
            continue
        if not isinstance(value, dict):
            raise InputError(path, "must be a signal name or a table { signal = \"…\", "
                             "scale = …, offset = …, unit = \"…\", channel = \"…\" }", where)
        for key, item in value.items():
            kinds = ENTRY_KEYS.get(key)
            if kinds is None:
                raise InputError(path, f"unknown key {key!r}; known: "
                                 + ", ".join(ENTRY_KEYS), f"{where}.{key}")
            if isinstance(item, bool) or not isinstance(item, kinds):
                kind = "a string" if kinds is str else (
                    "a number" if kinds == (int, float) else "a name or a number")
                raise InputError(path, f"{key} must be {kind}, not {item!r}", f"{where}.{key}")
        if "signal" not in value:
            raise InputError(path, "the table needs signal = \"Message.Signal\"", where)
        scale = float(value.get("scale", 1.0))
        if scale == 0.0 or scale != scale:
            raise InputError(path, "scale must be a non-zero number", f"{where}.scale")
        channel = value.get("channel")
        if channel is not None:
            parse_bus(channel, None, what="channel", path=str(path), position=f"{where}.channel")
        entries[quantity] = ChannelEntry(
            value["signal"], scale, float(value.get("offset", 0.0)), value.get("unit"),
            None if channel is None else str(channel), line)
    return ChannelMap(entries, source=str(path))


def quantity_values(values: np.ndarray, unit: str | None, quantity: str,
                    entry: ChannelEntry | None = None, *, what: str = "",
                    where: tuple[str | None, str | None] = (None, None)
                    ) -> tuple[np.ndarray, str]:
    """A mapped signal's values as the canonical ``quantity`` in SI.

    Parameters
    ----------
    values
        The signal's values in ``unit``.
    unit
        The signal's unit string (the DBC's); the entry's ``unit`` replaces it.
    quantity
        A key of :data:`QUANTITIES`.
    entry
        The map's entry: its ``scale`` and ``offset`` act before the unit conversion.
    what
        The signal's name, for messages.
    where
        ``(file, position)`` of the map entry, for messages.

    Returns
    -------
    (values [float64, SI], si_unit)

    Raises
    ------
    InputError
        The unit cannot give the quantity's dimension (names file, line, key, signal, unit
        and the dimension needed).
    """
    from dctval.core.units import conversion_for

    if entry is not None and entry.unit is not None:
        unit = entry.unit
    conv = conversion_for(unit, quantity, expected=QUANTITIES[quantity], what=what,
                          where=where)
    x = np.asarray(values, dtype=np.float64)
    if entry is not None and not (entry.scale == 1.0 and entry.offset == 0.0):
        x = x * entry.scale + entry.offset
    if conv.factor == 1.0 and conv.offset == 0.0:
        return x, conv.si_unit
    return x * conv.factor + conv.offset, conv.si_unit
