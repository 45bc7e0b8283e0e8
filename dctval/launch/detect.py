"""Find the launches (starts from standstill) in a recording.

A launch starts at the accelerator-pedal onset; without a pedal signal at the launch-clutch
torque onset; without either when the vehicle leaves standstill. Only a start from
standstill is a launch (a pedal press or kickdown while rolling is not); an onset within
``LaunchConfig.rollback_window`` of a standstill at no more than ``rollback_speed`` still is
(a creep, or a roll-back on a hill that an unsigned wheel speed reads as forward speed). It
ends at clutch lock-up, found from the best evidence the recording holds
(:mod:`.lockup`): with a (mapped or derived) slave speed the first time the slip
|master − slave| stays below ``LaunchConfig.lockup_slip`` for at least
``LaunchConfig.lockup_hold`` (100 ms) with the slave turning; else when engine speed /
driven-wheel speed settles; else when the TCU's slip flag clears. A launch that does not lock up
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
from dctval.launch.lockup import (
    DriveRatios,
    derived_slave_speed,
    driven_wheel_speed,
    is_derived,
    settled_ratio_lockup,
    slip_flag_lockup,
)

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
    lockup_evidence
        What lock-up was sought from (:data:`~dctval.launch.lockup.EVIDENCE`, or ``"none"``).
    lockup_detail
        How, in one line (signals, tolerance, ratio source).
    settled_ratio
        With ``speed_ratio`` evidence: engine speed / driven-wheel speed at lock-up [rad/m].
    """

    start: float
    end: float
    lockup: bool
    index: int
    onset: str = "accelerator_pedal"
    lockup_evidence: str = "clutch_speed"
    lockup_detail: str = ""
    settled_ratio: float = float("nan")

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


class _Evidence:
    """The lock-up evidence of one recording on the detection grid (best first)."""

    def __init__(self, rec: Recording, grid: np.ndarray, cfg: LaunchConfig,
                 ratios: DriveRatios | None) -> None:
        self.cfg, self.grid = cfg, grid
        self.kind, self.detail = "none", "no clutch, shaft or wheel speed nor slip flag logged"
        self.master = _on_grid(rec, "engine_speed", grid)
        self.lock_starts = self.lock_ends = np.zeros(0, dtype=int)
        q = f"clutch{cfg.launch_clutch}_speed"
        slave_sig = None
        if rec.has_quantity(q):
            source = rec.quantity_source(q)
            slave_sig = rec.quantity(q)
            kind = "derived_slave_speed" if is_derived(rec[source]) else "clutch_speed"
            how = rec[source].source.signal if kind != "clutch_speed" else source
        else:
            slave_sig = derived_slave_speed(rec, cfg, ratios)
            kind = "derived_slave_speed"
            how = slave_sig.source.signal if slave_sig is not None else ""
        if self.master is not None and slave_sig is not None and len(slave_sig) >= 2:
            slave = slave_sig.interp(grid)
            slip = np.abs(self.master - slave)
            limit = cfg.lockup_slip
            if kind == "derived_slave_speed":
                # a derived slave speed carries the error of its ratios and tyre radius
                limit = np.maximum(cfg.lockup_slip, cfg.ratio_tolerance * np.abs(self.master))
            locked = (slip < limit) & (slave > cfg.lockup_min_speed)
            starts, ends = _runs(locked)
            keep = (ends - starts) >= int(round(cfg.lockup_hold * cfg.detect_rate))
            self.lock_starts, self.lock_ends = starts[keep], ends[keep]
            self.kind = kind
            self.detail = (f"engine_speed vs {q} ({how}): slip below {cfg.lockup_slip:g} rad/s"
                           + (f" or {100 * cfg.ratio_tolerance:g} %" if kind != "clutch_speed"
                              else "") + f" for {cfg.lockup_hold:g} s")
            return
        if self.master is not None and driven_wheel_speed(rec) is not None:
            self.kind = "speed_ratio"
            return
        self.flag = _on_grid(rec, "clutch_slipping", grid)
        if self.flag is not None:
            self.kind = "slip_flag"
            self.flag_name = rec.quantity_source("clutch_slipping")

    def _ratio(self, i_start: int, stop: int, rec: Recording
               ) -> tuple[int | None, str, float, str] | None:
        if self.master is None:
            return None
        t0, t1 = self.grid[i_start], self.grid[stop]
        w = driven_wheel_speed(rec, t0, t1)     # the axle that pulls in this launch
        if w is None:
            return None
        cfg = self.cfg
        wheel = np.interp(self.grid, w[0], w[1], left=np.nan, right=np.nan)
        found = settled_ratio_lockup(self.grid, self.master, wheel, i_start, stop, cfg)
        detail = (f"engine_speed / {w[2]} settled within ±{100 * cfg.ratio_tolerance:g} % "
                  f"for {cfg.ratio_hold:g} s")
        if found is None:
            return None, detail + ": never settled", float("nan"), "speed_ratio"
        i, r_star = found
        return i, f"{detail} at {r_star:.4g} rad/m", r_star, "speed_ratio"

    def find(self, i_start: int, stop: int, rec: Recording
             ) -> tuple[int | None, str, float, str]:
        """Lock-up index in [i_start, stop] (or None), the detail line, the settled ratio and
        the evidence used."""
        cfg = self.cfg
        nan = float("nan")
        if self.kind in ("clutch_speed", "derived_slave_speed"):
            k = np.searchsorted(self.lock_starts, i_start)
            if k < self.lock_starts.size and self.lock_starts[k] <= stop:
                return int(self.lock_starts[k]), self.detail, nan, self.kind
            if self.kind == "derived_slave_speed":
                # ratios or a tyre radius a few % off keep a derived slave from ever meeting
                # the engine speed; the speed ratio needs neither
                found = self._ratio(i_start, stop, rec)
                if found is not None and found[0] is not None:
                    return (found[0], f"the derived slave speed never met engine_speed "
                            f"({self.detail}): check the ratios; {found[1]}", found[2],
                            "speed_ratio")
            return None, self.detail, nan, self.kind
        if self.kind == "speed_ratio":
            found = self._ratio(i_start, stop, rec)
            if found is not None:
                return found[0], found[1] + " (no clutch speeds)", found[2], found[3]
        if self.kind == "slip_flag":
            hold = max(int(round(cfg.lockup_hold * cfg.detect_rate)), 1)
            i = slip_flag_lockup(self.flag, i_start, stop, hold)
            detail = (f"TCU slip flag {self.flag_name} cleared for {cfg.lockup_hold:g} s "
                      "(a TCU may clear it late: it covers micro-slip)")
            return i, detail, nan, self.kind
        return None, self.detail, nan, self.kind


