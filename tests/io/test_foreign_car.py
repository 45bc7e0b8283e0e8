"""``dctval decode -o`` on a production car's log decoded with a DBC full of free-text units,
and the wrong-DBC warnings (issue 10)."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from foreign_car import ACCEL, START, foreign_messages, write_foreign_car

from dctval.cli import main
from dctval.core.channels import load_channel_map
from dctval.io.decode import load_recording
from dctval.io.export_layout import read_parquet_export


@pytest.fixture(scope="module")
def car(tmp_path_factory):
    return write_foreign_car(tmp_path_factory.mktemp("foreign"))


def _decode(capsys, *argv) -> tuple[int, list[str], str]:
    code = main(["decode", *map(str, argv)])
    captured = capsys.readouterr()
    return code, captured.out.splitlines(), captured.err


@pytest.mark.parametrize("suffix", [".csv", ".parquet", ".mf4"])
def test_decode_o_with_free_text_units(car, tmp_path, capsys, suffix) -> None:
    log, dbc, cmap = car
    out = tmp_path / f"car{suffix}"
    code, lines, err = _decode(capsys, log, "--dbc", dbc, "--map", cmap, "-o", out)
    assert code == 0, err
    assert lines[-1] == f"wrote {out}"
    # the 7-byte ABS_208 frames are the only warning; every mapped quantity has samples
    warnings = [x for x in lines if x.startswith("WARNING")]
    assert len(warnings) == 1 and "message ABS_208: 20 of 20 frames shorter" in warnings[0]
    if suffix == ".mf4":
        from asammdf import MDF

        with MDF(out) as mdf:
            def get(name):
                s = mdf.get(name)
                return s.timestamps, s.samples, s.unit
            t, accel, unit = get("ESP_2.LongAccel")
            assert unit == "m/s²"
            start = mdf.header.start_time.timestamp()
            _, selector, sel_unit = get("TCU_1.SelectorPos")
            assert sel_unit == "8 - parking,7 - rear,6 - N,5 - D"
            _, temp, temp_unit = get("EMS_1.CoolantTemp")
            _, wheel, wheel_unit = get("WHL_1.WhlSpdFL")
    else:
        frame = (pd.read_csv(out, comment="#") if suffix == ".csv"
                 else read_parquet_export(out))
        col = {c.split(" [")[0]: c for c in frame.columns}
        t_all = frame["time [s]"].to_numpy()

        def get(name):
            values = frame[col[name]].to_numpy()
            keep = ~np.isnan(values)
            return t_all[keep], values[keep], col[name].split(" [", 1)[1][:-1]
        t, accel, unit = get("ESP_2.LongAccel")
        assert unit == "m/s²"
        _, selector, sel_unit = get("TCU_1.SelectorPos")
        assert sel_unit == "8 - parking,7 - rear,6 - N,5 - D"
        _, temp, temp_unit = get("EMS_1.CoolantTemp")
        _, wheel, wheel_unit = get("WHL_1.WhlSpdFL")
        _, gear_hold, hold_unit = get("ABS_208.ASC_GearHoldRequest")
        assert hold_unit == "1-TCL,3-ASC,4-Requested,5-Hold and L/U"
        np.testing.assert_array_equal(gear_hold, 3.0)
        assert col["EMS_1.EngineRunning"] == "EMS_1.EngineRunning [flag]"
        assert col["TCU_1.ModeSwitch"] == "TCU_1.ModeSwitch [M/D]"
        if suffix == ".csv":
            header = out.read_text(encoding="utf-8").splitlines()[0]
            start = float(header.split("start_time = ")[1].split(" s POSIX")[0])
        else:
            import pyarrow.parquet as pq

            start = json.loads(pq.read_schema(out).metadata[b"dctval"])["start_time"]
    # the mapped acceleration is flipped to x forward and in SI; raw codes stay raw
    np.testing.assert_allclose(accel, ACCEL, atol=0.005)
    np.testing.assert_array_equal(selector, 5.0)
    assert temp_unit == "K"
    np.testing.assert_allclose(temp, 90 + 273.15)
    assert wheel_unit == "rad/s"                     # rpm of the wheel, as an angular speed
    np.testing.assert_allclose(wheel[-1], ACCEL * 1.98 / 0.3, atol=0.1 * 2 * math.pi / 60)
    # times: relative to the first frame, the absolute start alongside, within 1 µs
    esp = [m.timestamp for m in foreign_messages() if m.arbitration_id == 209]
    assert abs(start - START) < 1e-6
    assert np.max(np.abs(start + t - np.array(esp))) < 1e-6
    assert len(np.unique(t)) == len(esp) == 100


def test_foreign_quantities_and_the_sign_flip(car) -> None:
    log, dbc, cmap = car
    rec = load_recording(log, dbc, cmap)
    assert rec.quantity("accel_x").values.mean() == pytest.approx(ACCEL, abs=0.005)
    assert rec["ESP_2.LongAccel"].values.mean() == pytest.approx(-ACCEL, abs=0.005)
    v = rec.quantity("vehicle_speed")
    assert v.unit == "m/s" and v.values[-1] == pytest.approx(ACCEL * 1.98, abs=0.01)
    assert rec.quantity("engine_speed").unit == "rad/s"
    np.testing.assert_array_equal(rec.quantity("gear").values, 1.0)
    assert rec.quantity("brake").unit == "1"        # ON/OFF is no unit: a raw 0/1


def test_wheel_speed_in_rpm_mapped_as_a_speed_is_a_warning_not_a_crash(car, tmp_path,
                                                                       capsys) -> None:
    log, dbc, _ = car
    cmap = tmp_path / "bad.map.toml"
    cmap.write_text('[channels]\n# wheel speeds\nwheel_speed_fl = "WHL_1.WhlSpdFL"\n',
                    encoding="utf-8")
    out = tmp_path / "x.csv"
    code, lines, _ = _decode(capsys, log, "--dbc", dbc, "--map", cmap, "-o", out,
                             "--fail-on-warning")
    assert code == 1                                # written, but a warning
    assert out.is_file()
    warning = next(x for x in lines if "wheel_speed_fl" in x)
    assert warning == (f"WARNING   {cmap}:line 3, key channels.wheel_speed_fl: signal "
                       "'WHL_1.WhlSpdFL' has unit 'rpm' (rad/s, 1 / [time]) but quantity "
                       "'wheel_speed_fl' needs m/s (a speed); give the right unit in the map "
                       "(wheel_speed_fl = { signal = \"WHL_1.WhlSpdFL\", unit = \"…\" })")


def test_wrong_dbc_whose_ids_collide(car, tmp_path, capsys) -> None:
    """The rig DBC on the foreign log: no id matches? then an error; some collide? warnings."""
    log, dbc, _ = car
    # a DBC of another car whose ids happen to collide with this log's, and its map
    other = tmp_path / "other_car.dbc"
    other.write_text('VERSION ""\nNS_ :\nBS_:\nBU_: X\n'
                     'BO_ 201 MOT_1: 8 X\n SG_ Rpm : 8|16@1+ (1,0) [0|8000] "rpm" X\n'
                     ' SG_ Temp : 0|8@1+ (1,0) [0|120] "degC" X\n'
                     'BO_ 300 MOT_2: 8 X\n SG_ Torque : 0|16@1+ (1,0) [0|500] "Nm" X\n',
                     encoding="utf-8")
    other_map = tmp_path / "other_car.map.toml"
    other_map.write_text('[channels]\nengine_speed = "MOT_1.Rpm"\n'
                         'engine_torque = "MOT_2.Torque"\n', encoding="utf-8")
    code, lines, _ = _decode(capsys, log, "--dbc", other, "--map", other_map,
                             "--fail-on-warning")
    assert code == 1
    warnings = [x.removeprefix("WARNING   ") for x in lines if x.startswith("WARNING")]
    assert f"{log}: 1 of 2 mapped quantities have no samples: engine_torque (MOT_2.Torque) " \
           "(is it the DBC and map of this log?)" in warnings
    oor = next(w for w in warnings if "outside the DBC's [min, max]" in w)
    assert oor.startswith(f"{log}: 2 signal(s) with more than 5% of their samples outside")
    assert "MOT_1.Rpm (100%)" in oor and "MOT_1.Temp (" in oor


def test_out_of_range_under_five_percent_is_no_warning(tmp_path, capsys) -> None:
    import can

    db_text = ('VERSION ""\nNS_ :\nBS_:\nBU_: X\nBO_ 16 M: 1 X\n'
               ' SG_ S : 0|8@1+ (1,0) [0|200] "" X\n')
    dbc = tmp_path / "m.dbc"
    dbc.write_text(db_text, encoding="utf-8")
    for bad, warned in ((5, False), (6, True)):      # of 100 samples
        log = tmp_path / f"m{bad}.blf"
        with can.BLFWriter(log) as w:
            for k in range(100):
                w.on_message_received(can.Message(timestamp=START + k * 0.01, data=bytes(
                    [250 if k < bad else 100]), arbitration_id=16, is_extended_id=False))
        code, lines, _ = _decode(capsys, log, "--dbc", dbc, "--fail-on-warning")
        assert code == int(warned), bad
        assert any("1 signal(s) with more than 5%" in x for x in lines) == warned


def test_bus_names_of_a_vector_log_and_the_map_channel(car, tmp_path, capsys) -> None:
    log, dbc, cmap = car
    code, lines, _ = _decode(capsys, log, "--bus-dbc", "1", dbc, "--map", cmap)
    assert code == 0
    assert f"dbc:      {dbc}  (channel CAN1)" in lines
    assert any(x.startswith("channels: CAN1 (") for x in lines)
    cmap2 = tmp_path / "on_can2.map.toml"
    cmap2.write_text('[channels]\nengine_speed = { signal = "EngineSpeed", channel = "CAN2" }\n',
                     encoding="utf-8")
    assert load_channel_map(cmap2).entries["engine_speed"].channel == "CAN2"
    code, lines, _ = _decode(capsys, log, "--dbc", dbc, "--map", cmap2)
    assert any("1 of 1 mapped quantities have no samples: engine_speed (EngineSpeed on "
               "channel CAN2)" in x for x in lines if x.startswith("WARNING"))


def test_diagnose_and_compare_name_the_missing_quantities(car, tmp_path, capsys) -> None:
    log, dbc, _ = car
    cmap = tmp_path / "partial.map.toml"
    cmap.write_text('[channels]\nengine_speed = "EMS_1.EngineSpeed"\n'
                    'accelerator_pedal = "EMS_1.PedalPosition"\n'        # not in this DBC
                    'clutch1_torque = "TCU_9.Clutch1Torque"\n', encoding="utf-8")
    missing = ("2 of 3 mapped quantities have no samples: accelerator_pedal "
               "(EMS_1.PedalPosition), clutch1_torque (TCU_9.Clutch1Torque)")
    main(["diagnose", str(log), "--dbc", str(dbc), "--map", str(cmap)])
    out = capsys.readouterr().out
    assert f"WARNING   {log}: {missing}" in out
    code = main(["compare", str(log), "--dbc", str(dbc), "--map", str(cmap), "--no-figures",
                 "-o", str(tmp_path / "report")])
    out = capsys.readouterr().out
    assert code == 1
    assert ("note: no launch detected in the log (mapped quantities with no samples: "
            "accelerator_pedal, clutch1_torque): nothing to compare") in out
    assert f"{log}: {missing}" in out
