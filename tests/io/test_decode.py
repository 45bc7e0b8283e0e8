"""Deterministic tests of dctval.io.decode: the rig DBC, counts, short frames, ranges, mux."""

from __future__ import annotations

import math
from pathlib import Path

import can
import cantools
import numpy as np
import pytest

from dctval.core.channels import load_channel_map
from dctval.core.errors import InputError
from dctval.io.dbc import load_dbc
from dctval.io.decode import decode
from dctval.io.frames import FrameTable, ReadReport

REPO = Path(__file__).resolve().parents[2]
RIG_DBC = REPO / "dbc" / "dctval_rig.dbc"
RIG_MAP = REPO / "dbc" / "dctval_rig.map.toml"


def _m(**kwargs) -> can.Message:
    """A python-can Message with an 11-bit id unless told otherwise (python-can's default is
    29-bit)."""
    kwargs.setdefault("is_extended_id", False)
    return can.Message(**kwargs)


def frames_from_messages(messages: list[can.Message], path: str = "",
                         fmt: str = "test") -> FrameTable:
    """A FrameTable holding python-can Messages (test helper, no reader involved)."""
    table = FrameTable.empty(len(messages), ReadReport(path=path, format=fmt))
    for i, m in enumerate(messages):
        table.timestamp[i] = m.timestamp
        table.channel[i] = -1 if m.channel is None else int(m.channel)
        table.arbitration_id[i] = m.arbitration_id
        table.is_extended[i] = m.is_extended_id
        table.is_fd[i] = m.is_fd
        table.is_remote[i] = m.is_remote_frame
        table.is_error[i] = m.is_error_frame
        n = len(m.data)
        table.dlc[i] = n
        table.data[i, :n] = np.frombuffer(bytes(m.data), np.uint8)
    return table


@pytest.fixture(scope="module")
def rig():
    return load_dbc(RIG_DBC)


def _random_rig_frames(rig, n: int, seed: int) -> list[can.Message]:
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        m = rig.messages[int(rng.integers(len(rig.messages)))]
        data = bytearray(rng.integers(0, 256, m.length, dtype=np.uint8).tobytes())
        if m.name == "TCU_Diag":
            data[0] %= 3
        out.append(_m(timestamp=1.7e9 + i * 1e-3, arbitration_id=m.frame_id,
                               is_extended_id=m.is_extended_frame, is_fd=m.is_fd, data=data,
                               channel=0))
    return out


def _same(reference, value) -> bool:
    if isinstance(reference, float) and math.isnan(reference):
        return math.isnan(value)
    return reference == value


def test_rig_dbc_random_payloads_equal_cantools(rig):
    msgs = _random_rig_frames(rig, 3000, seed=7)
    rec = decode(frames_from_messages(msgs), rig)
    index = {name: {t: i for i, t in enumerate(rec[name].t)} for name in rec.names}
    checked = 0
    for msg in msgs:
        dbc_msg = rig.get_message_by_frame_id(msg.arbitration_id)
        expected = dbc_msg.decode(bytes(msg.data), decode_choices=False)
        for sname, ref in expected.items():
            sig = rec[f"{dbc_msg.name}.{sname}"]
            got = sig.values[index[sig.name][msg.timestamp]]
            assert _same(ref, got), (sig.name, ref, got)
            checked += 1
    assert checked > 15000
    assert rec.metadata.counts["frames_decoded"] == 3000
    assert rec.metadata.counts["unknown_mux"] == 0


