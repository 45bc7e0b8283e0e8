"""``calibration.html``: the report of ``dctval calibrate``.

Self-contained (inline SVG figures, inline styles, no scripts or network): the parameter table
with factors ± standard errors, the unidentifiable factors, the ISO/TS 18571 ratings before and
after per signal, the convergence of the objective, the correlation heat map, and before/after
overlays (with amplitude spectra of the jerk) of every launch. Figures use matplotlib's object
API (:class:`matplotlib.figure.Figure`), no pyplot state. Template:
``dctval/report/templates/calibration.html.j2``.
"""

from __future__ import annotations

import io
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from dctval.core.numbers import format_number

#: Overlays drawn per launch: (quantity, label [unit]).
OVERLAYS = [("engine_speed", "clutch master speed [rad/s]"),
            ("clutch1_speed", "clutch slave speed [rad/s]"),
            ("accel_x", "longitudinal acceleration [m/s²]"),
            ("jerk_x", "longitudinal jerk [m/s³]"),
            ("jerk_z", "vertical jerk [m/s³]")]


def _figure(width: float, height: float) -> Any:
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height))


def _svg(fig: Any) -> str:
    buf = io.StringIO()
    fig.savefig(buf, format="svg", bbox_inches="tight", metadata={"Date": None})
    text = buf.getvalue()
    return text[text.index("<svg"):]


def convergence_figure(history: list[dict[str, Any]], names: list[str]) -> str:
    """Objective and factors against the residual evaluation (inline SVG)."""
    fig = _figure(8, 3.2)
    ax1, ax2 = fig.subplots(1, 2)
    n = [h["evaluation"] for h in history]
    ax1.semilogy(n, [max(h["cost"], 1e-300) for h in history], "o-", ms=3, lw=0.8)
    ax1.set_xlabel("evaluation")
    ax1.set_ylabel("objective ½Σr² [1]")
    for j, name in enumerate(names):
        ax2.plot(n, [h["factors"][j] for h in history], "o-", ms=3, lw=0.8, label=name)
    ax2.set_xlabel("evaluation")
    ax2.set_ylabel("factor [1]")
    ax2.legend(fontsize=7)
    return _svg(fig)


def correlation_figure(matrix: np.ndarray, names: list[str]) -> str:
    """Heat map of the factors' correlation matrix (inline SVG)."""
    k = len(names)
    fig = _figure(1.2 + 0.7 * k, 1.0 + 0.6 * k)
    ax = fig.subplots()
    im = ax.imshow(np.asarray(matrix), vmin=-1, vmax=1, cmap="RdBu_r")
    ax.set_xticks(range(k), names, rotation=45, ha="right", fontsize=7)
    ax.set_yticks(range(k), names, fontsize=7)
    for i in range(k):
        for j in range(k):
            ax.text(j, i, f"{matrix[i][j]:+.2f}", ha="center", va="center", fontsize=7)
    fig.colorbar(im, ax=ax, shrink=0.8)
    return _svg(fig)


def overlay_figure(overlay: dict[str, Any]) -> str:
    """Measured, before and after of one launch, one panel per quantity (inline SVG)."""
    panels = [(q, label) for q, label in OVERLAYS if q in overlay["measured"]]
    fig = _figure(8, 1.9 * max(len(panels), 1))
    axes = np.atleast_1d(fig.subplots(max(len(panels), 1), 1, sharex=True))
    t = overlay["t"]
    for ax, (q, label) in zip(axes, panels):
        ax.plot(t, overlay["measured"][q], color="k", lw=0.9, label="test")
        ax.plot(t, overlay["before"][q], color="tab:red", lw=0.7, alpha=0.8, label="before")
        ax.plot(t, overlay["after"][q], color="tab:blue", lw=0.8, label="after")
        ax.set_ylabel(label, fontsize=7)
    axes[0].legend(fontsize=7, ncol=3)
    axes[-1].set_xlabel("time after onset [s]")
    return _svg(fig)


def spectrum_figure(overlay: dict[str, Any]) -> str | None:
    """Amplitude spectra of the longitudinal jerk: test, before, after (inline SVG)."""
    from dctval.spectral import amplitude_spectrum

    if "jerk_x" not in overlay["measured"]:
        return None
    t = overlay["t"]
    fs = 1.0 / float(t[1] - t[0])
    fig = _figure(8, 2.6)
    ax = fig.subplots()
    for key, colour in (("measured", "k"), ("before", "tab:red"), ("after", "tab:blue")):
        f, a = amplitude_spectrum(overlay[key]["jerk_x"], fs)
        sel = f <= 80.0
        ax.plot(f[sel], a[sel], color=colour, lw=0.8, label="test" if key == "measured" else key)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("jerk_x amplitude [m/s³]")
    ax.legend(fontsize=7)
    return _svg(fig)


def _fmt(x: Any, digits: int = 4) -> str:
    return format_number(x, digits)


def render_calibration_html(result: Any) -> str:
    """The HTML text of ``result`` (a :class:`dctval.app.calibrate.CalibrationResult`)."""
    from dctval import __version__
    from dctval.report.jinja import environment

    env = environment()
    names = result.names
    factors = result.factors()
    rows = [{"name": n, "factor": _fmt(f["factor"]), "std": _fmt(f["std_error"], 2),
             "bounds": f"{f['lower']:g}…{f['upper']:g}", "sensitivity": _fmt(f["sensitivity"], 2),
             "paths": ", ".join(f["paths"]), "flag": result.uncertainty.unidentifiable.get(n, "")}
            for n, f in factors.items()]
    quantities = sorted({q for r in result.ratings for q in r["before"]})
    ratings = [{"case": r["case"], "role": r["role"],
                "cells": [(_fmt(r["before"].get(q, {}).get("R"), 3),
                           _fmt(r["after"].get(q, {}).get("R"), 3)) for q in quantities]}
               for r in result.ratings]
    launches = [{"case": o["case"], "role": o["role"], "overlay": overlay_figure(o),
                 "spectrum": spectrum_figure(o)} for o in result.overlays]
    return env.get_template("calibration.html.j2").render(
        result=result, rows=rows, quantities=quantities, ratings=ratings, launches=launches,
        convergence=convergence_figure(result.fit.history, names),
        correlation=correlation_figure(result.uncertainty.correlation, names),
        fmt=_fmt, version=__version__)


def write_calibration_html(result: Any, path: str | PathLike[str]) -> Path:
    """Write ``calibration.html`` atomically (temporary file in the same folder, rename)."""
    import os
    import tempfile

    path = Path(path)
    text = render_calibration_html(result)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
