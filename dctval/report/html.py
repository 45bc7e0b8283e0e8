"""The self-contained HTML report of one comparison (jinja2 templates in ``templates/``).

Figures are inlined as base64 PNG ``data:`` URIs and the style sheet is inlined too: the file
opens offline, with no external script, font, image or URL.
"""

from __future__ import annotations

import math
from os import PathLike
from pathlib import Path
from typing import Any

from dctval.launch.results import kpi_label, kpi_unit
from dctval.validate.score import KPI_CRITERIA, RATED, SPECTRAL_CRITERIA, format_value

FIGURE_CAPTIONS = [
    ("speeds", "Clutch master (engine) and slave speeds, test vs model"),
    ("jerk_x", "Longitudinal jerk, test vs model"),
    ("jerk_z", "Vertical jerk, test vs model"),
    ("spectrum_jerk_x", "Spectrum of the longitudinal jerk; mount (8–14 Hz) and engine "
                        "order-2 peaks annotated"),
    ("spectrum_jerk_z", "Spectrum of the vertical jerk; mount and order-2 peaks annotated"),
    ("spectrogram", "Spectrogram of the measured longitudinal jerk with engine orders 1, 2, 4"),
    ("spectrogram_model", "Spectrogram of the simulated longitudinal jerk, same colour scale"),
]

#: KPI rows of the report: (KPI name, label, unit); labels and units from
#: dctval.launch.results, the one definition of the KPIs.
KPI_ROWS = [(k, kpi_label(k), kpi_unit(k)) for k in (
    "starting_time", "time_to_10kmh", "time_to_20kmh", "response_delay", "slip_work",
    "max_slip_power", "speed_at_lockup", "max_jerk_x", "max_jerk_z", "max_jerk_x_end",
    "max_jerk_z_end", "rms_jerk_x", "rms_jerk_z", "jerk_band_x", "awx_rms", "awz_rms", "vdv_x",
    "vdv_z")]

#: Spectral rows: (feature of dctval.validate.spectra.spectral_features, label, unit).
SPECTRAL_ROWS = [
    ("mount_peak_frequency", "mount-band peak (8–14 Hz): frequency", "Hz"),
    ("mount_peak_amplitude", "mount-band peak: amplitude", "m/s³"),
    ("order2_peak_frequency", "engine order 2 peak: frequency (2·n/60; information only)",
     "Hz"),
    ("order2_peak_amplitude", "engine order 2 peak: tracked amplitude", "m/s³"),
    ("order2_peak_time", "engine order 2 peak: time after onset", "s"),
    ("order2_snr", "engine order 2: tracked / noise floor (≥ 2: present)", "1"),
    ("order2_band_peak_frequency", "order-2 band peak of the spectrum: frequency", "Hz"),
    ("order2_band_peak_amplitude", "order-2 band peak of the spectrum: amplitude", "m/s³"),
    ("order2_band_low", "order 2 swept from", "Hz"), ("order2_band_high", "order 2 swept to", "Hz"),
    ("band_energy", "mean square 0–40 Hz", "(m/s³)²"),
]

#: KPI name → its criterion key (the inverse of dctval.validate.score.KPI_CRITERIA).
_KPI_KEY = {kpi: key for key, (kpi, _) in KPI_CRITERIA.items()}
#: Spectral feature → its criterion key suffix.
_SPECTRAL_KEY = {feat: suffix for suffix, (feat, _) in SPECTRAL_CRITERIA.items()}


def kpi_table(comparison: Any) -> list[dict[str, Any]]:
    """Rows of the KPI table: label, unit, test, model, Δ (model − test) and the criterion.

    ``criterion`` is the :class:`~dctval.validate.score.Criterion` judging that KPI, or
    ``None`` when no tolerance applies to it (informative rows).
    """
    s = comparison.scores
    by_key = {c.key: c for c in s.criteria}
    rows = []
    for kpi, label, unit in KPI_ROWS:
        if kpi not in s.kpi_measured and kpi not in s.kpi_simulated:
            continue
        m, sim = s.kpi_measured.get(kpi, math.nan), s.kpi_simulated.get(kpi, math.nan)
        rows.append({"name": kpi, "label": label, "unit": unit, "test": m, "model": sim,
                     "diff": sim - m, "criterion": by_key.get(_KPI_KEY.get(kpi, "")),
                     "why": _why_missing(m, sim)})
    return rows


