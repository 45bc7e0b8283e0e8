"""Launch KPIs: the numbers a drivability / NVH engineer reports for each launch.

:func:`launch_kpis` is a thin wrapper: it cuts and resamples the recording's signals around a
:class:`~dctval.launch.detect.Launch` and calls the array functions of :mod:`.jerk`,
:mod:`.clutch`, :mod:`.comfort` and :mod:`.drivability`. It returns a
:class:`~dctval.launch.results.LaunchKPIs`, whose fields document each KPI's unit and label
(the one definition of the KPI keys). All values are SI.

Slip speed, power and work come from the slave speed the launch's lock-up evidence gives: the
mapped clutch slave speed, a derived one (:mod:`.lockup`), or with ``speed_ratio`` evidence the
settled ratio × driven-wheel speed. The clutch torque is the TCU's, else engine torque −
engine inertia × dω/dt (``clutch_torque_source`` says which).

Every jerk is computed over a band 0 → ``jerk_band_x`` / ``jerk_band_z`` chosen from its source
signal's rate and resolution (:func:`~dctval.launch.jerk.jerk_band`), so that the steps of a
coarse 50 Hz signal do not become spikes. Comfort values cover start → end + ``comfort_tail``.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping

import numpy as np

from dctval.core.recording import Recording
from dctval.launch import clutch as clutch_mod
from dctval.launch.comfort import comfort_values
from dctval.launch.config import DEFAULT_CONFIG, LaunchConfig
from dctval.launch.detect import Launch, detect_launches, vehicle_speed_signal
from dctval.launch.drivability import engine_flare, initial_kick, response_delay, shuffle
from dctval.launch.jerk import (
    band_limited_derivative,
    jerk,
    jerk_band,
    jerk_stats,
    lowpass_zero_phase,
    resolution,
    signal_uniform,
    speed_jerk_note,
    to_uniform,
    white_noise,
)
from dctval.launch.lockup import DriveRatios, driven_wheel_speed, is_derived
from dctval.launch.results import LaunchKPIs

NAN = float("nan")
_PAD = 2.0  # [s] of signal either side of the launch, for filters to settle
#: Below this rate [Hz] an accelerometer's jerk is differentiated on a finer grid
#: (:func:`~dctval.launch.jerk.band_limited_derivative`); the rig's 1 kHz keeps its own.
SLOW_RATE = 200.0


def _first_crossing(t: np.ndarray, v: np.ndarray, level: float, t0: float, t1: float) -> float:
    sel = np.flatnonzero((t >= t0) & (t <= t1))
    if sel.size == 0:
        return NAN
    above = np.flatnonzero(v[sel] >= level)
    if not above.size:
        return NAN
    i = sel[above[0]]
    if i == 0 or v[i] == v[i - 1]:
        return float(t[i])
    return float(t[i - 1] + (level - v[i - 1]) / (v[i] - v[i - 1]) * (t[i] - t[i - 1]))


def _source_name(rec: Recording, quantity: str) -> str:
    return rec.quantity_source(quantity) or quantity


def _speed_kpis(rec: Recording, launch: Launch, cfg: LaunchConfig, out: LaunchKPIs,
                notes: list[str]) -> None:
    sp = vehicle_speed_signal(rec)
    if sp is None:
        notes.append("no vehicle or wheel speed: time_to_10kmh, time_to_20kmh and "
                     "speed_at_lockup not computed")
        out.update(time_to_10kmh=NAN, time_to_20kmh=NAN, speed_at_lockup=NAN)
        return
    t, v, _ = sp
    stop = launch.start + cfg.max_launch_duration
    for kmh in (10, 20):
        tc = _first_crossing(t, v, kmh / 3.6, launch.start, stop)
        out[f"time_to_{kmh}kmh"] = tc - launch.start
    out["speed_at_lockup"] = float(np.interp(launch.end, t, v))


def _slave(rec: Recording, launch: Launch, cfg: LaunchConfig, t: np.ndarray
           ) -> tuple[np.ndarray, str, str] | None:
    """Slave speed [rad/s] on ``t``, its source kind and a description."""
    q = f"clutch{cfg.launch_clutch}_speed"
    if rec.has_quantity(q):
        src = rec.quantity_source(q)
        kind = "derived_slave_speed" if is_derived(rec[src]) else "clutch_speed"
        return rec.quantity(q).interp(t), kind, src
    if launch.lockup_evidence == "speed_ratio" and math.isfinite(launch.settled_ratio):
        w = driven_wheel_speed(rec, launch.start, launch.end)
        if w is not None:
            v = np.interp(t, w[0], w[1], left=np.nan, right=np.nan)
            return (launch.settled_ratio * v, "speed_ratio",
                    f"settled ratio {launch.settled_ratio:.4g} rad/m × {w[2]}")
    return None


def _clutch_kpis(rec: Recording, launch: Launch, cfg: LaunchConfig, out: LaunchKPIs,
                 notes: list[str]) -> None:
    n = cfg.launch_clutch
    if not rec.has_quantity("engine_speed"):
        notes.append("no engine_speed: slip not computed")
        return
    master = rec.quantity("engine_speed")
    t, w_in, _ = signal_uniform(master, max(master.sample_rate, 100.0), launch.start - _PAD,
                                launch.end + _PAD)
    found = _slave(rec, launch, cfg, t)
    if found is None:
        notes.append(f"no clutch{n}_speed (logged or derived) nor settled speed ratio: slip "
                     "not computed")
        return
    w_out, out.slip_source, how = found
    if out.slip_source != "clutch_speed":
        notes.append(f"slip from a slave speed derived as {how}"
                     if out.slip_source == "speed_ratio" else f"slip from {how}")
    dw = clutch_mod.slip_speed(w_in, w_out)
    if rec.has_quantity(f"clutch{n}_torque"):
        torque = rec.quantity(f"clutch{n}_torque").interp(t)
        out.clutch_torque_source = "tcu"
    elif rec.has_quantity("engine_torque"):
        te = rec.quantity("engine_torque").interp(t)
        torque = clutch_mod.estimate_clutch_torque(t, te, w_in, cfg.engine_inertia,
                                                   cfg.speed_derivative_cutoff)
        out.clutch_torque_source = "estimated"
        notes.append(f"clutch torque estimated as engine_torque − {cfg.engine_inertia:g} kg·m² "
                     "× dω/dt (no clutch torque logged)")
    else:
        torque = None
        notes.append("no clutch or engine torque: slip power and work not computed")
    sel = (t >= launch.start) & (t <= launch.end) & np.isfinite(dw)
    if sel.any():
        out.max_slip_speed = float(np.max(np.abs(dw[sel])))
    if torque is not None and sel.sum() >= 2:
        p = clutch_mod.slip_power(torque[sel], w_in[sel], w_out[sel])
        ok = np.isfinite(p)
        out.slip_work = clutch_mod.slip_work(t[sel][ok], p[ok])
        out.max_slip_power = float(np.max(p[ok])) if ok.any() else NAN


def _accel(rec: Recording, axis: str, t0: float, t1: float
           ) -> tuple[np.ndarray, np.ndarray, float] | None:
    q = f"accel_{axis}"
    if not rec.has_quantity(q):
        return None
    s = rec.quantity(q)
    if len(s) < 10 or s.t[-1] < t0 or s.t[0] > t1:
        return None
    return signal_uniform(s, None, t0, t1)


def _band(cfg: LaunchConfig, rate: float, raw: np.ndarray, derivative: int,
          forced: float | None, cap: float | None) -> tuple[float, float]:
    """Jerk band [Hz] of a source signal from its raw samples, and its quantisation step.

    A production signal (below :data:`SLOW_RATE`) also has its measured white noise counted;
    an accelerometer at the rig's 1 kHz keeps the configured cut-off unless coarse."""
    step = resolution(raw)
    sensor = white_noise(raw) if rate < SLOW_RATE else 0.0
    band = jerk_band(rate, step, derivative, cfg.jerk_noise, cap, cfg.jerk_min_band, sensor)
    return (band if forced is None else min(forced, band)), step


