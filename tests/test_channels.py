"""Unit conversion to SI and the TOML channel map."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from dctval.core.channels import (
    QUANTITIES,
    ChannelMap,
    bus_label,
    load_channel_map,
    parse_bus,
    si_conversion,
    to_si,
)
from dctval.core.errors import InputError
from dctval.core.recording import Recording, Signal, SignalSource

G0 = 9.80665  # standard gravity [m/s²] (CGPM 1901)
RPM = 2 * math.pi / 60  # [rad/s per rpm]


@pytest.mark.parametrize(
    ("unit", "value", "si_unit", "expected"),
    [
        ("rpm", 60.0, "rad/s", 2 * math.pi),
        ("RPM", 60.0, "rad/s", 2 * math.pi),
        ("1/min", 60.0, "rad/s", 2 * math.pi),      # a revolution, not 1/60 Hz
        ("U/min", 60.0, "rad/s", 2 * math.pi),
        ("min-1", 30.0, "rad/s", math.pi),
        ("km/h", 36.0, "m/s", 10.0),
        ("kph", 36.0, "m/s", 10.0),
        ("KM/H", 3.6, "m/s", 1.0),
        ("mph", 10.0, "m/s", 4.4704),               # 1 mile = 1609.344 m exactly
        ("m/s/s", 2.5, "m/s²", 2.5),
        ("m/s^2", 2.5, "m/s²", 2.5),
        ("m/s²", 2.5, "m/s²", 2.5),
        ("g", 1.0, "m/s²", G0),
        ("%", 50.0, "1", 0.5),
        ("Nm", 12.5, "N·m", 12.5),                  # pint alone: "number metre"
        ("N.m", 12.5, "N·m", 12.5),
        ("N*m", 12.5, "N·m", 12.5),
        ("bar", 2.0, "Pa", 2e5),
        ("kpa", 101.325, "Pa", 101325.0),
        ("kPa", 101.325, "Pa", 101325.0),
        ("C", 25.0, "K", 298.15),                   # pint alone: coulomb
        ("degC", 0.0, "K", 273.15),
        ("°C", -40.0, "K", 233.15),
        ("°F", 32.0, "K", 273.15),
        ("deg", 180.0, "rad", math.pi),
        ("deg/s", 90.0, "rad/s", math.pi / 2),
        ("ms", 20.0, "s", 0.02),
        ("kW", 1.5, "W", 1500.0),
        ("kJ", 2.0, "J", 2000.0),
        ("g/s", 5.0, "kg/s", 0.005),                # in a compound unit g is the gram
        ("V", 13.8, "V", 13.8),
        ("", 3.0, "1", 3.0),
    ],
)
def test_to_si(unit: str, value: float, si_unit: str, expected: float) -> None:
    values, unit_out = to_si(np.array([value]), unit)
    assert unit_out == si_unit
    assert values[0] == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("text", [
    "-", "x", "flag", "gear", "M/D", "ON/OFF", "1-TCL,3-ASC,4-Requested,5-Hold and L/U",
    "8 - parking,7 - rear,6 - N,5 - D", "furlongs", "Zustand",
])
def test_text_that_is_no_unit_keeps_raw_values(text: str) -> None:
    from dctval.core.units import parse_unit

    assert not parse_unit(text).is_unit
    raw = np.array([1.0, 5.0, 8.0])
    values, unit = to_si(raw, text, "ABS_208.ASC_GearHoldRequest")
    assert unit == text
    np.testing.assert_array_equal(values, raw)


def test_factors_equal_the_defining_constants_exactly() -> None:
    """pint's factors are the same floats as the constants written out (samples unchanged)."""
    assert si_conversion("rpm") == ("rad/s", RPM, 0.0)
    assert si_conversion("km/h") == ("m/s", 1 / 3.6, 0.0)
    assert si_conversion("g") == ("m/s²", G0, 0.0)
    assert si_conversion("%") == ("1", 0.01, 0.0)
    assert si_conversion("bar") == ("Pa", 1e5, 0.0)
    assert si_conversion("degC") == ("K", 1.0, 273.15)


def test_mg_is_milli_g_only_for_an_acceleration_quantity() -> None:
    assert si_conversion("mg") == ("kg", 1e-6, 0.0)
    unit, factor, _ = si_conversion("mg", "IMU.AccX", quantity="accel_x")
    assert unit == "m/s²" and factor == pytest.approx(G0 / 1000, rel=1e-15)


def test_every_quantity_unit_is_si_and_known() -> None:
    for quantity, unit in QUANTITIES.items():
        si_unit, factor, offset = si_conversion(unit, quantity, quantity=quantity)
        assert (si_unit, factor, offset) == (unit, 1.0, 0.0)


