"""Figures of a diagnosis (``dctval diagnose --plot DIR``).

``diagnosis.html``: one self-contained page (plotly.js inline, opens offline) with, per launch
window, the amplitude spectrum of each analysed signal on a log axis with its attributed peaks
(labels staggered so they do not overlap), the less prominent peaks as markers, and the
spectrogram with the engine order lines. Static PNGs of the same (matplotlib object API, no
pyplot) for print. Launches are numbered from 1, as everywhere.
"""

from __future__ import annotations

import math
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from dctval.report.figures import FONT, new_figure, style_axes, to_png
from dctval.report.interactive import spread_labels

if TYPE_CHECKING:
    from dctval.validate.diagnosis_results import Diagnosis, SignalSpectrum


def _label_rows(spectrum: SignalSpectrum, hi: float) -> list[tuple[Any, int]]:
    peaks = [p for p in spectrum.peaks if p.frequency_range is None and p.frequency <= hi]
    rows = spread_labels([p.frequency for p in peaks], min_gap=0.08 * hi)
    return list(zip(peaks, rows))


def plot_spectrum(spectrum: SignalSpectrum, path: str | PathLike[str], title: str = "",
                  fmax: float | None = None) -> Path:
    """PNG of one :class:`~dctval.validate.diagnosis_results.SignalSpectrum`, peaks labelled,
    amplitude on a log axis.

    Parameters
    ----------
    spectrum
        Frequencies [Hz], amplitude [unit] and attributed peaks.
    path
        Output PNG.
    title
        Figure title.
    fmax
        Upper frequency shown [Hz]; 150 Hz or Nyquist by default.
    """
    from dctval.report.encoding import write_bytes_atomic

    fig, axes = new_figure(520)
    ax = axes[0, 0]
    hi = fmax or min(150.0, float(spectrum.f[-1]))
    sel = (spectrum.f <= hi) & (spectrum.f > 0)
    amp = np.where(spectrum.amplitude[sel] > 0, spectrum.amplitude[sel], np.nan)
    ax.semilogy(spectrum.f[sel], amp, lw=1.0)
    for p in spectrum.peaks:
        if p.frequency_range is not None:
            ax.axvspan(*p.frequency_range, color="C2", alpha=0.12)
            ax.annotate(f"{p.source}\n{p.frequency_range[0]:.0f}-{p.frequency_range[1]:.0f} Hz",
                        (float(np.mean(p.frequency_range)), 0.02),
                        xycoords=("data", "axes fraction"), fontsize=FONT - 2, ha="center")
    for p, row in _label_rows(spectrum, hi):
        ax.plot(p.frequency, p.amplitude, "v", color="C3")
        ax.annotate(f"{p.frequency:.1f} Hz\n{p.source}", (p.frequency, p.amplitude),
                    textcoords="offset points", xytext=(0, 10 + 26 * row), fontsize=FONT - 2,
                    ha="center", arrowprops={"arrowstyle": "-", "color": "0.5", "lw": 0.6})
    for p in spectrum.minor:
        if p.frequency <= hi:
            ax.plot(p.frequency, p.amplitude, ".", color="0.4")
    style_axes(ax, "frequency [Hz]", f"amplitude [{spectrum.unit}]",
               title or f"{spectrum.signal} amplitude spectrum (Hann)")
    ax.set_xlim(0, hi)
    return write_bytes_atomic(path, to_png(fig))


