"""Encoding a Recording to CAN frames and writing logs: checked against python-can and cantools."""

from __future__ import annotations

import math
from pathlib import Path

import can
import cantools
import numpy as np
import pytest

from dctval.core.channels import ChannelMap, si_conversion
from dctval.core.errors import InputError
from dctval.core.recording import Recording, Signal
from dctval.io.encode import (
    encode_recording,
    frame_times,
    pack_signal,
    signal_layout,
    to_raw,
    write_log,
)
from dctval.io.frames import FrameTable
from dctval.io.writers import WRITERS, asc_date

RIG_DBC = """\
VERSION ""

NS_ :

BS_:

BU_: ECU TCU ESP IMU

BO_ 256 ENG_1: 8 ECU
 SG_ ENG_Speed : 0|16@1+ (0.25,0) [0|16383.75] "rpm" TCU
 SG_ ENG_Torque : 16|12@1- (0.5,0) [-1000|1000] "Nm" TCU
 SG_ ENG_Pedal : 28|8@1+ (0.4,0) [0|100] "%" TCU
 SG_ ENG_AliveCounter : 36|4@1+ (1,0) [0|15] "" TCU

BO_ 512 TCU_1: 8 TCU
 SG_ TCU_Clutch1Speed : 7|16@0+ (0.25,0) [0|16383.75] "rpm" ECU
 SG_ TCU_Clutch2Speed : 23|16@0+ (0.25,0) [0|16383.75] "rpm" ECU
 SG_ TCU_Clutch1Torque : 39|12@0- (0.5,0) [-1000|1000] "Nm" ECU
 SG_ TCU_Gear : 43|4@0+ (1,0) [0|8] "" ECU
 SG_ TCU_Temp : 55|8@0+ (1,-40) [-40|215] "degC" ECU

BO_ 2566844416 IMU_Accel: 8 IMU
 SG_ IMU_AccelX : 0|16@1- (0.0001,0) [-3|3] "g" ECU
 SG_ IMU_AccelY : 16|16@1- (0.0001,0) [-3|3] "g" ECU
 SG_ IMU_AccelZ : 32|16@1- (0.0001,0) [-3|3] "g" ECU

BO_ 768 ESP_1: 8 ESP
 SG_ ESP_VehicleSpeed : 0|16@1+ (0.01,0) [0|655.35] "km/h" ECU
 SG_ ESP_WheelSpeedFL : 16|12@1+ (0.1,0) [0|409.5] "km/h" ECU
 SG_ ESP_Brake : 28|1@1+ (1,0) [0|1] "" ECU
 SG_ ESP_Float : 32|32@1- (1,0) [-1e6|1e6] "m" ECU

BO_ 1024 DIAG_Req: 8 ECU
 SG_ DIAG_Byte0 : 0|8@1+ (1,0) [0|255] "" ESP

BO_ 1696 TCU_Diag: 8 TCU
 SG_ TCU_DiagPage M : 0|8@1+ (1,0) [0|2] "" ECU
 SG_ TCU_Clutch1Temp m0 : 8|16@1+ (0.1,-40) [-40|400] "degC" ECU
 SG_ TCU_OilTemp m1 : 8|8@1+ (1,-40) [-40|160] "degC" ECU
 SG_ TCU_LinePressure m1 : 16|16@1+ (0.001,0) [0|30] "bar" ECU
 SG_ TCU_Adapt m2 : 15|16@0- (0.01,0) [-50|50] "Nm" ECU

BA_DEF_ BO_ "GenMsgCycleTime" INT 0 65535;
BA_DEF_ SG_ "GenSigStartValue" INT 0 65535;
BA_DEF_DEF_ "GenMsgCycleTime" 0;
BA_DEF_DEF_ "GenSigStartValue" 0;
BA_ "GenMsgCycleTime" BO_ 256 10;
BA_ "GenMsgCycleTime" BO_ 512 10;
BA_ "GenMsgCycleTime" BO_ 2566844416 1;
BA_ "GenMsgCycleTime" BO_ 768 20;
BA_ "GenMsgCycleTime" BO_ 1696 100;
BA_ "GenSigStartValue" SG_ 512 TCU_Temp 130;
VAL_ 512 TCU_Gear 0 "N" 1 "1" 2 "2" 3 "3" 4 "4" 5 "5" 6 "6" 7 "7" 8 "R";
SIG_VALTYPE_ 768 ESP_Float : 1;
"""

