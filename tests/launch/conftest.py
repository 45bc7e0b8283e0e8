"""Synthetic launch recordings with known answers (canonical names, SI units)."""

import numpy as np
import pytest

from dctval.core.recording import Recording, Signal

OVERALL = 16.8          # first gear × final drive [1]
RADIUS = 0.312          # tyre radius [m]


def master_speed(t, ts):
    """Clutch master speed [rad/s]: idle, flare to 190, down to 160 at lock-up, then +60/s."""
    t_lock = ts + 1.5
    return np.select(
        [t < ts, t < ts + 0.5, t < t_lock, t < ts + 4.0, t < ts + 6.0],
        [85.0, 85.0 + 210.0 * (t - ts), 190.0 - 30.0 * (t - ts - 0.5),
         160.0 + 60.0 * (t - t_lock), 310.0 - 155.0 * (t - ts - 4.0)],
        85.0)


def slave_speed(t, ts):
    """Clutch slave speed [rad/s]: 0, linear to 160 at lock-up, then the master's."""
    t_lock = ts + 1.5
    return np.where(t < ts + 0.2, 0.0,
                    np.where(t < t_lock, 160.0 * (t - ts - 0.2) / 1.3,
                             np.where(t < ts + 6.0, master_speed(t, ts), 0.0)))


def clutch_torque(t, ts):
    """Launch-clutch torque [N·m]: ramp to 120 in 0.3 s, held to the end of the launch."""
    return np.where(t < ts, 0.0, np.where(t < ts + 0.3, 400.0 * (t - ts),
                                          np.where(t < ts + 4.0, 120.0, 0.0)))


def make_launch_recording(starts=(1.0, 9.0), duration=16.0, fs=1000.0, seed=0,
                          accelerometer=True, pedal=True, tcu_torque=True,
                          shuffle_amplitude=0.3):
    rng = np.random.default_rng(seed)
    t = np.arange(int(duration * fs)) / fs
    wm = np.full_like(t, 85.0)
    ws = np.zeros_like(t)
    tq = np.zeros_like(t)
    ped = np.zeros_like(t)
    for ts in starts:
        span = (t >= ts - 0.5) & (t < ts + 7.5)
        wm[span] = master_speed(t[span], ts)
        ws[span] = slave_speed(t[span], ts)
        tq[span] = clutch_torque(t[span], ts)
        ped[span] = np.clip((t[span] - ts) / 0.1, 0, 1) * 0.3 * (t[span] < ts + 4.0)
    v = ws / OVERALL * RADIUS
    a = np.gradient(v, t)
    shuffle = np.zeros_like(t)
    for ts in starts:
        tl = ts + 1.5
        on = t >= tl
        shuffle[on] += (shuffle_amplitude * np.exp(-(t[on] - tl) / 0.6)
                        * np.sin(2 * np.pi * 5.0 * (t[on] - tl)))
    ax = a + shuffle + 0.05 * np.sin(2 * np.pi * 55.0 * t) + rng.normal(0, 0.01, t.size)
    az = 0.2 * np.sin(2 * np.pi * 10.0 * t) * (v > 0.1) + rng.normal(0, 0.01, t.size)
    sigs = [Signal("engine_speed", t, wm, "rad/s"), Signal("clutch1_speed", t, ws, "rad/s"),
            Signal("engine_torque", t, 100.0 + 0.2 * np.gradient(wm, t), "N·m")]
    # vehicle speed as an ESP would log it: 50 Hz
    sigs.append(Signal("vehicle_speed", t[::20], v[::20], "m/s"))
    if tcu_torque:
        sigs.append(Signal("clutch1_torque", t[::10], tq[::10], "N·m"))
    if pedal:
        sigs.append(Signal("accelerator_pedal", t[::10], ped[::10], "1"))
    if accelerometer:
        sigs += [Signal("accel_x", t, ax, "m/s²"), Signal("accel_z", t, az, "m/s²")]
    return Recording(sigs)


@pytest.fixture
def two_launches():
    return make_launch_recording()
