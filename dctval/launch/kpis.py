"""Launch KPIs: the numbers a drivability / NVH engineer reports for each launch.

:func:`launch_kpis` is a thin wrapper: it cuts and resamples the recording's signals around a
:class:`~dctval.launch.detect.Launch` and calls the array functions of :mod:`.jerk`,
:mod:`.clutch`, :mod:`.comfort` and :mod:`.drivability`. All values are SI:

========================  =======  =================================================
key                       unit     meaning
========================  =======  =================================================
start, end                s        onset and lock-up (or cut-off) time
starting_time             s        start → lock-up (``nan`` without lock-up)
time_to_10kmh/_20kmh      s        start → vehicle speed 10 / 20 km/h
slip_work                 J        ∫ |T_c·Δω| dt from start to lock-up
max_slip_power            W        peak slip power
max_slip_speed            rad/s    peak |master − slave|
max_jerk_x, max_jerk_z    m/s³     peak |jerk| from start to lock-up
rms_jerk_x, rms_jerk_z    m/s³     RMS jerk from start to lock-up
max_jerk_x_end/_z_end     m/s³     peak |jerk| in ``jerk_end_window`` after lock-up (the
                                   paper's "maximum jerk upon completion of starting")
speed_at_lockup           m/s      vehicle speed at ``end``
response_delay            s        onset → acceleration rise
initial_kick              m/s²     first acceleration peak above the launch mean
engine_flare              rad/s    peak engine speed above the speed at lock-up
shuffle_amplitude         m/s²     envelope peak of the 2–8 Hz mode ringing in a_x after
                                   lock-up (end → end + ``shuffle_tail``; start → end
                                   without lock-up); ``nan`` when the spectrum has no
                                   genuine interior peak in the band (see
                                   :func:`~dctval.launch.drivability.shuffle`)
shuffle_frequency         Hz       its damped natural frequency
awx_rms, awz_rms          m/s²     ISO 2631-1 Wd (x) / Wk (z) weighted RMS
mtvv_x, mtvv_z            m/s²     maximum transient vibration value (τ = 1 s)
vdv_x, vdv_z              m/s^1.75 vibration dose value
crest_factor_x/_z         1        peak / RMS of the weighted acceleration
jerk_source               text     ``accelerometer`` or ``vehicle_speed``
clutch_torque_source      text     ``tcu``, ``estimated`` or ``none``
warnings                  text     what could not be computed and why ("; "-separated)
========================  =======  =================================================

Comfort values cover start → end + ``comfort_tail``.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from dctval.core.recording import Recording
from dctval.launch import clutch as clutch_mod
from dctval.launch.comfort import comfort_values
from dctval.launch.config import DEFAULT_CONFIG, LaunchConfig
from dctval.launch.detect import Launch, detect_launches, vehicle_speed_signal
from dctval.launch.drivability import engine_flare, initial_kick, response_delay, shuffle
from dctval.launch.jerk import jerk, jerk_from_speed, jerk_stats, signal_uniform, to_uniform

NAN = float("nan")
_PAD = 2.0  # [s] of signal either side of the launch, for filters to settle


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


def _speed_kpis(rec: Recording, launch: Launch, cfg: LaunchConfig, out: dict,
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


def _clutch_kpis(rec: Recording, launch: Launch, cfg: LaunchConfig, out: dict,
                 notes: list[str]) -> None:
    n = cfg.launch_clutch
    out.update(slip_work=NAN, max_slip_power=NAN, max_slip_speed=NAN,
               clutch_torque_source="none")
    if not (rec.has_quantity("engine_speed") and rec.has_quantity(f"clutch{n}_speed")):
        notes.append(f"no engine_speed / clutch{n}_speed: slip not computed")
        return
    master, slave = rec.quantity("engine_speed"), rec.quantity(f"clutch{n}_speed")
    rate = max(master.sample_rate, slave.sample_rate)
    t, w_in, _ = signal_uniform(master, rate, launch.start - _PAD, launch.end + _PAD)
    w_out = slave.interp(t)
    dw = clutch_mod.slip_speed(w_in, w_out)
    if rec.has_quantity(f"clutch{n}_torque"):
        torque = rec.quantity(f"clutch{n}_torque").interp(t)
        out["clutch_torque_source"] = "tcu"
    elif rec.has_quantity("engine_torque"):
        te = rec.quantity("engine_torque").interp(t)
        torque = clutch_mod.estimate_clutch_torque(t, te, w_in, cfg.engine_inertia,
                                                   cfg.speed_derivative_cutoff)
        out["clutch_torque_source"] = "estimated"
        notes.append(f"clutch torque estimated as engine_torque − {cfg.engine_inertia:g} kg·m² "
                     "× dω/dt (no clutch torque logged)")
    else:
        torque = None
        notes.append("no clutch or engine torque: slip power and work not computed")
    sel = (t >= launch.start) & (t <= launch.end) & np.isfinite(dw)
    if sel.any():
        out["max_slip_speed"] = float(np.max(np.abs(dw[sel])))
    if torque is not None and sel.sum() >= 2:
        p = clutch_mod.slip_power(torque[sel], w_in[sel], w_out[sel])
        ok = np.isfinite(p)
        out["slip_work"] = clutch_mod.slip_work(t[sel][ok], p[ok])
        out["max_slip_power"] = float(np.max(p[ok])) if ok.any() else NAN


def _accel(rec: Recording, axis: str, t0: float, t1: float
           ) -> tuple[np.ndarray, np.ndarray, float] | None:
    q = f"accel_{axis}"
    if not rec.has_quantity(q):
        return None
    s = rec.quantity(q)
    if len(s) < 10 or s.t[-1] < t0 or s.t[0] > t1:
        return None
    return signal_uniform(s, None, t0, t1)


def _jerk_kpis(rec: Recording, launch: Launch, cfg: LaunchConfig, out: dict,
               notes: list[str], warn: bool) -> None:
    t0, t1 = launch.start - _PAD, launch.end + cfg.jerk_end_window + _PAD
    end_window = (launch.end, launch.end + cfg.jerk_end_window)
    out["jerk_source"] = "accelerometer"
    for axis in ("x", "z"):
        acc = _accel(rec, axis, t0, t1)
        j = None
        if acc is not None:
            t, a, fs = acc
            if cfg.jerk_cutoff >= 0.45 * fs:
                notes.append(f"{_source_name(rec, f'accel_{axis}')} sampled at {fs:.0f} Hz: "
                             f"jerk_{axis} bandwidth limited to {0.45 * fs:.0f} Hz")
            j = jerk(t, a, cfg.jerk_cutoff, cfg.jerk_filter_order)
        elif axis == "x":
            sp = vehicle_speed_signal(rec)
            if sp is not None:
                st = sp[2] if sp[2] != "vehicle_speed" else _source_name(rec, "vehicle_speed")
                t, v, _ = to_uniform(sp[0], sp[1], None, t0, t1)
                with warnings.catch_warnings():
                    if not warn:
                        warnings.simplefilter("ignore")
                    j, text = jerk_from_speed(t, v, name=st)
                notes.append(text)
                out["jerk_source"] = "vehicle_speed"
        if j is None:
            notes.append(f"no accel_{axis}: jerk_{axis} not computed")
            out.update({f"max_jerk_{axis}": NAN, f"rms_jerk_{axis}": NAN,
                        f"max_jerk_{axis}_end": NAN})
            if axis == "x":
                out["jerk_source"] = "none"
            continue
        mx, rms = jerk_stats(t, j, launch.start, launch.end)
        out[f"max_jerk_{axis}"], out[f"rms_jerk_{axis}"] = mx, rms
        out[f"max_jerk_{axis}_end"] = jerk_stats(t, j, *end_window)[0]


def _comfort_kpis(rec: Recording, launch: Launch, cfg: LaunchConfig, out: dict,
                  notes: list[str]) -> None:
    for axis, weighting in (("x", "Wd"), ("z", "Wk")):
        keys = (f"aw{axis}_rms", f"mtvv_{axis}", f"vdv_{axis}", f"crest_factor_{axis}")
        acc = _accel(rec, axis, launch.start - 5.0, launch.end + cfg.comfort_tail)
        if acc is None:
            out.update(dict.fromkeys(keys, NAN))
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


def _drivability_kpis(rec: Recording, launch: Launch, cfg: LaunchConfig, out: dict,
                      notes: list[str]) -> None:
    out.update(response_delay=NAN, initial_kick=NAN, engine_flare=NAN,
               shuffle_amplitude=NAN, shuffle_frequency=NAN)
    t0, t1 = launch.start - _PAD, launch.end + cfg.shuffle_tail + _PAD
    acc = _accel(rec, "x", t0, t1)
    if acc is None:
        sp = vehicle_speed_signal(rec)
        if sp is not None:
            t, v, _ = to_uniform(sp[0], sp[1], None, t0, t1)
            acc = (t, np.gradient(v, t), 1.0 / float(np.median(np.diff(t))))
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
                warn: bool = True) -> dict[str, float | str]:
    """Every KPI of one launch (see the module docstring for keys and units).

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

    Returns
    -------
    dict
        SI floats plus the text keys ``onset``, ``jerk_source``, ``clutch_torque_source`` and
        ``warnings``; ``nan`` where a value could not be computed (``warnings`` says why).
    """
    cfg = config or DEFAULT_CONFIG
    notes: list[str] = []
    out: dict[str, float | str] = {
        "index": launch.index, "start": launch.start, "end": launch.end,
        "lockup": launch.lockup, "onset": launch.onset,
        "starting_time": launch.duration if launch.lockup else NAN,
    }
    if not launch.lockup:
        notes.append("no clutch lock-up detected: starting_time undefined, end is the cut-off")
    _speed_kpis(rec, launch, cfg, out, notes)
    _clutch_kpis(rec, launch, cfg, out, notes)
    _jerk_kpis(rec, launch, cfg, out, notes, warn)
    _drivability_kpis(rec, launch, cfg, out, notes)
    _comfort_kpis(rec, launch, cfg, out, notes)
    out["warnings"] = "; ".join(notes)
    return out


def launch_table(rec: Recording, launches: list[Launch] | None = None,
                 config: LaunchConfig | None = None, *, warn: bool = True
                 ) -> list[dict[str, float | str]]:
    """:func:`launch_kpis` of every launch (detected when ``launches`` is ``None``)."""
    if launches is None:
        launches = detect_launches(rec, config)
    return [launch_kpis(rec, launch, config, warn=warn) for launch in launches]