MAP = {
    "engine_speed": "ENG_Speed",
    "engine_torque": "ENG_1.ENG_Torque",
    "accelerator_pedal": "ENG_Pedal",
    "clutch1_speed": "TCU_Clutch1Speed",
    "clutch2_speed": "TCU_Clutch2Speed",
    "clutch1_torque": "TCU_Clutch1Torque",
    "gear": "TCU_Gear",
    "accel_x": "IMU_AccelX",
    "accel_y": "IMU_AccelY",
    "accel_z": "IMU_AccelZ",
    "vehicle_speed": "ESP_VehicleSpeed",
    "wheel_speed_fl": "ESP_WheelSpeedFL",
}

START = 1_700_000_000.0123  # an absolute POSIX start [s]


@pytest.fixture(scope="module")
def dbc(tmp_path_factory) -> cantools.database.Database:
    path = tmp_path_factory.mktemp("dbc") / "rig.dbc"
    path.write_text(RIG_DBC)
    return cantools.database.load_file(path)


@pytest.fixture(scope="module")
def channel_map() -> ChannelMap:
    return ChannelMap(dict(MAP))


def launch_recording(duration: float = 2.0) -> Recording:
    """A smooth, launch-like recording in SI with known values."""
    t = np.arange(0.0, duration + 1e-9, 1e-3)

    def sig(name: str, values: np.ndarray, unit: str) -> Signal:
        return Signal(name, t, values, unit)

    return Recording([
        sig("engine_speed", 100 + 50 * np.sin(t), "rad/s"),
        sig("engine_torque", 80 * np.sin(3 * t), "N·m"),
        sig("accelerator_pedal", np.clip(t / 2, 0, 1), "1"),
        sig("clutch1_speed", 60 * t, "rad/s"),
        sig("clutch2_speed", 30 * t, "rad/s"),
        sig("clutch1_torque", 100 * t, "N·m"),
        sig("gear", np.where(t > 1, 1.0, 0.0), "1"),
        sig("accel_x", 2 * np.sin(20 * t), "m/s²"),
        sig("accel_y", 0 * t, "m/s²"),
        sig("accel_z", -9.81 + 0.5 * np.sin(50 * t), "m/s²"),
        sig("vehicle_speed", 3 * t, "m/s"),
        sig("wheel_speed_fl", 3 * t, "m/s"),
    ])


# SI → DBC unit factor of each mapped quantity (value_dbc = value_si * factor)
TO_DBC = {
    "engine_speed": 60 / (2 * math.pi), "clutch1_speed": 60 / (2 * math.pi),
    "clutch2_speed": 60 / (2 * math.pi), "engine_torque": 1.0, "clutch1_torque": 1.0,
    "accelerator_pedal": 100.0, "gear": 1.0, "accel_x": 1 / 9.80665, "accel_y": 1 / 9.80665,
    "accel_z": 1 / 9.80665, "vehicle_speed": 3.6, "wheel_speed_fl": 3.6,
}


@pytest.fixture(scope="module")
def frames(dbc, channel_map):
    return encode_recording(launch_recording(), dbc, channel_map, seed=7, start_time=START)


def test_bit_packing_matches_cantools(dbc):
    """Vectorised Intel/Motorola/signed/float packing gives cantools' bytes for random values."""
    rng = np.random.default_rng(1)
    for message in dbc.messages:
        if message.is_multiplexed():
            continue
        n = 200
        values = {}
        for sig in message.signals:
            values[sig.name] = rng.uniform(sig.minimum, sig.maximum, n)
        data = np.zeros((n, 64), np.uint8)
        for sig in message.signals:
            raw, clipped = to_raw(values[sig.name], sig)
            assert clipped == 0
            pack_signal(data, raw, signal_layout(sig))
        for i in range(n):
            expected = message.encode({k: float(v[i]) for k, v in values.items()}, strict=False)
            assert data[i, : message.length].tobytes() == expected, (message.name, i)


