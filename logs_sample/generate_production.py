#!/usr/bin/env python3
"""Regenerate the production-car sample ``logs_sample/production_dct_launch.blf`` (synthetic).

The launch model (``dctval.model.simulate``, bundled preset, scenario ``flat``) drives a
launch (and the 1→2 shift once the model shifts); its signals are put on the bus the way a
production DCT car's gateway logger sees them, with ``dbc/production_dct.dbc`` and
``dbc/production_dct.map.toml``:

* engine (crankshaft) speed at 100 Hz, averaged over a 10 ms segment as an ECU computes it;
  engine torque, accelerator pedal;
* engaged gear, output-shaft speed, the TCU's "clutch slipping" flag (it clears
  :data:`FLAG_CLEAR_DELAY` after the clutch has closed: it covers micro-slip), at 50 Hz, in a
  message whose frames carry 7 of its 8 bytes (the checksum in byte 7 never arrives);
* four wheel speeds and the ESP vehicle speed at 50 Hz in 0.01 km/h steps, with seeded
  sensor noise (:data:`WHEEL_NOISE`, :data:`SPEED_NOISE`);
* the ESP's longitudinal acceleration at 50 Hz in 0.15 m/s² steps with the OPPOSITE sign;
* no accelerometer module, no clutch speeds, no clutch torques; free-text units
  (``RPM``, ``kph``, ``m/s/s``, ``%``).

Beside it, ``production_dct_launch.truth.json`` holds what the simulation knows: the true
onset, lock-up and starting time (from the model's own clutch speeds), the max longitudinal
jerk over the band that the log's vehicle speed holds (the band ``dctval diagnose`` reports as
``jerk_band_x``), and the gear changes. Tests compare ``diagnose`` of the log with it.

    python logs_sample/generate_production.py            # into logs_sample/
    python logs_sample/generate_production.py -o /tmp/x

Deterministic: the same seed, dctval version and libraries give identical bytes.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
STEM = "production_dct_launch"
DBC = ROOT / "dbc" / "production_dct.dbc"
MAP = ROOT / "dbc" / "production_dct.map.toml"

#: Seed of the sensor noise and the bus timing.
SEED = 7
#: Simulated time [s] (pedal onset at the preset's driver.launch_delay).
DURATION = 6.0
#: Scenario of the model run.
SCENARIO = "flat"
#: Absolute start of the log (2024-06-13 14:00:00 UTC) [s since the epoch].
START_TIME = 1718287200.0
#: White noise of each wheel speed [m/s] (1 σ) and of the ESP vehicle speed [m/s].
WHEEL_NOISE = 0.004
SPEED_NOISE = 0.001
#: White noise of the ESP's longitudinal acceleration sensor [m/s²].
ACCEL_NOISE = 0.02
#: Segment over which the ECU averages the crankshaft speed [s].
SEGMENT = 0.010
#: The TCU's slip flag clears this long after the slip has closed [s].
FLAG_CLEAR_DELAY = 1.0
#: Slip above which the TCU counts the clutch as slipping [rad/s].
FLAG_SLIP = 1.0
#: Frame id of the message sent with 7 of its 8 bytes.
SHORT_MESSAGE = "TCM_Status"


def production_recording(sim, params, seed: int = SEED):
    """The production profile's signals (``Message.Signal``, SI) from a simulation."""
    from dctval.core.recording import Recording, Signal

    rng = np.random.default_rng(seed)
    t = sim["engine_speed"].t
    fs = 1.0 / float(np.median(np.diff(t)))
    crank = sim["crank_speed"] if "crank_speed" in sim.names else sim["engine_speed"]
    n = max(int(round(SEGMENT * fs)), 1)
    engine = np.convolve(crank.values, np.ones(n) / n, mode="full")[:t.size]  # causal average
    engine[:n] = crank.values[:n]
    gear = np.round(sim["gear"].values).astype(float)
    ratios = {1: params.gears.first.ratio, 2: params.gears.second.ratio}
    if "output_shaft_speed" in sim.names:
        output = sim["output_shaft_speed"].values
    else:
        # the engaged gear's output shaft: its input shaft (clutch 1 odd, clutch 2 even gears)
        # over the gear ratio
        odd = (gear.astype(int) % 2 == 1) | (gear < 1)
        shaft = np.where(odd, sim["clutch1_speed"].values, sim["clutch2_speed"].values)
        output = shaft / np.array([ratios.get(int(g), ratios[1]) for g in gear])
    transmission = np.array([ratios.get(int(g), np.nan) for g in gear])
    slip = np.abs(sim["slip_speed"].values) if "slip_speed" in sim.names else \
        np.abs(sim["engine_speed"].values - sim["clutch1_speed"].values)
    torque = sim["clutch1_torque"].values if "clutch1_torque" in sim.names else np.ones(t.size)
    slipping = (slip > FLAG_SLIP) & (torque > 5.0)
    flag = slipping.copy()
    delay = int(round(FLAG_CLEAR_DELAY * fs))
    for i in np.flatnonzero(slipping[:-1] & ~slipping[1:]):
        flag[i + 1:i + 1 + delay] = True
    brake = (sim["brake"].values > 0.02).astype(float)
    sigs = [
        Signal("ECM_Engine.EngineSpeed", t, engine, "rad/s"),
        Signal("ECM_Engine.EngineTorque", t, sim["engine_torque"].values, "N·m"),
        Signal("ECM_Engine.EngineTorqueRequested", t, sim["engine_torque"].values, "N·m"),
        Signal("ECM_Engine.AccelPedal", t, sim["accelerator_pedal"].values, "1"),
        Signal("TCM_Status.GearEngaged", t, gear, "1"),
        Signal("TCM_Status.GearTarget", t, gear, "1"),
        Signal("TCM_Status.OutputShaftSpeed", t, output, "rad/s"),
        Signal("TCM_Status.ClutchSlipping", t, flag.astype(float), "1"),
        Signal("TCM_Status.SelectorPosition", t, np.full(t.size, 8.0), "1"),
        Signal("TCM_Status.TransmissionRatio", t, np.nan_to_num(transmission), "1"),
        Signal("ESP_Dynamics.VehicleSpeed", t,
               sim["vehicle_speed"].values + rng.normal(0, SPEED_NOISE, t.size), "m/s"),
        Signal("ESP_Dynamics.LongAccel", t,
               -(sim["accel_x"].values + rng.normal(0, ACCEL_NOISE, t.size)), "m/s²"),
        Signal("ESP_Dynamics.BrakeSwitch", t, brake, "1"),
    ]
    for corner in ("fl", "fr", "rl", "rr"):
        v = sim[f"wheel_speed_{corner}"].values + rng.normal(0, WHEEL_NOISE, t.size)
        sigs.append(Signal(f"ESP_WheelSpeeds.WheelSpeed{corner.upper()}", t,
                           np.clip(v, 0.0, None), "m/s"))
    return Recording(sigs)


