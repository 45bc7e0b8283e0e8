"""Score one aligned launch: ISO/TS 18571 ratings, Sprague–Geers / Russell, KPI differences,
spectral features, and a verdict per criterion against the tolerances.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from dctval.core.numbers import format_number
from dctval.launch.results import kpi_unit
from dctval.validate.align import AlignedLaunch
from dctval.validate.iso18571 import ISO18571Result, iso18571
from dctval.validate.metrics import russell, sprague_geers
from dctval.validate.spectra import spectral_features
from dctval.validate.tolerances import Tolerance

#: Histories rated with ISO/TS 18571, in report order, with their labels and units.
RATED = {
    "engine_speed": ("clutch master speed", "rad/s"),
    "clutch1_speed": ("clutch slave speed", "rad/s"),
    "jerk_x": ("longitudinal jerk", "m/s³"),
    "jerk_z": ("vertical jerk", "m/s³"),
}

#: KPI criteria: tolerance key → (KPI name, its unit from dctval.launch.results).
KPI_CRITERIA = {
    f"kpi.{kpi}_{kind}": (kpi, kpi_unit(kpi)) for kpi, kind in (
        ("starting_time", "abs"), ("slip_work", "rel"), ("max_jerk_x", "rel"),
        ("max_jerk_z", "rel"), ("max_jerk_x_end", "rel"), ("max_jerk_z_end", "rel"),
        ("speed_at_lockup", "abs"))}

#: Spectral features compared, with their units.
#:
#: The frequency at which the tracked order 2 peaks (``order2_peak_frequency``) is reported but
#: not judged: order 2 lies at 2·n/60 by definition, so with the engine speeds agreeing (rated
#: above) its frequency is no model property; *where along the sweep* the amplitude happens to
#: be largest is. On a simulated launch replayed from its own log the tracked amplitudes at
#: the start (≈ 30 Hz) and the end (≈ 65 Hz) of the sweep were within 0.2 % of each other and
#: the "peak frequency" jumped by 36 Hz between test and model. The order's amplitude tracked
#: along the sweep (``order2_peak_amplitude_rel``) is the judged order-2 criterion.
SPECTRAL_CRITERIA = {
    "mount_peak_frequency_abs": ("mount_peak_frequency", "Hz"),
    "mount_peak_amplitude_rel": ("mount_peak_amplitude", "m/s³"),
    "order2_peak_amplitude_rel": ("order2_peak_amplitude", "m/s³"),
    "band_energy_rel": ("band_energy", "(m/s³)²"),
}


@dataclass
class Criterion:
    """The verdict of one criterion of one launch.

    Attributes
    ----------
    launch
        Launch number (0-based).
    key
        Tolerance key, ``"group.name"``.
    value
        What is judged: the rating R [1] (iso18571) or |Δ| (abs, SI unit) or |Δ|/|measured|
        (rel, [1]).
    unit
        Unit of ``value``.
    measured, simulated
        The two underlying numbers (ratings have no measured/simulated: NaN).
    quantity_unit
        Unit of ``measured`` and ``simulated``.
    pass_limit, warn_limit, mode
        From the tolerance.
    verdict
        ``"pass"``, ``"warn"``, ``"fail"`` or ``"skip"`` (value not available).
    message
        ``"measured X vs allowed Y"`` with the context.
    """

    launch: int
    key: str
    value: float
    unit: str
    measured: float
    simulated: float
    quantity_unit: str
    pass_limit: float
    warn_limit: float
    mode: str
    verdict: str
    message: str

    def to_dict(self) -> dict[str, Any]:
        """Fields as plain values."""
        return asdict(self)


@dataclass
class LaunchScores:
    """Everything scored for one launch (see :func:`score_launch`)."""

    iso: dict[str, ISO18571Result] = field(default_factory=dict)
    sprague_geers: dict[str, dict[str, float]] = field(default_factory=dict)
    russell: dict[str, dict[str, float]] = field(default_factory=dict)
    kpi_measured: dict[str, float] = field(default_factory=dict)
    kpi_simulated: dict[str, float] = field(default_factory=dict)
    spectra_measured: dict[str, dict[str, float]] = field(default_factory=dict)
    spectra_simulated: dict[str, dict[str, float]] = field(default_factory=dict)
    criteria: list[Criterion] = field(default_factory=list)


def format_value(x: float, unit: str, limit: float | None = None) -> str:
    """``x`` to 4 significant digits (more when that would print it equal to ``limit``)."""
    text = format_number(x, 4, missing="n/a", limit=limit)
    return f"{text} {unit}" if unit and unit != "1" and text != "n/a" else text


def judge(launch: int, tol: Tolerance, measured: float, simulated: float, quantity_unit: str,
          rating: float | None = None) -> Criterion:
    """One criterion's value, verdict and message.

    ``rating`` is given for ``min``-mode criteria (ISO ratings); otherwise the value is the
    absolute or relative difference of ``simulated`` and ``measured``.
    """
    if tol.mode == "min":
        value = math.nan if rating is None else float(rating)
        unit = "1"
        msg = f"measured R = {format_value(value, '', tol.pass_limit)} vs allowed {tol.allowed()}"
    else:
        m, s = float(measured), float(simulated)
        diff = abs(s - m)
        if tol.mode == "abs":
            value, unit = diff, quantity_unit
        else:
            value = diff / abs(m) if m != 0 else (0.0 if diff == 0 else math.inf)
            unit = "1"
        if math.isnan(m) or math.isnan(s):
            value = math.nan
        allowed = f"{tol.allowed()} {unit}" if unit != "1" else tol.allowed()
        what = "|Δ|" if tol.mode == "abs" else "|Δ|/|test|"
        shown = format_value(value, unit, tol.pass_limit)
        msg = (f"measured {what} = {shown} vs allowed {allowed} "
               f"(test {format_value(m, quantity_unit)}, model {format_value(s, quantity_unit)})")
    verdict = tol.verdict(value)
    if verdict == "skip":
        msg = "not available: " + msg
    return Criterion(launch, tol.key, value, unit,
                     math.nan if tol.mode == "min" else float(measured),
                     math.nan if tol.mode == "min" else float(simulated), quantity_unit,
                     tol.pass_limit, tol.warn_limit, tol.mode, verdict, msg)


def score_launch(index: int, aligned: AlignedLaunch, kpi_measured: dict[str, Any],
                 kpi_simulated: dict[str, Any], tolerances: dict[str, Tolerance]
                 ) -> LaunchScores:
    """Rate the histories, compare the KPIs and spectra, and judge every criterion.

    Parameters
    ----------
    index
        Launch number (0-based).
    aligned
        The launch on one time base (:func:`dctval.validate.align.align_launch`).
    kpi_measured, kpi_simulated
        :func:`dctval.launch.kpis.launch_kpis` of the test and of the model (SI).
    tolerances
        :func:`dctval.validate.tolerances.load_tolerances`.
    """
    out = LaunchScores()
    dt = aligned.dt
    for q in RATED:
        if q in aligned.measured and q in aligned.simulated:
            m, s = aligned.measured[q], aligned.simulated[q]
            out.iso[q] = iso18571(m, s, dt)
            out.sprague_geers[q] = sprague_geers(m, s, dt).to_dict()
            out.russell[q] = russell(m, s, dt).to_dict()
        key = f"iso18571.{q}"
        if key in tolerances:
            rating = out.iso[q].overall if q in out.iso else None
            out.criteria.append(judge(index, tolerances[key], math.nan, math.nan, "1", rating))
    out.kpi_measured = {k: _num(v) for k, v in kpi_measured.items() if _is_num(v)}
    out.kpi_simulated = {k: _num(v) for k, v in kpi_simulated.items() if _is_num(v)}
    for key, (kpi, unit) in KPI_CRITERIA.items():
        if key in tolerances:
            out.criteria.append(judge(index, tolerances[key],
                                      out.kpi_measured.get(kpi, math.nan),
                                      out.kpi_simulated.get(kpi, math.nan), unit))
    for side, target in ((aligned.measured, out.spectra_measured),
                         (aligned.simulated, out.spectra_simulated)):
        omega = side["engine_speed"] if "engine_speed" in side else math.nan
        for jq in ("jerk_x", "jerk_z"):
            if jq in side:
                target[jq] = spectral_features(side[jq], aligned.rate, omega)
    for jq in ("jerk_x", "jerk_z"):
        for suffix, (feature, unit) in SPECTRAL_CRITERIA.items():
            key = f"spectra.{jq}_{suffix}"
            if key not in tolerances:
                continue
            m = out.spectra_measured.get(jq, {}).get(feature, math.nan)
            s = out.spectra_simulated.get(jq, {}).get(feature, math.nan)
            out.criteria.append(judge(index, tolerances[key], m, s, unit))
    return out


def _is_num(v: Any) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


def _num(v: Any) -> float:
    return float(v)
