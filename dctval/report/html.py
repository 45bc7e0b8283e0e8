"""The HTML report of one comparison (jinja2 templates in ``templates/``).

Figures are interactive plotly figures (:mod:`dctval.report.interactive`); plotly.js is inlined
for a single ``compare`` report, so the file opens offline with no external script, font,
image or URL, or linked to the ``plotly.min.js`` a campaign writes once next to its index.
A failing report leads with its failures: a summary box at the top lists every failed and
warned criterion (launch, signal, value, limit), each linked to its table row.
Values are shown in the display units of :mod:`dctval.report.units` (SI in ``report.json``).
"""

from __future__ import annotations

import math
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

from dctval.core.numbers import format_number
from dctval.launch.results import kpi_label, kpi_unit
from dctval.report.interactive import FIGURE_CAPTIONS
from dctval.report.units import display_unit
from dctval.validate.score import KPI_CRITERIA, RATED, SPECTRAL_CRITERIA, format_value

if TYPE_CHECKING:
    from dctval.validate.results import CompareResult, LaunchComparison
    from dctval.validate.score import Criterion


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


def kpi_table(comparison: LaunchComparison) -> list[dict[str, Any]]:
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
        m, sim = _number(m), _number(sim)
        shown, factor = display_unit(unit)
        rows.append({"name": kpi, "label": label, "unit": shown, "test": m * factor,
                     "model": sim * factor, "diff": (sim - m) * factor,
                     "criterion": by_key.get(_KPI_KEY.get(kpi, "")),
                     "why": _why_missing(m, sim)})
    return rows


def _number(x: Any) -> float:
    """A KPI value as float (NaN for ``None`` or non-numbers)."""
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return math.nan
    return float(x)


def criterion_display(c: Criterion) -> dict[str, str]:
    """A criterion's value and limits as text in display units (``|Δ| = 1.2 kJ``)."""
    sign = "≥" if c.mode == "min" else "≤"
    if c.mode == "abs":
        unit, factor = display_unit(c.unit)
    else:
        unit, factor = ("" if c.unit == "1" else c.unit), 1.0
    tail = f" {unit}" if unit and unit != "1" else ""
    value = format_value(c.value * factor, "", c.pass_limit * factor)
    return {"value": value + tail, "pass": f"{sign} {fmt(c.pass_limit * factor)}{tail}",
            "warn": f"{sign} {fmt(c.warn_limit * factor)}{tail}"}


#: Criterion key prefix → the table section of a launch it is listed in.
_SECTION = {"iso18571": "iso", "kpi": "kpis", "spectra": "spectra"}


def criterion_anchor(launch_number: int, key: str) -> str:
    """The HTML id of a criterion's row: ``launch1-kpi.slip_work_rel``."""
    return f"launch{launch_number}-{key}"


def failure_summary(result: CompareResult) -> list[dict[str, Any]]:
    """Every failed and warned criterion, failures first: launch (1-based), signal, value,
    limit, verdict, message and the anchor of its row; launches that errored too."""
    rows = []
    for launch in result.launches:
        n = launch.index + 1
        if launch.error:
            rows.append({"launch": n, "signal": "simulation", "key": "error", "value": "–",
                         "limit": "–", "verdict": "fail", "message": launch.error,
                         "anchor": f"launch{n}"})
            continue
        for c in launch.scores.criteria:
            if c.verdict not in ("fail", "warn"):
                continue
            group, _, name = c.key.partition(".")
            d = criterion_display(c)
            rows.append({"launch": n, "signal": _signal_label(group, name), "key": c.key,
                         "value": d["value"],
                         "limit": f"pass {d['pass']}, warn {d['warn']}",
                         "verdict": c.verdict, "message": c.message,
                         "anchor": criterion_anchor(n, c.key)})
    rows.sort(key=lambda r: (r["verdict"] != "fail", r["launch"]))
    return rows


def _signal_label(group: str, name: str) -> str:
    if group == "iso18571":
        return f"{RATED.get(name, (name,))[0]} (ISO/TS 18571 R)"
    if group == "spectra":
        q = "_".join(name.split("_")[:2])
        feature = name[len(q) + 1:]
        return f"{RATED.get(q, (q,))[0]}: {feature.replace('_', ' ')}"
    return name.replace("_", " ")


