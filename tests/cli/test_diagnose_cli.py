"""``dctval diagnose`` end to end: a synthetic launch encoded to a real BLF with the rig DBC."""

import json

import numpy as np
import pytest

from dctval.cli import main
from dctval.core.channels import load_channel_map
from dctval.core.recording import Recording, Signal
from dctval.core.resources import default_channel_map, default_dbc


def _launch_recording(launch: bool = True) -> Recording:
    fs = 1000.0
    t = np.arange(int(6 * fs)) / fs
    ts, tl = 1.0, 2.5
    master = np.where(t < ts, 85.0, np.where(t < tl, 85 + 75 * (t - ts) / 1.5,
                                             160 + 40 * (t - tl)))
    slave = np.clip(160 * (t - ts - 0.2) / 1.3, 0, None)
    slave = np.where(t < tl, slave, master)
    if not launch:
        master, slave = np.full_like(t, 85.0), np.zeros_like(t)
    v = slave / 16.8 * 0.312
    torque = np.where(t < ts, 0.0, np.minimum(400 * (t - ts), 120.0)) if launch else 0 * t
    pedal = np.where(t >= ts, 0.3, 0.0) if launch else 0 * t
    rng = np.random.default_rng(4)
    ax = np.gradient(v, t) + 0.3 * np.sin(2 * np.pi * 10 * t) + rng.normal(0, 0.01, t.size)
    az = 0.1 * np.sin(2 * np.pi * 2 * master / (2 * np.pi) * t) + rng.normal(0, 0.01, t.size)
    sig = [("engine_speed", master, "rad/s"), ("clutch1_speed", slave, "rad/s"),
           ("clutch1_torque", torque, "N·m"), ("engine_torque", torque + 5, "N·m"),
           ("accel_x", ax, "m/s²"), ("accel_z", az, "m/s²"), ("vehicle_speed", v, "m/s"),
           ("accelerator_pedal", pedal, "1")]
    return Recording([Signal(n, t, x, u) for n, x, u in sig])


def _write_blf(rec: Recording, path) -> None:
    from dctval.io.dbc import load_dbc
    from dctval.io.encode import encode_recording, write_log

    frames = encode_recording(rec, load_dbc(default_dbc()),
                              load_channel_map(default_channel_map()), seed=1)
    write_log(frames, path)


