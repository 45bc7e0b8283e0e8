"""Attribution on signals with known sources; bandwidth flags; JSON-ready output."""

import json

import numpy as np
import pytest

from dctval.app.diagnosis import diagnose
from dctval.core.recording import Recording, RecordingMetadata, Signal
from dctval.launch.detect import Launch
from dctval.spectral.attribution import mount_band_from_modes
from dctval.spectral.orders import shaft_angle

FS = 1000.0


def chirp_recording(seed=7, accel_rate=FS):
    rng = np.random.default_rng(seed)
    t = np.arange(int(4 * FS)) / FS
    omega = (1500 + 300 * t / 4.0) * 2 * np.pi / 60
    theta = shaft_angle(t, t, omega)
    ax = (0.5 * np.sin(2 * theta) + 0.6 * np.sin(2 * np.pi * 10.0 * t)
          + rng.normal(0, 0.02, t.size))
    step = int(FS / accel_rate)
    return Recording([Signal("engine_speed", t[::10], omega[::10], "rad/s"),
                      Signal("ACC.LongAccel", t[::step], ax[::step], "m/s²")],
                     metadata=RecordingMetadata(),
                     channel_map=_map())


def _map():
    from dctval.core.channels import ChannelMap
    return ChannelMap({"accel_x": "ACC.LongAccel", "engine_speed": "engine_speed"})


def test_chirped_order_and_fixed_resonance_are_both_named():
    diag = diagnose(chirp_recording(), launches=[])
    peaks = diag.peaks
    assert peaks, "expected peaks"
    assert all(p.signal == "ACC.LongAccel" for p in peaks)
    mount = [p for p in peaks if abs(p.frequency - 10.0) < 0.3]
    assert len(mount) == 1
    assert mount[0].source == "powertrain mount"
    assert mount[0].amplitude == pytest.approx(0.6, rel=0.03)
    in_sweep = [p for p in peaks if 50.5 < p.frequency < 59.5]
    assert in_sweep and all(p.source == "engine order 2" for p in in_sweep)
    assert "firing order" in in_sweep[0].reason
    # the tracker saw the order at its full amplitude along the sweep
    o2 = [o for o in diag.windows[0].orders if o["source"] == "engine order 2"][0]
    assert o2["median_amplitude"] == pytest.approx(0.5, rel=0.05)
    assert 50 < o2["frequency_min"] < o2["frequency_max"] < 60
    json.dumps(diag.to_dict())


def test_slow_signal_flagged_not_reported_as_no_peak():
    diag = diagnose(chirp_recording(accel_rate=50.0), launches=[])
    flags = diag.flags
    assert any("ACC.LongAccel at 50 Hz cannot show 60 Hz" in f for f in flags), flags
    assert not any(50 < p.frequency for p in diag.peaks)
    # the 10 Hz mount mode is still there below Nyquist
    assert any(p.source == "powertrain mount" for p in diag.peaks)


def test_unattributed_peak_is_listed():
    t = np.arange(int(3 * FS)) / FS
    ax = 0.4 * np.sin(2 * np.pi * 23.0 * t)
    rec = Recording([Signal("accel_x", t, ax, "m/s²")])
    diag = diagnose(rec, launches=[])
    p = [p for p in diag.peaks if abs(p.frequency - 23.0) < 0.5]
    assert p and p[0].source == "unattributed"
    assert "no known source" in p[0].reason


def _standstill_then_driving(broadband: float, mode: float = 0.5, seed: int = 2):
    """accel_z: idle noise for 2 s at standstill, then a 17 Hz mode plus broadband input."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(5 * FS)) / FS
    moving = t >= 2.0
    az = (0.01 * rng.normal(size=t.size)
          + moving * (mode * np.sin(2 * np.pi * 17.0 * t) + broadband * rng.normal(size=t.size)))
    return Recording([Signal("accel_z", t, az, "m/s²")])


def test_mount_band_from_modal_analysis_and_road():
    modes = [(1.2, 0.3, "body heave"), (16.0, 0.1, "powertrain pitch"),
             (18.0, 0.1, "powertrain bounce"), (45.0, 0.05, "wheel hop front")]
    assert mount_band_from_modes(modes) == pytest.approx((13.6, 20.7))
    launch = [Launch(start=2.0, end=3.0, lockup=True, index=0)]
    diag = diagnose(_standstill_then_driving(0.3), launches=launch, modes=modes)
    p17 = [p for p in diag.peaks if abs(p.frequency - 17.0) < 0.3][0]
    assert p17.source == "powertrain mount"
    assert "road excitation" in p17.alternatives
    road = diag.windows[0].road["accel_z"]
    # white noise 0.3 m/s² over 0.01 m/s² at standstill: the density ratio is about 30
    assert road.excited and 20 < road.ratio < 45
    assert any("modal analysis" in n for n in diag.notes)
    json.dumps(diag.to_dict())


def test_no_road_excitation_without_broadband_rise():
    launch = [Launch(start=2.0, end=3.0, lockup=True, index=0)]
    diag = diagnose(_standstill_then_driving(0.0, mode=0.05), launches=launch)
    road = diag.windows[0].road["accel_z"]
    # a 17 Hz mode alone raises a few bins; the band median stays at the standstill level
    assert not road.excited and road.ratio < 1.5
    assert not any(p.source == "road excitation" or "road excitation" in p.alternatives
                   for p in diag.peaks)


def _swept_launch(seed=3, order2=0.0, mode_x=0.0, mode_z=0.0, f_mode=10.0):
    """A launch-like engine sweep 800 → 1800 rpm in 1.5 s and accelerations with chosen parts."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(2.0 * FS)) / FS
    rpm = np.clip(800 + 1000 * t / 1.5, None, 1800)
    omega = rpm * 2 * np.pi / 60
    theta = shaft_angle(t, t, omega)
    mode = np.sin(2 * np.pi * f_mode * t) * np.exp(-0.5 * t)
    ax = order2 * np.sin(2 * theta) + mode_x * mode + rng.normal(0, 0.02, t.size)
    az = 0.7 * order2 * np.sin(2 * theta + 1) + mode_z * mode + rng.normal(0, 0.02, t.size)
    return Recording([Signal("engine_speed", t[::10], omega[::10], "rad/s"),
                      Signal("accel_x", t, ax, "m/s²"), Signal("accel_z", t, az, "m/s²")])


