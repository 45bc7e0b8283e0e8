"""Align a measured and a simulated launch on their onsets and resample onto one time base.

The measured log and the simulation have different clocks (POSIX time vs seconds from the
start of the simulation) and different sample times (CAN messages with jitter at 1–20 ms vs
a uniform 1 kHz model output). Both are cut to the same span around their own launch onset
and linearly interpolated onto one uniform grid ``t`` [s] relative to the onset, so that
sample ``i`` of either means the same moment of the launch.

Jerk is derived the same way for both (zero-phase low-pass, then central differences, see
:func:`dctval.launch.jerk.jerk`) from the body acceleration, so that filtering does not
differ between test and model.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dctval.core.recording import Recording

#: Quantities compared as time histories, and where they come from.
SPEED_QUANTITIES = ("engine_speed", "clutch1_speed")
JERK_QUANTITIES = {"jerk_x": "accel_x", "jerk_z": "accel_z"}
#: Quantities resampled for the report only (never scored): what the engineer reads beside
#: the rated histories. ``gear`` is held, not interpolated.
CONTEXT_QUANTITIES = ("vehicle_speed", "accelerator_pedal", "clutch1_torque", "clutch2_torque",
                      "engine_torque", "gear")
#: Extra padding resampled on either side before differentiating [s] (filter edge effects).
JERK_PAD = 0.2


@dataclass
class AlignedLaunch:
    """Measured and simulated histories of one launch on one time base.

    Attributes
    ----------
    t
        Time since the launch onset [s], uniform at ``rate``.
    rate
        Sample rate of ``t`` [Hz].
    measured, simulated
        Quantity name → values in SI on ``t`` (``engine_speed``, ``clutch1_speed`` [rad/s],
        ``jerk_x``, ``jerk_z`` [m/s³], ``accel_x``, ``accel_z`` [m/s²] when present).
    onset_measured, onset_simulated
        Launch onset in each recording's own clock [s].
    missing
        Quantities that one of the two recordings lacks (compared nowhere), with the reason.
    context_measured, context_simulated
        :data:`CONTEXT_QUANTITIES` present in each recording, in SI on ``t`` (shown in the
        report, never scored).
    """

    t: np.ndarray
    rate: float
    measured: dict[str, np.ndarray] = field(default_factory=dict)
    simulated: dict[str, np.ndarray] = field(default_factory=dict)
    onset_measured: float = 0.0
    onset_simulated: float = 0.0
    missing: dict[str, str] = field(default_factory=dict)
    context_measured: dict[str, np.ndarray] = field(default_factory=dict)
    context_simulated: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def dt(self) -> float:
        """Sample interval [s]."""
        return 1.0 / self.rate


def time_base(duration: float, rate: float, pre: float = 0.0) -> np.ndarray:
    """Uniform grid from −``pre`` to ``duration`` [s] at ``rate`` [Hz] (onset at 0)."""
    n = int(np.floor((duration + pre) * rate + 1e-9)) + 1
    return -pre + np.arange(n) / rate


def resample_quantity(rec: Recording, quantity: str, t_abs: np.ndarray) -> np.ndarray:
    """``rec.quantity(quantity)`` in SI, interpolated at the absolute times ``t_abs`` [s].

    Samples outside the signal's span are held at its first / last value (a simulation that
    starts at the onset minus its standstill still covers the grid), duplicates in time are
    dropped.
    """
    sig = rec.quantity(quantity)
    t, idx = np.unique(sig.t, return_index=True)
    values = sig.values.astype(np.float64)[idx]
    if t.size == 0:
        return np.full(t_abs.shape, np.nan)
    return np.interp(t_abs, t, values)


def _jerk(t: np.ndarray, accel: np.ndarray, cutoff: float | None) -> np.ndarray:
    from dctval.launch.jerk import jerk

    return jerk(t, accel, cutoff=cutoff)


def align_launch(measured: Recording, simulated: Recording, onset_measured: float,
                 onset_simulated: float, duration: float, *, rate: float = 500.0,
                 jerk_cutoff: float | None = 100.0) -> AlignedLaunch:
    """Cut both recordings to ``duration`` [s] after their onsets and resample at ``rate``.

    Parameters
    ----------
    measured, simulated
        The decoded log and the simulated launch.
    onset_measured, onset_simulated
        Launch onset in each recording's clock [s].
    duration
        Span compared after the onset [s].
    rate
        Rate of the common grid [Hz].
    jerk_cutoff
        Low-pass before differentiating acceleration to jerk [Hz].
    """
    t = time_base(duration, rate)
    out = AlignedLaunch(t=t, rate=rate, onset_measured=onset_measured,
                        onset_simulated=onset_simulated)
    for q in SPEED_QUANTITIES:
        _take(out, measured, simulated, q, t)
    pad = int(round(JERK_PAD * rate))
    t_pad = time_base(duration + JERK_PAD, rate, pre=JERK_PAD)
    for jq, aq in JERK_QUANTITIES.items():
        if not (measured.has_quantity(aq) and simulated.has_quantity(aq)):
            who = "log" if not measured.has_quantity(aq) else "simulation"
            out.missing[jq] = f"{aq} not in the {who}"
            continue
        am = resample_quantity(measured, aq, onset_measured + t_pad)
        asim = resample_quantity(simulated, aq, onset_simulated + t_pad)
        out.measured[aq] = am[pad: pad + t.size]
        out.simulated[aq] = asim[pad: pad + t.size]
        out.measured[jq] = _jerk(t_pad, am, jerk_cutoff)[pad: pad + t.size]
        out.simulated[jq] = _jerk(t_pad, asim, jerk_cutoff)[pad: pad + t.size]
    for q in CONTEXT_QUANTITIES:
        for rec, onset, target in ((measured, onset_measured, out.context_measured),
                                   (simulated, onset_simulated, out.context_simulated)):
            if rec.has_quantity(q):
                target[q] = _context(rec, q, onset + t)
    return out


def _context(rec: Recording, q: str, t_abs: np.ndarray) -> np.ndarray:
    """A context quantity on ``t_abs``; ``gear`` held at its last value (a step, not a ramp)."""
    if q != "gear":
        return resample_quantity(rec, q, t_abs)
    sig = rec.quantity(q)
    if len(sig) == 0:
        return np.full(t_abs.shape, np.nan)
    idx = np.clip(np.searchsorted(sig.t, t_abs, side="right") - 1, 0, len(sig) - 1)
    return sig.values.astype(np.float64)[idx]


def _take(out: AlignedLaunch, measured: Recording, simulated: Recording, q: str,
          t: np.ndarray) -> None:
    if not measured.has_quantity(q):
        out.missing[q] = f"{q} not in the log"
        return
    if not simulated.has_quantity(q):
        out.missing[q] = f"{q} not in the simulation"
        return
    out.measured[q] = resample_quantity(measured, q, out.onset_measured + t)
    out.simulated[q] = resample_quantity(simulated, q, out.onset_simulated + t)
