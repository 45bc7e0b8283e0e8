"""Gear changes in a recording: time, from / to gear, duration from the speed ratio, kind.

A shift is a change of the engaged ``gear`` between two forward gears (codes 1…9; neutral 0,
reverse and invalid codes are not gears to shift between). Its duration comes from the ratio
r = engine speed / driven-wheel speed: from the moment r leaves the old gear's ratio (the
median of r over the first :data:`SHIFT_WINDOW` of the search span, :data:`SHIFT_SEARCH`
before the gear signal changes) by more than ``LaunchConfig.shift_ratio_tolerance`` to the
moment it reaches the new gear's ratio (the median over the last :data:`SHIFT_WINDOW`) and
stays there. A downshift with the accelerator at or
above ``LaunchConfig.kickdown_pedal`` within ``kickdown_window`` before it is a kickdown.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from dctval.core.recording import Recording
from dctval.launch.config import DEFAULT_CONFIG, LaunchConfig
from dctval.launch.lockup import driven_wheel_speed

#: Highest code that is a forward gear.
MAX_FORWARD_GEAR = 9
#: Length of the stretches at the ends of the search span that give the old / new ratio [s].
SHIFT_WINDOW = 0.25
#: A shift's ratio change is sought this far either side of the gear signal's change [s]
#: (never past the neighbouring changes).
SHIFT_SEARCH = 1.5


@dataclass(frozen=True)
class Shift:
    """One gear change.

    Attributes
    ----------
    time
        When the engaged-gear signal changed [s] (the recording's time base).
    from_gear, to_gear
        Old and new gear.
    duration
        Old ratio left → new ratio reached [s]; ``nan`` without engine and wheel speeds.
    kind
        ``"upshift"``, ``"downshift"`` or ``"kickdown"``.
    ratio_left, ratio_reached
        The times [s] the duration spans (``nan`` when unknown).
    """

    time: float
    from_gear: int
    to_gear: int
    duration: float
    kind: str
    ratio_left: float = math.nan
    ratio_reached: float = math.nan

    def to_dict(self, origin: float = 0.0) -> dict:
        """JSON form, times relative to ``origin`` [s]; ``nan`` → ``None``."""
        d = asdict(self)
        for k in ("time", "ratio_left", "ratio_reached"):
            d[k] = d[k] - origin
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in d.items()}


def _ratio(rec: Recording) -> tuple[np.ndarray, np.ndarray] | None:
    if not rec.has_quantity("engine_speed"):
        return None
    wheel = driven_wheel_speed(rec)
    if wheel is None:
        return None
    e = rec.quantity("engine_speed")
    t = e.t
    v = np.interp(t, wheel[0], wheel[1], left=np.nan, right=np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(v > 1.0, e.values.astype(np.float64) / v, np.nan)
    return t, r


def _steady_windows(t: np.ndarray, r: np.ndarray, lo: float, hi: float, tol: float
                    ) -> list[tuple[float, float, float]]:
    """``(start, end, median ratio)`` of the windows of :data:`SHIFT_WINDOW` in [lo, hi]
    (stepping half a window) over which the ratio holds within ±``tol`` of its median: a
    gear engaged with the clutch closed (a slipping launch or a shift moves the ratio)."""
    out = []
    start = lo
    while start + SHIFT_WINDOW <= hi:
        sel = (t >= start) & (t < start + SHIFT_WINDOW) & np.isfinite(r)
        if sel.sum() >= 3:
            med = float(np.median(r[sel]))
            if med > 0 and np.all(np.abs(r[sel] / med - 1.0) <= tol):
                out.append((start, start + SHIFT_WINDOW, med))
        start += SHIFT_WINDOW / 2
    return out


def _duration(t: np.ndarray, r: np.ndarray, tg: float, tol: float, lo: float, hi: float
              ) -> tuple[float, float, float]:
    """Duration, ratio-left and ratio-reached times of a shift at ``tg`` searched in
    [lo, hi] (the neighbouring gear changes bound it).

    The old ratio is the last steady stretch before ``tg`` (not the search window's start,
    which may fall in the slipping launch), the new one the first steady stretch after it;
    the shift lasts from the ratio leaving the old (±``tol``) to its reaching the new.
    """
    lo, hi = max(lo, tg - SHIFT_SEARCH), min(hi, tg + SHIFT_SEARCH)
    before = _steady_windows(t, r, lo, tg, tol)
    after = _steady_windows(t, r, tg, hi, tol)
    if not before or not after:
        return math.nan, math.nan, math.nan
    (_, old_end, r_old), (new_start, _, r_new) = before[-1], after[0]
    if abs(r_new / r_old - 1.0) <= tol:
        return math.nan, math.nan, math.nan          # the ratio did not change
    win = (t >= old_end - SHIFT_WINDOW) & (t <= new_start + SHIFT_WINDOW)
    tw, rw = t[win], r[win]
    left = np.flatnonzero(~(np.abs(rw / r_old - 1.0) <= tol))
    if not left.size:
        return math.nan, math.nan, math.nan
    i0 = int(left[0])
    not_new = np.flatnonzero(~(np.abs(rw[i0:] / r_new - 1.0) <= tol))
    i1 = i0 + (int(not_new[-1]) + 1 if not_new.size else 0)
    if i1 >= tw.size:
        return math.nan, float(tw[i0]), math.nan
    return float(tw[i1] - tw[i0]), float(tw[i0]), float(tw[i1])


def detect_shifts(rec: Recording, config: LaunchConfig | None = None) -> list[Shift]:
    """Every gear change in ``rec`` (empty without a ``gear`` signal).

    Parameters
    ----------
    rec
        Decoded test or simulation.
    config
        ``shift_ratio_tolerance``, ``kickdown_pedal``, ``kickdown_window``.
    """
    cfg = config or DEFAULT_CONFIG
    if not rec.has_quantity("gear"):
        return []
    g = rec.quantity("gear")
    if len(g) < 2:
        return []
    codes = np.round(g.values.astype(np.float64))
    forward = (codes >= 1) & (codes <= MAX_FORWARD_GEAR)
    t, codes = g.t[forward], codes[forward].astype(int)
    changes = np.flatnonzero(codes[1:] != codes[:-1]) + 1
    ratio = _ratio(rec)
    pedal = rec.quantity("accelerator_pedal") if rec.has_quantity("accelerator_pedal") else None
    out = []
    bounds = [-np.inf] + [float(t[i]) for i in changes] + [np.inf]
    for n, i in enumerate(changes):
        tg, old, new = float(t[i]), int(codes[i - 1]), int(codes[i])
        kind = "upshift" if new > old else "downshift"
        if kind == "downshift" and pedal is not None:
            sel = (pedal.t >= tg - cfg.kickdown_window) & (pedal.t <= tg)
            if sel.any() and float(np.max(pedal.values[sel])) >= cfg.kickdown_pedal:
                kind = "kickdown"
        dur, t_left, t_new = (math.nan,) * 3
        if ratio is not None:
            dur, t_left, t_new = _duration(*ratio, tg, cfg.shift_ratio_tolerance,
                                           bounds[n], bounds[n + 2])
        out.append(Shift(tg, old, new, dur, kind, t_left, t_new))
    return out