def test_noise_and_a_resonance_get_no_order_labels():
    # a fixed 10 Hz mode that the order 0.5 and 1 lines sweep through, in sensor noise
    diag = diagnose(_swept_launch(mode_x=1.0, mode_z=0.5), launches=[])
    assert not [p for p in diag.peaks if p.source.startswith("engine order")]
    orders = diag.windows[0].orders
    assert orders and all(not o["present"] for o in orders)
    # noise scores about 1 against its own floor
    assert max(o["snr"] for o in orders) < 2.0
    mode = [p for p in diag.peaks if abs(p.frequency - 10.0) < 0.6]
    assert {p.source for p in mode} == {"powertrain mount"}


def test_swept_order_is_one_entry_with_its_ripple_folded_in():
    diag = diagnose(_swept_launch(order2=0.5), launches=[])
    x = [p for p in diag.peaks if p.quantity == "accel_x"]
    o2 = [p for p in x if p.source == "engine order 2"]
    assert len(o2) == 1 and o2[0].kind == "order"
    assert o2[0].amplitude == pytest.approx(0.5, rel=0.05)
    lo, hi = o2[0].frequency_range
    # frame centres run from 0.25 s (967 rpm) to the 1800 rpm plateau
    assert lo == pytest.approx(2 * (800 + 1000 * 0.25 / 1.5) / 60, abs=0.2)
    assert hi == pytest.approx(60.0, abs=0.1)
    assert o2[0].merged >= 1            # the sweep leaves ripple peaks in one windowed FFT
    # nothing else is listed on the sweep, and no spurious low orders appear
    assert not [p for p in x if p is not o2[0] and lo <= p.frequency <= hi]
    assert not [p for p in diag.peaks if p.source in ("engine order 0.5", "engine order 1")]


def test_same_mode_in_x_and_z_is_the_mount_in_x_alone_the_shuffle():
    both = diagnose(_swept_launch(mode_x=1.0, mode_z=0.4, f_mode=7.8), launches=[])
    near = [p for p in both.peaks if abs(p.frequency - 7.8) < 0.6]
    assert {p.quantity for p in near} == {"accel_x", "accel_z"}
    assert {p.source for p in near} == {"powertrain mount"}
    assert "accel_z peaks at" in [p for p in near if p.quantity == "accel_x"][0].reason
    alone = diagnose(_swept_launch(mode_x=1.0, f_mode=7.8), launches=[])
    near = [p for p in alone.peaks if abs(p.frequency - 7.8) < 0.6]
    assert [(p.quantity, p.source) for p in near] == [("accel_x", "driveline shuffle")]


def test_only_the_top_peaks_are_listed_and_the_rest_counted():
    t = np.arange(int(3 * FS)) / FS
    freqs = [23.0, 31.0, 67.0, 83.0, 97.0, 131.0, 157.0, 173.0]
    ax = sum((1.0 - 0.1 * i) * np.sin(2 * np.pi * f * t) for i, f in enumerate(freqs))
    rec = Recording([Signal("accel_x", t, ax, "m/s²")])
    diag = diagnose(rec, launches=[], max_peaks=3)
    listed = sorted(round(p.frequency) for p in diag.peaks)
    assert listed == [23, 31, 67]
    assert sorted(round(p.frequency) for p in diag.minor_peaks) == [83, 97, 131, 157, 173]
    assert diag.to_dict()["minor_peaks"] == 5
