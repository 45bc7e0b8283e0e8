"""The calibration problem: free parameters as scale factors, launches, weighted residuals.

A free parameter is a preset path with fnmatch patterns (``mounts.stiffness``,
``dmf.stiffness``, ``clutch.mu_*``), matched like the virtual vehicle's tolerance keys
(:mod:`dctval.model.virtual_vehicle`): every numeric field (every element of a tuple) it names
is multiplied by one factor, so ``clutch.mu_*`` keeps the static/kinetic ratio and
``mounts.stiffness`` keeps the ratios between mounts and axes. Integer fields (tooth counts,
surfaces, tyre elements) are never scaled.

Each measured launch is replayed exactly as ``dctval compare`` does it
(:func:`~dctval.model.control.replay_inputs_from_recording`,
:func:`~dctval.model.simulate.simulate`, :func:`~dctval.validate.align.align_launch`), except
that the simulated onset is not re-detected: a replay starts at the log time ``t0``, so the
log's onset maps to ``onset − t0`` in the simulation's clock. That keeps the residuals a
smooth function of the parameters (a re-detected onset jumps by one sample at a time).

The residual of quantity ``q`` at sample ``i`` is ``w_q · (sim_i − meas_i) / s_q``, low-passed
at :data:`BAND`: ``s_q``
(:data:`SCALES`) is the typical measurement error of ``q`` on a production or rig log, so every
residual is dimensionless and a residual of 1 means "one measurement error off"; ``w_q`` is the
weight (:data:`WEIGHTS`). Normalising by each signal's spread over the launch instead was tried
and rejected: it divides the engine speed (spread ≈ 36 rad/s) by 36 and drowns the DMF's
1 rad/s oscillation in it; on a log simulated with DMF springs ×0.9 the fit then returned ×0.95.
"""

from __future__ import annotations

import dataclasses
import fnmatch
import math
import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dctval.core.errors import DctvalError, InputError
from dctval.model.param_paths import get_path, scaled, set_path  # noqa: F401 (re-exported)

#: Default weights of the compared quantities [1] (jerk is noisier: half weight).
WEIGHTS = {"engine_speed": 1.0, "clutch1_speed": 1.0, "accel_x": 1.0, "accel_z": 1.0,
           "jerk_x": 0.5, "jerk_z": 0.5}
#: Normalising scales s_q, the typical measurement error of each quantity: speeds [rad/s]
#: (CAN resolution and 50–100 Hz sampling of a speed ramp), accelerations [m/s²] (ESP
#: resolution 0.1–0.15 m/s², a rig accelerometer far better), jerk [m/s³] (band-limited
#: derivative of those accelerations).
SCALES = {"engine_speed": 1.0, "clutch1_speed": 1.0, "accel_x": 0.05, "accel_z": 0.05,
          "jerk_x": 1.0, "jerk_z": 1.0}
#: Zero-phase low-pass of every residual history [Hz] (4th-order Butterworth, both sides
#: alike). Above it the test and the replay are not phase-coherent: the firing order
#: (30–70 Hz in a launch) follows the crank angle, and a replay whose speed differs by 0.1 %
#: is half a cycle off after a few seconds, so least squares on those samples would shrink
#: the simulated ripple instead of fitting it (on the dry-asphalt sample: firing harmonics
#: ×0.71 for a drawn ×0.93). 20 Hz keeps the mount (≈ 5–12 Hz), DMF (≈ 8 Hz) and driveline
#: modes; the firing order is left to the spectral features.
BAND = 20.0
#: Scale of the mount-peak-frequency residual [Hz] and its weight (counts as this many
#: time samples) when spectral features are on.
MOUNT_PEAK_SCALE = 0.5
MOUNT_PEAK_WEIGHT = 30.0
#: Residual given to every sample of a simulation that failed or went non-finite [1].
FAILED_RESIDUAL = 1e3
#: Standstill simulated before the onset and span after lock-up [s] (as compare).
PRE = 0.6
POST = 0.5

_FREE = re.compile(r"^(?P<path>[A-Za-z0-9_.*?\[\]]+)(=(?P<lo>[^:]+):(?P<hi>.+))?$")


