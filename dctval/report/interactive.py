"""Interactive figures of the HTML reports, drawn with plotly (its JavaScript ships inside the
``plotly`` Python package, so a report works offline from ``file://``).

Every figure zooms and pans, reads out time/frequency and value under the cursor, and toggles
traces from its legend. The time histories of one launch are one figure with a shared time
axis, so zooming the speed panel zooms the acceleration and jerk panels too.

A page loads plotly.js once (:func:`plotly_script`): inline for a single ``compare`` report
(one self-contained file), or a ``<script src>`` to the ``plotly.min.js`` that a campaign
writes once next to its ``index.html`` (:func:`write_plotly_js`).

Values are converted to the display units of :mod:`dctval.report.units` here, at the edge.
"""

from __future__ import annotations

import math
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from dctval.report.units import display_unit

if TYPE_CHECKING:
    from dctval.validate.results import LaunchComparison


#: Colours of the two sides (test, model), the same in every figure.
COLORS = {"measured": "#1f4e79", "simulated": "#c0504d"}
LABEL = {"measured": "test", "simulated": "model"}
#: plotly's config: no logo, no network (no "edit in chart studio"), PNG export at 2×.
CONFIG = {"displaylogo": False, "responsive": True,
          "toImageButtonOptions": {"format": "png", "scale": 2}}
#: Font size [px] of every figure: reads at 100 % zoom.
FONT = 13
#: Engine orders drawn over spectrograms and Campbell maps.
ORDERS = (1, 2, 4)


def plotly_js() -> str:
    """The minified plotly.js bundled with the ``plotly`` package (offline; ~4.6 MB)."""
    from plotly.offline import get_plotlyjs

    return get_plotlyjs()


def plotly_script(src: str | None = None) -> str:
    """The ``<script>`` that loads plotly.js: inline when ``src`` is ``None``, else a link."""
    if src is not None:
        return f'<script src="{src}"></script>'
    return '<script type="text/javascript">' + plotly_js() + "</script>"


def write_plotly_js(folder: str | PathLike[str]) -> Path:
    """Write ``plotly.min.js`` into ``folder`` (atomically) and return its path."""
    from dctval.report.encoding import write_text_atomic

    path = Path(folder) / "plotly.min.js"
    return write_text_atomic(path, plotly_js())


def figure_html(fig: Any, div_id: str) -> str:
    """A ``<div>`` and the script that draws ``fig`` into it (plotly.js loaded separately)."""
    import plotly.io as pio

    return pio.to_html(fig, full_html=False, include_plotlyjs=False, div_id=div_id,
                       config=CONFIG, validate=False)


def _layout(fig: Any, title: str, height: int) -> None:
    fig.update_layout(title={"text": title, "x": 0.01, "font": {"size": FONT + 2}},
                      height=height, font={"size": FONT}, template="plotly_white",
                      margin={"l": 70, "r": 20, "t": 50, "b": 50},
                      legend={"font": {"size": FONT - 1}, "orientation": "v"},
                      hoverlabel={"font": {"size": FONT - 1}})


def _finite(*values: Any) -> bool:
    return all(v is not None and isinstance(v, (int, float)) and math.isfinite(v)
               for v in values)


# --- time histories ----------------------------------------------------------------------

#: Panels of the time-history figure: (title, quantities, SI unit). Rated quantities come
#: from ``aligned.measured/simulated``, context ones from ``aligned.context_*``.
PANELS = [
    ("engine / slave speed", ("engine_speed", "clutch1_speed"), "rad/s"),
    ("vehicle speed", ("vehicle_speed",), "m/s"),
    ("accelerator pedal", ("accelerator_pedal",), "1"),
    ("clutch torques", ("clutch1_torque", "clutch2_torque"), "N·m"),
    ("longitudinal acceleration", ("accel_x",), "m/s²"),
    ("longitudinal jerk", ("jerk_x",), "m/s³"),
    ("vertical jerk", ("jerk_z",), "m/s³"),
    ("gear", ("gear",), "1"),
]
_NAMES = {"engine_speed": "engine", "clutch1_speed": "slave (clutch 1)",
          "clutch1_torque": "clutch 1", "clutch2_torque": "clutch 2"}
_DASH = {0: "solid", 1: "dash"}


def _series(aligned: Any, side: str) -> dict[str, np.ndarray]:
    out = dict(getattr(aligned, f"context_{side}", {}) or {})
    out.update(getattr(aligned, side))
    return out


