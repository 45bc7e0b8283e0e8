"""Static figures (PNG/SVG) for print, PDF and the Markdown summary, drawn with matplotlib's
object API.

Only :class:`matplotlib.figure.Figure` and its Agg canvas are used — never ``pyplot``,
``matplotlib.use(...)`` or a global ``rcParams`` change — so that drawing a report inside a
Jupyter session leaves the user's backend and style alone. Sizes are chosen so that text reads
at 100 % zoom: :data:`WIDTH_PX` wide at :data:`DPI`, fonts of :data:`FONT` pt.

The interactive figures of the HTML reports are in :mod:`dctval.report.interactive`.
"""

from __future__ import annotations

import io
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from dctval.report.units import display_unit

if TYPE_CHECKING:
    from dctval.validate.results import LaunchComparison


#: Pixel width of a static figure and its resolution [dots per inch].
WIDTH_PX, DPI = 1200, 100
#: Font size [pt] of static figures (11 pt at 100 dpi ≈ 15 px: readable at 100 %).
FONT = 11
COLORS = {"measured": "#1f4e79", "simulated": "#c0504d"}
LABEL = {"measured": "test", "simulated": "model"}


def new_figure(height_px: int, nrows: int = 1, ncols: int = 1, **kw: Any) -> tuple[Any, Any]:
    """A ``Figure`` of :data:`WIDTH_PX` × ``height_px`` with its axes (no pyplot).

    Fonts are set per artist through ``rc_context``-free keyword arguments: the caller passes
    ``fontsize=FONT``; this function only builds the canvas.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(WIDTH_PX / DPI, height_px / DPI), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False, **kw)
    return fig, axes


def style_axes(ax: Any, xlabel: str, ylabel: str, title: str = "") -> None:
    """Labels, title, grid and tick labels of one axes at :data:`FONT`."""
    ax.set_xlabel(xlabel, fontsize=FONT)
    ax.set_ylabel(ylabel, fontsize=FONT)
    if title:
        ax.set_title(title, fontsize=FONT + 1, loc="left")
    ax.tick_params(labelsize=FONT - 1)
    ax.grid(alpha=0.3)


def to_png(fig: Any) -> bytes:
    """The figure as PNG bytes (no timestamp metadata, so equal figures give equal bytes)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, metadata={"Software": None})
    return buf.getvalue()


def to_svg(fig: Any) -> str:
    """The figure as an inline ``<svg>`` element (reproducible ids, no XML header)."""
    import matplotlib

    buf = io.StringIO()
    # reproducible element ids; rc_context restores the user's settings on exit
    with matplotlib.rc_context({"svg.hashsalt": "dctval"}):
        fig.savefig(buf, format="svg", metadata={"Date": None})
    text = buf.getvalue()
    return text[text.index("<svg"):]


def launch_overview(comparison: LaunchComparison) -> Any:
    """Static overview of one launch: speeds [rpm], longitudinal and vertical jerk [m/s³],
    test vs model, on a shared time axis. ``None`` without aligned data."""
    aligned = comparison.aligned
    if aligned is None:
        return None
    rows = [("engine_speed", "clutch1_speed"), ("jerk_x",), ("jerk_z",)]
    rows = [r for r in rows if any(q in aligned.measured for q in r)]
    if not rows:
        return None
    fig, axes = new_figure(220 * len(rows) + 60, len(rows), 1, sharex=True)
    titles = {"engine_speed": "engine (solid) and slave (dashed) speed",
              "jerk_x": "longitudinal jerk", "jerk_z": "vertical jerk"}
    for ax, qs in zip(axes[:, 0], rows):
        unit = ""
        for k, q in enumerate(qs):
            for side in ("measured", "simulated"):
                values = getattr(aligned, side).get(q)
                if values is None:
                    continue
                si = "rad/s" if q.endswith("_speed") else "m/s³"
                unit, factor = display_unit(si)
                ax.plot(aligned.t, values * factor, "-" if k == 0 else "--",
                        color=COLORS[side], lw=1.2, label=LABEL[side] if k == 0 else None)
        style_axes(ax, "", f"[{unit}]", titles[qs[0]])
        ax.legend(fontsize=FONT - 1, loc="upper right")
    axes[-1, 0].set_xlabel("time since launch onset [s]", fontsize=FONT)
    axes[-1, 0].set_xlim(aligned.t[0], aligned.t[-1])
    fig.suptitle(f"Launch {comparison.index + 1}: test vs model", fontsize=FONT + 2)
    return fig


def write_launch_png(comparison: LaunchComparison, path: str | PathLike[str]) -> Path | None:
    """Write :func:`launch_overview` as PNG (atomically); ``None`` when there is nothing to
    draw."""
    from dctval.report.encoding import write_bytes_atomic

    fig = launch_overview(comparison)
    if fig is None:
        return None
    return write_bytes_atomic(path, to_png(fig))


def finite_positive(a: np.ndarray) -> np.ndarray:
    """``a`` with non-positive values masked (NaN), for a log axis."""
    a = np.asarray(a, dtype=float)
    return np.where(a > 0, a, np.nan)
