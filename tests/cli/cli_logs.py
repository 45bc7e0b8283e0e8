"""Logs for the CLI tests, made here with the encode team's writer (no files copied)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dctval.core.recording import Recording, Signal

START = 1718184600.0  # absolute time of t = 0 [s]


def standstill_recording(duration: float = 3.0, seed: int = 0) -> Recording:
    """A car idling at standstill: no launch in it."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, 1e-3)

    def sig(name: str, values: np.ndarray, unit: str) -> Signal:
        return Signal(name, t, values, unit)

    idle = 800 * 2 * np.pi / 60
    return Recording([
        sig("engine_speed", idle + 0.5 * rng.standard_normal(t.size), "rad/s"),
        sig("engine_torque", 15 + 0 * t, "N·m"),
        sig("accelerator_pedal", 0 * t, "1"),
        sig("clutch1_speed", 0 * t, "rad/s"),
        sig("clutch2_speed", 0 * t, "rad/s"),
        sig("clutch1_torque", 0 * t, "N·m"),
        sig("gear", 1 + 0 * t, "1"),
        sig("accel_x", 0.02 * rng.standard_normal(t.size), "m/s²"),
        sig("accel_y", 0 * t, "m/s²"),
        sig("accel_z", 0.02 * rng.standard_normal(t.size), "m/s²"),
        sig("vehicle_speed", 0 * t, "m/s"),
    ])


def write_standstill_log(path: Path, seed: int = 0) -> Path:
    """Encode :func:`standstill_recording` with the bundled rig DBC into ``path``."""
    from dctval.core.channels import load_channel_map
    from dctval.core.resources import default_channel_map, default_dbc
    from dctval.io.dbc import load_dbc
    from dctval.io.encode import encode_recording, write_log

    dbc = load_dbc(default_dbc())
    cmap = load_channel_map(default_channel_map())
    frames = encode_recording(standstill_recording(seed=seed), dbc, cmap, seed=seed,
                              start_time=START)
    write_log(frames, path)
    return path


def write_corrupt_log(path: Path) -> Path:
    """Bytes that are not a BLF file, under a .blf name."""
    path.write_bytes(b"this is not a BLF file\x00" * 40)
    return path