def detect_launches(rec: Recording, config: LaunchConfig | None = None, *,
                    ratios: DriveRatios | None = None) -> list[Launch]:
    """Every launch from standstill in ``rec``.

    Parameters
    ----------
    rec
        A decoded test or a simulation (canonical quantities, see :mod:`dctval.core.channels`).
    config
        Thresholds; :data:`~dctval.launch.config.DEFAULT_CONFIG` by default.
    ratios
        The car's gear ratios, final drives and tyre radius, to derive a clutch slave speed
        from shaft or wheel speeds (:mod:`.lockup`); never taken from a preset implicitly.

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
    evidence = _Evidence(rec, grid, cfg, ratios)

    edges = np.flatnonzero(active[1:] & ~active[:-1]) + 1
    max_len = int(round(cfg.max_launch_duration * cfg.detect_rate))
    back = int(round(cfg.rollback_window * cfg.detect_rate))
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
                # a creep or roll-back since a recent standstill is still a start from rest
                lo = max(cursor, i - back)
                stood = np.flatnonzero(standstill[lo:i])
                if not (stood.size and np.nanmax(np.abs(speed[lo + stood[-1]:i + 1]))
                        <= cfg.rollback_speed):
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
        i_lock, detail, ratio, kind = evidence.find(i_start, stop, rec)
        if i_lock is not None:
            i_end, lockup = i_lock, True
        else:
            i_end, lockup = stop, False
            if evidence.kind == "none":
                # no lock-up evidence at all: the launch ends where the driver lifts off for
                # good (liftoff_hold), not at a short lift and press again
                r_starts, r_ends = _runs(~active[i_start:stop + 1])
                hold = max(int(round(cfg.liftoff_hold * cfg.detect_rate)), 1)
                lasting = (r_ends - r_starts >= hold) | (i_start + r_ends > stop)
                if lasting.any():
                    i_end = i_start + int(r_starts[np.argmax(lasting)])
        if i_end <= i_start:
            continue
        launches.append(Launch(float(grid[i_start]), float(grid[i_end]), lockup,
                               len(launches), onset, kind, detail, ratio))
        # the next launch needs the car standing again
        if speed is not None:
            rest = np.flatnonzero(standstill[i_end:])
            cursor = i_end + int(rest[0]) if rest.size else n
        else:
            idle = np.flatnonzero(~active[i_end:])
            cursor = i_end + int(idle[0]) if idle.size else n
    return launches