def shift_events(t: np.ndarray, gear: np.ndarray) -> list[tuple[float, int, int]]:
    """``(time [s], from, to)`` of every change of the engaged gear (NaN samples ignored)."""
    ok = np.isfinite(gear)
    tt, g = t[ok], np.rint(gear[ok]).astype(int)
    change = np.flatnonzero(np.diff(g) != 0) + 1
    return [(float(tt[i]), int(g[i - 1]), int(g[i])) for i in change]


def _event_line(fig: Any, x: float, text: str, color: str, dash: str, anchor: str) -> None:
    """A vertical line through every panel (the x axes are matched) labelled once on top."""
    fig.add_shape(type="line", x0=x, x1=x, xref="x", yref="paper", y0=0, y1=1,
                  line={"color": color, "dash": dash, "width": 1.2})
    fig.add_annotation(x=x, y=1.0, xref="x", yref="paper", text=text, showarrow=False,
                       xanchor=anchor, yanchor="bottom", font={"size": FONT - 2,
                                                               "color": color})


def _f32(a: np.ndarray) -> np.ndarray:
    """Values as float32 for the page (7 significant digits; half the bytes)."""
    return np.asarray(a, dtype=np.float32)


def traces_figure(comparison: LaunchComparison,
                  lockups: dict[str, float | None] | None = None) -> Any:
    """One figure, one panel per quantity present, sharing the time axis [s since onset].

    Test solid, model in its colour; lock-up of each side and gear shifts of the test as
    vertical lines across every panel.
    """
    from plotly.subplots import make_subplots

    aligned = comparison.aligned
    sides = {side: _series(aligned, side) for side in ("measured", "simulated")}
    panels = [(title, [q for q in qs if q in sides["measured"] or q in sides["simulated"]], u)
              for title, qs, u in PANELS]
    panels = [p for p in panels if p[1]]
    if not panels:
        return None
    titles = []
    for title, qs, si in panels:
        unit, _ = display_unit(si, qs[0])
        titles.append(f"{title} [{unit}]" if unit not in ("1", "") else title)
    fig = make_subplots(rows=len(panels), cols=1, shared_xaxes=True, vertical_spacing=0.035,
                        subplot_titles=titles)
    t = aligned.t
    for row, (_, qs, si) in enumerate(panels, start=1):
        for k, q in enumerate(qs):
            unit, factor = display_unit(si, q)
            for side in ("measured", "simulated"):
                if q not in sides[side]:
                    continue
                name = f"{_NAMES.get(q, q.replace('_', ' '))}, {LABEL[side]}"
                fig.add_scatter(
                    x=_f32(t), y=_f32(sides[side][q] * factor), name=name, row=row, col=1,
                    mode="lines", line={"color": COLORS[side], "width": 1.4,
                                        "dash": _DASH.get(k, "dot"),
                                        "shape": "hv" if q == "gear" else "linear"},
                    legendgroup=q, hovertemplate=f"%{{y:.4g}} {unit}<extra>{name}</extra>")
        fig.update_yaxes(title_text=None, row=row, col=1)
    for side, t_lock in (lockups or {}).items():
        if _finite(t_lock):
            _event_line(fig, t_lock, f"lock-up, {LABEL[side]}", COLORS[side], "dot",
                        "right" if side == "measured" else "left")
    gear = sides["measured"].get("gear")
    if gear is not None:
        for t_shift, g0, g1 in shift_events(t, gear):
            _event_line(fig, t_shift, f"shift {g0}→{g1}", "#6a3d9a", "dash", "left")
    fig.update_xaxes(title_text="time since launch onset [s]", row=len(panels), col=1)
    fig.update_layout(hovermode="x unified")
    _layout(fig, "Time histories, test vs model (zoom any panel: all follow)",
            150 + 170 * len(panels))
    return fig


# --- spectra ------------------------------------------------------------------------------

def spread_labels(xs: list[float], min_gap: float, rows: int = 4) -> list[int]:
    """A row per label such that labels of one row are at least ``min_gap`` apart in x.

    Greedy in ascending x: each label goes to the lowest row whose last label is far enough
    left; when all rows are taken, to the row whose last label is furthest left.
    """
    order = np.argsort(xs, kind="stable")
    last = [-math.inf] * rows
    out = [0] * len(xs)
    for i in order:
        x = xs[i]
        free = [r for r in range(rows) if x - last[r] >= min_gap]
        r = free[0] if free else int(np.argmin(last))
        out[i] = r
        last[r] = x
    return out