def _why_missing(measured: float, simulated: float) -> str:
    """Which side lacks a value (``""`` when both have one)."""
    sides = [name for name, v in (("test", measured), ("model", simulated))
             if not math.isfinite(v)]
    return " and ".join(sides) + " value not available" if sides else ""


def spectral_table(comparison: Any) -> list[dict[str, Any]]:
    """Rows of the spectral table per jerk (``jerk_x``, ``jerk_z``), as :func:`kpi_table`."""
    s = comparison.scores
    by_key = {c.key: c for c in s.criteria}
    rows = []
    for q in ("jerk_x", "jerk_z"):
        if q not in s.spectra_measured:
            continue
        meas, simu = s.spectra_measured[q], s.spectra_simulated.get(q, {})
        for feat, label, unit in SPECTRAL_ROWS:
            m, sim = meas.get(feat, math.nan), simu.get(feat, math.nan)
            key = f"spectra.{q}_{_SPECTRAL_KEY[feat]}" if feat in _SPECTRAL_KEY else ""
            rows.append({"signal": RATED[q][0], "name": feat, "label": label, "unit": unit,
                         "test": m, "model": sim, "diff": sim - m,
                         "criterion": by_key.get(key), "why": _why_missing(m, sim)})
    return rows


def _environment():
    import jinja2

    return jinja2.Environment(
        loader=jinja2.PackageLoader("dctval.report", "templates"),
        autoescape=jinja2.select_autoescape(["html", "j2"]),
        undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True,
    )


def fmt(x: Any) -> str:
    """A number for a table cell: 4 significant digits, ``–`` for missing/NaN."""
    if x is None:
        return "–"
    if isinstance(x, float):
        return "–" if math.isnan(x) else f"{x:.4g}"
    return str(x)


def fmt_criterion(c: Any) -> str:
    """A criterion's value, with enough digits not to print a miss as its limit."""
    return format_value(c.value, "", c.pass_limit)


def _flatten(d: dict[str, Any], prefix: str = "") -> list[tuple[str, str]]:
    rows: list[tuple[str, str]] = []
    for k, v in d.items():
        key = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, dict):
            rows.extend(_flatten(v, key))
        else:
            rows.append((key, fmt(v) if isinstance(v, float) else str(v)))
    return rows


def render_report(result: Any, figures: dict[int, dict[str, str]]) -> str:
    """The report HTML of a ``CompareResult``; ``figures`` maps launch index → figures."""
    first = [launch.start for launch in result.launches]
    t_origin = result.provenance.get("log_start", min(first) if first else 0.0)
    template = _environment().get_template("report.html.j2")
    return template.render(
        r=result, log_name=Path(result.log).name, counts=result.verdict_counts(),
        launches=[{"c": c, "figures": figures.get(c.index, {}),
                   "kpis": kpi_table(c),
                   "iso_criteria": {c_.key.partition(".")[2]: c_ for c_ in c.scores.criteria
                                    if c_.key.startswith("iso18571.")},
                   "spectra": spectral_table(c)} for c in result.launches],
        figure_captions=FIGURE_CAPTIONS, rated=RATED, params_rows=_flatten(result.params),
        fmt=fmt, fmt_c=fmt_criterion,
        t_origin=t_origin,
    )


def write_html(result: Any, path: str | PathLike[str],
               figures: dict[int, dict[str, str]] | None = None) -> None:
    """Write the report HTML."""
    Path(path).write_text(render_report(result, figures or {}), encoding="utf-8")
