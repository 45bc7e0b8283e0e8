"""HTML and JSON output of a parameter study (:mod:`dctval.app.study`).

The HTML is self-contained: figures are inline SVG, styles inline, no scripts or external
resources, so it opens anywhere without Python or a network. The template is the file
``dctval/report/templates/study.html.j2``.
"""

from __future__ import annotations

import io
import json
import math
from os import PathLike
from pathlib import Path
from typing import Any

from dctval.spectral import amplitude_spectrum  # Hann: a tone of amplitude A reads A
from dctval.validate.study_results import TABLE_KPIS, StudyResult

#: Time histories of the report: (title, y label, [(quantity, line style)]).
HISTORIES = [
    ("Clutch master (solid) and slave (dashed) speed", "speed [rad/s]",
     [("engine_speed", "-"), ("clutch1_speed", "--")]),
    ("Longitudinal jerk", "jerk_x [m/s³]", [("jerk_x", "-")]),
    ("Vertical jerk", "jerk_z [m/s³]", [("jerk_z", "-")]),
    ("Clutch slip power", "slip power [W]", [("slip_power", "-")]),
    ("Longitudinal speed", "vehicle speed [m/s]", [("vehicle_speed", "-")]),
]

#: Spectra of the report: (title, quantity), each over the launch and after lock-up.
SPECTRA = [("Longitudinal jerk spectrum", "jerk_x"), ("Vertical jerk spectrum", "jerk_z")]


def _svg(fig: Any) -> str:
    buf = io.StringIO()
    fig.savefig(buf, format="svg", bbox_inches="tight")
    text = buf.getvalue()
    return text[text.index("<svg"):]


def study_figures(result: StudyResult) -> list[tuple[str, str]]:
    """``(title, inline svg)`` of every time history and spectrum, all scenarios overlaid."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams["svg.hashsalt"] = "dctval"  # reproducible ids in the SVG
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    figures = []
    for title, ylabel, lines in HISTORIES:
        fig, ax = plt.subplots(figsize=(8, 3.2))
        for i, run in enumerate(result.runs):
            for quantity, style in lines:
                if quantity not in run.recording.names:
                    continue
                sig = run.recording[quantity]
                ax.plot(sig.t, sig.values, style, color=colours[i % len(colours)], lw=0.8,
                        alpha=0.8, label=run.name if style == "-" else None)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
        figures.append((title, _svg(fig)))
        plt.close(fig)
    for title, quantity in SPECTRA:
        for window, caption in (("launch", "pedal onset to lock-up"),
                                ("after", "lock-up to 2 s after")):
            fig, ax = plt.subplots(figsize=(8, 3.2))
            for i, run in enumerate(result.runs):
                if quantity not in run.recording.names:
                    continue
                sig = run.recording[quantity]
                t0, t1 = _window(run, sig, window)
                inside = (sig.t >= t0) & (sig.t <= t1)
                if inside.sum() < 16:
                    continue
                f, a = amplitude_spectrum(sig.values[inside], sig.sample_rate)
                keep = f <= 100.0
                ax.plot(f[keep], a[keep], color=colours[i % len(colours)], lw=0.9,
                        alpha=0.85, label=run.name)
            ax.set_xlabel("frequency [Hz]")
            ax.set_ylabel(f"amplitude of {quantity} [m/s³]")
            ax.set_title(f"{title}, {caption} (Hann window)")
            ax.grid(alpha=0.3)
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=8)
            figures.append((f"{title}, {caption}", _svg(fig)))
            plt.close(fig)
    return figures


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
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, float)):
        if not math.isfinite(value):
            return "–"
        return f"{value:.4g}"
    return "–" if value is None else str(value)


def render_study_html(result: StudyResult) -> str:
    """The self-contained HTML report of a study."""
    from jinja2 import Environment, FileSystemLoader, select_autoescape

    from dctval import __version__
    from dctval.core.resources import template_dir

    env = Environment(loader=FileSystemLoader(template_dir()),
                      autoescape=select_autoescape(["html", "j2"]))
    template = env.get_template("study.html.j2")
    rows = [{"name": run.name, "note": run.note,
             "values": [_fmt(run.kpis.get(k)) for k in TABLE_KPIS]} for run in result.runs]
    return template.render(
        result=result, kpis=TABLE_KPIS, rows=rows, figures=study_figures(result),
        version=__version__,
    )


def write_study(result: StudyResult, out_dir: str | PathLike[str]) -> tuple[Path, Path]:
    """Write ``study.html`` and ``study.json`` into ``out_dir``; returns both paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    html_path = out / "study.html"
    json_path = out / "study.json"
    from dctval.core.atomic import write_text

    write_text(html_path, render_study_html(result))
    write_text(json_path, json.dumps(result.to_dict(), indent=2, allow_nan=False) + "\n")
    return html_path, json_path
