"""load_dbc: errors with file and line, merging, and the design of the bundled rig DBC/map."""

from __future__ import annotations

from pathlib import Path

import pytest

from dctval.core.channels import QUANTITIES, load_channel_map, si_conversion
from dctval.core.errors import InputError
from dctval.io.dbc import file_sha256, load_dbc, scan_dbc

REPO = Path(__file__).resolve().parents[2]
RIG_DBC = REPO / "dbc" / "dctval_rig.dbc"
RIG_MAP = REPO / "dbc" / "dctval_rig.map.toml"

SMALL = """VERSION ""
NS_ :
BS_:
BU_: A
BO_ 100 Small: 2 A
 SG_ Speed : 0|16@1+ (0.25,0) [0|16383.75] "rpm" A
"""


def test_syntax_error_names_file_and_line(tmp_path):
    bad = tmp_path / "bad.dbc"
    lines = SMALL.splitlines()
    lines[5] = ' SG_ Speed : 0|16@1+ (0.25,0 [0|16383.75] "rpm" A'  # missing ')' on line 6
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError) as info:
        load_dbc(bad)
    err = info.value
    assert err.path == str(bad)
    assert err.position is not None and err.position.startswith("line 6, column ")
    assert "syntax error" in err.problem
    assert "\n" not in str(err)


def test_missing_and_wrong_suffix(tmp_path):
    with pytest.raises(InputError, match="not found"):
        load_dbc(tmp_path / "nope.dbc")
    other = tmp_path / "rig.txt"
    other.write_text(SMALL)
    with pytest.raises(InputError, match="supported: .dbc"):
        load_dbc(other)


def test_merge_two_dbcs_and_conflicts(tmp_path):
    vehicle = tmp_path / "vehicle.dbc"
    vehicle.write_text(SMALL)
    db = load_dbc([RIG_DBC, vehicle])
    names = {m.name for m in db.messages}
    assert "Small" in names and "ENG_1" in names
    assert [p for p, _ in db.dctval_sources] == [str(RIG_DBC), str(vehicle)]
    assert db.dctval_sources[1][1] == file_sha256(vehicle)
    # the same file twice merges silently (identical messages)
    assert len(load_dbc([vehicle, vehicle]).messages) == 1
    clash = tmp_path / "clash.dbc"
    clash.write_text(SMALL.replace("BO_ 100 Small", "BO_ 288 Other"))  # 288 = ENG_1
    with pytest.raises(InputError) as info:
        load_dbc([RIG_DBC, clash])
    assert str(clash) in str(info.value) and "0x120" in str(info.value)


def test_strict_mode_rejects_overlap(tmp_path):
    overlap = tmp_path / "overlap.dbc"
    overlap.write_text(SMALL + ' SG_ Other : 8|8@1+ (1,0) [0|0] "" A\n')
    assert len(load_dbc(overlap).messages[0].signals) == 2
    with pytest.raises(InputError):
        load_dbc(overlap, strict=True)


@pytest.fixture(scope="module")
def rig():
    return load_dbc(RIG_DBC, strict=True)


def test_rig_dbc_cycle_times_and_kinds(rig):
    cycle = {m.name: m.cycle_time for m in rig.messages}
    assert cycle["ACC_Body"] == 1
    assert cycle["ENG_1"] == cycle["TCU_1"] == cycle["TCU_2"] == 10
    assert cycle["ESP_1"] == cycle["ESP_2"] == 20
    assert all(m.cycle_time for m in rig.messages)
    orders = {s.byte_order for m in rig.messages for s in m.signals}
    assert orders == {"little_endian", "big_endian"}
    assert any(m.is_extended_frame for m in rig.messages)
    assert any(m.is_fd and m.length > 8 for m in rig.messages)
    assert any(m.is_multiplexed() for m in rig.messages)
    assert any(s.is_float for m in rig.messages for s in m.signals)
    for m in rig.messages:
        assert m.comment, m.name
        for s in m.signals:
            assert s.minimum is not None and s.maximum is not None, s.name
            assert s.minimum < s.maximum, s.name


