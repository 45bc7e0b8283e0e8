"""Find the launches (starts from standstill) in a recording.

A launch starts at the accelerator-pedal onset; without a pedal signal at the launch-clutch
torque onset; without either when the vehicle leaves standstill. It ends at clutch lock-up:
the first time the slip |master − slave| stays below ``LaunchConfig.lockup_slip`` for at least
``LaunchConfig.lockup_hold`` (100 ms) with the slave turning. A launch that does not lock up
within ``LaunchConfig.max_launch_duration`` (or whose car stops again first) ends there with
``lockup=False``; the car counts as stopped again only after ``LaunchConfig.restop_hold``
(0.5 s) back under ``standstill_speed``, so a dip of the speed (a roll-back, wheelspin) does
not end a launch. A log may hold any number of launches; the next one is only sought once the
car is standing again.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dctval.core.recording import Recording
from dctval.launch.config import DEFAULT_CONFIG, LaunchConfig

WHEELS = ("wheel_speed_fl", "wheel_speed_fr", "wheel_speed_rl", "wheel_speed_rr")


@dataclass(frozen=True)
class Launch:
    """One launch.

    Attributes
    ----------
    start
        Onset time [s] (same time base as the recording's signals).
    end
        Lock-up time, or where the launch was cut off without lock-up [s].
    lockup
        Whether the launch clutch locked up.
    index
        Number of the launch in the recording, from 0.
    onset
        What marked the start: ``"accelerator_pedal"``, ``"clutch1_torque"`` /
        ``"clutch2_torque"`` or ``"vehicle_speed"``.
    """

    start: float
    end: float
    lockup: bool
    index: int
    onset: str = "accelerator_pedal"

    @property
    def duration(self) -> float:
        """``end − start`` [s]."""
        return self.end - self.start


def vehicle_speed_signal(rec: Recording) -> tuple[np.ndarray, np.ndarray, str] | None:
    """Vehicle speed [m/s]: ``vehicle_speed``, else the mean of the logged wheel speeds.

    Returns
    -------
    (t, v, source) or None
        Times [s], speed [m/s] and the quantity (or ``"mean wheel speed"``) it came from.
    """
    if rec.has_quantity("vehicle_speed"):
        s = rec.quantity("vehicle_speed")
        if len(s) >= 2:
            return s.t, s.values.astype(np.float64), "vehicle_speed"
    wheels = [rec.quantity(w) for w in WHEELS if rec.has_quantity(w)]
    wheels = [w for w in wheels if len(w) >= 2]
    if not wheels:
        return None
    t = wheels[0].t
    v = np.nanmean([w.interp(t) for w in wheels], axis=0)
    return t, v, "mean wheel speed"


def _on_grid(rec: Recording, quantity: str, grid: np.ndarray) -> np.ndarray | None:
    if not rec.has_quantity(quantity):
        return None
    s = rec.quantity(quantity)
    if len(s) < 2:
        return None
    return s.interp(grid)


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start and end (exclusive) indices of the runs of True in ``mask``."""
    padded = np.concatenate([[False], mask, [False]]).astype(np.int8)
    d = np.diff(padded)
    return np.flatnonzero(d == 1), np.flatnonzero(d == -1)


def _span(rec: Recording) -> tuple[float, float] | None:
    spans = [(s.t[0], s.t[-1]) for s in rec if len(s) >= 2]
    if not spans:
        return None
    return min(a for a, _ in spans), max(b for _, b in spans)


def detect_launches(rec: Recording, config: LaunchConfig | None = None) -> list[Launch]:
    """Every launch from standstill in ``rec``.

    Parameters
    ----------
    rec
        A decoded test or a simulation (canonical quantities, see :mod:`dctval.core.channels`).
    config
        Thresholds; :data:`~dctval.launch.config.DEFAULT_CONFIG` by default.

    Returns
    -------
    list of Launch
        In time order; empty when the recording holds no launch.
    """
    cfg = config or DEFAULT_CONFIG
    span = _span(rec)
    if span is None:
        return []
    n = int(np.floor((span[1] - span[0]) * cfg.detect_rate)) + 1
    grid = span[0] + np.arange(n) / cfg.detect_rate

    speed_src = vehicle_speed_signal(rec)
    speed = None
    if speed_src is not None:
        speed = np.interp(grid, speed_src[0], speed_src[1], left=np.nan, right=np.nan)
    clutch = cfg.launch_clutch
    pedal = _on_grid(rec, "accelerator_pedal", grid)
    torque = _on_grid(rec, f"clutch{clutch}_torque", grid)
    if pedal is not None:
        active, onset = pedal > cfg.pedal_threshold, "accelerator_pedal"
    elif torque is not None:
        active, onset = np.abs(torque) > cfg.clutch_torque_threshold, f"clutch{clutch}_torque"
    elif speed is not None:
        active, onset = speed > cfg.standstill_speed, "vehicle_speed"
    else:
        return []
    standstill = (speed < cfg.standstill_speed) if speed is not None else np.ones(n, bool)

    master = _on_grid(rec, "engine_speed", grid)
    slave = _on_grid(rec, f"clutch{clutch}_speed", grid)
    lock_starts = lock_ends = np.zeros(0, dtype=int)
    if master is not None and slave is not None:
        locked = (np.abs(master - slave) < cfg.lockup_slip) & (slave > cfg.lockup_min_speed)
        lock_starts, lock_ends = _runs(locked)
        keep = (lock_ends - lock_starts) >= int(round(cfg.lockup_hold * cfg.detect_rate))
        lock_starts, lock_ends = lock_starts[keep], lock_ends[keep]

    edges = np.flatnonzero(active[1:] & ~active[:-1]) + 1
    max_len = int(round(cfg.max_launch_duration * cfg.detect_rate))
    launches: list[Launch] = []
    cursor = 0
    for i in edges:
        if i < cursor:
            continue
        if onset == "vehicle_speed":
            # back-date to the last sample where the car was still truly at rest
            rest = np.flatnonzero(speed[cursor:i] <= 0.1 * cfg.standstill_speed)
            i_start = cursor + rest[-1] if rest.size else i
        else:
            if not (standstill[i] or (speed is not None and np.isnan(speed[i]))):
                continue
            i_start = i
        stop = min(i_start + max_len, n - 1)
        # a car that stops again before lock-up (stands for restop_hold) ends the launch
        # there; a dip under standstill_speed (wheelspin, a creep on a slope) does not
        moving = np.flatnonzero(~standstill[i_start:stop + 1])
        if speed is not None and moving.size:
            i_moving = i_start + int(moving[0])
            starts, ends = _runs(standstill[i_moving:stop + 1])
            hold = max(int(round(cfg.restop_hold * cfg.detect_rate)), 1)
            long_enough = (ends - starts >= hold) | (i_moving + ends > stop)
            if long_enough.any():
                stop = i_moving + int(starts[np.argmax(long_enough)])
        k = np.searchsorted(lock_starts, i_start)
        if k < lock_starts.size and lock_starts[k] <= stop:
            i_end, lockup = int(lock_starts[k]), True
        else:
            i_end, lockup = stop, False
            if master is None or slave is None:
                released = np.flatnonzero(~active[i_start:stop + 1])
                if released.size:
                    i_end = i_start + int(released[0])
        if i_end <= i_start:
            continue
        launches.append(Launch(float(grid[i_start]), float(grid[i_end]), lockup,
                               len(launches), onset))
        # the next launch needs the car standing again
        if speed is not None:
            rest = np.flatnonzero(standstill[i_end:])
            cursor = i_end + int(rest[0]) if rest.size else n
        else:
            idle = np.flatnonzero(~active[i_end:])
            cursor = i_end + int(idle[0]) if idle.size else n
    return launches