def spectrum_figure(aligned: Any, quantity: str, spectra_measured: dict,
                    spectra_simulated: dict, fmax: float = 100.0) -> Any:
    """Amplitude spectra of a jerk, test vs model, on a log amplitude axis [m/s³].

    A log axis keeps the 10 Hz mount and the 50–60 Hz orders visible beside the 0–1 Hz body
    motion. Bands shaded: the mount band grey, the order-2 sweep of the test orange; peaks
    marked and labelled in staggered rows so that labels do not overlap.
    """
    import plotly.graph_objects as go

    from dctval.validate.spectra import MOUNT_BAND, amplitude_spectrum

    if quantity not in aligned.measured:
        return None
    fig = go.Figure()
    labels: list[tuple[float, float, str, str]] = []
    floor, top = math.inf, 0.0
    for side, feats in (("measured", spectra_measured), ("simulated", spectra_simulated)):
        if quantity not in getattr(aligned, side):
            continue
        f, a = amplitude_spectrum(getattr(aligned, side)[quantity], aligned.rate)
        sel = (f <= fmax) & (f > 0)
        positive = a[sel][a[sel] > 0]
        if positive.size:
            floor = min(floor, float(np.percentile(positive, 1)))
            top = max(top, float(positive.max()))
        fig.add_scatter(x=_f32(f[sel]), y=_f32(a[sel]), mode="lines", name=LABEL[side],
                        line={"color": COLORS[side], "width": 1.4},
                        hovertemplate="%{x:.2f} Hz: %{y:.3g} m/s³<extra>" + LABEL[side]
                        + "</extra>")
        for key_f, key_a, what, symbol in (
                ("mount_peak_frequency", "mount_peak_amplitude", "mount", "circle-open"),
                ("order2_band_peak_frequency", "order2_band_peak_amplitude", "order 2",
                 "square-open")):
            fp, ap = feats.get(key_f), feats.get(key_a)
            if _finite(fp, ap) and fp <= fmax and ap > 0:
                text = f"{what}, {LABEL[side]}: {fp:.1f} Hz, {ap:.3g} m/s³"
                fig.add_scatter(x=[fp], y=[ap], mode="markers", name=text,
                                marker={"color": COLORS[side], "size": 11, "symbol": symbol,
                                        "line": {"width": 2}},
                                hovertemplate=text + "<extra></extra>", showlegend=True)
                labels.append((fp, ap, f"{what} {fp:.1f} Hz", COLORS[side]))
    fig.add_vrect(x0=MOUNT_BAND[0], x1=MOUNT_BAND[1], fillcolor="#bbbbbb", opacity=0.25,
                  line_width=0, annotation_text="mount band",
                  annotation_position="bottom left",
                  annotation_font_size=FONT - 2)
    lo, hi = spectra_measured.get("order2_band_low"), spectra_measured.get("order2_band_high")
    if _finite(lo, hi) and lo < fmax:
        fig.add_vrect(x0=lo, x1=min(hi, fmax), fillcolor="#f4a460", opacity=0.2, line_width=0,
                      annotation_text="order-2 sweep (test)",
                      annotation_position="bottom right",
                      annotation_font_size=FONT - 2)
    rows = spread_labels([x for x, *_ in labels], min_gap=0.12 * fmax)
    for (x, y, text, color), row in zip(labels, rows):
        fig.add_annotation(x=x, y=math.log10(y), text=text, showarrow=True, arrowhead=0,
                           ax=0, ay=-28 - 22 * row, font={"size": FONT - 2, "color": color},
                           bgcolor="rgba(255,255,255,0.8)")
    name = "longitudinal" if quantity == "jerk_x" else "vertical"
    fig.update_xaxes(title_text="frequency [Hz]", range=[0, fmax])
    # 80 dB below the largest bin at most: a noise-free model must not squash the test
    floor = max(floor, 1e-4 * top) if top > 0 else floor
    y_lo = math.log10(floor) if math.isfinite(floor) and floor > 0 else None
    fig.update_yaxes(title_text="amplitude [m/s³]", type="log",
                     range=[y_lo, None] if y_lo is not None else None)
    _layout(fig, f"Spectrum of the {name} jerk over the compared span (Hann, log amplitude)",
            460)
    return fig


# --- spectrogram and Campbell map ---------------------------------------------------------