@dataclass(frozen=True)
class FreeParameter:
    """One scale factor on every parameter a pattern matches.

    Attributes
    ----------
    pattern
        ``group.field`` with fnmatch wildcards (``clutch.mu_*``).
    lower, upper
        Bounds of the factor [1] (default ×0.5…×2).
    paths
        The parameter paths it scales (filled by :func:`resolve_free`).
    """

    pattern: str
    lower: float = 0.5
    upper: float = 2.0
    paths: tuple[str, ...] = ()


def parse_free(text: str) -> FreeParameter:
    """``mounts.stiffness`` or ``mounts.stiffness=0.7:1.4`` → :class:`FreeParameter`.

    Raises
    ------
    InputError
        Bad syntax, non-numeric bounds, or not ``0 < lower < 1 < upper`` … ``lower < upper``.
    """
    m = _FREE.match(text.strip())
    if not m:
        raise InputError(None, f"--free {text!r}: expected PARAM or PARAM=LO:HI, e.g. "
                         "mounts.stiffness=0.7:1.4")
    lo, hi = 0.5, 2.0
    if m.group("lo") is not None:
        try:
            lo, hi = float(m.group("lo")), float(m.group("hi"))
        except ValueError:
            raise InputError(None, f"--free {text!r}: bounds must be numbers") from None
        if not (0.0 < lo < hi and math.isfinite(hi)):
            raise InputError(None, f"--free {text!r}: bounds must satisfy 0 < LO < HI")
    return FreeParameter(m.group("path"), lo, hi)


def matching_paths(params: Any, pattern: str) -> list[str]:
    """Paths of the float fields (or float tuples) of ``params`` that ``pattern`` names."""
    level = [("", params)]
    for part in pattern.split("."):
        nxt = []
        for prefix, obj in level:
            if not dataclasses.is_dataclass(obj):
                continue
            for f in dataclasses.fields(obj):
                if f.name in ("source", "sha256"):
                    continue
                if fnmatch.fnmatchcase(f.name, part):
                    nxt.append((f"{prefix}.{f.name}" if prefix else f.name,
                                getattr(obj, f.name)))
        level = nxt
    return sorted(p for p, value in level if _is_float_valued(value))


def _is_float_valued(value: Any) -> bool:
    if isinstance(value, bool):
        return False
    if isinstance(value, float):
        return True
    if isinstance(value, tuple):
        return len(value) > 0 and all(_is_float_valued(v) for v in value)
    return False


def resolve_free(params: Any, free: list[FreeParameter]) -> list[FreeParameter]:
    """Fill each free parameter's ``paths``; a pattern matching nothing, or a path matched
    by two patterns, is an :class:`InputError`."""
    out, seen = [], {}
    for fp in free:
        paths = matching_paths(params, fp.pattern)
        if not paths:
            raise InputError(None, f"--free {fp.pattern}: matches no real-valued model "
                             "parameter (patterns like mounts.stiffness, clutch.mu_*)")
        for p in paths:
            if p in seen:
                raise InputError(None, f"--free {fp.pattern}: {p} is already scaled by "
                                 f"--free {seen[p]}")
            seen[p] = fp.pattern
        out.append(dataclasses.replace(fp, paths=tuple(paths)))
    return out


def apply_factors(params: Any, free: list[FreeParameter], factors: np.ndarray) -> Any:
    """``params`` with every path of ``free[j]`` scaled by ``factors[j]``."""
    for fp, k in zip(free, factors):
        for path in fp.paths:
            params = set_path(params, path, scaled(get_path(params, path), float(k)))
    return params


@dataclass
class LaunchCase:
    """One measured launch to replay.

    Attributes
    ----------
    label
        ``log name #launch``.
    log
        Path of the log.
    rec
        The decoded log (a :class:`~dctval.core.recording.Recording`).
    launch
        The measured :class:`~dctval.launch.detect.Launch`.
    scenario
        The scenario it is replayed in.
    t0, t1
        Replay window in the log's clock [s].
    duration
        Span compared after the onset [s].
    scales
        Quantity → normalising scale s_q used [SI unit of q] (filled by the first residuals).
    """

    label: str
    log: str
    rec: Any
    launch: Any
    scenario: Any
    t0: float
    t1: float
    duration: float
    scales: dict[str, float] = field(default_factory=dict)

    @property
    def onset_simulated(self) -> float:
        """The onset in the simulation's clock [s]."""
        return float(self.launch.start) - self.t0