def _model_shifts(sim) -> list[dict]:
    """The model's own shift events: the gear signal changes at the end of the inertia phase
    (``time``); the ratio moves during the inertia phase, from the end of the torque phase
    (torque-phase start + the strategy's ``torque_phase_time``) to ``inertia_phase_end``."""
    from dctval.model.params_toml import load_params

    torque_phase = load_params().shift.torque_phase_time
    out = []
    for ev in sim.metadata.extra.get("shift_events", []):
        start = ev["torque_phase_start"] + torque_phase
        out.append({"time": START_TIME + ev["inertia_phase_end"], "from_gear": ev["from"],
                    "to_gear": ev["to"],
                    "kind": "upshift" if ev["to"] > ev["from"] else "downshift",
                    "torque_phase_start": START_TIME + ev["torque_phase_start"],
                    "inertia_phase": [START_TIME + start, START_TIME + ev["inertia_phase_end"]]})
    return out


def truth(sim, log_kpis) -> dict:
    """What the simulation knows, over the band the log's jerk was computed over."""
    from dctval.core.recording import Recording
    from dctval.launch.detect import detect_launches
    from dctval.launch.kpis import launch_kpis
    (launch,) = detect_launches(sim)[:1]
    band = log_kpis.jerk_band_x
    # the vehicle's own longitudinal motion (no pitch × g in it, as a speed signal has none)
    motion = Recording([sim[q] for q in ("vehicle_speed", "accelerator_pedal", "engine_speed",
                                         "clutch1_speed")])
    k_motion = launch_kpis(motion, launch, warn=False, jerk_bands={"x": band})
    k_body = launch_kpis(sim, launch, warn=False, jerk_bands={"x": band})
    return {
        "note": "synthetic: the launch model's own values (see generate_production.py)",
        "time_origin": START_TIME,
        "onset": START_TIME + launch.start,
        "lockup": START_TIME + launch.end,
        "starting_time": launch.duration,
        "model_lockup_time": sim.metadata.extra.get("lockup_time"),
        "jerk_band_x": band,
        "max_jerk_x": k_motion.max_jerk_x,
        "max_jerk_x_accelerometer": k_body.max_jerk_x,
        "slip_work": k_body.slip_work,
        "shifts": _model_shifts(sim),
        "scenario": SCENARIO, "duration": DURATION, "seed": SEED,
    }


