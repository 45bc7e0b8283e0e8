"""Long logs: launches found in a cheap first pass, only their windows decoded in full."""

from __future__ import annotations

import numpy as np
import pytest

from dctval.app import long_log
from dctval.app.long_log import launch_windows, load_log
from dctval.core.channels import load_channel_map
from dctval.core.recording import Recording, Signal
from dctval.core.resources import default_channel_map, default_dbc
from dctval.io.decode import load_recording
from dctval.launch.detect import detect_launches

T_LAUNCH, T_LOCK = 30.0, 31.5  # [s] pedal onset and lock-up inside 90 s of idle and cruise
START = 1_718_000_000.0  # [s] POSIX time of t = 0


def _long_recording() -> Recording:
    """Idle 30 s, a launch locking up at 31.5 s, cruise, a stop at ~65 s, idle to 90 s."""
    fs = 200.0
    t = np.arange(int(90 * fs)) / fs
    idle = 85.0  # [rad/s]
    master = np.where(t < T_LAUNCH, idle,
                      np.where(t < T_LOCK, idle + 75 * (t - T_LAUNCH) / 1.5, 160.0))
    slave = np.clip(160 * (t - T_LAUNCH - 0.2) / 1.3, 0, None)
    slave = np.where(t < T_LOCK, slave, master)
    stop = np.clip((t - 60.0) / 5.0, 0, 1)  # brake to standstill between 60 and 65 s
    slave = slave * (1 - stop)
    master = np.where(t > 60.0, np.maximum(idle, master * (1 - stop)), master)
    v = slave / 16.8 * 0.312
    torque = np.where((t >= T_LAUNCH) & (t < 60.0), np.minimum(400 * (t - T_LAUNCH), 120.0),
                      0.0)
    pedal = np.where((t >= T_LAUNCH) & (t < 60.0), 0.3, 0.0)
    ax = np.gradient(v, t)
    sig = [("engine_speed", master, "rad/s"), ("clutch1_speed", slave, "rad/s"),
           ("clutch1_torque", torque, "N·m"), ("engine_torque", torque + 5, "N·m"),
           ("accel_x", ax, "m/s²"), ("vehicle_speed", v, "m/s"),
           ("accelerator_pedal", pedal, "1")]
    return Recording([Signal(n, t, x, u) for n, x, u in sig])


@pytest.fixture(scope="module")
def long_blf(tmp_path_factory):
    from dctval.io.dbc import load_dbc
    from dctval.io.encode import encode_recording, write_log

    frames = encode_recording(_long_recording(), load_dbc(default_dbc()),
                              load_channel_map(default_channel_map()), seed=2,
                              start_time=START)
    path = tmp_path_factory.mktemp("long") / "day.blf"
    write_log(frames, path)
    return path


def test_launch_windows_merge_and_pad() -> None:
    class L:
        def __init__(self, start, end):
            self.start, self.end = start, end

    assert launch_windows([L(10, 12), L(16, 20), L(40, 41)], 3, 3) == \
        [(7, 23), (37, 44)]


def test_two_passes_find_the_launch_and_decode_only_its_window(long_blf) -> None:
    whole = load_recording(long_blf)
    assert long_log.estimate_frames(long_blf) == sum(
        whole.metadata.counts.get(k, 0) for k in ("frames_read",))
    rec = load_log(long_blf, threshold=10_000, chunk_frames=4096)
    info = rec.metadata.extra["long_log"]
    assert info["frames"] == whole.metadata.counts["frames_read"]
    assert info["launches"] == 1
    (a, b), = info["windows"]
    # the window is the launch ± the margins, a small part of the 90 s log
    assert a == pytest.approx(whole.metadata.start_time + T_LAUNCH - 3.0, abs=0.05)
    assert b == pytest.approx(whole.metadata.start_time + T_LOCK + 3.0, abs=0.05)
    assert info["decoded_frames"] < 0.15 * info["frames"]
    # the same launch as decoding everything
    full, = detect_launches(whole)
    windowed, = detect_launches(rec)
    assert windowed.lockup and full.lockup
    assert windowed.start == pytest.approx(full.start, abs=1e-3)
    assert windowed.end == pytest.approx(full.end, abs=1e-3)
    # every signal holds exactly the whole decode's samples inside the window
    assert rec.names == whole.names
    for sig in whole:
        inside = (sig.t >= a) & (sig.t <= b)
        np.testing.assert_array_equal(rec[sig.name].t, sig.t[inside])
        np.testing.assert_array_equal(rec[sig.name].values, sig.values[inside])
    # the reader's counts are the whole file's: nothing lost is hidden
    assert rec.metadata.extra["read_counts"] == whole.metadata.extra["read_counts"]
    assert any("long log" in line for line in rec.provenance)


def test_short_logs_decode_exactly_as_before(long_blf) -> None:
    whole = load_recording(long_blf)
    rec = load_log(long_blf)  # far below the default threshold
    assert "long_log" not in rec.metadata.extra
    assert rec.names == whole.names
    for sig in whole:
        np.testing.assert_array_equal(rec[sig.name].values, sig.values)
    assert rec.metadata.counts == whole.metadata.counts


def test_diagnose_of_a_long_log_reads_the_launch_window_only(long_blf, monkeypatch,
                                                            capsys) -> None:
    """The CLI hook: above the threshold, ``diagnose`` finds the launch from two passes."""
    import json

    from dctval.cli import main

    monkeypatch.setattr(long_log, "LONG_LOG_FRAMES", 10_000)
    calls = []
    real = long_log.launch_windows
    monkeypatch.setattr(long_log, "launch_windows",
                        lambda launches: calls.append(len(launches)) or real(launches))
    assert main(["diagnose", str(long_blf), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert calls == [1]  # the two-pass path ran and found one launch
    launch, = out["launches"]
    assert launch["start"] == pytest.approx(START + T_LAUNCH, abs=0.05)
    assert launch["end"] == pytest.approx(START + T_LOCK, abs=0.1)
