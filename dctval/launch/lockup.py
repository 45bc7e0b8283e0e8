"""Clutch lock-up without clutch speeds: the evidence, in order, and the derived signals.

Production cars rarely log the clutch slave speeds. Lock-up is taken from the best evidence a
recording holds, in this order (the launch says which it used, ``Launch.lockup_evidence``):

1. ``clutch_speed``: the launch clutch's slave speed, mapped;
2. ``derived_slave_speed``: a slave speed derived from the input-shaft speed, or from the
   output-shaft speed × the engaged gear's ratio, or from the driven-wheel speed / tyre radius
   × final drive × gear ratio. The ratios come only from an explicit :class:`DriveRatios`
   (``--params``); the bundled preset's ratios are never used for another car's log;
3. ``speed_ratio``: the moment the ratio engine speed / driven-wheel speed settles to a
   constant within ``LaunchConfig.ratio_tolerance`` for ``LaunchConfig.ratio_hold``. This
   needs no ratios: the settled value *is* the gear's overall ratio (over the tyre radius), and
   the slip follows as ω_e − r*·v_wheel;
4. ``slip_flag``: the TCU's "clutch slipping" flag (``clutch_slipping``) falling to 0; a TCU
   clears it late (it covers micro-slip), so it is the last resort.

:func:`add_derived_signals` adds the derived quantities to a recording as real signals with
their provenance (``SignalSource(message="derived", signal="derived from …")``).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np
from scipy.ndimage import maximum_filter1d, minimum_filter1d

from dctval.core.recording import Recording, Signal, SignalSource
from dctval.launch.config import DEFAULT_CONFIG, LaunchConfig
from dctval.launch.jerk import (
    band_limited_derivative,
    jerk_band,
    resolution,
    to_uniform,
    white_noise,
)

FRONT = ("wheel_speed_fl", "wheel_speed_fr")
REAR = ("wheel_speed_rl", "wheel_speed_rr")
DERIVED = "derived"

#: Evidence names, best first.
EVIDENCE = ("clutch_speed", "derived_slave_speed", "speed_ratio", "slip_flag")


@dataclass(frozen=True)
class DriveRatios:
    """Ratios of one car's driveline, to derive a clutch slave speed.

    Attributes
    ----------
    gear_ratios
        Gear → ratio input shaft / output shaft [1].
    final_drives
        Gear → ratio output shaft / wheel of the final drive that gear drives through [1].
    tyre_radius
        Dynamic rolling radius [m].
    source
        The file the ratios came from (named in the KPIs).
    """

    gear_ratios: dict[int, float] = field(default_factory=dict)
    final_drives: dict[int, float] = field(default_factory=dict)
    tyre_radius: float = float("nan")
    source: str = ""

    @classmethod
    def from_params(cls, params, source: str = "") -> DriveRatios:
        """Ratios of a :class:`~dctval.model.params.VehicleParams` (gears 1 and 2)."""
        g = params.gears
        return cls({1: g.first.ratio, 2: g.second.ratio}, {1: g.final1.ratio, 2: g.final2.ratio},
                   float(params.tyre.radius), source or ", ".join(params.source))


_TYRE = re.compile(r"^\s*(\d{3})\s*/\s*(\d{2})\s*Z?R\s*(\d{2}(?:\.\d)?)\s*$", re.I)


def tyre_rolling_radius(size: str) -> float:
    """Dynamic rolling radius [m] of a tyre size such as ``"225/45 R17"``.

    Unloaded diameter D = rim + 2 · width · aspect ratio; the rolling circumference is
    taken as 3.05 · D (the ETRTO rule for passenger-car tyres), so r = 3.05·D / (2π) ≈ 0.971·D/2.

    Raises
    ------
    ValueError
        The text is no ``width/aspect Rrim`` size.
    """
    m = _TYRE.match(size)
    if not m:
        raise ValueError(f"tyre size {size!r} is not of the form '225/45 R17'")
    width, aspect, rim = float(m.group(1)) * 1e-3, float(m.group(2)) / 100.0, float(m.group(3))
    diameter = rim * 0.0254 + 2.0 * width * aspect
    return 3.05 * diameter / (2.0 * math.pi)


def is_derived(sig: Signal) -> bool:
    """Whether a signal was derived by dctval (not logged)."""
    return sig.source is not None and sig.source.message == DERIVED


def _derived(name: str, t: np.ndarray, v: np.ndarray, unit: str, how: str) -> Signal:
    return Signal(name, t, v, unit, source=SignalSource(DERIVED, f"derived from {how}"))


def _mean_of(rec: Recording, names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray] | None:
    sigs = [rec.quantity(n) for n in names if rec.has_quantity(n)]
    sigs = [s for s in sigs if len(s) >= 2]
    if not sigs:
        return None
    t = sigs[0].t
    return t, np.nanmean([s.interp(t) for s in sigs], axis=0)


def driven_wheel_speed(rec: Recording, t0: float | None = None, t1: float | None = None
                       ) -> tuple[np.ndarray, np.ndarray, str] | None:
    """Speed of the driven wheels [m/s]: the axle that turns faster while pulling away
    (its tyres carry the traction slip), else the vehicle speed.

    Returns
    -------
    (t, v, what) or None
        Times [s], circumferential speed [m/s] and which signals it is.
    """
    axles = [(a, m) for a, m in (("front", _mean_of(rec, FRONT)), ("rear", _mean_of(rec, REAR)))
             if m is not None]
    if axles:
        def mean_speed(item):
            t, v = item[1]
            sel = np.ones(t.shape, bool)
            if t0 is not None and t1 is not None:
                sel = (t >= t0) & (t <= t1)
            return float(np.nanmean(v[sel])) if sel.any() else -np.inf
        name, (t, v) = max(axles, key=mean_speed)
        return t, v, f"{name} wheel speeds"
    if rec.has_quantity("vehicle_speed"):
        s = rec.quantity("vehicle_speed")
        if len(s) >= 2:
            return s.t, s.values.astype(np.float64), "vehicle_speed"
    return None


def _gear_hold(rec: Recording, t: np.ndarray) -> np.ndarray | None:
    if not rec.has_quantity("gear"):
        return None
    g = rec.quantity("gear")
    if len(g) == 0:
        return None
    i = np.clip(np.searchsorted(g.t, t, side="right") - 1, 0, len(g) - 1)
    return np.round(g.values.astype(np.float64)[i])


def _by_gear(gear: np.ndarray, table: dict[int, float]) -> np.ndarray:
    out = np.full(gear.shape, np.nan)
    for k, r in table.items():
        out[gear == k] = r
    return out


def derived_slave_speed(rec: Recording, config: LaunchConfig | None = None,
                        ratios: DriveRatios | None = None) -> Signal | None:
    """The launch clutch's slave speed [rad/s] derived from shaft or wheel speeds.

    From ``input_shaft_speed`` (no ratio needed); else ``output_shaft_speed`` × gear ratio of
    the engaged ``gear``; else driven-wheel speed / tyre radius × final drive × gear ratio —
    the last two only with ``ratios``. ``None`` when nothing fits.
    """
    cfg = config or DEFAULT_CONFIG
    name = f"clutch{cfg.launch_clutch}_speed"
    if rec.has_quantity("input_shaft_speed"):
        s = rec.quantity("input_shaft_speed")
        return _derived(name, s.t, s.values.astype(np.float64), "rad/s",
                        f"input_shaft_speed ({rec.quantity_source('input_shaft_speed')})")
    if ratios is None or not ratios.gear_ratios:
        return None
    if rec.has_quantity("output_shaft_speed"):
        s = rec.quantity("output_shaft_speed")
        gear = _gear_hold(rec, s.t)
        if gear is not None:
            w = s.values.astype(np.float64) * _by_gear(gear, ratios.gear_ratios)
            return _derived(name, s.t, w, "rad/s",
                            f"output_shaft_speed × ratio of the engaged gear ({ratios.source})")
    wheel = driven_wheel_speed(rec)
    if wheel is not None and np.isfinite(ratios.tyre_radius) and ratios.final_drives:
        t, v, what = wheel
        gear = _gear_hold(rec, t)
        if gear is not None:
            w = (v / ratios.tyre_radius * _by_gear(gear, ratios.final_drives)
                 * _by_gear(gear, ratios.gear_ratios))
            return _derived(name, t, w, "rad/s", f"{what} / tyre radius × final drive × "
                            f"gear ratio ({ratios.source})")
    return None


def add_derived_signals(rec: Recording, ratios: DriveRatios | None = None,
                        config: LaunchConfig | None = None) -> list[str]:
    """Add the derivable quantities the recording lacks, as signals with provenance.

    Adds the launch clutch's slave speed (:func:`derived_slave_speed`), ``vehicle_speed``
    from the wheel speeds (mean of the non-driven axle when both axles are logged) and
    ``accel_x_from_speed`` (the derivative of the vehicle speed [m/s²]; not ``accel_x``, so no
    KPI mistakes it for an accelerometer). Each step is logged in ``rec.provenance``.

    Returns
    -------
    list of str
        Names of the signals added.
    """
    cfg = config or DEFAULT_CONFIG
    added = []
    slave = f"clutch{cfg.launch_clutch}_speed"
    if not rec.has_quantity(slave) and slave not in rec.names:
        sig = derived_slave_speed(rec, cfg, ratios)
        if sig is not None:
            rec.add(sig)
            added.append(sig.name)
    if not rec.has_quantity("vehicle_speed") and "vehicle_speed" not in rec.names:
        front, rear = _mean_of(rec, FRONT), _mean_of(rec, REAR)
        both = front is not None and rear is not None
        if both:
            drv = driven_wheel_speed(rec)
            pick, what = ((rear, "rear (non-driven) wheel speeds")
                          if drv is not None and drv[2].startswith("front")
                          else (front, "front (non-driven) wheel speeds"))
        else:
            pick = front or rear
            what = "wheel speeds"
        if pick is not None:
            rec.add(_derived("vehicle_speed", pick[0], pick[1], "m/s", f"mean of the {what}"))
            added.append("vehicle_speed")
    if rec.has_quantity("vehicle_speed") and "accel_x_from_speed" not in rec.names:
        s = rec.quantity("vehicle_speed")
        if len(s) >= 16:
            t, v, fs = to_uniform(s.t, s.values)
            # the band a jerk from this speed holds: its steps and noise stay out of the slope
            band = jerk_band(fs, resolution(s.values), 2, cfg.jerk_noise, None,
                             cfg.jerk_min_band, white_noise(s.values))
            t, a = band_limited_derivative(t, v, band, cfg.jerk_filter_order, 1, upsample=1)
            rec.add(_derived("accel_x_from_speed", t, a, "m/s²",
                             f"d/dt of {rec.quantity_source('vehicle_speed')} low-passed at "
                             f"{band:.3g} Hz"))
            added.append("accel_x_from_speed")
    for name in added:
        rec.log(f"{name}: {rec[name].source.signal}")
    return added


def settled_ratio_lockup(t: np.ndarray, engine: np.ndarray, wheel: np.ndarray, i0: int, i1: int,
                         config: LaunchConfig | None = None) -> tuple[int, float] | None:
    """Lock-up as the moment engine speed / driven-wheel speed settles.

    Parameters
    ----------
    t
        Uniform grid [s].
    engine
        Engine (clutch master) speed on it [rad/s].
    wheel
        Driven-wheel (or vehicle) speed on it [m/s].
    i0, i1
        Search from index ``i0`` to ``i1`` (inclusive).
    config
        ``ratio_tolerance`` (relative band), ``ratio_hold`` [s], ``ratio_speed_change`` (the
        wheel speed must change by this fraction within the window: only then does a
        constant ratio prove a closed clutch), ``ratio_min_speed`` [m/s],
        ``ratio_smoothing`` [s].

    Returns
    -------
    (index, ratio) or None
        Index of lock-up (the first sample from which the ratio stays within the band up to
        the settled window) and the settled ratio r* [rad/m] (ω_e / v).
    """
    cfg = config or DEFAULT_CONFIG
    seg_e = engine[i0:i1 + 1]
    seg_v = wheel[i0:i1 + 1]
    dt = float(t[1] - t[0]) if t.size > 1 else 1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(seg_v > cfg.ratio_min_speed, seg_e / seg_v, np.nan)
    n_smooth = max(int(round(cfg.ratio_smoothing / dt)), 1)
    if n_smooth > 1:
        ok = np.isfinite(r)
        kernel = np.ones(n_smooth)
        num = np.convolve(np.where(ok, r, 0.0), kernel, mode="same")
        den = np.convolve(ok.astype(float), kernel, mode="same")
        with np.errstate(invalid="ignore", divide="ignore"):
            r = np.where(den >= 0.9 * n_smooth, num / den, np.nan)
    hold = max(int(round(cfg.ratio_hold / dt)), 2)
    if r.size < hold:
        return None
    filled_hi = np.where(np.isfinite(r), r, np.inf)
    filled_lo = np.where(np.isfinite(r), r, -np.inf)
    # window [k, k + hold): origin shifts the centred filters onto the window's start
    hi = maximum_filter1d(filled_hi, hold, origin=-(hold // 2))
    lo = minimum_filter1d(filled_lo, hold, origin=-(hold // 2))
    tol = cfg.ratio_tolerance
    with np.errstate(invalid="ignore"):
        settled = np.isfinite(hi) & np.isfinite(lo) & (lo > 0) & (hi <= lo * (1 + tol) / (1 - tol))
    v = np.where(np.isfinite(seg_v), seg_v, np.nan)
    v_hi = maximum_filter1d(np.where(np.isfinite(v), v, -np.inf), hold, origin=-(hold // 2))
    v_lo = minimum_filter1d(np.where(np.isfinite(v), v, np.inf), hold, origin=-(hold // 2))
    with np.errstate(invalid="ignore"):
        settled &= v_hi >= v_lo * (1 + cfg.ratio_speed_change)   # the speeds must move
    settled[r.size - hold + 1:] = False
    ks = np.flatnonzero(settled)
    if not ks.size:
        return None
    k = int(ks[0])
    r_star = float(np.median(r[k:k + hold]))
    outside = np.flatnonzero(~(np.abs(r[:k] / r_star - 1.0) < tol))
    j = int(outside[-1]) + 1 if outside.size else 0
    return i0 + j, r_star


def slip_flag_lockup(flag: np.ndarray, i0: int, i1: int, hold: int) -> int | None:
    """First index in [i0, i1] after which the slip flag (≥ 0.5 slipping) stays clear for
    ``hold`` samples, having been set since ``i0`` or later; ``None`` when it never clears."""
    seg = flag[i0:i1 + 1] >= 0.5
    if not seg.any():
        return None
    first = int(np.argmax(seg))
    clear = ~seg[first:]
    padded = np.concatenate([[False], clear, [False]]).astype(np.int8)
    d = np.diff(padded)
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    long_enough = (ends - starts >= hold) | (ends == clear.size)
    if not long_enough.any():
        return None
    return i0 + first + int(starts[np.argmax(long_enough)])