def test_known_values_motorola_and_intel(rig):
    """Hand-packed frames with analytic answers."""
    eng = _m(timestamp=1.0, arbitration_id=0x120,
                      # ENG_Speed 0x1F40 = 8000 → 2000 rpm; torque 0xFF38 = -200 → -100 Nm;
                      # pedal 0x7D = 125 → 50 %
                      data=bytes([0x1F, 0x40, 0xFF, 0x38, 0x7D, 0x00, 0x00, 0x00]))
    acc = _m(timestamp=1.0005, arbitration_id=0x100,
                      # ACC_X = 2000 → 1 g (little endian 0x07D0); ACC_Z = -2000 → -1 g
                      data=bytes([0xD0, 0x07, 0, 0, 0x30, 0xF8, 0x35, 0x5A]))
    rec = decode(frames_from_messages([eng, acc]), rig,
                 channel_map=load_channel_map(RIG_MAP))
    assert rec["ENG_Speed"].values[0] == 2000.0
    assert rec["ENG_1.ENG_TorqueActual"].values[0] == -100.0
    assert rec["ENG_AccelPedal"].values[0] == 50.0
    assert rec["ACC_X"].values[0] == 2000 * 0.0005
    assert rec["ACC_Z"].values[0] == -2000 * 0.0005
    assert rec["ACC_Counter"].values[0] == 5 and rec["ACC_Status"].values[0] == 3
    assert rec["ACC_Temperature"].values[0] == 0x5A - 40
    assert rec["ACC_Body.ACC_Temperature"].unit == "degC"
    assert rec["ENG_Speed"].unit == "rpm"
    accel = rec.quantity("accel_x")
    assert accel.unit == "m/s²" and accel.values[0] == pytest.approx(9.80665)
    assert rec.quantity("accelerator_pedal").values[0] == pytest.approx(0.5)
    src = rec["ENG_Speed"].source
    assert (src.message, src.signal, src.frame_id) == ("ENG_1", "ENG_Speed", 0x120)


def test_short_frame_decodes_what_fits_and_counts_the_rest(rig):
    full = bytes([0x10, 0x27, 0x20, 0x4E, 0x30, 0x75, 0x12, 0x00])  # TCU_1
    short = full[:5]  # TCU_InputSpeed, TCU_Clutch1Speed fit; the rest (6 signals) do not
    msgs = [_m(timestamp=t, arbitration_id=0x1A0, data=d)
            for t, d in ((0.0, full), (0.01, short))]
    rec = decode(frames_from_messages(msgs), rig)
    c = rec.metadata.counts
    assert c["short_frames"] == 1 and c["truncated"] == 1
    assert c["truncated_signals"] == 6
    assert c["frames_decoded"] == 2
    assert list(rec["TCU_InputSpeed"].values) == [10000 * 0.25] * 2
    assert list(rec["TCU_Clutch1Speed"].values) == [20000 * 0.25] * 2
    assert len(rec["TCU_Clutch2Speed"]) == 1 and len(rec["TCU_GearActual"]) == 1
    ref = rig.get_message_by_name("TCU_1").decode(short, decode_choices=False,
                                                  allow_truncated=True)
    assert set(ref) == {"TCU_InputSpeed", "TCU_Clutch1Speed"}
    # signal values were cut: a data warning that says so
    from dctval.io.data_warnings import data_warnings

    (line,) = [w for w in data_warnings(rec) if "message TCU_1" in w]
    assert "1 of 2 frames shorter than the DBC's 8 bytes" in line
    assert "6 signal values did not fit" in line


def test_short_frames_that_hold_every_signal_are_counted_not_warned():
    # a reverse-engineered DBC says 8 bytes for a message the car sends with 7, and every
    # signal ends within the 7th byte: nothing is lost, so decode counts it, no data warning
    from dctval.io.data_warnings import data_warnings

    dbc = cantools.database.load_string(
        'VERSION ""\nNS_ :\nBS_:\nBU_: TCM\nBO_ 1281 TCM_Status: 8 TCM\n'
        ' SG_ Gear : 0|4@1+ (1,0) [0|15] "gear" TCM\n'
        ' SG_ Ratio : 32|16@1+ (0.001,0) [0|65.535] "-" TCM\n', "dbc")
    msgs = [_m(timestamp=0.01 * i, arbitration_id=1281, data=bytes([3, 0, 0, 0, 0xB8, 0x0B, 0]))
            for i in range(5)]
    rec = decode(frames_from_messages(msgs), dbc)
    c = rec.metadata.counts
    assert c["short_frames"] == 5 and c["truncated_signals"] == 0
    assert list(rec["Ratio"].values) == [3.0] * 5
    assert rec.metadata.extra["dlc_mismatch"]["TCM_Status"]["short"] == 5
    assert not any("TCM_Status" in w for w in data_warnings(rec))


def test_out_of_range_kept_and_flagged(rig):
    # ESP_VehicleSpeed 0xFFFF = 655.35 km/h is within [0, 655.35]; pedal 0xFF → 102 % > 100
    eng = _m(timestamp=0.0, arbitration_id=0x120, data=bytes(4) + b"\xff" + bytes(3))
    ok = _m(timestamp=0.01, arbitration_id=0x120, data=bytes(4) + b"\x64" + bytes(3))
    rec = decode(frames_from_messages([eng, ok]), rig)
    pedal = rec["ENG_AccelPedal"]
    assert pedal.values[0] == pytest.approx(102.0)
    assert list(pedal.out_of_range) == [True, False]
    assert rec.metadata.counts["out_of_range"] == 1


