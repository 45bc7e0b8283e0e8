"""Golden-output tests of ``dctval decode`` on logs written here with python-can writers."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import can
import cantools
import numpy as np
import pandas as pd
import pytest

from dctval.cli import main
from dctval.io.export_layout import read_parquet_export

REPO = Path(__file__).resolve().parents[2]
RIG_DBC = REPO / "dbc" / "dctval_rig.dbc"
T0 = 1718184600.0  # absolute start [s]


def rig_messages() -> list[can.Message]:
    """One second of rig traffic with known values, two unknown ids, two error frames and one
    7-byte ENG_1 frame (DLC mismatch)."""
    db = cantools.database.load_file(str(RIG_DBC))
    out = []

    def add(name: str, period: float, values, n: int | None = None) -> None:
        m = db.get_message_by_name(name)
        count = n or int(round(1.0 / period))
        for k in range(count):
            t = k * period
            data = m.encode(values(t), strict=False)
            out.append(can.Message(timestamp=T0 + t + 1e-5, arbitration_id=m.frame_id,
                                   is_extended_id=False, data=data, channel=0))

    add("ACC_Body", 0.001, lambda t: {"ACC_X": 0.2, "ACC_Y": 0.0, "ACC_Z": -0.05,
                                      "ACC_Counter": 0, "ACC_Status": 0,
                                      "ACC_Temperature": 25})
    add("ENG_1", 0.01, lambda t: {"ENG_Speed": 800 + 1000 * t, "ENG_TorqueActual": 40.0,
                                  "ENG_AccelPedal": 20.0, "ENG_IdleActive": 0,
                                  "ENG_Counter": 0, "ENG_Checksum": 0})
    add("TCU_1", 0.01, lambda t: {"TCU_InputSpeed": 800 + 1000 * t, "TCU_Clutch1Speed": 0,
                                  "TCU_Clutch2Speed": 0, "TCU_GearTarget": 1,
                                  "TCU_GearActual": 1, "TCU_Counter": 0,
                                  "TCU_ShiftActive": 0, "TCU_LaunchActive": 1})
    add("ESP_1", 0.02, lambda t: {f"ESP_WheelSpeed_{w}": 3.6 for w in ("FL", "FR", "RL", "RR")})
    out.append(can.Message(timestamp=T0 + 0.5, arbitration_id=0x120, is_extended_id=False,
                           data=bytes(7), channel=0))
    for k in range(7):
        out.append(can.Message(timestamp=T0 + 0.1 * k + 2e-5, arbitration_id=0x7FF,
                               is_extended_id=False, data=b"\x01\x02", channel=0))
    for k in range(3):
        out.append(can.Message(timestamp=T0 + 0.2 * k + 3e-5, arbitration_id=0x555,
                               is_extended_id=False, data=b"\x00", channel=0))
    for k in range(2):
        out.append(can.Message(timestamp=T0 + 0.3 + 0.1 * k + 4e-5, is_error_frame=True,
                               arbitration_id=0, channel=0))
    out.sort(key=lambda m: m.timestamp)
    return out


def write(path: Path) -> Path:
    writer_cls = {".blf": can.BLFWriter, ".asc": can.ASCWriter, ".log": can.CanutilsLogWriter}
    with writer_cls[path.suffix](path) as writer:
        for m in rig_messages():
            writer.on_message_received(m)
    return path


N_DATA = 1000 + 100 + 100 + 50 + 1  # + the short ENG_1 frame


@pytest.fixture(scope="module")
def blf_log(tmp_path_factory):
    return write(tmp_path_factory.mktemp("decode_cli") / "launch.blf")


def test_summary_golden_lines(blf_log, capsys):
    assert main(["decode", str(blf_log)]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert lines[0] == f"log:      {blf_log}  (blf)"
    assert "frames:   1 263 read, 1 251 decoded" in lines
    assert N_DATA + 12 == 1263 and N_DATA == 1251
    assert "errors:   2 error frames, 0 remote frames" in lines
    assert ("unknown:  10 frames of 2 ids not in the DBC: 0x7FF (7), 0x555 (3)" in lines)
    assert ("DLC:      1 frames shorter than their DBC message, 1 signal values did not fit, "
            "0 frames longer" in lines)
    # the short frame is also a warning at the top, naming the message and the lengths seen
    assert lines[2] == (f"WARNING   {blf_log}: message ENG_1: 1 of 101 frames shorter than "
                        "the DBC's 8 bytes (7 bytes: 1); 1 signal values did not fit")
    # the rig map's quantities whose messages (TCU_2, ESP_2) this log lacks are named
    assert lines[3] == (f"WARNING   {blf_log}: 6 of 19 mapped quantities have no samples: "
                        "clutch1_torque (TCU_2.TCU_Clutch1Torque), clutch2_torque "
                        "(TCU_2.TCU_Clutch2Torque), clutch1_pressure (TCU_2.TCU_Clutch1Pressure), "
                        "clutch2_pressure (TCU_2.TCU_Clutch2Pressure), vehicle_speed "
                        "(ESP_2.ESP_VehicleSpeed), brake (ESP_2.ESP_BrakeSwitch) (is it the DBC "
                        "and map of this log?)")
    assert sum(line.startswith("WARNING") for line in lines) == 2
    table = {line.split()[0]: line.split() for line in lines if line.startswith(("ACC_", "ENG_",
                                                                                "TCU_", "ESP_"))}
    acc = table["ACC_Body.ACC_X"]
    assert acc[1:3] == ["g", "1000"]
    assert float(acc[3]) == pytest.approx(1000.0, rel=1e-3)  # 1 ms cycle (float time jitter)
    assert acc[4] == "0.000" and acc[5] == "0.999"
    assert table["ENG_1.ENG_Speed"][1:3] == ["rpm", "101"]
    assert table["ENG_1.ENG_Checksum"][2] == "100"  # byte 7 missing in the short frame
    assert table["ESP_1.ESP_WheelSpeed_FL"][1:3] == ["km/h", "50"]
    assert float(table["ESP_1.ESP_WheelSpeed_FL"][3]) == pytest.approx(50.0, rel=1e-3)
    assert re.search(r"^\d+ signals; times relative to the first frame at 1718184600\.", out,
                     re.M)


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_output_files_in_si(blf_log, tmp_path, suffix, capsys):
    out = tmp_path / f"decoded{suffix}"
    assert main(["decode", str(blf_log), "-o", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    frame = pd.read_csv(out, comment="#") if suffix == ".csv" else read_parquet_export(out)
    col = "TCU_1.TCU_InputSpeed [rad/s]"
    values = frame[col].dropna().to_numpy()
    expected = (800 + 1000 * np.arange(100) * 0.01) * 2 * np.pi / 60
    assert np.allclose(values, expected, atol=0.25 * 2 * np.pi / 60)
    assert "ACC_Body.ACC_X [m/s²]" in frame.columns


def test_wide_parquet_layout_reads_as_a_plain_table(blf_log, tmp_path, capsys):
    grouped, wide = tmp_path / "grouped.parquet", tmp_path / "wide.parquet"
    assert main(["decode", str(blf_log), "-o", str(grouped)]) == 0
    assert main(["decode", str(blf_log), "-o", str(wide), "--parquet-layout", "wide"]) == 0
    pd.testing.assert_frame_equal(pd.read_parquet(wide), read_parquet_export(grouped),
                                  check_exact=True)
    with pytest.raises(SystemExit):
        main(["decode", str(blf_log), "-o", str(wide), "--parquet-layout", "tall"])


def test_asc_and_candump_give_same_counts(tmp_path, capsys):
    for suffix in (".asc", ".log"):
        path = write(tmp_path / f"launch{suffix}")
        assert main(["decode", str(path)]) == 0
        out = capsys.readouterr().out
        assert "0x7FF (7)" in out and "1 frames shorter" in out


def test_wrong_dbc_and_bad_inputs(blf_log, tmp_path, capsys):
    other = tmp_path / "other.dbc"
    other.write_text('VERSION ""\nNS_ :\nBS_:\nBU_: A\nBO_ 1 X: 1 A\n'
                     ' SG_ S : 0|8@1+ (1,0) [0|0] "" A\n')
    assert main(["decode", str(blf_log), "--dbc", str(other)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: {other}: matches none of the 6 frame ids in ")
    assert main(["decode", str(tmp_path / "missing.blf")]) == 2
    assert "missing.blf" in capsys.readouterr().err
    assert main(["decode", str(blf_log), "-o", str(tmp_path / "x.xlsx")]) == 2
    assert "supported: .csv, .parquet, .mf4" in capsys.readouterr().err
    bad = tmp_path / "bad.dbc"
    bad.write_text('VERSION ""\nNS_ :\nBS_:\nBU_: A\nBO_ 1 X: 1 A\n SG_ S : 0|8@1+ (1,0 [0|0]\n')
    assert main(["decode", str(blf_log), "--dbc", str(bad)]) == 2
    assert f"error: {bad}:line 6" in capsys.readouterr().err


def test_channel_option(blf_log, capsys):
    """A Vector log's channels are named as Vector does: CAN1 (or 1) is the first."""
    assert main(["decode", str(blf_log), "--channel", "5"]) == 2  # nothing on CAN5
    assert "no data frames on channel CAN5; the log has channel(s) CAN1" in (
        capsys.readouterr().err)
    for name in ("1", "CAN1", "can1"):
        assert main(["decode", str(blf_log), "--channel", name]) == 0
        out = capsys.readouterr().out
        assert "frames:   1 263 read, 1 251 decoded" in out
        assert "channels: CAN1 (1 261 frames)" in out
    assert main(["decode", str(blf_log), "--channel", "0"]) == 2
    assert "counts its channels from CAN1" in capsys.readouterr().err
    assert main(["decode", str(blf_log), "--channel", "left"]) == 2
    assert "--channel 'left' is not a channel name" in capsys.readouterr().err