def spectrogram_levels(x: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray,
                                                            np.ndarray, int]:
    """(f [Hz], frame centres [s from the first sample], power [dB re 1 unit²], frame length)."""
    from scipy import signal as sps

    nper = int(min(256, max(32, x.size // 8)))
    f, t, sxx = sps.spectrogram(x, fs=fs, window="hann", nperseg=nper,
                                noverlap=int(0.875 * nper), scaling="spectrum")
    return f, t, 10 * np.log10(np.maximum(sxx, 1e-12)), nper


def campbell_map(level: np.ndarray, rpm_frames: np.ndarray, bin_width: float,
                 lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    """Bin spectrogram frames by engine speed: (bin centres [rpm], max level per bin).

    ``level`` has shape (frequencies, frames); ``rpm_frames`` is the engine speed at each
    frame [rpm]. A bin without frames is NaN (drawn as a gap).
    """
    edges = np.arange(lo, hi + bin_width, bin_width)
    centres = 0.5 * (edges[:-1] + edges[1:])
    out = np.full((level.shape[0], centres.size), np.nan)
    which = np.clip(np.digitize(rpm_frames, edges) - 1, 0, centres.size - 1)
    for j in range(centres.size):
        sel = which == j
        if sel.any():
            out[:, j] = level[:, sel].max(axis=1)
    return centres, out


def campbell_figure(aligned: Any, quantity: str = "jerk_x", fmax: float = 150.0) -> Any:
    """Campbell map (engine speed [rpm] × frequency [Hz], level in dB) of a jerk, test and
    model side by side on one colour scale, with engine order lines f = k·n/60."""
    from plotly.subplots import make_subplots

    if "engine_speed" not in aligned.measured or quantity not in aligned.measured:
        return None
    _, rpm = display_unit("rad/s")
    sides = [s for s in ("measured", "simulated")
             if quantity in getattr(aligned, s) and "engine_speed" in getattr(aligned, s)]
    data = {}
    for side in sides:
        series = getattr(aligned, side)
        f, tf, level, _ = spectrogram_levels(series[quantity], aligned.rate)
        n = np.interp(tf + aligned.t[0], aligned.t, series["engine_speed"] * rpm)
        data[side] = (f, n, level)
    all_n = np.concatenate([d[1] for d in data.values()])
    lo, hi = float(np.nanmin(all_n)), float(np.nanmax(all_n))
    if not hi > lo:
        return None
    # about three spectrogram frames per speed bin (a launch gives a few dozen frames), so
    # that the map has no gaps where the speed sweeps fast
    frames = min(d[1].size for d in data.values())
    width = max(10.0, (hi - lo) / min(80, max(8, frames // 3)))
    vmax = max(float(np.max(d[2])) for d in data.values())
    fig = make_subplots(rows=1, cols=len(sides), shared_yaxes=True, horizontal_spacing=0.04,
                        subplot_titles=[f"{LABEL[s]}" for s in sides])
    for col, side in enumerate(sides, start=1):
        f, n, level = data[side]
        sel = f <= fmax
        centres, z = campbell_map(level[sel], n, width, lo, hi)
        fig.add_heatmap(x=_f32(centres), y=_f32(f[sel]), z=_f32(z), coloraxis="coloraxis",
                        row=1, col=col,
                        name=LABEL[side],
                        hovertemplate="%{x:.0f} rpm, %{y:.1f} Hz: %{z:.1f} dB<extra>"
                        + LABEL[side] + "</extra>")
        for order in ORDERS:
            xs = np.array([lo, hi])
            fig.add_scatter(x=xs, y=order * xs / 60.0, mode="lines", row=1, col=col,
                            line={"color": "white", "dash": "dash", "width": 1},
                            name=f"order {order}", showlegend=False,
                            hovertemplate=f"order {order}: %{{y:.1f}} Hz at %{{x:.0f}} rpm"
                            "<extra></extra>")
            f_mid = order * (0.5 * (lo + hi)) / 60.0
            if f_mid < 0.95 * fmax:
                fig.add_annotation(x=0.5 * (lo + hi), y=f_mid, text=f"order {order}",
                                   showarrow=False, yanchor="bottom",
                                   font={"color": "white", "size": FONT - 2}, row=1, col=col)
        fig.update_xaxes(title_text="engine speed [rpm]", row=1, col=col)
    fig.update_yaxes(title_text="frequency [Hz]", range=[0, fmax], row=1, col=1)
    fig.update_layout(coloraxis={"colorscale": "Viridis", "cmin": vmax - 50, "cmax": vmax,
                                 "colorbar": {"title": {"text": "dB re 1 (m/s³)²"}}})
    name = "longitudinal" if quantity == "jerk_x" else "vertical"
    _layout(fig, f"Campbell map of the {name} jerk with engine orders (max over frames at "
            "each speed)", 460)
    return fig


def spectrogram_figure(aligned: Any, quantity: str = "jerk_x", fmax: float = 150.0) -> Any:
    """Spectrograms of a jerk (test, model) over time since onset, one colour scale, with
    engine order lines."""
    from plotly.subplots import make_subplots

    sides = [s for s in ("measured", "simulated") if quantity in getattr(aligned, s)]
    if not sides:
        return None
    data = {s: spectrogram_levels(getattr(aligned, s)[quantity], aligned.rate) for s in sides}
    vmax = max(float(np.max(d[2])) for d in data.values())
    fig = make_subplots(rows=1, cols=len(sides), shared_yaxes=True, horizontal_spacing=0.04,
                        subplot_titles=[LABEL[s] for s in sides])
    for col, side in enumerate(sides, start=1):
        f, tf, level, nper = data[side]
        sel = f <= fmax
        fig.add_heatmap(x=_f32(tf + aligned.t[0]), y=_f32(f[sel]), z=_f32(level[sel]),
                        coloraxis="coloraxis", row=1, col=col,
                        hovertemplate="%{x:.2f} s, %{y:.1f} Hz: %{z:.1f} dB<extra>"
                        + LABEL[side] + "</extra>")
        series = getattr(aligned, side)
        if "engine_speed" in series:
            for order in ORDERS:
                fig.add_scatter(x=_f32(aligned.t),
                                y=_f32(order * series["engine_speed"] / (2 * math.pi)),
                                mode="lines", row=1, col=col, name=f"order {order}",
                                line={"color": "white", "dash": "dash", "width": 1},
                                showlegend=False,
                                hovertemplate=f"order {order}: %{{y:.1f}} Hz<extra></extra>")
                k = int(0.5 * (aligned.t.size - 1))
                f_mid = order * float(series["engine_speed"][k]) / (2 * math.pi)
                if f_mid < 0.95 * fmax:
                    fig.add_annotation(x=float(aligned.t[k]), y=f_mid, text=f"order {order}",
                                       showarrow=False, yanchor="bottom",
                                       font={"color": "white", "size": FONT - 2},
                                       row=1, col=col)
        fig.update_xaxes(title_text="time since launch onset [s]", row=1, col=col)
    fig.update_yaxes(title_text="frequency [Hz]", range=[0, fmax], row=1, col=1)
    fig.update_layout(coloraxis={"colorscale": "Viridis", "cmin": vmax - 50, "cmax": vmax,
                                 "colorbar": {"title": {"text": "dB re 1 (m/s³)²"}}})
    name = "longitudinal" if quantity == "jerk_x" else "vertical"
    _layout(fig, f"Spectrogram of the {name} jerk with engine orders 1, 2, 4", 460)
    return fig


#: Figures of one launch in report order: (key, caption).
FIGURE_CAPTIONS = [
    ("traces", "Time histories: speeds, pedal, clutch torques, acceleration, jerks and gear"),
    ("spectrum_jerk_x", "Spectrum of the longitudinal jerk; mount (8–14 Hz) and engine "
                        "order-2 peaks marked"),
    ("spectrum_jerk_z", "Spectrum of the vertical jerk; mount and order-2 peaks marked"),
    ("campbell", "Campbell map of the longitudinal jerk, test and model, engine orders"),
    ("spectrogram", "Spectrogram of the longitudinal jerk, test and model, same colour scale"),
]


def launch_figures(comparison: LaunchComparison) -> dict[str, str]:
    """Every interactive figure of one launch as HTML snippets, keyed as
    :data:`FIGURE_CAPTIONS` (missing ones left out)."""
    aligned = comparison.aligned
    if aligned is None:
        return {}
    s = comparison.scores
    lockups = {"measured": comparison.end - comparison.start if comparison.lockup else None,
               "simulated": (comparison.end_simulated - comparison.onset_simulated
                             if comparison.lockup_simulated else None)}
    figs = {
        "traces": traces_figure(comparison, lockups),
        "spectrum_jerk_x": spectrum_figure(aligned, "jerk_x", s.spectra_measured.get(
            "jerk_x", {}), s.spectra_simulated.get("jerk_x", {})),
        "spectrum_jerk_z": spectrum_figure(aligned, "jerk_z", s.spectra_measured.get(
            "jerk_z", {}), s.spectra_simulated.get("jerk_z", {})),
        "campbell": campbell_figure(aligned, "jerk_x"),
        "spectrogram": spectrogram_figure(aligned, "jerk_x"),
    }
    n = comparison.index + 1
    return {k: figure_html(fig, f"launch{n}-{k}") for k, fig in figs.items() if fig is not None}