def test_error_remote_and_unknown_frames_counted(rig):
    msgs = _random_rig_frames(rig, 50, seed=1)
    msgs += [_m(timestamp=2e9, is_error_frame=True, arbitration_id=0, data=b"")]
    msgs += [_m(timestamp=2e9, arbitration_id=0x120, is_remote_frame=True, dlc=8)]
    msgs += [_m(timestamp=2e9 + i, arbitration_id=0x7FF, data=b"\x01") for i in range(3)]
    msgs += [_m(timestamp=2e9, arbitration_id=0x1FFFFFF, is_extended_id=True,
                         data=b"\x02")]
    rec = decode(frames_from_messages(msgs), rig)
    c = rec.metadata.counts
    assert c["frames_read"] == 56
    assert c["error_frames"] == 1 and c["remote_frames"] == 1
    assert c["unknown_id"] == 4
    assert rec.metadata.extra["unknown_ids"] == {"0x7FF": 3, "0x01FFFFFF": 1}
    assert c["frames_decoded"] == 50
    total = sum(len(rec[n]) for n in rec.names if n.startswith("ENG_1.ENG_Speed"))
    assert total == sum(m.arbitration_id == 0x120 for m in msgs[:50])


def test_dbc_matching_no_id_is_an_error(rig, tmp_path):
    msgs = [_m(timestamp=i, arbitration_id=0x700 + i % 3, data=b"\x00" * 8)
            for i in range(9)]
    with pytest.raises(InputError) as info:
        decode(frames_from_messages(msgs, path=str(tmp_path / "log.blf")), rig)
    text = str(info.value)
    assert str(RIG_DBC) in text and "matches none of the 3 frame ids" in text
    assert "log.blf" in text


def test_extended_id_and_fd_float_message(rig):
    env = _m(timestamp=0.0, arbitration_id=0x18FF5001, is_extended_id=True,
                      data=bytes([65, 123, 0x39, 0x30, 1, 0, 0, 0]))
    # same id as standard frame: not the extended message
    wrong = _m(timestamp=0.1, arbitration_id=0x001, data=bytes(8))
    seat = np.array([1.5, -0.25, 9.80665], np.float32).tobytes() + bytes([7]) + bytes(3)
    fd = _m(timestamp=0.2, arbitration_id=0x310, is_fd=True, data=seat)
    rec = decode(frames_from_messages([env, wrong, fd]), rig)
    assert rec["RIG_AmbientTemp"].values[0] == 25
    assert rec["RIG_SupplyVoltage"].values[0] == pytest.approx(12.3)
    assert rec["RIG_TestNumber"].values[0] == 12345
    assert rec["RIG_Trigger"].choices == {0: "idle", 1: "recording"}
    assert list(rec["RIG_Trigger"].labels) == ["recording"]
    assert rec["ACC_Seat_X"].values[0] == 1.5
    assert rec["ACC_Seat_Z"].values[0] == float(np.float32(9.80665))
    assert rec["ACC_Seat_Counter"].values[0] == 7
    assert rec.metadata.extra["unknown_ids"] == {"0x001": 1}


def test_simple_multiplexer_pages(rig):
    page0 = bytes([0, 0x10, 0x27, 0x20, 0x4E, 0, 0, 0])  # temps raw 10000, 20000
    page1 = bytes([1, 130, 0xE8, 0x03, 0, 0, 0, 0])      # oil 130-40 = 90 degC; 1.000 bar
    bad = bytes([9] + [0] * 7)                           # page 9 is not in the DBC
    msgs = [_m(timestamp=t, arbitration_id=0x6A0, data=d)
            for t, d in ((0.0, page0), (0.1, page1), (0.2, bad), (0.3, page0))]
    rec = decode(frames_from_messages(msgs), rig)
    assert list(rec["TCU_DiagPage"].values) == [0, 1, 9, 0]
    assert list(rec["TCU_Clutch1Temp"].t) == [0.0, 0.3]
    assert rec["TCU_Clutch1Temp"].values[0] == pytest.approx(10000 * 0.1 - 40)
    assert list(rec["TCU_OilTemp"].values) == [90]
    assert rec["TCU_LinePressure"].values[0] == pytest.approx(1.0)
    assert "TCU_Diag.TCU_Clutch1TorqueAdapt" not in rec.names
    assert rec.metadata.counts["unknown_mux"] == 1