def test_multiplexed_pages_in_turn_match_cantools(frames, dbc):
    diag = dbc.get_message_by_name("TCU_Diag")
    rows = np.flatnonzero(frames.arbitration_id == diag.frame_id)
    assert rows.size >= 6
    for k, i in enumerate(rows):
        decoded = diag.decode(frames.payload(i), decode_choices=False)
        page = k % 3
        assert decoded["TCU_DiagPage"] == page
        expected = diag.encode({**decoded}, strict=False)
        assert frames.payload(i) == expected  # nothing of another page leaked into the frame


def test_to_raw_clips_and_counts(dbc):
    sig = dbc.get_message_by_name("ENG_1").get_signal_by_name("ENG_Pedal")
    raw, clipped = to_raw(np.array([-5.0, 50.0, 150.0]), sig)
    assert clipped == 2
    assert raw.tolist() == [0, 125, 250]  # 0 %, 50 % / 0.4, 100 % / 0.4


def test_frame_times_cycle_and_jitter_statistics():
    rng = np.random.default_rng(3)
    t = frame_times(0.0, 20.0, 1e-3, rng, jitter=1e-4)
    assert np.all(np.diff(t) > 0)  # never reordered
    k = np.arange(t.size)
    slope, intercept = np.polyfit(k, t, 1)
    assert slope == pytest.approx(1e-3, rel=1e-5)
    residual = t - (intercept + slope * k)
    assert residual.std() == pytest.approx(1e-4, rel=0.05)
    assert np.abs(residual).max() <= 0.45e-3 + 1e-9
    exact = frame_times(0.0, 1.0, 0.01, np.random.default_rng(0), jitter=0.0)
    np.testing.assert_allclose(np.diff(exact), 0.01, rtol=0, atol=1e-12)


def test_each_message_at_its_cycle_time(frames, dbc):
    counts = frames.report.counts
    for message in dbc.messages:
        if not message.cycle_time:
            assert f"frames.{message.name}" not in counts
            continue
        t = frames.timestamp[frames.arbitration_id == message.frame_id]
        assert counts[f"frames.{message.name}"] == t.size
        assert np.all(np.diff(t) > 0)
        assert np.median(np.diff(t)) == pytest.approx(message.cycle_time * 1e-3, rel=0.05)
        assert t.size == pytest.approx(2.0 / (message.cycle_time * 1e-3), abs=1.5)
    assert np.all(np.diff(frames.timestamp) >= 0)
    assert counts["messages_without_cycle_time"] == 1
    assert counts["frames"] == len(frames)
    ext = frames.is_extended[frames.arbitration_id == 0x18FEF000]
    assert ext.all() and ext.size > 0


def test_defaults_counters_and_report(frames, dbc):
    tcu = dbc.get_message_by_name("TCU_1")
    rows = np.flatnonzero(frames.arbitration_id == tcu.frame_id)
    temps = [tcu.decode(frames.payload(i))["TCU_Temp"] for i in rows[:20]]
    assert set(temps) == {90}  # GenSigStartValue 130 raw → 90 °C
    eng = dbc.get_message_by_name("ENG_1")
    rows = np.flatnonzero(frames.arbitration_id == eng.frame_id)
    counters = [eng.decode(frames.payload(i))["ENG_AliveCounter"] for i in rows[:40]]
    assert counters == [i % 16 for i in range(40)]
    assert frames.report.counts["counters"] == 1
    defaulted = {pos for pos, _ in frames.report.problems if "default" in _}
    assert defaulted == {"TCU_1.TCU_Temp", "ESP_1.ESP_Brake", "ESP_1.ESP_Float",
                         "TCU_Diag.TCU_Clutch1Temp", "TCU_Diag.TCU_OilTemp",
                         "TCU_Diag.TCU_LinePressure", "TCU_Diag.TCU_Adapt"}


def _dbc_signal(dbc, name: str):
    return next(s for m in dbc.messages for s in m.signals
                if name in (s.name, f"{m.name}.{s.name}"))


