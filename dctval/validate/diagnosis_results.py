"""Typed results of a spectral diagnosis (:func:`dctval.app.diagnosis.diagnose`): one
:class:`Diagnosis` of :class:`WindowDiagnosis` windows of :class:`SignalSpectrum` spectra.
Shared by the application layer that computes them and the report layer that draws them."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dctval.launch.detect import Launch
from dctval.spectral.attribution import AttributedPeak, finite_or_none
from dctval.spectral.evidence import RoadEvidence

__all__ = ["Diagnosis", "SignalSpectrum", "WindowDiagnosis"]


@dataclass
class SignalSpectrum:
    """Spectrum and peaks of one signal in one window.

    Attributes
    ----------
    quantity, signal, unit
        Canonical quantity, recorded signal name, amplitude unit.
    rate
        Sample rate of the recorded signal [Hz].
    f, amplitude
        Hann amplitude spectrum [Hz], [unit].
    peaks
        The main table: order components and the ``max_peaks`` most prominent other peaks,
        ascending in frequency.
    minor
        Significant peaks left out of the main table (less prominent), ascending in frequency.
    """

    quantity: str
    signal: str
    unit: str
    rate: float
    f: np.ndarray
    amplitude: np.ndarray
    peaks: list[AttributedPeak] = field(default_factory=list)
    minor: list[AttributedPeak] = field(default_factory=list)


@dataclass
class WindowDiagnosis:
    """Diagnosis of one launch window.

    Attributes
    ----------
    launch
        Launch index, or ``None`` for the whole recording.
    t0, t1
        Window [s].
    spectra
        One per analysed signal.
    orders
        Summary of each order track (signal, source, peak amplitude and where, evidence).
    road
        Broadband road evidence of each vertical signal.
    flags
        Bandwidth limits found.
    spectrogram
        ``(quantity, f [Hz], t [s], amplitude)`` of the first analysed signal, for plots.
    order_lines
        ``label → (t [s], f [Hz])`` of the engine orders over the window, for plots.
    """

    launch: int | None
    t0: float
    t1: float
    spectra: list[SignalSpectrum] = field(default_factory=list)
    orders: list[dict] = field(default_factory=list)
    road: dict[str, RoadEvidence] = field(default_factory=dict)
    flags: list[str] = field(default_factory=list)
    spectrogram: tuple | None = None
    order_lines: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)

    @property
    def peaks(self) -> list[AttributedPeak]:
        """Every main-table entry of every signal in the window."""
        return [p for s in self.spectra for p in s.peaks]

    @property
    def minor_count(self) -> int:
        """Significant peaks left out of the main table."""
        return sum(len(s.minor) for s in self.spectra)


@dataclass
class Diagnosis:
    """The spectral diagnosis of a recording.

    Attributes
    ----------
    windows
        One per launch (or one for the whole recording when it has none).
    launches
        The launches analysed.
    notes
        What was assumed (e.g. the mount band taken from a modal analysis).
    """

    windows: list[WindowDiagnosis]
    launches: list[Launch]
    notes: list[str] = field(default_factory=list)

    @property
    def peaks(self) -> list[AttributedPeak]:
        """All main-table entries."""
        return [p for w in self.windows for p in w.peaks]

    @property
    def minor_peaks(self) -> list[AttributedPeak]:
        """All significant peaks left out of the main tables."""
        return [p for w in self.windows for s in w.spectra for p in s.minor]

    @property
    def flags(self) -> list[str]:
        """All bandwidth flags, without repeats."""
        return list(dict.fromkeys(f for w in self.windows for f in w.flags))

    def to_dict(self) -> dict:
        """JSON-ready: ``peaks``, ``minor_peaks`` (count), ``flags``, ``windows``, ``notes``."""
        return {
            "peaks": [p.to_dict() for p in self.peaks],
            "minor_peaks": len(self.minor_peaks),
            "flags": self.flags,
            "windows": [{"launch": w.launch, "t0": w.t0, "t1": w.t1,
                         "signals": [{"quantity": s.quantity, "signal": s.signal,
                                      "unit": s.unit, "rate": s.rate,
                                      "minor_peaks": [p.to_dict() for p in s.minor]}
                                     for s in w.spectra],
                         "orders": w.orders,
                         "road": {k: {"driving": finite_or_none(v.driving),
                                      "standstill": finite_or_none(v.standstill),
                                      "ratio": finite_or_none(v.ratio), "excited": v.excited,
                                      "band": list(v.band)} for k, v in w.road.items()},
                         "flags": w.flags} for w in self.windows],
            "notes": list(self.notes),
        }