NESTED_DBC = """VERSION ""
NS_ :
BS_:
BU_: N
BO_ 1 Nested: 8 N
 SG_ Root : 56|8@1+ (1,0) [0|255] "" N
 SG_ Outer M : 0|2@1+ (1,0) [0|3] "" N
 SG_ Inner m1M : 2|2@1+ (1,0) [0|3] "" N
 SG_ A m0 : 8|8@1+ (1,0) [0|255] "" N
 SG_ B m2 : 8|16@0- (0.5,1) [0|0] "" N
 SG_ C m0 : 16|8@1+ (2,0) [0|255] "" N
 SG_ D m1 : 24|8@1+ (1,0) [0|255] "" N
SG_MUL_VAL_ 1 A Outer 0-0, 3-3;
SG_MUL_VAL_ 1 Inner Outer 1-1;
SG_MUL_VAL_ 1 B Outer 2-2;
SG_MUL_VAL_ 1 C Inner 0-1;
SG_MUL_VAL_ 1 D Inner 2-2;
"""


def test_nested_extended_multiplexing_against_cantools(tmp_path):
    path = tmp_path / "nested.dbc"
    path.write_text(NESTED_DBC)
    db = load_dbc(path)
    message = db.get_message_by_name("Nested")
    rng = np.random.default_rng(3)
    payloads = [rng.integers(0, 256, 8, dtype=np.uint8).tobytes() for _ in range(400)]
    msgs = [_m(timestamp=i, arbitration_id=1, data=p) for i, p in enumerate(payloads)]
    rec = decode(frames_from_messages(msgs), db)
    raised = 0
    seen = set()
    for i, p in enumerate(payloads):
        try:
            ref = message.decode(p, decode_choices=False)
        except cantools.database.DecodeError:
            raised += 1
            continue
        for name, value in ref.items():
            sig = rec[f"Nested.{name}"]
            j = np.searchsorted(sig.t, i)
            assert sig.t[j] == i and sig.values[j] == value
            seen.add(name)
        for other in set("A B C D Inner".split()) - set(ref):
            if f"Nested.{other}" in rec.names:
                assert i not in set(rec[f"Nested.{other}"].t)
    assert seen == {"Root", "Outer", "Inner", "A", "B", "C", "D"}
    assert raised == rec.metadata.counts["unknown_mux"] > 0


def test_channel_filter_and_several_channels(rig):
    msgs = []
    for i in range(10):
        for ch, rpm_raw in ((0, 4000), (1, 8000)):
            if ch == 1 and i >= 4:
                continue
            data = rpm_raw.to_bytes(2, "big") + bytes(6)
            msgs.append(_m(timestamp=i * 0.01, arbitration_id=0x120, data=data,
                                    channel=ch))
    frames = frames_from_messages(msgs)
    both = decode(frames, rig)
    assert list(both["ENG_1.ENG_Speed"].values) == [1000.0] * 10
    assert both["ENG_1.ENG_Speed"].source.channel == 0
    assert list(both["ENG_1.ENG_Speed@1"].values) == [2000.0] * 4
    only1 = decode(frames, rig, channel=1)
    assert list(only1["ENG_1.ENG_Speed"].values) == [2000.0] * 4
    assert only1.metadata.counts["other_channel"] == 10
    assert any("channel 1 only" in line for line in only1.provenance)


def test_metadata_provenance_and_sha(rig, tmp_path):
    log = tmp_path / "fake.blf"
    log.write_bytes(b"not really a log, but a file with bytes")
    msgs = _random_rig_frames(rig, 20, seed=2)
    frames = frames_from_messages(msgs, path=str(log), fmt="blf")
    frames.report.count("timestamps_backwards", 2)
    frames.report.count("error_frames", 5)
    rec = decode(frames, rig)
    md = rec.metadata
    import hashlib

    assert md.sha256 == hashlib.sha256(log.read_bytes()).hexdigest()
    assert md.source_file == str(log)
    assert md.start_time == msgs[0].timestamp
    assert md.counts["timestamps_backwards"] == 2
    assert md.counts["reader_error_frames"] == 5  # the reader's own count, kept apart
    assert rec.provenance[0] == "read fake.blf (blf, 20 frames)"
    assert rec.provenance[1].startswith(f"decoded with {RIG_DBC} sha256 ")
    assert md.extra["dbc"][0]["path"] == str(RIG_DBC)