def _jerk_kpis(rec: Recording, launch: Launch, cfg: LaunchConfig, out: LaunchKPIs,
               notes: list[str], warn: bool, bands: Mapping[str, float] | None,
               source: str | None) -> None:
    t0, t1 = launch.start - _PAD, launch.end + cfg.jerk_end_window + _PAD
    end_window = (launch.end, launch.end + cfg.jerk_end_window)
    out.jerk_source = "accelerometer"
    for axis in ("x", "z"):
        forced = (bands or {}).get(axis)
        if forced is not None and not math.isfinite(forced):
            forced = None
        acc = _accel(rec, axis, t0, t1)
        if axis == "x" and source == "vehicle_speed":
            acc = None
        j = None
        if acc is not None:
            t, a, fs = acc
            name = _source_name(rec, f"accel_{axis}")
            raw = rec.quantity(f"accel_{axis}")
            band, step = _band(cfg, fs, raw.values[(raw.t >= t0) & (raw.t <= t1)], 1, forced,
                               cfg.jerk_cutoff)
            if band < cfg.jerk_cutoff:
                notes.append(f"jerk_{axis} from {name} ({fs:.0f} Hz"
                             + (f", {step:.3g} m/s² steps" if step else "")
                             + f"): bandwidth limited to {band:.3g} Hz"
                             + (" (the band of the test log)" if forced is not None
                                and band == forced else ""))
            if fs < SLOW_RATE:
                t, j = band_limited_derivative(t, a, band, cfg.jerk_filter_order, 1)
            else:
                j = jerk(t, a, band, cfg.jerk_filter_order)
        elif axis == "x":
            sp = vehicle_speed_signal(rec)
            if sp is not None:
                st = sp[2] if sp[2] != "vehicle_speed" else _source_name(rec, "vehicle_speed")
                t, v, fs = to_uniform(sp[0], sp[1], None, t0, t1)
                band, _ = _band(cfg, fs, sp[1][(sp[0] >= t0) & (sp[0] <= t1)], 2, forced,
                                None)
                band = min(band, 0.4 * fs)
                t, j = band_limited_derivative(t, v, band, cfg.jerk_filter_order, 2)
                text = speed_jerk_note(st, fs, band)
                if warn:
                    warnings.warn(text, UserWarning, stacklevel=3)
                notes.append(text)
                out.jerk_source = "vehicle_speed"
        if j is None:
            notes.append(f"no accel_{axis}: jerk_{axis} not computed")
            if axis == "x":
                out.jerk_source = "none"
            continue
        mx, rms = jerk_stats(t, j, launch.start, launch.end)
        out[f"max_jerk_{axis}"], out[f"rms_jerk_{axis}"] = mx, rms
        out[f"max_jerk_{axis}_end"] = jerk_stats(t, j, *end_window)[0]
        out[f"jerk_band_{axis}"] = float(band)