def test_identity(result: CompareResult) -> dict[str, Any]:
    """The recording's date/time (UTC), its hash and the sidecar's ``[test]`` table."""
    import datetime as _dt

    start = result.provenance.get("log_start")
    when = "–"
    if isinstance(start, (int, float)) and start > 1e8:   # a POSIX clock, not a relative one
        when = _dt.datetime.fromtimestamp(start, _dt.UTC).strftime("%Y-%m-%d %H:%M:%S UTC")
    return {"recorded": when, "sha256": result.log_sha256 or "–",
            "test": dict(result.provenance.get("test") or {})}


def _why_missing(measured: float, simulated: float) -> str:
    """Which side lacks a value (``""`` when both have one)."""
    sides = [name for name, v in (("test", measured), ("model", simulated))
             if not math.isfinite(v)]
    return " and ".join(sides) + " value not available" if sides else ""


def spectral_table(comparison: LaunchComparison) -> list[dict[str, Any]]:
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
    from dctval.report.jinja import environment

    return environment()


def fmt(x: Any) -> str:
    """A number for a table cell: 4 significant digits, ``–`` for missing/NaN."""
    return format_number(x)


def fmt_criterion(c: Criterion) -> str:
    """A criterion's value, with enough digits not to print a miss as its limit."""
    return format_value(c.value, "", c.pass_limit)


def fmt_quantity(value: Any, si_unit: str) -> str:
    """An SI number in its display unit, without the unit (``fmt`` of the scaled value)."""
    unit, factor = display_unit(si_unit)
    return fmt(value * factor if isinstance(value, (int, float)) else value)


def _flatten(d: dict[str, Any], prefix: str = "") -> list[tuple[str, str]]:
    rows: list[tuple[str, str]] = []
    for k, v in d.items():
        key = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, dict):
            rows.extend(_flatten(v, key))
        else:
            rows.append((key, fmt(v) if isinstance(v, float) else str(v)))
    return rows


def render_report(result: CompareResult, figures: dict[int, dict[str, str]],
                  plotly_src: str | None = None, title: str | None = None) -> str:
    """The report HTML of a ``CompareResult``.

    ``figures`` maps launch index → figure key → HTML snippet
    (:func:`dctval.report.interactive.launch_figures`); ``plotly_src`` links plotly.js
    (a campaign's ``../plotly.min.js``) instead of inlining it; ``title`` names the log
    (default its file name; a campaign passes the path relative to its inputs).
    """
    from dctval.report.interactive import plotly_script

    first = [launch.start for launch in result.launches]
    t_origin = result.provenance.get("log_start", min(first) if first else 0.0)
    template = _environment().get_template("report.html.j2")
    return template.render(
        r=result, log_name=title or Path(result.log).name, counts=result.verdict_counts(),
        failures=failure_summary(result), identity=test_identity(result),
        plotly=plotly_script(plotly_src) if any(figures.values()) else "",
        anchor=criterion_anchor, fmt_cd=criterion_display, fmt_q=fmt_quantity,
        launches=[{"c": c, "figures": figures.get(c.index, {}),
                   "kpis": kpi_table(c),
                   "iso_criteria": {c_.key.partition(".")[2]: c_ for c_ in c.scores.criteria
                                    if c_.key.startswith("iso18571.")},
                   "spectra": spectral_table(c)} for c in result.launches],
        figure_captions=FIGURE_CAPTIONS, rated=RATED, params_rows=_flatten(result.params),
        fmt=fmt, fmt_c=fmt_criterion,
        t_origin=t_origin,
    )


def write_html(result: CompareResult, path: str | PathLike[str],
               figures: dict[int, dict[str, str]] | None = None,
               plotly_src: str | None = None, title: str | None = None) -> None:
    """Write the report HTML (atomically, :mod:`dctval.core.atomic`)."""
    from dctval.core.atomic import write_text

    write_text(path, render_report(result, figures or {}, plotly_src, title))
