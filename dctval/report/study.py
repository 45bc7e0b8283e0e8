"""HTML and JSON output of a parameter study (:mod:`dctval.app.study`).

The HTML is self-contained: figures are inline SVG (matplotlib object API, one panel per
scenario so that the overlays read), styles inline, no scripts or external resources, so it
opens anywhere without Python or a network. The template is the file
``dctval/report/templates/study.html.j2``.
"""

from __future__ import annotations

import math
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from dctval.core.numbers import format_number
from dctval.spectral import amplitude_spectrum  # Hann: a tone of amplitude A reads A
from dctval.validate.study_results import TABLE_KPIS, StudyResult

#: Time histories of the report: (title, SI unit, [(quantity, line style)]).
HISTORIES = [
    ("Clutch master (solid) and slave (dashed) speed", "rad/s",
     [("engine_speed", "-"), ("clutch1_speed", "--")]),
    ("Longitudinal jerk", "m/s³", [("jerk_x", "-")]),
    ("Vertical jerk", "m/s³", [("jerk_z", "-")]),
    ("Clutch slip power", "W", [("slip_power", "-")]),
    ("Vehicle speed", "m/s", [("vehicle_speed", "-")]),
]

#: Spectra of the report: (title, quantity), each over the launch and after lock-up.
SPECTRA = [("Longitudinal jerk spectrum", "jerk_x"), ("Vertical jerk spectrum", "jerk_z")]


def study_figures(result: StudyResult) -> list[tuple[str, str]]:
    """``(title, inline svg)`` of every time history and spectrum: one panel per scenario,
    stacked with shared axes, so that the scenarios read apart and compare on one scale.

    Drawn with matplotlib's object API (no pyplot, no global style change); speeds in rpm,
    vehicle speed in km/h, slip power in kW (:mod:`dctval.report.units`); spectra on a log
    amplitude axis.
    """
    from dctval.report.figures import FONT, new_figure, style_axes, to_svg
    from dctval.report.units import display_unit

    colours = [f"C{i}" for i in range(10)]
    figures = []
    n = len(result.runs)
    height = 80 + 150 * n
    for title, si_unit, lines in HISTORIES:
        unit, factor = display_unit(si_unit)
        fig, axes = new_figure(height, n, 1, sharex=True, sharey=True)
        for i, (ax, run) in enumerate(zip(axes[:, 0], result.runs)):
            for quantity, style in lines:
                if quantity not in run.recording.names:
                    continue
                sig = run.recording[quantity]
                t, v = _decimate(sig.t, sig.values * factor)
                ax.plot(t, v, style, color=colours[i % len(colours)], lw=0.9)
            style_axes(ax, "", f"[{unit}]")
            ax.text(0.01, 0.92, run.name, transform=ax.transAxes, fontsize=FONT,
                    va="top", color=colours[i % len(colours)], fontweight="bold")
        axes[0, 0].set_title(title, fontsize=FONT + 1, loc="left")
        axes[-1, 0].set_xlabel("time [s]", fontsize=FONT)
        figures.append((title, to_svg(fig)))
    for title, quantity in SPECTRA:
        for window, caption in (("launch", "pedal onset to lock-up"),
                                ("after", "lock-up to 2 s after")):
            fig, axes = new_figure(height, n, 1, sharex=True, sharey=True)
            for i, (ax, run) in enumerate(zip(axes[:, 0], result.runs)):
                style_axes(ax, "", "[m/s³]")
                ax.text(0.01, 0.92, run.name, transform=ax.transAxes, fontsize=FONT,
                        va="top", color=colours[i % len(colours)], fontweight="bold")
                if quantity not in run.recording.names:
                    continue
                sig = run.recording[quantity]
                t0, t1 = _window(run, sig, window)
                inside = (sig.t >= t0) & (sig.t <= t1)
                if inside.sum() < 16:
                    continue
                f, a = amplitude_spectrum(sig.values[inside], sig.sample_rate)
                keep = (f <= 100.0) & (f > 0) & (a > 0)
                ax.semilogy(f[keep], a[keep], color=colours[i % len(colours)], lw=0.9)
            axes[0, 0].set_title(f"{title}, {caption} (Hann window, log amplitude)",
                                 fontsize=FONT + 1, loc="left")
            axes[-1, 0].set_xlabel("frequency [Hz]", fontsize=FONT)
            figures.append((f"{title}, {caption}", to_svg(fig)))
    return figures


def _decimate(t: np.ndarray, v: np.ndarray, points: int = 2000) -> tuple[np.ndarray,
                                                                         np.ndarray]:
    """At most ``points`` samples of a trace, keeping each bucket's min and max (so that
    peaks survive) — keeps the inline SVG small."""
    if t.size <= points:
        return t, v
    k = int(np.ceil(t.size / (points / 2)))
    n = t.size // k * k
    tb, vb = t[:n].reshape(-1, k), v[:n].reshape(-1, k)
    lo, hi = vb.argmin(axis=1), vb.argmax(axis=1)
    first = np.minimum(lo, hi)
    second = np.maximum(lo, hi)
    rows = np.arange(tb.shape[0])
    tt = np.column_stack([tb[rows, first], tb[rows, second]]).ravel()
    vv = np.column_stack([vb[rows, first], vb[rows, second]]).ravel()
    return tt, vv


def _window(run: Any, sig: Any, window: str) -> tuple[float, float]:
    """Times [s] of the spectral window ``"launch"`` (onset → lock-up) or ``"after"``."""
    start = run.kpis.get("start")
    end = run.kpis.get("end")
    start = float(start) if isinstance(start, float) and math.isfinite(start) else sig.t[0]
    end = float(end) if isinstance(end, float) and math.isfinite(end) else sig.t[-1]
    if window == "launch":
        return start, end
    return end, end + 2.0


def _fmt(value: Any) -> str:
    return format_number(value)


def render_study_html(result: StudyResult) -> str:
    """The self-contained HTML report of a study."""
    from dctval import __version__
    from dctval.report.jinja import environment

    template = environment().get_template("study.html.j2")
    from dctval.report.units import display_unit, to_display

    rows = [{"name": run.name, "note": run.note,
             "values": [_fmt(to_display(run.kpis.get(k), unit)[0])
                        for k, (_, unit) in TABLE_KPIS.items()]} for run in result.runs]
    shown = {k: (label, display_unit(unit)[0]) for k, (label, unit) in TABLE_KPIS.items()}
    return template.render(
        result=result, kpis=shown, rows=rows, figures=study_figures(result),
        version=__version__,
    )


def write_study(result: StudyResult, out_dir: str | PathLike[str]) -> tuple[Path, Path]:
    """Write ``study.html`` and ``study.json`` into ``out_dir``; returns both paths."""
    from dctval.report.encoding import write_json, write_text_atomic

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    html_path = out / "study.html"
    json_path = out / "study.json"
    write_text_atomic(html_path, render_study_html(result))
    write_json(result.to_dict(), json_path)
    return html_path, json_path
