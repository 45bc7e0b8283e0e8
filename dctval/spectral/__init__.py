"""Spectra (amplitude, Welch PSD, spectrogram), orders (Campbell, tracking), peaks and the
attributed spectral diagnosis of a launch.

Public API: :func:`amplitude_spectrum`, :func:`welch_psd`, :func:`spectrogram`,
:func:`order_track`, :func:`campbell`, :func:`find_peaks`, :class:`Peak` and
``dctval.app.diagnosis.diagnose``. Plots live in :mod:`dctval.report.diagnosis_plots`
(matplotlib imported lazily).
"""

from dctval.spectral.orders import campbell, order_frequency, order_track
from dctval.spectral.peaks import Peak, find_peaks
from dctval.spectral.spectrum import amplitude_spectrum, spectrogram, welch_psd

__all__ = ["Peak", "amplitude_spectrum", "campbell", "find_peaks", "order_frequency",
           "order_track", "spectrogram", "welch_psd"]