def test_subprocess_real_command(blf_log, tmp_path):
    out = tmp_path / "rec.mf4"
    proc = subprocess.run([sys.executable, "-m", "dctval", "decode", str(blf_log), "-o",
                           str(out)], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "errors:   2 error frames" in proc.stdout
    from asammdf import MDF

    with MDF(out) as mdf:
        speed = mdf.get("ENG_1.ENG_Speed")
        assert speed.unit == "rad/s"
        assert speed.samples[0] == pytest.approx(800 * 2 * np.pi / 60)


def test_one_dbc_per_bus(tmp_path, capsys):
    vehicle = tmp_path / "vehicle.dbc"
    vehicle.write_text('VERSION ""\nNS_ :\nBS_:\nBU_: VEH\nBO_ 288 VEH_Engine: 4 VEH\n'
                       ' SG_ VEH_Rpm : 0|16@1+ (0.25,0) [0|16383.75] "rpm" VEH\n')
    messages = rig_messages()  # channel 0; the same id 0x120 on channel 1 is the vehicle's
    messages += [can.Message(timestamp=T0 + 0.02 * k + 5e-5, arbitration_id=0x120,
                             is_extended_id=False, data=(4 * (1000 + k)).to_bytes(2, "little")
                             + bytes(2), channel=1) for k in range(50)]
    messages.sort(key=lambda m: m.timestamp)
    path = tmp_path / "two_buses.blf"
    with can.BLFWriter(path) as writer:
        for m in messages:
            writer.on_message_received(m)
    code = main(["decode", str(path), "--bus-dbc", "1", str(RIG_DBC), "--bus-dbc", "CAN2",
                 str(vehicle), "-o", str(tmp_path / "out.csv")])
    assert code == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[1:3] == [f"dbc:      {RIG_DBC}  (channel CAN1)",
                          f"dbc:      {vehicle}  (channel CAN2)"]
    assert "frames:   1 313 read, 1 301 decoded" in lines
    assert "unknown:  10 frames of 2 ids not in the DBC: 0x7FF@0 (7), 0x555@0 (3)" in lines
    frame = pd.read_csv(tmp_path / "out.csv", comment="#")
    rpm = frame["VEH_Engine.VEH_Rpm [rad/s]"].dropna().to_numpy()
    np.testing.assert_allclose(rpm, (1000 + np.arange(50)) * 2 * np.pi / 60)
    assert main(["decode", str(path), "--bus-dbc", "1", str(vehicle), "--channel", "1"]) == 2
    assert "do not combine it with --dbc or --channel" in capsys.readouterr().err