def test_time_base_is_frame_timestamp_and_names_resolve(rig):
    msgs = _random_rig_frames(rig, 200, seed=5)
    rec = decode(frames_from_messages(msgs), rig)
    for name in rec.names:
        sig = rec[name]
        msg_name = name.split(".")[0]
        frame_id = rig.get_message_by_name(msg_name).frame_id
        expected_t = [m.timestamp for m in msgs if m.arbitration_id == frame_id]
        if sig.source.signal.startswith("TCU_Clutch") and msg_name == "TCU_Diag":
            continue  # multiplexed: subset
        if msg_name != "TCU_Diag":
            assert list(sig.t) == expected_t
    assert rec["ESP_WheelSpeed_FL"] is rec["ESP_1.ESP_WheelSpeed_FL"]


def test_empty_frame_table_gives_empty_recording(rig):
    rec = decode(FrameTable.empty(0), rig)
    assert len(rec) == 0 and rec.metadata.counts["frames_read"] == 0


def test_load_recording_defaults_to_rig_dbc_and_map(rig, tmp_path):
    """Through a real BLF written by python-can: read_frames + decode + the bundled map."""
    import dctval

    path = tmp_path / "launch.blf"
    tcu = rig.get_message_by_name("TCU_1")
    with can.BLFWriter(path) as writer:
        for k in range(50):
            data = tcu.encode({"TCU_InputSpeed": 1000 + 10 * k, "TCU_Clutch1Speed": 10 * k,
                               "TCU_Clutch2Speed": 0, "TCU_GearTarget": 1,
                               "TCU_GearActual": 1, "TCU_Counter": k % 16,
                               "TCU_ShiftActive": 0, "TCU_LaunchActive": 0})
            writer.on_message_received(_m(timestamp=1.7e9 + 0.01 * k,
                                          arbitration_id=tcu.frame_id, data=data, channel=0))
    from dctval.io.decode import load_recording

    rec = load_recording(path)
    speed = rec.quantity("engine_speed")
    assert speed.unit == "rad/s" and speed.name == "engine_speed"
    assert np.allclose(speed.values, (1000 + 10 * np.arange(50)) * 2 * np.pi / 60)
    assert rec.quantity("gear").values[0] == 1
    assert rec.metadata.source_file == str(path)
    assert rec.metadata.extra["format"] == "blf"
    assert rec.channel_map.source is not None and rec.channel_map.source.endswith(
        "dctval_rig.map.toml")
    assert dctval.decode is decode and dctval.load_dbc is load_dbc


def test_resolve_dbc_and_map_defaults(tmp_path):
    from dctval.core.channels import ChannelMap
    from dctval.io.decode import resolve_dbc_and_map

    paths, cmap = resolve_dbc_and_map()
    # the bundled DBC: the repo's dbc/ in a checkout, dctval/dbc in an installed package
    assert len(paths) == 1 and paths[0].name == RIG_DBC.name
    assert paths[0].read_bytes() == RIG_DBC.read_bytes()
    assert cmap.channels["engine_speed"] == "TCU_1.TCU_InputSpeed"
    # the rig DBC named explicitly (plus a vehicle DBC) still brings its map
    vehicle = tmp_path / "vehicle.dbc"
    vehicle.write_text("VERSION \"\"\n")
    _, cmap = resolve_dbc_and_map([RIG_DBC, vehicle])
    assert cmap is not None and "gear" in cmap.channels
    # a copy of the rig DBC elsewhere (the checkout's dbc/ beside an installed package) too
    copy = tmp_path / "rig_copy.dbc"
    copy.write_bytes(RIG_DBC.read_bytes())
    assert resolve_dbc_and_map([copy])[1] is not None
    # another DBC alone: no map unless given
    assert resolve_dbc_and_map([vehicle])[1] is None
    mine = ChannelMap({"gear": "X.Gear"})
    assert resolve_dbc_and_map([vehicle], mine)[1] is mine


VEHICLE_DBC = ('VERSION ""\nNS_ :\nBS_:\nBU_: VEH\n'
               'BO_ 288 VEH_Engine: 4 VEH\n'
               ' SG_ VEH_Rpm : 0|16@1+ (0.25,0) [0|16383.75] "rpm" VEH\n'
               ' SG_ VEH_Temp : 16|8@1- (1,-40) [-40|215] "degC" VEH\n')