def make_case(label: str, log: str, rec: Any, launch: Any, scenario: Any) -> LaunchCase:
    """The replay window of one launch (as :func:`dctval.app.compare.compare_launch`)."""
    t_end = max(float(s.t[-1]) for s in rec if len(s))
    t_start = min(float(s.t[0]) for s in rec if len(s))
    t0 = max(float(launch.start) - PRE, t_start)
    t1 = min(float(launch.end) + POST, t_end)
    if not t1 > float(launch.start) + 0.2:
        raise InputError(log, f"{label}: the log ends too soon after the onset to compare")
    return LaunchCase(label, log, rec, launch, scenario, t0, t1, t1 - float(launch.start))


#: Quantities the simulation is sampled at the log's own sample instants before alignment.
LOG_SAMPLED = ("engine_speed", "clutch1_speed", "accel_x", "accel_z")


def sampled_like_log(sim: Any, rec: Any, t0: float) -> Any:
    """``sim`` with each of :data:`LOG_SAMPLED` replaced by its values at the instants the
    log sampled that quantity (log time − ``t0`` in the simulation's clock).

    The log's speeds arrive at 50–100 Hz while the engine's firing order sweeps 30–70 Hz: the
    logged speed is the aliased oscillation, and linearly interpolating it onto the 500 Hz
    comparison grid cannot restore the 1 kHz simulation's ripple. Compared as they are, the
    fit would shrink the firing harmonics and soften the DMF to remove a ripple the log
    cannot show (on the dry-asphalt sample: harmonic amplitudes ×0.71 for a drawn ×0.93).
    Sampled at the same instants, both sides alias the same way.
    """
    from dctval.core.recording import Recording, Signal

    out = Recording(metadata=sim.metadata, provenance=list(sim.provenance),
                    channel_map=sim.channel_map)
    replace = {}
    for q in LOG_SAMPLED:
        if rec.has_quantity(q) and sim.has_quantity(q):
            t_log = rec.quantity(q).t.astype(np.float64) - t0
            s = sim.quantity(q)
            t_log = np.unique(t_log[(t_log >= s.t[0]) & (t_log <= s.t[-1])])
            if t_log.size >= 2:
                replace[sim.quantity_source(q)] = Signal(
                    q, t_log, np.interp(t_log, s.t, s.values.astype(np.float64)), s.unit)
    for sig in sim:
        out.add(replace.get(sig.name, sig))
    out.log("calibrate: " + ", ".join(sorted(v.name for v in replace.values()))
            + " sampled at the log's sample instants")
    return out