def plot_spectrogram(f: np.ndarray, t: np.ndarray, amplitude: np.ndarray,
                     path: str | PathLike[str], order_lines: dict | None = None,
                     title: str = "", unit: str = "", fmax: float | None = None,
                     xlabel: str = "time [s]") -> Path:
    """PNG of a spectrogram (dB re 1 unit) with engine order lines drawn over it.

    Parameters
    ----------
    f, t, amplitude
        Frequencies [Hz], frame times [s] and amplitude, shape ``(len(f), len(t))``.
    path
        Output PNG.
    order_lines
        ``label → (t [s], f [Hz])``.
    """
    from dctval.report.encoding import write_bytes_atomic

    fig, axes = new_figure(520)
    ax = axes[0, 0]
    hi = fmax or min(150.0, float(f[-1]))
    sel = f <= hi
    db = 20 * np.log10(np.maximum(amplitude[sel], 1e-9))
    if t.size >= 2:
        mesh = ax.pcolormesh(t, f[sel], db, shading="nearest", cmap="viridis",
                             vmin=np.percentile(db, 5), vmax=db.max())
        bar = fig.colorbar(mesh, ax=ax)
        bar.set_label(f"amplitude [dB re 1 {unit}]", fontsize=FONT)
    for label, (tl, fl) in (order_lines or {}).items():
        ax.plot(tl, fl, "--", lw=0.8, color="w")
        inside = np.flatnonzero(fl <= hi)
        if inside.size:
            j = inside[inside.size // 2]          # over the mesh, not the blank margin
            ax.text(tl[j], fl[j], label, color="w", fontsize=FONT - 2, ha="right",
                    va="bottom")
    ax.set_ylim(0, hi)
    style_axes(ax, xlabel, "frequency [Hz]", title)
    return write_bytes_atomic(path, to_png(fig))


def spectrum_plotly(spectrum: SignalSpectrum, title: str, fmax: float | None = None) -> Any:
    """Interactive spectrum: log amplitude, attributed peaks labelled in staggered rows,
    minor peaks as grey markers (their source on hover)."""
    import plotly.graph_objects as go

    from dctval.report.interactive import FONT as PFONT
    from dctval.report.interactive import _layout

    hi = fmax or min(150.0, float(spectrum.f[-1]))
    sel = (spectrum.f <= hi) & (spectrum.f > 0)
    fig = go.Figure()
    fig.add_scatter(x=spectrum.f[sel], y=spectrum.amplitude[sel], mode="lines",
                    name=spectrum.signal, line={"width": 1.3, "color": "#1f4e79"},
                    hovertemplate=f"%{{x:.2f}} Hz: %{{y:.3g}} {spectrum.unit}<extra></extra>")
    for p in spectrum.peaks:
        if p.frequency_range is not None:
            fig.add_vrect(x0=p.frequency_range[0], x1=p.frequency_range[1], opacity=0.15,
                          fillcolor="#2ca02c", line_width=0, annotation_text=p.source,
                          annotation_position="bottom left",
                          annotation_font_size=PFONT - 2)
    labelled = _label_rows(spectrum, hi)
    if labelled:
        fig.add_scatter(x=[p.frequency for p, _ in labelled],
                        y=[p.amplitude for p, _ in labelled], mode="markers",
                        name="attributed peaks",
                        marker={"symbol": "triangle-down", "size": 10, "color": "#c0504d"},
                        text=[f"{p.source}: {p.reason}" for p, _ in labelled],
                        hovertemplate="%{x:.2f} Hz, %{y:.3g}<br>%{text}<extra></extra>")
    for p, row in labelled:
        if p.amplitude > 0:
            fig.add_annotation(x=p.frequency, y=math.log10(p.amplitude),
                               text=f"{p.frequency:.1f} Hz {p.source}", showarrow=True,
                               arrowhead=0, ax=0, ay=-26 - 22 * row,
                               font={"size": PFONT - 2}, bgcolor="rgba(255,255,255,0.8)")
    minor = [p for p in spectrum.minor if p.frequency <= hi]
    if minor:
        fig.add_scatter(x=[p.frequency for p in minor], y=[p.amplitude for p in minor],
                        mode="markers", name=f"less prominent peaks ({len(minor)})",
                        marker={"size": 7, "color": "#777"},
                        text=[f"{p.source}: {p.reason}" for p in minor],
                        hovertemplate="%{x:.2f} Hz, %{y:.3g}<br>%{text}<extra></extra>")
    fig.update_xaxes(title_text="frequency [Hz]", range=[0, hi])
    fig.update_yaxes(title_text=f"amplitude [{spectrum.unit}]", type="log")
    _layout(fig, title, 440)
    return fig


def spectrogram_plotly(f: np.ndarray, t: np.ndarray, amplitude: np.ndarray,
                       order_lines: dict, title: str, unit: str) -> Any:
    """Interactive spectrogram (dB re 1 unit) with the engine order lines."""
    import plotly.graph_objects as go

    from dctval.report.interactive import _layout

    hi = min(150.0, float(f[-1]))
    sel = f <= hi
    db = 20 * np.log10(np.maximum(amplitude[sel], 1e-9))
    fig = go.Figure()
    fig.add_heatmap(x=t, y=f[sel], z=db, colorscale="Viridis", zmin=float(np.percentile(db, 5)),
                    zmax=float(db.max()), colorbar={"title": {"text": f"dB re 1 {unit}"}},
                    hovertemplate="%{x:.2f} s, %{y:.1f} Hz: %{z:.1f} dB<extra></extra>")
    for label, (tl, fl) in order_lines.items():
        fig.add_scatter(x=tl, y=fl, mode="lines", name=label, showlegend=False,
                        line={"color": "white", "dash": "dash", "width": 1},
                        hovertemplate=f"{label}: %{{y:.1f}} Hz<extra></extra>")
    fig.update_xaxes(title_text="time from window start [s]")
    fig.update_yaxes(title_text="frequency [Hz]", range=[0, hi])
    _layout(fig, title, 440)
    return fig


def _window_tag(win: Any) -> tuple[str, str]:
    """(file-name tag, heading) of a window; launches numbered from 1."""
    if win.launch is None:
        return "recording", "Whole recording"
    return f"launch{win.launch + 1}", f"Launch {win.launch + 1}"


def plot_diagnosis(diag: Diagnosis, out_dir: str | PathLike[str], *, log_name: str = "",
                   png: bool = True) -> list[Path]:
    """``diagnosis.html`` and (``png``) spectrum and spectrogram PNGs of every window.

    Returns the written paths, the HTML first.
    """
    from dctval.report.encoding import write_text_atomic
    from dctval.report.html import _environment
    from dctval.report.interactive import figure_html, plotly_script

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    sections = []
    for win in diag.windows:
        tag, heading = _window_tag(win)
        figures = []
        for spec in win.spectra:
            safe = spec.quantity.replace("/", "_")
            title = f"{heading}: {spec.signal}, {win.t1 - win.t0:.2f} s from {win.t0:.3f} s"
            figures.append(figure_html(spectrum_plotly(spec, title), f"{tag}-{safe}-spectrum"))
            if png:
                written.append(plot_spectrum(spec, out / f"{tag}_{safe}_spectrum.png", title))
        if win.spectrogram is not None:
            q, f, t, amp = win.spectrogram
            unit = next((s.unit for s in win.spectra if s.quantity == q), "")
            # times from the launch onset: absolute log times (POSIX) make unreadable axes
            lines = {k: (tl - win.t0, fl) for k, (tl, fl) in win.order_lines.items()}
            title = f"{heading}: {q} with engine orders (t = 0 at {win.t0:.3f} s)"
            figures.append(figure_html(spectrogram_plotly(f, t - win.t0, amp, lines, title,
                                                          unit), f"{tag}-{q}-spectrogram"))
            if png:
                written.append(plot_spectrogram(
                    f, t - win.t0, amp, out / f"{tag}_{q}_spectrogram.png", lines, title, unit,
                    xlabel="time from window start [s]"))
        sections.append({"id": tag, "heading": heading, "figures": figures,
                         "peaks": win.peaks, "minor": [p for s in win.spectra for p in s.minor]})
    html = _environment().get_template("diagnosis.html.j2").render(
        log_name=log_name, sections=sections, notes=diag.notes, flags=diag.flags,
        plotly=plotly_script())
    written.insert(0, write_text_atomic(out / "diagnosis.html", html))
    return written
