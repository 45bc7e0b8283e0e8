"""Jerk: the time derivative of acceleration, from an accelerometer or from a speed signal.

Pure array functions. Acceleration is low-passed zero-phase (Butterworth, forward and
backward) before it is differentiated, so the jerk is not dominated by sensor noise and is
not shifted in time. When only a speed is logged, jerk is its second derivative and carries
no information above that signal's Nyquist frequency; :func:`jerk_from_speed` says so.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy import signal as sps

from dctval.core.recording import Signal


def to_uniform(t: np.ndarray, values: np.ndarray, rate: float | None = None,
               t0: float | None = None, t1: float | None = None
               ) -> tuple[np.ndarray, np.ndarray, float]:
    """Resample samples onto a uniform time grid by linear interpolation.

    Parameters
    ----------
    t
        Sample times [s], non-decreasing (CAN logs have jitter; duplicates are dropped).
    values
        Samples.
    rate
        Rate of the grid [Hz]; the median rate of ``t`` by default.
    t0, t1
        Span of the grid [s]; the span of ``t`` by default (clipped to it).

    Returns
    -------
    t_uniform, values_uniform, rate
        The grid [s], the interpolated values and the rate used [Hz].
    """
    t = np.asarray(t, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    t, idx = np.unique(t, return_index=True)
    values = values[idx]
    if t.size < 2:
        raise ValueError("need at least two samples to resample")
    if rate is None:
        rate = float(1.0 / np.median(np.diff(t)))
    lo = t[0] if t0 is None else max(t0, t[0])
    hi = t[-1] if t1 is None else min(t1, t[-1])
    n = int(math.floor((hi - lo) * rate + 1e-9)) + 1
    grid = lo + np.arange(max(n, 0)) / rate
    return grid, np.interp(grid, t, values), float(rate)


def signal_uniform(sig: Signal, rate: float | None = None, t0: float | None = None,
                   t1: float | None = None) -> tuple[np.ndarray, np.ndarray, float]:
    """:func:`to_uniform` of a :class:`~dctval.core.recording.Signal` (values as float)."""
    return to_uniform(sig.t, sig.values.astype(np.float64), rate, t0, t1)


def lowpass_zero_phase(x: np.ndarray, fs: float, cutoff: float, order: int = 4) -> np.ndarray:
    """Zero-phase Butterworth low-pass (``sosfiltfilt``).

    Parameters
    ----------
    x
        Uniformly sampled signal.
    fs
        Sample rate [Hz].
    cutoff
        Cut-off of the one-way filter [Hz]; at or above 0.45·fs the signal is returned as is.
    order
        Order of the one-way filter; the forward–backward magnitude is its square.
    """
    x = np.asarray(x, dtype=np.float64)
    if cutoff >= 0.45 * fs or x.size < 3 * (2 * order + 1):
        return x.copy()
    sos = sps.butter(order, cutoff, btype="low", fs=fs, output="sos")
    return sps.sosfiltfilt(sos, x)


def jerk(t: np.ndarray, accel: np.ndarray, cutoff: float | None = 100.0,
         order: int = 4) -> np.ndarray:
    """Jerk j = da/dt of a uniformly sampled acceleration.

    Parameters
    ----------
    t
        Sample times [s], uniform.
    accel
        Acceleration [m/s²].
    cutoff
        Zero-phase low-pass cut-off applied before differentiating [Hz]; ``None`` for none.
    order
        Butterworth order of the one-way low-pass.

    Returns
    -------
    ndarray
        Jerk [m/s³] at the times ``t`` (central differences, one-sided at the ends).
    """
    t = np.asarray(t, dtype=np.float64)
    a = np.asarray(accel, dtype=np.float64)
    if t.size < 2:
        return np.full(t.shape, np.nan)
    fs = 1.0 / float(np.median(np.diff(t)))
    if cutoff is not None:
        a = lowpass_zero_phase(a, fs, cutoff, order)
    return np.gradient(a, t)


def jerk_from_speed(t: np.ndarray, speed: np.ndarray, cutoff: float | None = None,
                    order: int = 4, name: str = "vehicle_speed",
                    warn: bool = True) -> tuple[np.ndarray, str]:
    """Longitudinal jerk as the second derivative of a speed signal.

    Parameters
    ----------
    t
        Sample times [s], uniform at the speed signal's own rate.
    speed
        Vehicle or wheel speed [m/s].
    cutoff
        Low-pass cut-off [Hz]; by default 0.4 × the signal's rate, i.e. just below Nyquist.
    order
        Butterworth order.
    name
        Name of the signal, for the warning.
    warn
        Emit a :class:`UserWarning` stating the bandwidth limit.

    Returns
    -------
    jerk, warning
        Jerk [m/s³] and the warning text (also emitted with :func:`warnings.warn`).
    """
    t = np.asarray(t, dtype=np.float64)
    v = np.asarray(speed, dtype=np.float64)
    fs = 1.0 / float(np.median(np.diff(t)))
    cut = 0.4 * fs if cutoff is None else min(cutoff, 0.4 * fs)
    t_fine, j = band_limited_derivative(t, v, cut, order, 2)
    text = speed_jerk_note(name, fs, cut)
    if warn:
        warnings.warn(text, UserWarning, stacklevel=2)
    return j[::8] if t_fine.size != t.size else j, text


def speed_jerk_note(name: str, rate: float, band: float) -> str:
    """The warning that goes with a jerk from a speed signal (rate and band in [Hz])."""
    return (f"jerk from {name} sampled at {rate:.0f} Hz: bandwidth limited to {band:.3g} Hz "
            f"(Nyquist {rate / 2:.0f} Hz); no accelerometer content such as the 50-60 Hz "
            "engine order can show")


def resolution(values: np.ndarray) -> float:
    """Quantisation step of a signal [its unit], 0 for an unquantised one.

    The distinct values of a quantised signal lie on a grid: the spacings between them are
    whole multiples of the step. The step is the largest fraction 1/k (k ≤ 10) of the
    smallest spacing of which at least 90 % of the spacings are multiples (to 1e-3 of it);
    otherwise the signal counts as unquantised (a simulation, or a float-valued channel).
    """
    v = np.asarray(values, dtype=np.float64)
    u = np.unique(v[np.isfinite(v)])
    if u.size < 3:
        return 0.0
    d = np.diff(u)
    step = float(np.min(d))
    scale = float(np.max(np.abs(u)))
    if not step > 1e-12 * max(scale, 1e-300):
        return 0.0
    for k in range(1, 11):           # the smallest spacing may be several steps
        q = step / k
        m = d / q
        if np.mean(np.abs(m - np.round(m)) < 1e-3 + 1e-9 * m) >= 0.9:
            return q
    return 0.0


def white_noise(values: np.ndarray) -> float:
    """RMS of the white noise on a smooth signal [its unit], from its third differences.

    A third difference of white noise σ has the variance 20·σ²; that of a smooth signal
    sampled fast enough is near 0. The median absolute deviation keeps the estimate robust
    against the signal's own steps (a launch, a quantisation step).
    """
    x = np.asarray(values, dtype=np.float64)
    x = x[np.isfinite(x)]
    if x.size < 10:
        return 0.0
    d3 = np.diff(x, 3)
    return float(1.4826 * np.median(np.abs(d3 - np.median(d3))) / math.sqrt(20.0))


def jerk_band(rate: float, step: float, derivative: int, noise: float = 0.3,
              cap: float | None = None, floor: float = 2.0, sensor_noise: float = 0.0
              ) -> float:
    r"""Band limit of a jerk [Hz] that a signal of this rate and resolution can hold.

    Quantisation by ``step`` q adds white noise of variance q²/12 spread over 0…rate/2 (a
    sensor adds its own, ``sensor_noise``; σ is the larger of the two). A derivative of order
    *k* (1 for an acceleration, 2 for a speed) low-passed at f_c turns it into jerk noise of RMS

    .. math::

        \sigma_j = \sigma \, (2\pi)^k \sqrt{\frac{f_c^{2k+1}}{(2k+1)\,f_s/2}},
        \qquad \sigma = \max(q/\sqrt{12}, \sigma_n)

    (a brick-wall approximation of the zero-phase Butterworth). The band is the f_c at which
    σ_j equals ``noise``, at most 0.4·rate (and ``cap``), at least ``floor``.

    Parameters
    ----------
    rate
        Sample rate of the source signal [Hz].
    step
        Its quantisation step [m/s for a speed, m/s² for an acceleration]; 0 for none.
    noise
        Allowed RMS jerk from the quantisation (and sensor noise) [m/s³].
    sensor_noise
        White noise of the signal (:func:`white_noise`) [its unit]; the band accounts for
        the larger of it and step/√12.
    derivative
        1 (jerk from an acceleration) or 2 (from a speed).
    cap
        Upper limit [Hz] (the configured accelerometer cut-off).
    floor
        Lower limit [Hz].

    Returns
    -------
    float
        Band limit [Hz].
    """
    hi = 0.4 * rate if cap is None else min(cap, 0.45 * rate)
    sigma = max(step / math.sqrt(12.0), sensor_noise)
    if not sigma > 0:
        return float(hi)
    k = derivative
    fc = ((noise / (sigma * (2 * math.pi) ** k)) ** 2 * (2 * k + 1) * rate / 2.0) \
        ** (1.0 / (2 * k + 1))
    return float(min(max(fc, floor), hi))


def band_limited_derivative(t: np.ndarray, x: np.ndarray, cutoff: float | None, order: int,
                            derivative: int, upsample: int = 8
                            ) -> tuple[np.ndarray, np.ndarray]:
    """The ``derivative``-th time derivative of a slow signal, on a finer grid.

    The signal is low-passed zero-phase at its own rate, a cubic spline is laid through it and
    its derivative evaluated on a grid ``upsample`` times finer. At a signal's own rate a
    central difference over 2·Δt loses sin(ωΔt)/(ωΔt) per derivative (−20 % for a second
    derivative at 6.5 Hz from 50 Hz samples); the spline's second derivative is within
    (ωΔt)²/12 (5 % there), and the finer grid shows the peak between two samples.

    Parameters
    ----------
    t
        Uniform sample times [s].
    x
        Samples (speed [m/s] or acceleration [m/s²]).
    cutoff
        Low-pass cut-off [Hz]; ``None`` for none.
    order
        Butterworth order of the one-way low-pass.
    derivative
        1 or 2.
    upsample
        Refinement factor of the grid.

    Returns
    -------
    t_fine, d
        The finer grid [s] (every ``upsample``-th point is a sample time) and the derivative
        [unit of x / s^derivative].
    """
    from scipy.interpolate import CubicSpline

    t = np.asarray(t, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    fs = 1.0 / float(np.median(np.diff(t)))
    if cutoff is not None:
        x = lowpass_zero_phase(x, fs, cutoff, order)
    if upsample <= 1 or x.size < 4:
        for _ in range(derivative):
            x = np.gradient(x, t)
        return t, x
    t_fine = t[0] + np.arange((x.size - 1) * upsample + 1) / (fs * upsample)
    t_fine = t_fine[t_fine <= t[-1]]
    return t_fine, CubicSpline(t, x)(t_fine, derivative)


def jerk_stats(t: np.ndarray, j: np.ndarray, t0: float, t1: float) -> tuple[float, float]:
    """Peak |jerk| and RMS jerk over ``[t0, t1]``.

    Returns
    -------
    max_abs, rms
        Both [m/s³]; ``nan`` when no sample lies in the window.
    """
    sel = (t >= t0) & (t <= t1) & np.isfinite(j)
    if not sel.any():
        return float("nan"), float("nan")
    js = j[sel]
    return float(np.max(np.abs(js))), float(np.sqrt(np.mean(js * js)))