def _decoded(messages, dbc, t0: float) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    out: dict[str, tuple[list[float], list[float]]] = {}
    for msg in messages:
        m = dbc.get_message_by_frame_id(msg.arbitration_id)
        for name, value in m.decode(msg.data, decode_choices=False).items():
            ts, vs = out.setdefault(name, ([], []))
            ts.append(msg.timestamp - t0)
            vs.append(float(value))
    return {k: (np.array(ts), np.array(vs)) for k, (ts, vs) in out.items()}


@pytest.mark.parametrize("suffix", sorted(WRITERS))
def test_round_trip_through_each_writer(suffix, frames, dbc, tmp_path):
    """encode → write → python-can read → cantools decode = original within one step."""
    path = tmp_path / f"launch{suffix}"
    write_log(frames, path)
    if suffix == ".asc":
        messages = list(can.ASCReader(path, relative_timestamp=False))
    else:
        messages = list(can.LogReader(path))
    assert len(messages) == len(frames)
    # times come back absolute (ASC/TRC/candump hold microseconds, MF4/BLF/CSV more)
    got_t = np.array([m.timestamp for m in messages])
    np.testing.assert_allclose(got_t, frames.timestamp, rtol=0, atol=2e-6)
    decoded = _decoded(messages, dbc, START)
    rec = launch_recording()
    for quantity, target in MAP.items():
        name = target.split(".")[-1]
        t, values = decoded[name]
        sig = _dbc_signal(dbc, name)
        src = rec.quantity(quantity)
        if quantity == "gear":
            idx = np.clip(np.searchsorted(src.t, t, side="right") - 1, 0, len(src) - 1)
            expected = src.values[idx]
        else:
            expected = src.interp(t) * TO_DBC[quantity]
        # half a step of quantisation; text logs keep 1 µs, which moves a 4 g/s signal by
        # up to 2e-6 g (0.02 steps of 1e-4 g)
        tol = 0.505 if suffix in (".blf", ".mf4", ".csv") else 0.53
        assert np.max(np.abs(values - expected)) <= tol * sig.scale, quantity


def test_asc_header_is_the_recordings_start(frames, tmp_path):
    path = tmp_path / "launch.asc"
    write_log(frames, path)
    first = path.read_text().splitlines()[0]
    assert first == f"date {asc_date(START)}"
    assert first.endswith(".012 2023")  # three-digit milliseconds
    reader = can.ASCReader(path, relative_timestamp=False)
    assert next(iter(reader)).timestamp == pytest.approx(frames.timestamp[0], abs=1e-6)


@pytest.mark.parametrize("suffix", [".blf", ".asc", ".mf4", ".trc", ".csv", ".log"])
def test_seeded_encoding_gives_identical_bytes(suffix, dbc, channel_map, tmp_path):
    rec = launch_recording(0.5)
    path = tmp_path / f"launch{suffix}"  # the same path: TRC writes its own path in the header
    contents = []
    for seed in (11, 11, 12):
        frames = encode_recording(rec, dbc, channel_map, seed=seed, start_time=START)
        write_log(frames, path)
        contents.append(path.read_bytes())
    assert contents[0] == contents[1]
    assert contents[0] != contents[2]


def test_decoded_recording_round_trips_by_message_signal_name(dbc, frames):
    """A recording of "Message.Signal" names (as decode makes) re-encodes to the same values."""
    eng = dbc.get_message_by_name("ENG_1")
    rows = np.flatnonzero(frames.arbitration_id == eng.frame_id)
    t = frames.timestamp[rows]
    speed = np.array([eng.decode(frames.payload(i))["ENG_Speed"] for i in rows])
    rec = Recording([Signal("ENG_1.ENG_Speed", t, speed, "rpm")])
    again = encode_recording(rec, dbc, ChannelMap(), seed=0, jitter=0.0)
    rows2 = np.flatnonzero(again.arbitration_id == eng.frame_id)
    speed2 = np.array([eng.decode(again.payload(i))["ENG_Speed"] for i in rows2])
    expected = np.interp(again.timestamp[rows2], t, speed)
    assert np.max(np.abs(speed2 - expected)) <= 0.125 + 1e-9