def _comfort_kpis(rec: Recording, launch: Launch, cfg: LaunchConfig, out: LaunchKPIs,
                  notes: list[str]) -> None:
    for axis, weighting in (("x", "Wd"), ("z", "Wk")):
        keys = (f"aw{axis}_rms", f"mtvv_{axis}", f"vdv_{axis}", f"crest_factor_{axis}")
        acc = _accel(rec, axis, launch.start - 5.0, launch.end + cfg.comfort_tail)
        if acc is None:
            notes.append(f"no accel_{axis}: ISO 2631-1 values for {axis} not computed")
            continue
        t, a, fs = acc
        i0, i1 = np.searchsorted(t, [launch.start, launch.end + cfg.comfort_tail])
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            vals = comfort_values(a, fs, weighting, int(i0), int(i1))
        notes.extend(f"accel_{axis}: {w.message}" for w in caught)
        for key, name in zip(keys, ("rms", "mtvv", "vdv", "crest_factor"), strict=True):
            out[key] = vals[name]


def _accel_sign_check(rec: Recording, launch: Launch, notes: list[str]) -> None:
    """Warn when accel_x falls while the vehicle speed rises (an ESP sensor's sign
    convention: one production car's reads negative while speeding up)."""
    acc = _accel(rec, "x", launch.start, launch.end + 1.0)
    sp = vehicle_speed_signal(rec)
    if acc is None or sp is None:
        return
    t, a, fs = acc
    if t.size < 10:
        return
    band = min(2.0, 0.2 * fs)
    dv = np.gradient(lowpass_zero_phase(np.interp(t, sp[0], sp[1]), fs, band), t)
    a = lowpass_zero_phase(a, fs, band)
    if np.std(a) == 0 or np.std(dv) == 0 or np.max(np.abs(dv)) < 0.3:
        return
    c = float(np.corrcoef(a, dv)[0, 1])
    if c < -0.5:
        notes.append(f"{_source_name(rec, 'accel_x')} falls while the vehicle speed rises "
                     f"(correlation {c:.2f} with its derivative): its sign looks inverted; "
                     "acceleration KPIs use it as logged — fix the sign in the DBC or map")


