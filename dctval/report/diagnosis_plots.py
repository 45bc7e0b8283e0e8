"""Figures of a diagnosis: spectrum with annotated peaks, spectrogram with order lines.

matplotlib is imported inside the functions with the Agg backend, so importing
:mod:`dctval.spectral` stays light and works without a display.
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from dctval.core.atomic import atomic_path

if TYPE_CHECKING:
    from dctval.validate.diagnosis_results import Diagnosis, SignalSpectrum


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_spectrum(spectrum: SignalSpectrum, path: str | PathLike[str], title: str = "",
                  fmax: float | None = None) -> Path:
    """PNG of one :class:`~dctval.validate.diagnosis_results.SignalSpectrum`, peaks labelled.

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
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(9, 4.5))
    hi = fmax or min(150.0, float(spectrum.f[-1]))
    sel = spectrum.f <= hi
    ax.plot(spectrum.f[sel], spectrum.amplitude[sel], lw=0.9)
    for p in spectrum.peaks:
        if p.frequency_range is not None:
            ax.axvspan(*p.frequency_range, color="C2", alpha=0.12)
            ax.annotate(f"{p.source}\n{p.frequency_range[0]:.0f}-{p.frequency_range[1]:.0f} Hz",
                        (p.frequency, 0), xycoords=("data", "axes fraction"),
                        textcoords="offset points", xytext=(0, 40), fontsize=7, ha="center")
            continue
        if p.frequency <= hi:
            ax.plot(p.frequency, p.amplitude, "v", color="C3")
            ax.annotate(f"{p.frequency:.1f} Hz\n{p.source}", (p.frequency, p.amplitude),
                        textcoords="offset points", xytext=(4, 6), fontsize=7)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(f"amplitude [{spectrum.unit}]")
    ax.set_title(title or f"{spectrum.signal} amplitude spectrum (Hann)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path = Path(path)
    with atomic_path(path) as tmp:      # the format follows the suffix, which tmp keeps
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return path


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
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(9, 4.5))
    hi = fmax or min(150.0, float(f[-1]))
    sel = f <= hi
    db = 20 * np.log10(np.maximum(amplitude[sel], 1e-9))
    if t.size >= 2:
        mesh = ax.pcolormesh(t, f[sel], db, shading="nearest", cmap="viridis",
                             vmin=np.percentile(db, 5), vmax=db.max())
        fig.colorbar(mesh, ax=ax, label=f"amplitude [dB re 1 {unit}]")
    for label, (tl, fl) in (order_lines or {}).items():
        ax.plot(tl, fl, "--", lw=0.8, color="w")
        inside = np.flatnonzero(fl <= hi)
        if inside.size:
            j = inside[inside.size // 2]          # over the mesh, not the blank margin
            ax.text(tl[j], fl[j], label, color="w", fontsize=7, ha="right", va="bottom")
    ax.set_ylim(0, hi)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("frequency [Hz]")
    ax.set_title(title)
    fig.tight_layout()
    path = Path(path)
    with atomic_path(path) as tmp:      # the format follows the suffix, which tmp keeps
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return path


def plot_diagnosis(diag: Diagnosis, out_dir: str | PathLike[str]) -> list[Path]:
    """Spectrum (per signal) and spectrogram PNGs of every window of a diagnosis."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for win in diag.windows:
        tag = f"launch{win.launch}" if win.launch is not None else "recording"
        for spec in win.spectra:
            safe = spec.quantity.replace("/", "_")
            written.append(plot_spectrum(
                spec, out / f"{tag}_{safe}_spectrum.png",
                f"{tag}: {spec.signal}, {win.t1 - win.t0:.2f} s from {win.t0:.3f} s"))
        if win.spectrogram is not None:
            q, f, t, amp = win.spectrogram
            unit = next((s.unit for s in win.spectra if s.quantity == q), "")
            # times from the launch onset: absolute log times (POSIX) make unreadable axes
            lines = {k: (tl - win.t0, fl) for k, (tl, fl) in win.order_lines.items()}
            written.append(plot_spectrogram(
                f, t - win.t0, amp, out / f"{tag}_{q}_spectrogram.png", lines,
                f"{tag}: {q} with engine orders (t = 0 at {win.t0:.3f} s)", unit,
                xlabel="time from window start [s]"))
    return written