@dataclass
class CalibrationProblem:
    """Everything one residual evaluation needs (picklable: shipped to worker processes).

    Attributes
    ----------
    base
        The starting parameters (factors 1).
    free
        Resolved free parameters.
    cases
        The launches fitted.
    weights
        Quantity → weight [1].
    rate
        Rate of the comparison grid [Hz].
    step
        Integrator step [s] (``None``: the parameters' own).
    spectral
        Add the mount-peak-frequency residual of ``jerk_x``.
    band
        Low-pass of the residual histories [Hz] (:data:`BAND`; ``None``: none).
    """

    base: Any
    free: list[FreeParameter]
    cases: list[LaunchCase]
    weights: dict[str, float] = field(default_factory=lambda: dict(WEIGHTS))
    rate: float = 500.0
    step: float | None = None
    spectral: bool = False
    band: float | None = BAND
    sizes: list[int] = field(default_factory=list)

    def params_at(self, factors: np.ndarray) -> Any:
        """The parameters at ``factors``."""
        return apply_factors(self.base, self.free, factors)

    def simulate_case(self, case: LaunchCase, params: Any) -> Any:
        """Replay ``case`` with ``params``; the aligned launch
        (:class:`~dctval.validate.align.AlignedLaunch`)."""
        from dctval.model.control import replay_inputs_from_recording
        from dctval.model.simulate import simulate
        from dctval.validate.align import align_launch

        inputs = replay_inputs_from_recording(case.rec, case.t0, case.t1,
                                              brake_release=params.driver.brake_release)
        sim = simulate(case.scenario, params, duration=case.t1 - case.t0,
                       seed=case.scenario.seed, inputs=inputs, progress=False, step=self.step)
        sim = sampled_like_log(sim, case.rec, case.t0)
        return align_launch(case.rec, sim, float(case.launch.start), case.onset_simulated,
                            case.duration, rate=self.rate)

    def quantities(self, aligned: Any) -> list[str]:
        """The weighted quantities both sides of ``aligned`` have."""
        return [q for q in self.weights if self.weights[q] > 0 and q in aligned.measured
                and q in aligned.simulated]

    def case_residuals(self, case: LaunchCase, aligned: Any) -> np.ndarray:
        """Weighted, normalised residuals of one launch (fixed length for a case)."""
        parts = []
        sos = None
        if self.band and self.band < 0.5 * aligned.rate:
            from scipy.signal import butter

            sos = butter(4, self.band, fs=aligned.rate, output="sos")
        for q in self.quantities(aligned):
            scale = case.scales.setdefault(q, SCALES.get(q, 1.0))
            diff = aligned.simulated[q] - aligned.measured[q]
            if sos is not None and diff.size > 30 and np.all(np.isfinite(diff)):
                from scipy.signal import sosfiltfilt

                diff = sosfiltfilt(sos, diff)
            parts.append(self.weights[q] * diff / scale)
        if self.spectral and "jerk_x" in aligned.measured:
            parts.append(np.array([self._mount_peak_residual(aligned)]))
        return np.concatenate(parts) if parts else np.zeros(0)

    def _mount_peak_residual(self, aligned: Any) -> float:
        from dctval.validate.spectra import spectral_features

        w = aligned.measured.get("engine_speed", 0.0)
        fm = spectral_features(aligned.measured["jerk_x"], aligned.rate, w)
        fs = spectral_features(aligned.simulated["jerk_x"], aligned.rate,
                               aligned.simulated.get("engine_speed", w))
        df = fs["mount_peak_frequency"] - fm["mount_peak_frequency"]
        return MOUNT_PEAK_WEIGHT * df / MOUNT_PEAK_SCALE if math.isfinite(df) else 0.0

    def prepare(self) -> list[int]:
        """Replay every case at factors 1 to fix the scales; the residual count per case."""
        sizes = []
        for case in self.cases:
            aligned = self.simulate_case(case, self.base)
            sizes.append(self.case_residuals(case, aligned).size)
        self.sizes = sizes
        return sizes

    def residuals(self, factors: np.ndarray) -> np.ndarray:
        """All cases' residuals at ``factors``; a failed simulation gives
        :data:`FAILED_RESIDUAL` everywhere (the optimiser backs off)."""
        params = self.params_at(np.asarray(factors, float))
        parts = []
        for case, size in zip(self.cases, self.sizes):
            try:
                r = self.case_residuals(case, self.simulate_case(case, params))
            except (DctvalError, ValueError, FloatingPointError):
                r = np.full(size, FAILED_RESIDUAL)
            if r.size != size:
                r = np.full(size, FAILED_RESIDUAL)
            parts.append(np.where(np.isfinite(r), r, FAILED_RESIDUAL))
        return np.concatenate(parts)

    def segments(self) -> list[tuple[str, int]]:
        """``(case label/quantity, length)`` of each stretch of the residual vector (the
        time-series stretches; a spectral residual is its own stretch of 1)."""
        out = []
        for case, size in zip(self.cases, self.sizes):
            qs = [q for q in self.weights if q in case.scales]
            n_spec = 1 if self.spectral and "jerk_x" in case.scales else 0
            n = (size - n_spec) // max(len(qs), 1)
            out += [(f"{case.label}/{q}", n) for q in qs]
            if n_spec:
                out.append((f"{case.label}/mount_peak_frequency", 1))
        return out