def test_each_channel_decoded_with_its_own_dbc(rig, tmp_path):
    vehicle_path = tmp_path / "vehicle.dbc"
    vehicle_path.write_text(VEHICLE_DBC)
    vehicle = load_dbc(vehicle_path)
    rng = np.random.default_rng(5)
    msgs = []
    for i in range(40):  # the same id 0x120 means different things on the two buses
        msgs.append(_m(timestamp=i * 0.01, arbitration_id=0x120, channel=0,
                       data=rng.integers(0, 256, 8, dtype=np.uint8).tobytes()))
        msgs.append(_m(timestamp=i * 0.01 + 1e-4, arbitration_id=0x120, channel=1,
                       data=rng.integers(0, 256, 4, dtype=np.uint8).tobytes()))
    msgs += [_m(timestamp=0.5, arbitration_id=0x7AA, channel=1, data=b"\x00"),
             _m(timestamp=0.6, arbitration_id=0x120, channel=2, data=bytes(8))]
    frames = frames_from_messages(msgs, path=str(vehicle_path), fmt="test")
    rec = decode(frames, {0: rig, 1: vehicle_path})
    rig_msg, veh_msg = rig.get_message_by_name("ENG_1"), vehicle.get_message_by_name(
        "VEH_Engine")
    on0 = [m for m in msgs if m.channel == 0]
    on1 = [m for m in msgs if m.channel == 1 and m.arbitration_id == 0x120]
    assert rec["ENG_1.ENG_Speed"].values.tolist() == [
        rig_msg.decode(m.data, decode_choices=False)["ENG_Speed"] for m in on0]
    assert rec["VEH_Engine.VEH_Temp"].values.tolist() == [
        veh_msg.decode(m.data)["VEH_Temp"] for m in on1]
    assert rec["VEH_Engine.VEH_Rpm"].source.channel == 1
    counts = rec.metadata.counts
    assert counts["frames_read"] == 82
    assert counts["frames_decoded"] == 80
    assert counts["other_channel"] == 1  # the frame on channel 2
    assert counts["unknown_id"] == 1
    assert rec.metadata.extra["unknown_ids"] == {"0x7AA@1": 1}
    assert [(d["channel"], d["path"]) for d in rec.metadata.extra["dbc"]] == [
        (0, str(RIG_DBC)), (1, str(vehicle_path))]
    assert rec.metadata.sha256 is not None  # the log (here: the DBC file) hashed once
    assert any(step.startswith("channel 1: decoded with") for step in rec.provenance)
    with pytest.raises(InputError, match="matches none"):
        decode(frames, {0: rig, 1: rig.__class__()})  # an empty DBC for bus 1
    with pytest.raises(InputError, match="not both"):
        decode(frames, {0: rig}, channel=0)


def test_long_frames_and_dlc_mismatch_per_message(rig):
    msgs = [_m(timestamp=i * 0.01, arbitration_id=0x120, data=bytes(8)) for i in range(10)]
    msgs[3] = _m(timestamp=0.03, arbitration_id=0x120, data=bytes(6))
    msgs[5] = _m(timestamp=0.05, arbitration_id=0x120, data=bytes(6))
    vehicle = cantools.database.load_string(VEHICLE_DBC, "dbc")
    rec = decode(frames_from_messages(msgs), vehicle)  # VEH_Engine is 4 bytes: all long
    assert rec.metadata.counts["long_frames"] == 10
    assert rec.metadata.counts["short_frames"] == 0
    assert rec.metadata.extra["dlc_mismatch"] == {"VEH_Engine": {
        "dbc_length": 4, "frames": 10, "short": 0, "long": 10, "truncated_signals": 0,
        "lengths": {6: 2, 8: 8}}}
    rec = decode(frames_from_messages(msgs), rig)  # ENG_1 is 8 bytes: two short
    assert rec.metadata.counts["long_frames"] == 0
    assert rec.metadata.extra["dlc_mismatch"]["ENG_1"]["lengths"] == {6: 2}


def test_fd_frame_length():
    from dctval.io.decode import fd_frame_length

    assert [fd_frame_length(n) for n in (0, 8, 9, 12, 13, 33, 64)] == [0, 8, 12, 12, 16, 48, 64]
