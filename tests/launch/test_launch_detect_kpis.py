"""Launch detection and KPIs on synthetic recordings with known answers."""

import dataclasses
import math

import numpy as np
import pytest
from conftest import clutch_torque, make_launch_recording, master_speed, slave_speed
from scipy.integrate import quad

from dctval.core.recording import Recording, Signal
from dctval.launch.config import DEFAULT_CONFIG
from dctval.launch.detect import detect_launches
from dctval.launch.kpis import launch_kpis, launch_table


def test_two_launches_found_with_lockup(two_launches):
    launches = detect_launches(two_launches)
    assert len(launches) == 2
    for launch, ts in zip(launches, (1.0, 9.0), strict=True):
        assert launch.lockup
        assert launch.onset == "accelerator_pedal"
        # pedal 0 → 0.3 in 0.1 s crosses 0.05 after 1/60 s
        assert launch.start == pytest.approx(ts + 0.1 / 6, abs=0.011)
        # lock-up at ts + 1.5; slip closes at 153 rad/s², < 2 rad/s 13 ms before
        assert launch.end == pytest.approx(ts + 1.5, abs=0.02)
    assert [x.index for x in launches] == [0, 1]


def test_onset_falls_back_to_clutch_torque_then_speed():
    rec = make_launch_recording(pedal=False)
    launches = detect_launches(rec)
    assert [x.onset for x in launches] == ["clutch1_torque"] * 2
    assert launches[0].start == pytest.approx(1.0, abs=0.02)
    rec = make_launch_recording(pedal=False, tcu_torque=False)
    launches = detect_launches(rec)
    assert [x.onset for x in launches] == ["vehicle_speed"] * 2
    # the slave (and so the car) starts moving 0.2 s after the pedal
    assert launches[0].start == pytest.approx(1.2, abs=0.03)
    assert all(x.lockup for x in launches)


def test_lockup_hold_and_threshold_are_configurable(two_launches):
    strict = dataclasses.replace(DEFAULT_CONFIG, lockup_slip=0.01)
    launches = detect_launches(two_launches, strict)
    # the synthetic slip is exactly 0 after lock-up, so a tiny threshold moves the end little
    assert launches[0].end == pytest.approx(2.5, abs=0.01)
    short = dataclasses.replace(DEFAULT_CONFIG, max_launch_duration=1.0)
    launches = detect_launches(two_launches, short)
    assert len(launches) == 2 and not launches[0].lockup
    assert launches[0].duration == pytest.approx(1.0, abs=0.01)


def test_no_launch_in_a_standing_log():
    t = np.arange(0, 5, 0.01)
    rec = Recording([Signal("engine_speed", t, np.full_like(t, 85.0), "rad/s"),
                     Signal("clutch1_speed", t, np.zeros_like(t), "rad/s"),
                     Signal("vehicle_speed", t, np.zeros_like(t), "m/s"),
                     Signal("accelerator_pedal", t, np.zeros_like(t), "1")])
    assert detect_launches(rec) == []
    assert launch_table(rec) == []
    assert detect_launches(Recording()) == []


def test_pedal_press_while_driving_is_not_a_launch():
    t = np.arange(0, 6, 0.01)
    ped = np.where((t > 2) & (t < 4), 0.5, 0.0)
    rec = Recording([Signal("vehicle_speed", t, np.full_like(t, 15.0), "m/s"),
                     Signal("accelerator_pedal", t, ped, "1")])
    assert detect_launches(rec) == []