def generate(out_dir: Path = HERE, *, seed: int = SEED, duration: float = DURATION) -> dict:
    """Simulate, encode, write the BLF and the truth JSON; returns the truth."""
    import warnings

    from dctval.core.channels import load_channel_map
    from dctval.io.dbc import load_dbc
    from dctval.io.decode import load_recording
    from dctval.io.encode import encode_recording, write_log
    from dctval.launch.detect import detect_launches
    from dctval.launch.kpis import launch_kpis
    from dctval.model.params_toml import load_params
    from dctval.model.simulate import simulate

    params = load_params()
    sim = simulate(SCENARIO, params, duration=duration, seed=seed, progress=False)
    prod = production_recording(sim, params, seed)
    dbc = load_dbc(DBC)
    frames = encode_recording(prod, dbc, load_channel_map(MAP), seed=seed,
                              start_time=START_TIME, sampling="hold")
    short = dbc.get_message_by_name(SHORT_MESSAGE).frame_id
    sel = frames.arbitration_id == short
    frames.dlc[sel] = 7
    frames.data[np.ix_(sel, np.arange(7, frames.data.shape[1]))] = 0
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{STEM}.blf"
    tmp = out_dir / f".{STEM}.tmp.blf"
    write_log(frames, tmp)
    os.replace(tmp, path)
    rec = load_recording(path, [DBC], MAP)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        log_kpis = launch_kpis(rec, detect_launches(rec)[0], warn=False)
    result = truth(sim, log_kpis)
    result["frames"] = len(frames)
    text = json.dumps(result, indent=2) + "\n"
    tmp = out_dir / f".{STEM}.truth.json.tmp"
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, out_dir / f"{STEM}.truth.json")
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--out", type=Path, default=HERE, help="output folder")
    parser.add_argument("--seed", type=int, default=SEED)
    parser.add_argument("--duration", type=float, default=DURATION, help="simulated time [s]")
    args = parser.parse_args(argv)
    tic = time.monotonic()
    result = generate(args.out, seed=args.seed, duration=args.duration)
    print(f"{STEM}.blf: {result['frames']} frames; true starting time "
          f"{result['starting_time']:.3f} s, max jerk {result['max_jerk_x']:.2f} m/s³ over "
          f"0-{result['jerk_band_x']:.3g} Hz, {len(result['shifts'])} shift(s) "
          f"({time.monotonic() - tic:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
