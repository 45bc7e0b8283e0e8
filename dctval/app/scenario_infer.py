"""Infer the test scenario (grade, road class) from a decoded log when nobody said which.

What is inferred from what, so that a report can say it:

* **Grade** — at standstill the body accelerometer reads the component of gravity along the
  car's x axis, :math:`a_x = g \\sin\\alpha` (uphill positive). The mean ``accel_x`` over the
  standstill before the first launch gives :math:`\\alpha = \\arcsin(a_x/g)` and the grade
  :math:`\\tan\\alpha` [rise/run].
  The model's ``accel_x`` is a specific force like a real sensor's, so this works on
  simulations too. Where the accelerometer does not sense gravity (a gravity-compensated
  module) or the ramp begins ahead of the standing car, the standstill reads ≈0; then the
  **driving-resistance balance** after lock-up (first gear, clutch closed) is used:
  :math:`\\sin\\alpha = [T_e i / r - m_{eq} \\dot v - \\tfrac12 \\rho c_d A v^2]/(m g) - f_r`
  with the engine torque T_e and speed v of the log, the overall first-gear ratio i, the
  tyre's loaded radius r, the car's total mass m (body, powertrain, wheels), equivalent mass
  :math:`m_{eq} = m + J/r^2` with J every rotating inertia reflected to the wheels (engine,
  DMF, clutch disc and input shaft × i², output shaft × i_fd², differential, wheels) and the
  resistances of the vehicle parameters; it is taken when it reads at
  least 3 % (below that it is within the parameters' uncertainty) and rounded to 0.5 %.
* **Road class** — the body's vertical acceleration grows with the road's roughness:
  for the ISO 8608 displacement PSD :math:`G_q(n) = G_q(n_0)(n/n_0)^{-2}` driven at speed v
  the time PSD is :math:`G_q(f) = G_q(n_0) n_0^2 v / f^2`, so the band-limited variance of
  the body acceleration is :math:`\\sigma^2 = K\\, G_q(n_0)\\, v\\, I(v)` with
  :math:`I(v) = \\int |H(f)|^2 n_0^2 / f^2\\,df`, H the quarter-car response from road
  displacement to body acceleration and K the full-car factor (below). With the measured
  :math:`\\sigma` (``accel_z`` band-passed 0.5–10 Hz, robust σ = 1.4826·MAD so that a short
  event such as running onto a ramp does not count as roughness, minus its level at
  standstill, which
  is engine and sensor noise, not road) and the mean speed v̄ this estimates
  :math:`G_q(n_0)`; the class is the one whose ÷2…×2 span contains it, and "I" (smooth) below
  half of class A. The window is the drive after lock-up (0.3 s after it, up to 3 s long),
  where the speed is highest and the launch's own pitch and mount transients have decayed;
  without 1 s of it, the launch itself (which reads rougher: its transients count as road).

  The thresholds this implies for the accel_z RMS are :func:`road_class_thresholds`; at
  v̄ = 5 m/s: class A from ≈0.06 m/s², B ≈0.12, C ≈0.24, D ≈0.47 …, doubling per class.
* **Adhesion** — cannot be seen at standstill; the default (dry asphalt) is kept and the
  report says so.

The quarter-car is the compact-car set of the field notes (sprung 868 kg / 4, unsprung
29.5 kg, spring 20.6 kN/m, damper 1600 N·s/m per corner, tyre 200 kN/m). A full car responds
less at the body accelerometer: the two axles' inputs are uncorrelated at these wavelengths
(averaging them halves the variance), the tyre envelops short wavelengths and pitch inertia
takes a share. K = 0.2 is that ratio measured on the bundled model (dctval.model.simulate,
road classes A–D, seeds 1 and 2, 3 s after lock-up at ≈4.7 m/s: K = 0.18–0.27). On seeds 1–4
of flat and A–D, 17 of 20 runs land in their own class and the other three one class off: a
few metres of random road are a short sample. The estimate is good to about one class.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dctval.core.constants import STANDARD_GRAVITY
from dctval.core.recording import Recording
from dctval.model.road import N0, ROAD_CLASSES

G0 = STANDARD_GRAVITY  # [m/s²]
N_RANGE = (0.011, 2.83)  # ISO 8608 validity of the PSD [1/m]
ACCEL_BAND = (0.5, 10.0)  # band of accel_z used for the road estimate [Hz]

#: Class geometric means Gq(n0) [m³] (ISO 8608 / GB 7031): the model's classes, less the
#: smooth "I".
CLASS_GQ0 = {c: gq0 for c, gq0 in ROAD_CLASSES.items() if gq0 > 0}


@dataclass(frozen=True)
class QuarterCar:
    """Quarter-car of the road-class estimate.

    Attributes
    ----------
    sprung_mass, unsprung_mass
        [kg] per corner.
    spring, tyre
        Suspension and tyre vertical stiffness [N/m].
    damper
        Suspension damping [N·s/m].
    full_car_factor
        K: body-accelerometer variance of the full car per quarter-car variance [1].
    """

    sprung_mass: float = 217.0
    unsprung_mass: float = 29.5
    spring: float = 20.6e3
    damper: float = 1600.0
    tyre: float = 200e3
    full_car_factor: float = 0.2


@dataclass
class InferredScenario:
    """A scenario inferred from a log, with the evidence.

    Attributes
    ----------
    names
        Scenario names for :func:`dctval.model.scenarios.resolve_scenario`
        (``["road-B"]`` or ``["flat"]``).
    grade
        Inferred grade [1, rise/run].
    road_class
        ``"A"`` … ``"H"`` or ``"I"`` (smooth).
    notes
        One sentence per inference: what was inferred from what.
    evidence
        The numbers behind it (SI).
    """

    names: list[str]
    grade: float
    road_class: str
    notes: list[str] = field(default_factory=list)
    evidence: dict[str, Any] = field(default_factory=dict)


def body_accel_response(f: np.ndarray, car: QuarterCar = QuarterCar()) -> np.ndarray:
    """|H(f)|: body acceleration per road displacement of the quarter-car [1/s²]."""
    w = 2 * np.pi * np.asarray(f, dtype=np.float64)
    ms, mu, ks, cs, kt = (car.sprung_mass, car.unsprung_mass, car.spring, car.damper,
                          car.tyre)
    s = 1j * w
    a11 = ms * s**2 + cs * s + ks
    a12 = -(cs * s + ks)
    a22 = mu * s**2 + cs * s + ks + kt
    det = a11 * a22 - a12 * a12
    zs = -a12 * kt / det  # body displacement per road displacement
    return np.abs(-(w**2) * zs)


def road_sensitivity(speed: float, car: QuarterCar = QuarterCar(),
                     band: tuple[float, float] = ACCEL_BAND) -> float:
    """I(v) = σ²/(Gq(n0)·v): band-limited body-acceleration variance per unit PSD [1/(m·s⁴)·s].

    Parameters
    ----------
    speed
        Driving speed v [m/s].
    """
    lo = max(band[0], N_RANGE[0] * speed)
    hi = min(band[1], N_RANGE[1] * speed)
    if not hi > lo:
        return 0.0
    f = np.geomspace(lo, hi, 2000)
    integrand = body_accel_response(f, car) ** 2 * N0**2 / f**2
    return float(car.full_car_factor * np.trapezoid(integrand, f))


def road_class_thresholds(speed: float, car: QuarterCar = QuarterCar()) -> dict[str, float]:
    """accel_z RMS [m/s²] at the lower edge (mean ÷ 2) of each class at ``speed`` [m/s]."""
    sens = road_sensitivity(speed, car)
    return {c: math.sqrt(g / 2 * speed * sens) for c, g in CLASS_GQ0.items()}


def classify_gq0(gq0: float) -> str:
    """Road class whose ÷2…×2 span holds Gq(n0) [m³]; ``"I"`` below half of class A."""
    if not gq0 >= CLASS_GQ0["A"] / 2:
        return "I"
    best = min(CLASS_GQ0, key=lambda c: abs(math.log(gq0 / CLASS_GQ0[c])))
    return best


def _away_from_shifts(rec: Recording, grid: np.ndarray, before: float, after: float
                      ) -> np.ndarray:
    """Mask of ``grid`` [s] outside [change − before, change + after] of every change of the
    logged ``gear`` (all true without one)."""
    keep = np.ones(grid.size, dtype=bool)
    if rec.has_quantity("gear"):
        g = rec.quantity("gear")
        codes = np.round(g.values.astype(np.float64))
        for tc in g.t[1:][codes[1:] != codes[:-1]]:
            keep &= ~((grid > tc - before) & (grid < tc + after))
    return keep


def robust_variance(x: np.ndarray) -> float:
    """Variance from the median absolute deviation, (1.4826·MAD)² (unit of x squared).

    Equals the variance for a Gaussian signal (the body's response to random roughness) but
    ignores short events, such as the wheels running onto a ramp or over a kerb.
    """
    x = np.asarray(x, dtype=np.float64)
    if x.size == 0:
        return 0.0
    mad = float(np.median(np.abs(x - np.median(x))))
    return (1.482602218505602 * mad) ** 2


def _bandpass(x: np.ndarray, fs: float, band: tuple[float, float]) -> np.ndarray:
    from scipy import signal as sps

    hi = min(band[1], 0.45 * fs)
    sos = sps.butter(2, [band[0], hi], btype="band", fs=fs, output="sos")
    if x.size <= 30:
        return x - x.mean()
    return sps.sosfiltfilt(sos, x)


def _uniform(rec: Recording, quantity: str, t0: float, t1: float, rate: float
             ) -> np.ndarray:
    sig = rec.quantity(quantity)
    t, idx = np.unique(sig.t, return_index=True)
    grid = t0 + np.arange(int(max((t1 - t0) * rate, 0)) + 1) / rate
    return np.interp(grid, t, sig.values.astype(np.float64)[idx])


#: Smallest grade the resistance balance reports [1]; below it is parameter uncertainty.
BALANCE_MIN_GRADE = 0.03


def grade_from_balance(rec: Recording, launch: Any, params: Any, *, rate: float = 100.0
                       ) -> tuple[float, dict[str, Any]] | None:
    """Grade [1] from the driving-resistance balance after lock-up, or ``None``.

    Needs ``engine_torque`` and ``vehicle_speed``, a lock-up, and 0.6 s of driving after it
    away from gear changes; each sample is balanced with its engaged gear's ratio and
    inertias (``gear`` when logged, else 1st). ``params`` is a ``VehicleParams``.
    """
    from dctval.launch.jerk import lowpass_zero_phase

    if not (launch.lockup and rec.has_quantity("engine_torque")
            and rec.has_quantity("vehicle_speed")):
        return None
    t_last = min(float(rec.quantity(q).t[-1]) for q in ("engine_torque", "vehicle_speed"))
    t0, t1 = launch.end + 0.3, t_last - 0.3
    if t1 - t0 < 1.0:
        return None
    pad = 1.0
    te = lowpass_zero_phase(_uniform(rec, "engine_torque", t0 - pad, t1 + pad, rate), rate, 1.0)
    v = lowpass_zero_phase(_uniform(rec, "vehicle_speed", t0 - pad, t1 + pad, rate), rate, 1.0)
    a = np.gradient(v, 1.0 / rate)
    k0, k1 = int(pad * rate), int(pad * rate) + int((t1 - t0) * rate) + 1
    te, v, a = te[k0:k1], v[k0:k1], a[k0:k1]
    g, b, e = params.gears, params.body, params.engine
    # per engaged gear: its mesh, the clutch / input shaft / output shaft it runs on, its
    # final drive (1st and 3rd on clutch 1 and output shaft 1, 2nd on clutch 2 and shaft 2)
    trains = {1: (g.first, 0, g.final1), 2: (g.second, 1, g.final2), 3: (g.third, 0, g.final1)}
    # the tyre force acts at the loaded radius (the unloaded one overstates the lever by ~6 %)
    r = params.tyre.radius - params.tyre.nominal_load / params.tyre.vertical_stiffness
    mass = params.total_mass
    gears = np.ones(te.size, dtype=int)
    keep = np.ones(te.size, dtype=bool)
    if rec.has_quantity("gear"):
        gears = np.round(_uniform(rec, "gear", t0, t1, rate))[: te.size].astype(int)
        # a shift's torque phase precedes the logged gear change, its clamp and the 1 Hz
        # low-pass follow it: leave [change − 0.6 s, change + 0.5 s] out
        keep &= _away_from_shifts(rec, t0 + np.arange(te.size) / rate, 0.6, 0.5)
        keep &= np.isin(gears, list(trains))
    if keep.sum() < 0.6 * rate:
        return None
    ratio = np.empty(te.size)
    m_eq = np.empty(te.size)
    for n, (mesh, k, final) in trains.items():
        sel = gears == n
        if not sel.any():
            continue
        i_fd = final.teeth_wheel / final.teeth_pinion
        i_total = mesh.teeth_wheel / mesh.teeth_pinion * i_fd
        # every rotating inertia reflected to the wheels: engine side up to the gear's
        # pinion, its output shaft, the differential, the wheels
        j_engine = (e.inertia + params.dmf.primary_inertia + params.dmf.secondary_inertia
                    + params.clutch.disc_inertia[k] + g.input_inertia[k])
        j_wheels = (j_engine * i_total**2 + g.output_inertia[k] * i_fd**2
                    + g.differential_inertia + 4 * params.driveline.wheel_inertia)
        ratio[sel] = i_total
        m_eq[sel] = mass + j_wheels / r**2
    te, v, a, ratio, m_eq = te[keep], v[keep], a[keep], ratio[keep], m_eq[keep]
    drag = 0.5 * b.air_density * b.drag_coefficient * b.frontal_area * v**2
    sin_alpha = (te * ratio / r - m_eq * a - drag) / (mass * G0) - b.rolling_resistance
    s_med = float(np.clip(np.median(sin_alpha), -1.0, 1.0))
    grade = math.tan(math.asin(s_med))
    return grade, {"balance_grade": grade, "balance_window": [t0, t1],
                   "balance_gears": sorted({int(n) for n in gears[keep]}),
                   "balance_ratio": float(np.median(ratio)),
                   "balance_equivalent_mass": float(np.median(m_eq))}


def infer_scenario(rec: Recording, launches: list, *, rate: float = 200.0,
                   car: QuarterCar = QuarterCar(), standstill: float = 1.0,
                   params: Any = None) -> InferredScenario:
    """Infer grade and road class from ``rec`` around its first launch.

    Parameters
    ----------
    rec
        The decoded log (needs ``accel_x`` for the grade, ``accel_z`` and
        ``vehicle_speed`` for the road class; what is missing is kept at its default).
    launches
        Detected launches (objects with ``start`` and ``end`` [s] in ``rec``'s clock).
    rate
        Resampling rate for the estimate [Hz].
    standstill
        Longest standstill span before the launch that is averaged [s].
    params
        ``VehicleParams`` for the resistance balance (default: the bundled preset).
    """
    notes: list[str] = []
    evidence: dict[str, Any] = {}
    grade = 0.0
    road_class = "I"
    if not launches:
        notes.append("no launch detected: kept the flat, smooth, dry-asphalt default")
        return InferredScenario(["flat"], 0.0, "I", notes, evidence)
    launch = launches[0]
    t_first = min(float(s.t[0]) for s in rec if len(s))
    s0 = max(t_first, launch.start - standstill)
    s1 = launch.start - 0.05
    if rec.has_quantity("accel_x") and s1 - s0 > 0.1:
        ax = float(np.mean(_uniform(rec, "accel_x", s0, s1, rate)))
        alpha = math.asin(max(-1.0, min(1.0, ax / G0)))
        grade = round(math.tan(alpha), 3)
        evidence.update(standstill_accel_x=ax, standstill_span=s1 - s0, grade=grade)
        notes.append(f"grade {100 * grade:.1f} % inferred from the mean longitudinal "
                     f"acceleration {ax:.3f} m/s² = g·sin α over {s1 - s0:.2f} s of standstill "
                     f"before launch 1 (a ramp that begins ahead of the standing car is not "
                     f"seen at standstill: give --scenario slope-N or a sidecar file)")
    else:
        notes.append("no grade at standstill: no accel_x or no standstill before the launch")
    if abs(grade) < 0.005:
        grade = 0.0
        if params is None:
            from dctval.model.params_toml import load_params

            params = load_params()
        balance = grade_from_balance(rec, launch, params)
        if balance is not None and abs(balance[0]) >= BALANCE_MIN_GRADE:
            grade = round(balance[0] * 200) / 200
            evidence.update(balance[1], grade=grade)
            w0, w1 = balance[1]["balance_window"]
            notes.append(f"grade {100 * grade:.1f} % inferred from the driving-resistance "
                         f"balance (engine torque, vehicle speed, engaged gear) over "
                         f"{w1 - w0:.1f} s after lock-up of launch 1 (the standstill read "
                         "≈0: the ramp begins ahead of the car, or the accelerometer does "
                         "not sense gravity)")
        elif balance is not None:
            evidence.update(balance[1])
    if rec.has_quantity("accel_z") and rec.has_quantity("vehicle_speed"):
        t_last = max(float(s.t[-1]) for s in rec if len(s))
        w0, w1 = launch.end + 0.3, min(launch.end + 3.3, t_last)
        if launch.lockup and w1 - w0 >= 1.0:
            where = f"{w1 - w0:.1f} s of driving after lock-up of launch 1"
        else:
            w0, w1 = launch.start, launch.end
            where = "launch 1 (no 1 s of driving after lock-up; reads rough)"
        az = _uniform(rec, "accel_z", w0, w1, rate)
        v = _uniform(rec, "vehicle_speed", w0, w1, rate)
        band = _bandpass(az, rate, ACCEL_BAND)
        quiet = _away_from_shifts(rec, w0 + np.arange(band.size) / rate, 0.6, 1.0)
        if quiet.sum() >= 0.5 * rate:    # a shift's own body motion is not road roughness
            band, v = band[quiet], v[: band.size][quiet]
            where += " away from gear changes"
        var_drive = robust_variance(band)
        var_still = 0.0
        if s1 - s0 > 0.3:
            var_still = robust_variance(_bandpass(_uniform(rec, "accel_z", s0, s1, rate),
                                                  rate, ACCEL_BAND))
        v_mean = float(np.mean(np.abs(v)))
        sens = road_sensitivity(v_mean, car)
        var_road = max(var_drive - var_still, 0.0)
        gq0 = var_road / (v_mean * sens) if v_mean > 0 and sens > 0 else 0.0
        road_class = classify_gq0(gq0)
        evidence.update(accel_z_rms=math.sqrt(var_drive),
                        accel_z_rms_standstill=math.sqrt(var_still), mean_speed=v_mean,
                        window=[w0, w1], gq0_estimate=gq0, road_class=road_class)
        label = "smooth (I)" if road_class == "I" else f"class {road_class}"
        notes.append(f"road {label} inferred from the vertical acceleration: RMS "
                     f"{math.sqrt(var_drive):.3f} m/s² (0.5–10 Hz) over {where} vs "
                     f"{math.sqrt(var_still):.3f} m/s² at standstill, at mean speed "
                     f"{v_mean:.2f} m/s → Gq(n0) ≈ {gq0:.3g} m³ (quarter-car estimate, "
                     f"full-car factor {car.full_car_factor:g})")
    else:
        notes.append("road kept smooth (I): no accel_z or vehicle_speed in the log")
    notes.append("adhesion kept at the default (dry asphalt): it cannot be inferred at "
                 "standstill")
    names = ["flat"] if road_class == "I" else [f"road-{road_class}"]
    return InferredScenario(names, grade, road_class, notes, evidence)