def test_unit_mismatch_is_an_input_error(dbc):
    t = np.linspace(0, 1, 11)
    rec = Recording([Signal("vehicle_speed", t, t, "m/s")])
    with pytest.raises(InputError, match="ENG_Speed"):
        encode_recording(rec, dbc, ChannelMap({"vehicle_speed": "ENG_Speed"}))


def test_nothing_to_encode_is_an_input_error(dbc):
    rec = Recording([Signal("something", np.arange(3.0), np.arange(3.0), "1")])
    with pytest.raises(InputError, match="nothing to encode"):
        encode_recording(rec, dbc, ChannelMap())


def test_unknown_suffix_is_an_input_error(frames, tmp_path):
    with pytest.raises(InputError, match="supported: .blf"):
        write_log(frames, tmp_path / "launch.xyz")
    assert not list(tmp_path.iterdir())


def test_bundled_rig_dbc_round_trip(tmp_path):
    """Every quantity the bundled map names survives encode → BLF → load_recording."""
    from dctval.core.resources import default_channel_map, default_dbc

    if not default_dbc().is_file() or not default_channel_map().is_file():
        pytest.skip("bundled rig DBC not present")
    pytest.importorskip("dctval.io.readers")
    decode = pytest.importorskip("dctval.io.decode")
    from dctval.core.channels import load_channel_map
    from dctval.io.dbc import load_dbc

    dbc = load_dbc(default_dbc())
    cmap = load_channel_map(default_channel_map())
    rec = launch_recording(1.0)
    frames = encode_recording(rec, dbc, cmap, seed=3, start_time=START)
    path = tmp_path / "rig.blf"
    write_log(frames, path)
    back = decode.load_recording(path)
    assert back.metadata.counts.get("unknown_id", 0) == 0
    assert back.metadata.counts.get("frames_read", len(frames)) == len(frames)
    checked = 0
    for sig in rec:
        if sig.name not in cmap.channels or not back.has_quantity(sig.name):
            continue
        got = back.quantity(sig.name)
        dbc_sig = _dbc_signal(dbc, cmap.channels[sig.name])
        step_si = dbc_sig.scale * si_conversion(dbc_sig.unit)[1]
        inside = (got.t - START > 0.02) & (got.t - START < 0.98)
        if sig.name == "gear":
            idx = np.clip(np.searchsorted(sig.t, got.t[inside] - START, side="right") - 1, 0,
                          len(sig) - 1)
            expected = sig.values[idx]
        else:
            expected = sig.interp(got.t[inside] - START)
        assert np.max(np.abs(got.values[inside] - expected)) <= 0.51 * step_si, sig.name
        checked += 1
    assert checked >= 8


def test_write_log_is_atomic_on_failure(tmp_path, frames):
    bad = frames.select(np.arange(len(frames))[::-1])
    with pytest.raises(ValueError, match="sorted"):
        write_log(bad, tmp_path / "x.blf")
    assert not any(Path(tmp_path).iterdir())


def test_mf4_start_is_the_logs_start_not_the_wall_clock(frames, tmp_path):
    from datetime import UTC, datetime

    from asammdf import MDF

    path = tmp_path / "launch.mf4"
    write_log(frames, path)
    mdf = MDF(path)
    try:
        start = datetime.fromtimestamp(math.floor(START), tz=UTC)
        assert mdf.header.start_time == start
        assert [fh.time_stamp for fh in mdf.file_history] == [start]
    finally:
        mdf.close()


def test_write_recording_log_uses_the_bundled_rig_dbc(tmp_path):
    """The path of ``dctval simulate -o sim.blf``: canonical SI quantities → rig BLF."""
    from dctval.core.resources import default_channel_map, default_dbc
    from dctval.io.encode import write_recording_log

    if not default_dbc().is_file() or not default_channel_map().is_file():
        pytest.skip("bundled rig DBC not present")
    rec = launch_recording(0.5)
    path = tmp_path / "sim.blf"
    frames = write_recording_log(rec, path, seed=2)
    messages = list(can.LogReader(path))
    assert len(messages) == len(frames) > 500
    assert frames.report.counts["signals_from_recording"] >= 12