def test_kpis_match_analytic_answers(two_launches):
    launch = detect_launches(two_launches)[0]
    k = launch_kpis(two_launches, launch)
    ts = 1.0
    assert k["starting_time"] == pytest.approx(launch.end - launch.start)
    assert k["clutch_torque_source"] == "tcu"
    assert k["jerk_source"] == "accelerometer"

    def power(t):
        return clutch_torque(t, ts) * abs(master_speed(t, ts) - slave_speed(t, ts))

    expected, _ = quad(power, launch.start, launch.end, points=[1.2, 1.3, 1.5], limit=200)
    assert k["slip_work"] == pytest.approx(expected, rel=0.01)
    # peak power: T = 120 and Δω = 190 - slave(1.5) at the flare peak, near t = ts + 0.5
    tt = np.linspace(ts, ts + 1.5, 150001)
    assert k["max_slip_power"] == pytest.approx(np.max(power(tt)), rel=0.01)
    assert k["engine_flare"] == pytest.approx(30.0, abs=0.5)
    # v = ω_s·r/16.8: 10 km/h at ω_s = 149.6 rad/s → t = 0.2 + 1.3·149.6/160
    t10 = 0.2 + 1.3 * (10 / 3.6 * 16.8 / 0.312) / 160.0
    assert k["time_to_10kmh"] + launch.start - ts == pytest.approx(t10, abs=0.03)
    t20 = 1.5 + ((20 / 3.6 * 16.8 / 0.312) - 160.0) / 60.0
    assert k["time_to_20kmh"] + launch.start - ts == pytest.approx(t20, abs=0.03)
    assert k["speed_at_lockup"] == pytest.approx(160 / 16.8 * 0.312, rel=0.01)
    # the car starts to accelerate when the slave turns: 0.2 s after the pedal
    assert k["response_delay"] + launch.start - ts == pytest.approx(0.2, abs=0.06)
    # the 0.3 m/s² 5 Hz shuffle that rings from lock-up (τ = 0.6 s); the window starts at the
    # detected lock-up, up to 20 ms late, when the ring has decayed by 3 %
    assert k["shuffle_frequency"] == pytest.approx(5.0, rel=0.03)
    assert k["shuffle_amplitude"] == pytest.approx(0.3, rel=0.10)
    assert "shuffle" not in "; ".join(k["warnings"])
    # the synthetic acceleration steps up by 2.29 m/s² when the slave starts turning and drops
    # by 1.17 m/s² at lock-up; through the same low-pass the jerk peaks scale with the steps
    assert k["max_jerk_x"] > 150
    assert k["max_jerk_x_end"] / k["max_jerk_x"] == pytest.approx(1.17 / 2.29, rel=0.12)
    assert k["max_jerk_x"] > k["rms_jerk_x"] > 0
    for key in ("awx_rms", "awz_rms", "mtvv_x", "mtvv_z", "vdv_x", "vdv_z"):
        assert math.isfinite(k[key]) and k[key] > 0
    # a_z = 0.2 sin(2π·10 t) once moving: Wk(10 Hz) = 0.988
    assert k["awz_rms"] == pytest.approx(0.988 * 0.2 / np.sqrt(2), rel=0.15)


def test_a_launch_without_shuffle_reports_none_and_says_why():
    rec = make_launch_recording(starts=(1.0,), duration=8.0, shuffle_amplitude=0.0)
    (k,) = launch_table(rec)
    assert math.isnan(k["shuffle_frequency"]) and math.isnan(k["shuffle_amplitude"])
    assert "shuffle not computed: no shuffle oscillation found" in "; ".join(k["warnings"])
    # the rest of the launch is unaffected
    assert math.isfinite(k["response_delay"]) and math.isfinite(k["max_jerk_x"])


def test_estimated_clutch_torque_and_speed_jerk_are_labelled():
    rec = make_launch_recording(tcu_torque=False, accelerometer=False)
    launch = detect_launches(rec)[0]
    with pytest.warns(UserWarning, match="Nyquist 25 Hz"):
        k = launch_kpis(rec, launch)
    assert k["clutch_torque_source"] == "estimated"
    assert k["jerk_source"] == "vehicle_speed"
    assert "bandwidth limited" in "; ".join(k["warnings"])
    assert math.isnan(k["max_jerk_z"]) and math.isnan(k["awz_rms"])
    # engine torque was made as 100 + 0.2·dω/dt, so the estimate is exactly 100 N·m
    def power(t):
        return 100.0 * abs(master_speed(t, 1.0) - slave_speed(t, 1.0))
    expected, _ = quad(power, launch.start, launch.end, points=[1.2, 1.5], limit=200)
    assert k["slip_work"] == pytest.approx(expected, rel=0.03)
