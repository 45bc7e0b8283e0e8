"""Spectral diagnosis of a recording: per launch, the peaks of each signal and their sources.

For each launch window (start → lock-up + ``tail``; the whole recording when there is no
launch) and each analysed signal the diagnosis

1. computes a Hann amplitude spectrum and finds its significant peaks (prominence above the
   noise floor, :func:`~.peaks.find_peaks`);
2. tracks the engine orders (and gear mesh / wheel orders when configured and logged) along the
   measured speeds and keeps those that stand above the local spectral floor
   (:func:`~.evidence.order_evidence`) as one *order component* entry each;
3. attributes every peak (:mod:`.attribution`): peaks whose energy follows a present order are
   folded into its entry, the rest go to the mount / shuffle / road bands or stay
   ``unattributed``;
4. lists the ``max_peaks`` most prominent remaining peaks per signal; the others are kept in
   :attr:`SignalSpectrum.minor` and counted, not shown in the main table.

Signals sampled too slowly for a band are flagged ("ESP_1.LongAccel at 50 Hz cannot show
58 Hz …"), never reported as having no peak there.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from dctval.core.recording import Recording
from dctval.launch.detect import Launch, detect_launches, vehicle_speed_signal
from dctval.launch.jerk import signal_uniform
from dctval.spectral.attribution import (
    PARTNERS,
    VERTICAL,
    AttributedPeak,
    AttributionConfig,
    TrackedSource,
    attribute_peak,
    engine_sources,
    finite_or_none,
    follows_order,
    mount_band_from_modes,
)
from dctval.spectral.evidence import RoadEvidence, order_evidence, road_evidence
from dctval.spectral.orders import order_frequency, order_track
from dctval.spectral.peaks import Peak, find_peaks
from dctval.spectral.spectrum import amplitude_spectrum, spectrogram
from dctval.validate.diagnosis_results import Diagnosis, SignalSpectrum, WindowDiagnosis

#: Quantities analysed when present (canonical and model-only names). A simulation's
#: ``engine_torque_total`` (crank torque with the firing harmonics) replaces its
#: ``engine_torque`` (the ECU's mean torque, which holds no orders).
ANALYSED = ("accel_x", "accel_y", "accel_z", "engine_torque", "engine_torque_total",
            "jerk_x", "jerk_z",
            "mount_force_x", "mount_force_z", "suspension_force_f", "suspension_force_r")

#: Longest standstill (before the onset) and drive (after lock-up) compared for road input [s].
ROAD_STRETCH = 2.0


@dataclass
class _SignalWork:
    """What phase 1 found for one signal, before attribution."""

    spec: SignalSpectrum
    stft: tuple
    tracked: list[TrackedSource]
    peaks: list[Peak]
    resolution: float
    road: RoadEvidence | None


def _bandwidth_flags(name: str, rate: float, bands: dict[str, float]) -> list[str]:
    nyquist = rate / 2.0
    return [f"{name} at {rate:.0f} Hz cannot show {f:.0f} Hz ({band}; Nyquist {nyquist:.0f} Hz)"
            for band, f in bands.items() if f > nyquist]


def _tracked_sources(rec: Recording, t: np.ndarray, x: np.ndarray, fs: float, frame: float,
                     cfg: AttributionConfig, engine) -> list[TrackedSource]:
    nyq = fs / 2.0
    out: list[TrackedSource] = []
    if engine is not None:
        et, ew = engine
        top = float(np.nanmax(ew)) if ew.size else 0.0
        orders = tuple(k for k in cfg.engine_orders if order_frequency(k, top) < nyq)
        if orders:
            out += engine_sources(order_track(t, x, et, ew, orders, frame), cfg.firing_order)
    for name, (teeth, shaft) in cfg.gear_mesh.items():
        if rec.has_quantity(shaft):
            s = rec.quantity(shaft)
            if order_frequency(teeth, float(np.nanmax(s.values))) < nyq:
                tr = order_track(t, x, s.t, s.values.astype(float), (float(teeth),), frame)
                out.append(TrackedSource(f"gear mesh {name}",
                                         f"{teeth} teeth × {shaft} / 2π (gear mesh)",
                                         tr[float(teeth)]))
    sp = vehicle_speed_signal(rec)
    if sp is not None and cfg.wheel_orders:
        wt, wv = sp[0], sp[1] / cfg.tyre_radius
        tr = order_track(t, x, wt, wv, cfg.wheel_orders, frame)
        for k, track in tr.items():
            out.append(TrackedSource(f"wheel order {k:g}",
                                     f"{k:g} × wheel rotation ({sp[2]} / tyre radius)", track))
    return out


def _road(sig, win: WindowDiagnosis, launch: Launch | None, span: tuple[float, float],
          cfg: AttributionConfig) -> RoadEvidence | None:
    """Road evidence of a vertical signal: after lock-up against standstill before the onset."""
    if launch is None:
        return None
    d0 = launch.end if launch.lockup else 0.5 * (launch.start + launch.end)
    d1 = min(d0 + ROAD_STRETCH, span[1])
    s0 = max(launch.start - ROAD_STRETCH, span[0])
    try:
        _, drive, fs = signal_uniform(sig, None, d0, d1)
        _, stand, _ = signal_uniform(sig, None, s0, launch.start)
    except ValueError:
        return None
    return road_evidence(drive, stand, fs, cfg.road_band, cfg.road_ratio)


def _prepare(rec: Recording, quantity: str, win: WindowDiagnosis, cfg: AttributionConfig,
             engine, order_bands: dict[str, float], launch: Launch | None,
             span: tuple[float, float]) -> _SignalWork | None:
    """Phase 1 for one signal: spectrum, peaks, order tracks with evidence, road evidence."""
    sig = rec.quantity(quantity)
    name = rec.quantity_source(quantity) or quantity
    if len(sig) < 16:
        return None
    rate = sig.sample_rate
    bands = {f"driveline shuffle {cfg.shuffle_band[0]:g}-{cfg.shuffle_band[1]:g} Hz":
             cfg.shuffle_band[1],
             f"powertrain mount {cfg.mount_band[0]:g}-{cfg.mount_band[1]:g} Hz":
             cfg.mount_band[1], **order_bands}
    if quantity in VERTICAL:
        bands[f"road {cfg.road_band[0]:g}-{cfg.road_band[1]:g} Hz"] = cfg.road_band[1]
    win.flags += _bandwidth_flags(name, rate, bands)
    t, x, fs = signal_uniform(sig, rate, win.t0, win.t1)
    if t.size < 16:
        win.flags.append(f"{name}: fewer than 16 samples in {win.t0:.2f}-{win.t1:.2f} s")
        return None
    f, a = amplitude_spectrum(x, fs, "hann")
    spec = SignalSpectrum(quantity, name, sig.unit, rate, f, a)
    win.spectra.append(spec)
    duration = t[-1] - t[0]
    frame = min(0.5, duration / 2.0)
    n = int(round(frame * fs))
    stft = spectrogram(x, fs, n, (3 * n) // 4, "hann")
    if win.spectrogram is None:
        win.spectrogram = (quantity, stft[0], t[0] + stft[1], stft[2])
    peaks = find_peaks(f, a, window="hann", min_frequency=max(0.5, 2.0 / duration),
                       max_frequency=0.45 * fs, max_peaks=50)
    tracked = _tracked_sources(rec, t, x, fs, frame, cfg, engine)
    for src in tracked:
        # peaks whose energy does not follow this order are resonances its line may pass
        fixed = [p.frequency for p in peaks
                 if (follows_order(p, src, stft, 1.0 / duration) or ("off",))[0] != "yes"]
        src.evidence = order_evidence(src.track, stft, fs, frame, snr=cfg.order_snr,
                                      fixed=fixed)
        s = src.track.summary()
        ev = src.evidence
        s.update(signal=name, source=src.label, present=ev.significant, snr=ev.snr,
                 floor=ev.floor, tracked_amplitude=ev.amplitude)
        win.orders.append({k: (finite_or_none(v) if isinstance(v, float) else v)
                           for k, v in s.items()})
    road = None
    if quantity in VERTICAL:
        road = _road(sig, win, launch, span, cfg)
        if road is not None:
            win.road[quantity] = road
    return _SignalWork(spec, stft, tracked, peaks, 1.0 / duration, road)


def _attribute(work: _SignalWork, partner_freqs: Sequence[float], cfg: AttributionConfig,
               launch_index: int | None, max_peaks: int) -> None:
    """Phase 2 for one signal: attribute, fold order ripple into order entries, rank."""
    spec = work.spec
    merged: dict[str, int] = {}
    entries: list[AttributedPeak] = []
    for p in work.peaks:
        source, reason, alts, folded = attribute_peak(
            p, spec.quantity, work.tracked, work.stft, work.resolution, cfg, work.road,
            partner_freqs, spec.unit)
        if folded:
            merged[source] = merged.get(source, 0) + 1
            continue
        entries.append(AttributedPeak(spec.signal, spec.quantity, spec.unit, p.frequency,
                                      p.amplitude, source, reason, alts, launch_index,
                                      prominence=p.prominence))
    orders = []
    for src in work.tracked:
        ev = src.evidence
        if not ev.significant:
            continue
        valid = (src.track.frequency >= ev.frequency_min) & \
            (src.track.frequency <= ev.frequency_max)
        reason = src.describe()
        if merged.get(src.label):
            reason += f"; {merged[src.label]} spectral peaks on the order line folded in"
        orders.append(AttributedPeak(
            spec.signal, spec.quantity, spec.unit, float(np.mean(src.track.frequency[valid])),
            ev.amplitude, src.label, reason, [], launch_index, kind="order",
            frequency_range=(ev.frequency_min, ev.frequency_max),
            prominence=ev.amplitude - ev.floor, merged=merged.get(src.label, 0)))
    entries.sort(key=lambda e: e.prominence, reverse=True)
    spec.peaks = sorted(orders + entries[:max_peaks], key=lambda e: e.frequency)
    spec.minor = sorted(entries[max_peaks:], key=lambda e: e.frequency)


def _windows(rec_span: tuple[float, float], launches: list[Launch], tail: float,
             min_window: float) -> list[tuple[WindowDiagnosis, Launch | None]]:
    if not launches:
        return [(WindowDiagnosis(None, *rec_span), None)]
    out = []
    for launch in launches:
        t1 = max(launch.end + tail, launch.start + min_window)
        out.append((WindowDiagnosis(launch.index, launch.start, min(t1, rec_span[1])), launch))
    return out


def _order_lines(win: WindowDiagnosis, engine, cfg: AttributionConfig) -> dict[str, float]:
    """Engine order lines for the plots; returns the firing-order band for bandwidth flags."""
    bands: dict[str, float] = {}
    if engine is None:
        return bands
    sel = (engine[0] >= win.t0) & (engine[0] <= win.t1)
    if not sel.any():
        return bands
    hi = float(engine[1][sel].max())
    fo = cfg.firing_order
    bands[f"engine order {fo:g} up to {order_frequency(fo, hi):.0f} Hz"] = \
        float(order_frequency(fo, hi))
    tt = np.linspace(win.t0, win.t1, 50)
    for k in cfg.engine_orders:
        win.order_lines[f"order {k:g}"] = (tt, order_frequency(k, np.interp(tt, *engine)))
    return bands


def diagnose(rec: Recording, launches: list[Launch] | None = None, *,
             config: AttributionConfig | None = None,
             modes: Sequence[tuple[float, float, str]] | None = None,
             tail: float = 0.5, min_window: float = 1.0, max_peaks: int = 5,
             quantities: Sequence[str] = ANALYSED) -> Diagnosis:
    """Spectral diagnosis of ``rec``.

    Parameters
    ----------
    rec
        Decoded test or simulation.
    launches
        Windows to analyse; detected with default thresholds when ``None``. With no launch,
        the whole recording is one window (``launch = None``).
    config
        Bands, thresholds, orders, gear teeth.
    modes
        Optional modal analysis ``(frequency [Hz], damping [1], dominant DOF)``: the mount band
        is taken from the powertrain modes in it.
    tail
        Time after lock-up included [s].
    min_window
        Shortest window [s] (extended past the end when shorter).
    max_peaks
        Spectral peaks per signal and window in the main table (order components come on
        top); the less prominent ones are kept in :attr:`SignalSpectrum.minor`.
    quantities
        Quantities analysed when present.
    """
    cfg = config or AttributionConfig()
    notes: list[str] = []
    if modes:
        band = mount_band_from_modes(modes)
        if band is not None:
            cfg = replace(cfg, mount_band=band)
            notes.append(f"powertrain mount band {band[0]:.1f}-{band[1]:.1f} Hz from the "
                         "modal analysis")
    if launches is None:
        launches = detect_launches(rec)
    spans = [(s.t[0], s.t[-1]) for s in rec if len(s) >= 2]
    if not spans:
        return Diagnosis([], [], ["empty recording"])
    rec_span = (min(a for a, _ in spans), max(b for _, b in spans))
    if not launches:
        notes.append("no launch found: the whole recording is analysed as one window; "
                     "road excitation needs a standstill to compare with and is not judged")
    engine = None
    if rec.has_quantity("engine_speed"):
        es = rec.quantity("engine_speed")
        if len(es) >= 2:
            engine = (es.t, es.values.astype(np.float64))
    if "engine_torque_total" in quantities and rec.has_quantity("engine_torque_total"):
        quantities = [q for q in quantities if q != "engine_torque"]
    windows = []
    for win, launch in _windows(rec_span, list(launches), tail, min_window):
        order_bands = _order_lines(win, engine, cfg)
        work = {q: w for q in quantities if rec.has_quantity(q)
                and (w := _prepare(rec, q, win, cfg, engine, order_bands, launch, rec_span))}
        for q, w in work.items():
            partner = work.get(PARTNERS.get(q, ""))
            partner_freqs = [p.frequency for p in partner.peaks] if partner else []
            _attribute(w, partner_freqs, cfg, win.launch, max_peaks)
        win.flags = list(dict.fromkeys(win.flags))
        windows.append(win)
    return Diagnosis(windows, list(launches), notes)


@dataclass
class LaunchAnalysis:
    """The launches, their KPIs, the gear changes and the derived signals of one recording.

    Attributes
    ----------
    launches
        Every launch from standstill (:func:`~dctval.launch.detect.detect_launches`).
    kpis
        One :class:`~dctval.launch.results.LaunchKPIs` per launch.
    shifts
        Every gear change (:func:`~dctval.launch.shifts.detect_shifts`).
    derived
        Name → provenance of each signal derived and added to the recording.
    """

    launches: list[Launch]
    kpis: list
    shifts: list
    derived: dict[str, str]


def analyse_launches(rec: Recording, ratios=None, config=None) -> LaunchAnalysis:
    """Derive what the recording lacks, find launches and shifts, compute the KPIs.

    Parameters
    ----------
    rec
        Decoded test or simulation; the derived signals (slave speed from shaft or wheel
        speeds with ``ratios``, vehicle speed from the wheels, acceleration from the speed) are
        added to it (:func:`~dctval.launch.lockup.add_derived_signals`).
    ratios
        :class:`~dctval.launch.lockup.DriveRatios` of this car, or ``None`` (never a preset's).
    config
        :class:`~dctval.launch.config.LaunchConfig`.
    """
    import warnings

    from dctval.launch.kpis import launch_kpis
    from dctval.launch.lockup import add_derived_signals
    from dctval.launch.shifts import detect_shifts

    added = add_derived_signals(rec, ratios, config)
    launches = detect_launches(rec, config, ratios=ratios)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")         # the same text goes into each KPI's warnings
        kpis = [launch_kpis(rec, launch, config, warn=False) for launch in launches]
    return LaunchAnalysis(launches, kpis, detect_shifts(rec, config),
                          {name: rec[name].source.signal for name in added})


def load_drive_ratios(path):
    """:class:`~dctval.launch.lockup.DriveRatios` of the car a log comes from.

    Either a vehicle parameter TOML of the model (:func:`~dctval.model.params_toml.load_params`:
    gears 1 and 2, their final drives, the tyre radius), or a small vehicle file::

        [vehicle]
        gear_ratios = [3.5, 2.087, 1.343, 0.933, 0.974, 0.778, 0.653]   # gear 1, 2, … [1]
        final_drive = [4.8, 4.8, 4.8, 4.8, 3.429, 3.429, 3.429]        # per gear, or one number
        tyre = "225/45 R17"          # or tyre_radius = 0.308 [m]

    Raises
    ------
    InputError
        A missing or malformed entry, naming the file and key.
    """
    from dctval.core.errors import InputError
    from dctval.core.tomlfile import read_toml
    from dctval.launch.lockup import DriveRatios, tyre_rolling_radius

    data = read_toml(path, "vehicle file")
    table = data.get("vehicle")
    if not isinstance(table, dict):
        from dctval.model.params_toml import load_params

        return DriveRatios.from_params(load_params(path), str(path))

    def numbers(key: str, value) -> list[float]:
        values = value if isinstance(value, list) else [value]
        if not values or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                 and v > 0 for v in values):
            raise InputError(path, "must be a positive number or a list of them",
                             f"key vehicle.{key}")
        return [float(v) for v in values]

    if "gear_ratios" not in table:
        raise InputError(path, "missing gear_ratios (gear 1, 2, …)", "key vehicle.gear_ratios")
    gears = numbers("gear_ratios", table["gear_ratios"])
    finals = numbers("final_drive", table.get("final_drive", float("nan"))) \
        if "final_drive" in table else []
    if len(finals) == 1:
        finals = finals * len(gears)
    if finals and len(finals) != len(gears):
        raise InputError(path, f"{len(finals)} final drives for {len(gears)} gears",
                         "key vehicle.final_drive")
    if "tyre" in table:
        try:
            radius = tyre_rolling_radius(str(table["tyre"]))
        except ValueError as exc:
            raise InputError(path, str(exc), "key vehicle.tyre") from None
    elif "tyre_radius" in table:
        radius = numbers("tyre_radius", table["tyre_radius"])[0]
    else:
        radius = float("nan")
    return DriveRatios(dict(enumerate(gears, 1)), dict(enumerate(finals, 1)), radius, str(path))