def test_hold_sampling_sends_the_latest_sample(dbc, channel_map):
    """sampling="hold": each frame carries the sensor sample at or before its time."""
    t = np.arange(0.0, 1.0, 1e-3)
    noise = np.random.default_rng(4).normal(0.0, 0.5, t.size)  # white: interpolation would blur
    rec = Recording([Signal("accel_x", t, noise, "m/s²")])
    frames = encode_recording(rec, dbc, channel_map, seed=1, sampling="hold")
    imu = dbc.get_message_by_name("IMU_Accel")
    rows = np.flatnonzero(frames.arbitration_id == imu.frame_id)
    got = np.array([imu.decode(frames.payload(i))["IMU_AccelX"] for i in rows]) * 9.80665
    idx = np.searchsorted(t, frames.timestamp[rows], side="right") - 1
    np.testing.assert_allclose(got, noise[idx], atol=0.5 * 1e-4 * 9.80665 + 1e-9)
    assert got.std() == pytest.approx(0.5, rel=0.1)  # the noise is not averaged away
    with pytest.raises(ValueError, match="sampling"):
        encode_recording(rec, dbc, channel_map, sampling="nearest")


def _special_frames() -> FrameTable:
    table = FrameTable.empty(5)
    table.timestamp[:] = START + np.array([0.0, 0.001, 0.002, 0.003, 0.004])
    table.channel[:] = 0
    table.arbitration_id[:] = [0x100, 0x18FEF000, 0x310, 0x123, 0]
    table.is_extended[1] = True
    table.is_fd[2] = True
    table.is_remote[3] = True
    table.is_error[4] = True
    table.dlc[:] = [8, 8, 16, 4, 0]
    rng = np.random.default_rng(9)
    table.data[0, :8] = rng.integers(0, 256, 8)
    table.data[1, :8] = rng.integers(0, 256, 8)
    table.data[2, :16] = rng.integers(0, 256, 16)
    return table


@pytest.mark.parametrize("suffix", [".blf", ".asc", ".mf4"])
def test_fd_remote_and_error_frames_survive_the_writers(suffix, tmp_path):
    table = _special_frames()
    path = tmp_path / f"special{suffix}"
    write_log(table, path)
    reader = (can.ASCReader(path, relative_timestamp=False) if suffix == ".asc"
              else can.LogReader(path))
    got = sorted(reader, key=lambda m: m.timestamp)
    assert len(got) == len(table)
    for i, msg in enumerate(got):
        assert msg.timestamp == pytest.approx(table.timestamp[i], abs=2e-6)
        assert msg.is_error_frame == bool(table.is_error[i])
        if msg.is_error_frame:
            continue
        assert msg.arbitration_id == table.arbitration_id[i]
        assert msg.is_extended_id == bool(table.is_extended[i])
        assert msg.is_fd == bool(table.is_fd[i])
        assert msg.is_remote_frame == bool(table.is_remote[i])
        assert msg.dlc == table.dlc[i]
        if not msg.is_remote_frame:
            assert bytes(msg.data) == table.payload(i)


def test_bulk_mf4_matches_python_cans_own_writer(frames, tmp_path):
    """The chunked MF4 data-frame path reads back exactly like MF4Writer frame by frame."""
    from dctval.io.writers import _messages

    table = FrameTable.concat([frames, _special_frames()])
    table = table.select(np.argsort(table.timestamp, kind="stable"))
    write_log(table, tmp_path / "bulk.mf4")
    writer = can.MF4Writer(tmp_path / "ref.mf4")
    for msg in _messages(table):
        writer.on_message_received(msg)
    writer.stop()

    def key(m):
        return (round(m.timestamp, 6), m.arbitration_id, m.is_extended_id, m.is_fd,
                m.is_remote_frame, m.is_error_frame, m.dlc, bytes(m.data), m.channel)

    ours = sorted(key(m) for m in can.LogReader(tmp_path / "bulk.mf4"))
    theirs = sorted(key(m) for m in can.LogReader(tmp_path / "ref.mf4"))
    assert len(ours) == len(table)
    assert ours == theirs