def _drivability_kpis(rec: Recording, launch: Launch, cfg: LaunchConfig, out: LaunchKPIs,
                      notes: list[str]) -> None:
    t0, t1 = launch.start - _PAD, launch.end + cfg.shuffle_tail + _PAD
    acc = _accel(rec, "x", t0, t1)
    if acc is None:
        sp = vehicle_speed_signal(rec)
        if sp is not None:
            t, v, fs = to_uniform(sp[0], sp[1], None, t0, t1)
            # the speed's steps are smoothed over the band a speed-derived jerk holds
            band, _ = _band(cfg, fs, sp[1][(sp[0] >= t0) & (sp[0] <= t1)], 2, None, None)
            v = lowpass_zero_phase(v, fs, band)
            acc = (t, np.gradient(v, t), fs)
    if acc is not None and len(acc[0]) > 10:
        t, a, _ = acc
        delay = response_delay(t, a, launch.start, cfg.accel_rise_threshold)
        out["response_delay"] = delay
        if math.isfinite(delay):
            out["initial_kick"] = initial_kick(t, a, launch.start + delay, launch.end,
                                               cfg.kick_window)
        # a slipping clutch damps the driveline mode: shuffle is what rings after lock-up
        w0 = launch.end if launch.lockup else launch.start
        found = shuffle(t, a, w0, launch.end + cfg.shuffle_tail, cfg.shuffle_band,
                        cfg.shuffle_min_amplitude, cfg.shuffle_settle)
        out["shuffle_amplitude"], out["shuffle_frequency"] = found.amplitude, found.frequency
        if found.note:
            notes.append(f"shuffle not computed: {found.note}")
    else:
        notes.append("no longitudinal acceleration or speed: response delay, kick and "
                     "shuffle not computed")
    if rec.has_quantity("engine_speed"):
        s = rec.quantity("engine_speed")
        t, w, _ = signal_uniform(s, None, launch.start - _PAD, launch.end + _PAD)
        if t.size > 2:
            out["engine_flare"] = engine_flare(t, w, launch.start, launch.end)


def launch_kpis(rec: Recording, launch: Launch, config: LaunchConfig | None = None, *,
                warn: bool = True, jerk_bands: Mapping[str, float] | None = None,
                jerk_source: str | None = None) -> LaunchKPIs:
    """Every KPI of one launch (see :class:`~dctval.launch.results.LaunchKPIs`).

    Parameters
    ----------
    rec
        The recording the launch was found in.
    launch
        From :func:`~dctval.launch.detect.detect_launches`.
    config
        Thresholds and windows.
    warn
        Also emit the bandwidth warning of a speed-derived jerk with :func:`warnings.warn`.
    jerk_bands
        Axis (``"x"``, ``"z"``) → band limit [Hz] to compute that jerk over instead of the one
        its signal holds (never wider): a model's jerk over a test log's band.
    jerk_source
        ``"vehicle_speed"``: the longitudinal jerk from the vehicle speed even when an
        accelerometer is there (a model's jerk from the same kind of source as a test log's;
        an accelerometer also reads the body's pitch × g).

    Returns
    -------
    LaunchKPIs
        SI values, ``nan`` where a value could not be computed (``warnings`` says why); reads
        like a dict (``kpis["starting_time"]``), :meth:`~LaunchKPIs.to_dict` for JSON.
    """
    cfg = config or DEFAULT_CONFIG
    notes: list[str] = []
    out = LaunchKPIs(index=launch.index, start=launch.start, end=launch.end,
                     lockup=launch.lockup, onset=launch.onset,
                     lockup_evidence=launch.lockup_evidence, lockup_detail=launch.lockup_detail,
                     starting_time=launch.duration if launch.lockup else NAN)
    if not launch.lockup:
        notes.append("no clutch lock-up detected: starting_time undefined, end is the cut-off"
                     + (f" ({launch.lockup_detail})" if launch.lockup_detail else ""))
    _speed_kpis(rec, launch, cfg, out, notes)
    _clutch_kpis(rec, launch, cfg, out, notes)
    _jerk_kpis(rec, launch, cfg, out, notes, warn, jerk_bands, jerk_source)
    _drivability_kpis(rec, launch, cfg, out, notes)
    _comfort_kpis(rec, launch, cfg, out, notes)
    _accel_sign_check(rec, launch, notes)
    out.warnings = notes
    return out


def launch_table(rec: Recording, launches: list[Launch] | None = None,
                 config: LaunchConfig | None = None, *, warn: bool = True,
                 ratios: DriveRatios | None = None) -> list[LaunchKPIs]:
    """:func:`launch_kpis` of every launch (detected when ``launches`` is ``None``)."""
    if launches is None:
        launches = detect_launches(rec, config, ratios=ratios)
    return [launch_kpis(rec, launch, config, warn=warn) for launch in launches]