@pytest.mark.slow
def test_diagnose_json_on_a_blf_with_one_launch(tmp_path, capsys):
    log = tmp_path / "launch.blf"
    _write_blf(_launch_recording(), log)
    plots = tmp_path / "plots"
    assert main(["diagnose", str(log), "--json", "--plot", str(plots)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["launches"]) == 1
    k = out["launches"][0]
    for key in ("start", "end", "starting_time", "slip_work", "max_jerk_x", "max_jerk_z",
                "max_jerk_z_end"):
        assert key in k
    assert k["start"] == pytest.approx(1.0, abs=0.03)
    assert k["end"] == pytest.approx(2.5, abs=0.05)
    assert k["clutch_torque_source"] == "tcu" and k["jerk_source"] == "accelerometer"
    assert k["slip_work"] > 0
    assert any(abs(p["frequency"] - 10) < 0.6 and p["source"] == "powertrain mount"
               for p in out["peaks"])
    pngs = sorted(p.name for p in plots.glob("*.png"))
    assert any("spectrogram" in n for n in pngs) and any("spectrum" in n for n in pngs)


@pytest.mark.slow
def test_diagnose_no_launch_is_a_message_not_an_error(tmp_path, capsys):
    log = tmp_path / "idle.blf"
    _write_blf(_launch_recording(launch=False), log)
    assert main(["diagnose", str(log)]) == 0
    assert "no launch found" in capsys.readouterr().out
    assert main(["diagnose", str(log), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["launches"] == []
    assert any("no launch" in n for n in out["notes"])


def test_missing_log_is_one_line_error(tmp_path, capsys):
    assert main(["diagnose", str(tmp_path / "nope.blf")]) == 2
    assert "log file not found" in capsys.readouterr().err


# -- the production-car sample (logs_sample/generate_production.py) ------------------------
ROOT = __import__("pathlib").Path(__file__).resolve().parents[2]
PRODUCTION = ROOT / "logs_sample" / "production_dct_launch.blf"
PRODUCTION_ARGS = ["--dbc", str(ROOT / "dbc" / "production_dct.dbc"),
                   "--map", str(ROOT / "dbc" / "production_dct.map.toml")]


def _diagnose_json(capsys, log, *extra):
    assert main(["diagnose", str(log), *PRODUCTION_ARGS, "--json", *extra]) == 0
    return json.loads(capsys.readouterr().out)


def _check_against_truth(out, truth):
    (k,) = out["launches"]
    assert k["start"] == pytest.approx(truth["onset"], abs=0.05)
    assert k["starting_time"] == pytest.approx(truth["starting_time"], abs=0.1)
    assert k["jerk_band_x"] == pytest.approx(truth["jerk_band_x"], rel=1e-6)
    assert k["jerk_band"]["max_jerk_x"] == k["jerk_band_x"]
    assert k["max_jerk_x"] == pytest.approx(truth["max_jerk_x"], rel=0.30)
    # every gear change of the simulation, in the launches' time base
    assert len(out["shifts"]) == len(truth["shifts"])
    for got, want in zip(out["shifts"], truth["shifts"], strict=True):
        assert (got["from_gear"], got["to_gear"], got["kind"]) == \
            (want["from_gear"], want["to_gear"], want["kind"])
        assert got["time"] == pytest.approx(want["time"], abs=0.1)
        # the speed ratio moves through the model's inertia phase and settles within the
        # clamp (50 Hz quantised speeds, the driveline's shuffle after the clamp)
        inertia = want["inertia_phase"][1] - want["inertia_phase"][0]
        assert 0.8 * inertia <= got["duration"] <= inertia + 0.55, (got, want)
    return k


def test_production_sample_recovers_the_true_starting_time_and_jerk(capsys):
    truth = json.loads(PRODUCTION.with_suffix(".truth.json").read_text())
    out = _diagnose_json(capsys, PRODUCTION)
    k = _check_against_truth(out, truth)
    # no clutch speeds logged: lock-up from the settling engine / wheel speed ratio
    assert k["lockup_evidence"] == "speed_ratio" and k["jerk_source"] == "vehicle_speed"
    assert k["clutch_torque_source"] == "estimated"
    # the ESP accelerometer's sign and coarse steps stay out of it; 7-byte frames are reported
    assert any("shorter than the DBC" in w for w in out["data_warnings"])
    # with this car's own parameter file: a slave speed from output shaft × gear ratio
    out = _diagnose_json(capsys, PRODUCTION, "--params",
                         str(ROOT / "dctval" / "model" / "presets" / "compact_dct.toml"))
    k = _check_against_truth(out, truth)
    assert k["lockup_evidence"] == "derived_slave_speed"
    assert "output_shaft_speed" in out["derived_signals"]["clutch1_speed"]
    assert k["slip_work"] == pytest.approx(truth["slip_work"], rel=0.25)


def test_production_sample_text_names_evidence_band_and_derived_signals(capsys):
    assert main(["diagnose", str(PRODUCTION), *PRODUCTION_ARGS]) == 0
    text = capsys.readouterr().out
    assert "lock-up from speed_ratio" in text and "jerk_band_x" in text
    assert "derived signal accel_x_from_speed: derived from d/dt of " \
        "ESP_Dynamics.VehicleSpeed" in text


@pytest.mark.slow
def test_production_sample_regenerated_from_todays_model(tmp_path, capsys):
    """The generator follows the model (a shifting model adds its 1→2 shift to the truth):
    diagnose recovers whatever the model does today."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "generate_production", ROOT / "logs_sample" / "generate_production.py")
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    truth = gen.generate(tmp_path)
    log = tmp_path / PRODUCTION.name
    assert log.stat().st_size < 300_000
    assert json.loads(log.with_suffix(".truth.json").read_text()) == \
        json.loads(json.dumps(truth))
    _check_against_truth(_diagnose_json(capsys, log), truth)


def _production_launch_and_shift() -> Recording:
    """A launch (lock-up 2.5 s) and a 1→2 upshift whose ratio moves from 3.9 to 4.3 s,
    gear signal at 4.1 s, as canonical quantities for the production DBC."""
    fs = 1000.0
    t = np.arange(int(7 * fs)) / fs
    r1, r2 = 3.5 * 4.8 / 0.312, 2.087 * 4.8 / 0.312            # [rad/m]
    v = 2.0 * np.clip(t - 1.2, 0, None)
    r = np.interp(t, [0, 3.9, 4.3, 7], [r1, r1, r2, r2])
    slipping = np.interp(t, [0, 1.0, 1.5, 2.5, 7], [85, 85, 190, r1 * v[2500], 0])
    engine = np.where(t < 2.5, slipping, r * v)
    gear = np.where(t < 4.1, 1.0, 2.0)
    sig = [("engine_speed", engine, "rad/s"), ("vehicle_speed", v, "m/s"),
           ("accelerator_pedal", np.where(t >= 1.0, 0.3, 0.0), "1"), ("gear", gear, "1"),
           ("engine_torque", np.where(t >= 1.0, 120.0, 5.0), "N·m")]
    sig += [(f"wheel_speed_{c}", v * (1.01 if c[0] == "f" else 1.0), "m/s")
            for c in ("fl", "fr", "rl", "rr")]
    return Recording([Signal(n, t, x, u) for n, x, u in sig])


def test_diagnose_lists_shifts_in_the_launches_time_base(tmp_path, capsys):
    from dctval.io.dbc import load_dbc
    from dctval.io.encode import encode_recording, write_log

    frames = encode_recording(_production_launch_and_shift(), load_dbc(PRODUCTION_ARGS[1]),
                              load_channel_map(PRODUCTION_ARGS[3]), seed=3,
                              start_time=1.7e9)
    log = tmp_path / "shift.blf"
    write_log(frames, log)
    out = _diagnose_json(capsys, log)
    (k,) = out["launches"]
    assert k["end"] - k["start"] == pytest.approx(1.5, abs=0.05)
    (shift,) = out["shifts"]
    assert (shift["from_gear"], shift["to_gear"], shift["kind"]) == (1, 2, "upshift")
    assert shift["time"] - k["start"] == pytest.approx(3.1, abs=0.03)
    # the 3 % bands around the two ratios are left at 3.93 s and reached at 4.28 s
    assert shift["duration"] == pytest.approx(0.35, abs=0.05)
    assert main(["diagnose", str(log), *PRODUCTION_ARGS]) == 0
    text = capsys.readouterr().out
    assert "1 → 2  upshift" in text and "duration" in text


def test_a_vehicle_file_gives_the_ratios(tmp_path, capsys):
    vehicle = tmp_path / "car.toml"
    vehicle.write_text('[vehicle]\ngear_ratios = [3.5, 2.087, 1.343]\nfinal_drive = 4.8\n'
                       'tyre = "225/45 R17"\n')
    out = _diagnose_json(capsys, PRODUCTION, "--params", str(vehicle))
    (k,) = out["launches"]
    assert k["lockup_evidence"] == "derived_slave_speed" and str(vehicle) in k["lockup_detail"]
    truth = json.loads(PRODUCTION.with_suffix(".truth.json").read_text())
    assert k["starting_time"] == pytest.approx(truth["starting_time"], abs=0.1)
    vehicle.write_text('[vehicle]\ngear_ratios = [3.5, 2.087]\nfinal_drive = [4.8]\n'
                       'tyre = "225/45"\n')
    assert main(["diagnose", str(PRODUCTION), *PRODUCTION_ARGS, "--params", str(vehicle)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "car.toml" in err and "vehicle.tyre" in err