def test_rig_dbc_resolutions(rig):
    sig = {s.name: s for m in rig.messages for s in m.signals}
    assert (sig["ENG_Speed"].scale, sig["ENG_Speed"].length) == (0.25, 16)
    assert not sig["ENG_Speed"].is_signed
    assert (sig["ENG_TorqueActual"].scale, sig["ENG_TorqueActual"].is_signed) == (0.5, True)
    assert sig["ENG_AccelPedal"].scale == 0.4
    assert sig["ACC_X"].scale == 0.0005 and sig["ACC_X"].unit == "g" and sig["ACC_X"].is_signed
    assert sig["ESP_WheelSpeed_FL"].scale == 0.01 and sig["ESP_WheelSpeed_FL"].unit == "km/h"
    assert sig["TCU_GearActual"].choices[1] == "first"
    # a ±16 g range at 0.5 mg/bit: the signal's declared range fits its signed 16-bit raw range
    acc = sig["ACC_X"]
    assert acc.length == 16
    assert -(2**15) * acc.scale <= acc.minimum and acc.maximum <= (2**15 - 1) * acc.scale
    assert acc.maximum >= 15.9


def test_rig_map_covers_every_quantity_with_convertible_units(rig):
    channel_map = load_channel_map(RIG_MAP)
    # production-car quantities the rig's TCU does not send (its clutch speeds stand in)
    production_only = {"clutch_slipping", "input_shaft_speed", "output_shaft_speed"}
    assert set(channel_map.channels) == set(QUANTITIES) - production_only
    signals = {f"{m.name}.{s.name}": s for m in rig.messages for s in m.signals}
    for quantity, name in channel_map.channels.items():
        assert name in signals, name
        si_unit = si_conversion(signals[name].unit or "", name)[0]
        assert si_unit == QUANTITIES[quantity], (quantity, name)
    # the model's engine_speed is the clutch master (input) speed, not the crankshaft speed
    assert channel_map.channels["engine_speed"] == "TCU_1.TCU_InputSpeed"
    assert "ENG_1.ENG_Speed" in RIG_MAP.read_text()


# --- issue 11 item 11: damage cantools lets through ------------------------------------

def test_a_signal_name_twice_in_one_message_names_the_line(tmp_path):
    dup = tmp_path / "dup.dbc"
    dup.write_text(SMALL + ' SG_ Speed : 16|8@1+ (1,0) [0|255] "" A\n')
    with pytest.raises(InputError) as info:
        load_dbc(dup)
    assert info.value.position == "line 7"
    assert "signal Speed defined twice in message Small (first on line 6)" in info.value.problem


@pytest.mark.parametrize("cut", [' SG_ Torque : 16|8@1+ (1,', ' SG_ Torque : 16|8@1+ (1,0) [0',
                                 ' SG_ Torque : 16|8@1+ (1,0) [0|255] "N', "BO_ 101 Se"])
def test_a_dbc_cut_off_inside_a_message_names_the_line(tmp_path, cut):
    path = tmp_path / "cut.dbc"
    path.write_text(SMALL + cut)  # no line break: the file ends inside the line
    with pytest.raises(InputError) as info:  # cantools' syntax error, or the scan's
        load_dbc(path)
    assert info.value.position.startswith("line 7")


def test_a_signal_beyond_its_message_is_a_data_warning(tmp_path):
    import can

    from dctval.io.data_warnings import data_warnings
    from dctval.io.decode import decode
    from dctval.io.readers import read_frames

    path = tmp_path / "beyond.dbc"
    path.write_text(SMALL + ' SG_ Gear : 12|8@1+ (1,0) [0|255] "" A\n')  # bits 12..19 of 2 B
    assert scan_dbc(path)[1] == [f"{path}:line 7: signal Gear of message Small needs 3 bytes, "
                                 "the message has 2: its bits past the message are missing"]
    motorola = tmp_path / "motorola.dbc"  # big endian, MSB bit 7 of byte 1, 8 bits: fits
    motorola.write_text(SMALL + ' SG_ Gear : 15|8@0+ (1,0) [0|255] "" A\n')
    assert scan_dbc(motorola)[1] == []
    motorola.write_text(SMALL + ' SG_ Gear : 11|8@0+ (1,0) [0|255] "" A\n')  # into byte 2
    assert len(scan_dbc(motorola)[1]) == 1
    log = tmp_path / "x.log"
    with can.Logger(log) as writer:
        for k in range(5):
            writer.on_message_received(can.Message(timestamp=1.7e9 + k, arbitration_id=100,
                                                   is_extended_id=False, data=b"\x10\x20"))
    rec = decode(read_frames(log), load_dbc(path))
    assert any("signal Gear of message Small needs 3 bytes" in w for w in data_warnings(rec))
    clean = tmp_path / "clean.dbc"
    clean.write_text(SMALL)
    assert data_warnings(decode(read_frames(log), load_dbc(clean))) == []