def test_mapped_quantity_with_wrong_dimension_names_map_line_signal_unit(tmp_path) -> None:
    path = tmp_path / "car.map.toml"
    path.write_text('[channels]\nengine_speed = "EMS.EngSpd"\n'
                    'vehicle_speed = { signal = "ESP.VehSpd" }\n', encoding="utf-8")
    cmap = load_channel_map(path)
    t = np.arange(3.0)
    rec = Recording([Signal("EMS.EngSpd", t, t, "rpm"), Signal("ESP.VehSpd", t, t, "kpa")],
                    channel_map=cmap)
    with pytest.raises(InputError) as exc:
        rec.quantity("vehicle_speed")
    message = str(exc.value)
    assert message.startswith(f"{path}:line 3, key channels.vehicle_speed: ")
    assert "'ESP.VehSpd'" in message and "'kpa'" in message and "needs m/s (a speed)" in message
    # a flag where a speed is needed: an error, but only for the mapped quantity
    rec2 = Recording([Signal("ESP.VehSpd", t, t, "flag")], channel_map=cmap)
    with pytest.raises(InputError, match="'flag', which is no physical unit"):
        rec2.quantity("vehicle_speed")
    assert rec2["ESP.VehSpd"].to_si().unit == "flag"   # unmapped use never fails


def test_dimensionless_quantity_accepts_a_code_unit() -> None:
    t = np.arange(3.0)
    rec = Recording([Signal("TCU.Gear", t, np.array([0, 1, 2]), "gear")],
                    channel_map=ChannelMap({"gear": "TCU.Gear"}))
    q = rec.quantity("gear")
    assert q.unit == "1"
    np.testing.assert_array_equal(q.values, [0.0, 1.0, 2.0])


def test_pint_is_not_imported_by_help_or_by_channels() -> None:
    code = ("import sys; import dctval.core.channels; from dctval.cli import build_parser; "
            "build_parser(); print('pint' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def test_channel_map_loading_and_errors(tmp_path) -> None:
    good = tmp_path / "map.toml"
    good.write_text('[channels]\nengine_speed = "ENG_Speed"\n', encoding="utf-8")
    assert load_channel_map(good).channels == {"engine_speed": "ENG_Speed"}

    bad_key = tmp_path / "bad.toml"
    bad_key.write_text('[channels]\nengine_sped = "X"\n', encoding="utf-8")
    with pytest.raises(InputError, match="bad.toml.*channels.engine_sped.*unknown quantity"):
        load_channel_map(bad_key)

    no_table = tmp_path / "none.toml"
    no_table.write_text('engine_speed = "X"\n', encoding="utf-8")
    with pytest.raises(InputError, match=r"missing \[channels\]"):
        load_channel_map(no_table)

    syntax = tmp_path / "syntax.toml"
    syntax.write_text("[channels\n", encoding="utf-8")
    with pytest.raises(InputError, match="TOML syntax error"):
        load_channel_map(syntax)

    with pytest.raises(InputError, match="not found"):
        load_channel_map(tmp_path / "missing.toml")

    with pytest.raises(InputError, match="unknown quantity"):
        ChannelMap({"warp_speed": "X"})


def test_toml_syntax_error_names_line_and_column(tmp_path) -> None:
    from dctval.core.tomlfile import read_toml

    path = tmp_path / "x.toml"
    path.write_text('a = 1\nb = "unterminated\n', encoding="utf-8")
    with pytest.raises(InputError) as exc:
        read_toml(path, "test")
    assert exc.value.position == "line 2, column 18"
    assert str(exc.value) == f"{path}:line 2, column 18: TOML syntax error: Illegal character '\\n'"


def _sig(name: str, values, unit: str, channel: int | None = None) -> Signal:
    t = np.arange(len(values), dtype=float) * 0.02
    msg, sig = name.split("@")[0].split(".")
    return Signal(name, t, np.asarray(values, float), unit, source=SignalSource(msg, sig, channel))


def test_map_table_form_scale_offset_unit_channel(tmp_path) -> None:
    path = tmp_path / "car.map.toml"
    path.write_text(
        "[channels]\n"
        'engine_speed = "EMS_1.EngineSpeed"\n'
        'accel_x = { signal = "ESP_2.LongAccel", scale = -1.0 }   # negative forward\n'
        'vehicle_speed = { signal = "ESP_2.VehSpeed", unit = "kph" }\n'
        'clutch1_pressure = { signal = "TCU_3.K1Press", offset = -1.0, unit = "bar" }\n'
        "\n[channels.wheel_speed_fl]\n"
        'signal = "ABS_1.WhlSpd_FL"\nchannel = "CAN2"\n', encoding="utf-8")
    cmap = load_channel_map(path)
    assert cmap.channels["accel_x"] == "ESP_2.LongAccel"
    assert cmap.entries["accel_x"].scale == -1.0 and cmap.entries["accel_x"].line == 3
    assert cmap.entries["wheel_speed_fl"].channel == "CAN2"
    rec = Recording([
        _sig("EMS_1.EngineSpeed", [600.0, 900.0], "RPM", 0),
        _sig("ESP_2.LongAccel", [-1.5, 0.2], "m/s/s", 0),
        _sig("ESP_2.VehSpeed", [36.0, 72.0], "x", 0),           # the DBC's unit is wrong
        _sig("TCU_3.K1Press", [1.0, 3.0], "", 0),                 # absolute bar, no unit
        _sig("ABS_1.WhlSpd_FL", [1.0, 1.0], "km/h", 0),
        _sig("ABS_1.WhlSpd_FL@1", [18.0, 36.0], "km/h", 1),
    ])
    rec.channel_map = cmap
    rec.metadata.extra["format"] = "blf"                          # Vector: CAN2 is channel 1
    np.testing.assert_allclose(rec.quantity("engine_speed").values, [20 * math.pi, 30 * math.pi])
    np.testing.assert_array_equal(rec.quantity("accel_x").values, [1.5, -0.2])
    assert rec.quantity("accel_x").unit == "m/s²"
    np.testing.assert_allclose(rec.quantity("vehicle_speed").values, [10.0, 20.0])
    np.testing.assert_allclose(rec.quantity("clutch1_pressure").values, [0.0, 2e5])
    assert rec.quantity_source("wheel_speed_fl") == "ABS_1.WhlSpd_FL@1"
    np.testing.assert_allclose(rec.quantity("wheel_speed_fl").values, [5.0, 10.0])
    rec.metadata.extra["format"] = "candump"                      # can2 would be channel 2
    assert rec.quantity_source("wheel_speed_fl") is None
    assert not rec.has_quantity("wheel_speed_fl")


@pytest.mark.parametrize(("body", "line", "problem"), [
    ('engine_speed = { signal = "A", scael = 2 }', 2, "key channels.engine_speed.scael: "
     "unknown key 'scael'"),
    ('engine_speed = { signal = "A", scale = "-1" }', 2, "scale must be a number"),
    ('engine_speed = { signal = "A", scale = 0 }', 2, "scale must be a non-zero number"),
    ('engine_speed = { unit = "rpm" }', 2, "needs signal"),
    ('engine_speed = 3', 2, "must be a signal name or a table"),
    ('engine_speed = { signal = "A", channel = "CANX" }', 2, "not a channel name"),
    ('engine_speed = { signal = "A", unit = 5 }', 2, "unit must be a string"),
    ('# a comment\nwarp_speed = { signal = "A" }', 3, "unknown quantity 'warp_speed'"),
])
def test_map_errors_name_file_line_and_key(tmp_path, body: str, line: int, problem: str) -> None:
    path = tmp_path / "bad.map.toml"
    path.write_text(f"[channels]\n{body}\n", encoding="utf-8")
    with pytest.raises(InputError) as exc:
        load_channel_map(path)
    assert str(exc.value).startswith(f"{path}:line {line}, key channels.")
    assert problem in str(exc.value)


@pytest.mark.parametrize(("text", "fmt", "number"), [
    ("CAN1", "blf", 0), ("1", "blf", 0), ("can2", "asc", 1), (2, "asc", 1),
    ("can0", "candump", 0), ("0", "candump", 0), ("can1", "candump", 1),
    ("bus 0", "gvret", 0), ("1", "gvret", 1), ("Bus1", "gvret", 1),
    ("ch 3", None, 3), ("CAN1", "mf4", 1),
])
def test_channel_names_in_the_logs_own_numbering(text, fmt, number) -> None:
    assert parse_bus(text, fmt) == number
    assert parse_bus(bus_label(number, fmt), fmt) == number


def test_channel_name_errors() -> None:
    with pytest.raises(InputError, match="counts its channels from CAN1"):
        parse_bus("0", "blf")
    with pytest.raises(InputError, match="not a channel name"):
        parse_bus("left", "blf")
    assert bus_label(0, "blf") == "CAN1" and bus_label(0, "candump") == "can0"
    assert bus_label(2, "gvret") == "bus 2" and bus_label(-1, "blf") == "(no channel)"


def test_the_readme_map_example_loads(tmp_path) -> None:
    import re
    from pathlib import Path

    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text(encoding="utf-8")
    block = re.search(r"```toml\n(# car\.map\.toml.*?)```", readme, re.S).group(1)
    path = tmp_path / "car.map.toml"
    path.write_text(block, encoding="utf-8")
    cmap = load_channel_map(path)
    assert cmap.entries["accel_x"].scale == -1.0
    assert cmap.entries["clutch1_pressure"].unit == "bar"
    assert cmap.entries["gear"].channel == "CAN2" and cmap.entries["gear"].line == 7
