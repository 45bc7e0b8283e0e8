"""Typed launch KPIs: :class:`LaunchKPIs`, the one definition of every KPI's key, unit and label.

Each field carries its SI unit and a label for tables and reports in
``dataclasses.field(metadata=...)``; the unit it is shown in comes from the one display-unit
table (:mod:`dctval.core.display_units`). :func:`kpi_unit`, :func:`kpi_label` and
:func:`kpi_display` read them, so the CLI, the HTML report and the study table do not repeat
them. The object still reads like the dict it replaces (``kpis["starting_time"]``,
``kpis.get``, ``kpis.items()``), and :meth:`LaunchKPIs.to_dict` gives the JSON form.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, fields
from typing import Any

from dctval.core.display_units import display_unit

NAN = float("nan")


def _kpi(unit: str, label: str, default: Any = NAN) -> Any:
    meta = {"unit": unit, "label": label}
    return field(default=default, metadata=meta)


def _text(label: str, default: Any = "") -> Any:
    return field(default=default, metadata={"unit": "text", "label": label})


@dataclass(eq=False)
class LaunchKPIs(Mapping):
    """Every KPI of one launch, SI units (each field's unit is in its metadata).

    Attributes
    ----------
    index
        Number of the launch in the recording, from 0.
    start, end
        Onset and lock-up (or cut-off) time [s], in the recording's time base.
    lockup
        Whether lock-up was found.
    onset
        What marked the start (``accelerator_pedal``, ``clutch1_torque``, ``vehicle_speed``).
    lockup_evidence
        What the lock-up was found from: ``clutch_speed`` (mapped slave speed),
        ``derived_slave_speed`` (from input/output-shaft or wheel speed and given ratios),
        ``speed_ratio`` (engine / driven-wheel speed settled), ``slip_flag`` (the TCU's flag),
        or ``none``.
    lockup_detail
        One line on how (signals, ratios and their source, tolerance).
    starting_time
        Onset → lock-up [s]; ``nan`` without lock-up.
    time_to_10kmh, time_to_20kmh
        Onset → vehicle speed 10 / 20 km/h [s].
    slip_work
        ∫ |T_c·Δω| dt from start to lock-up [J].
    max_slip_power
        Peak slip power [W].
    max_slip_speed
        Peak |master − slave| [rad/s].
    slip_source
        Where the slave speed of the slip came from (``clutch_speed``, ``derived_slave_speed``,
        ``speed_ratio``, or ``none``).
    max_jerk_x, max_jerk_z
        Peak |jerk| from start to lock-up [m/s³], over ``jerk_band_x`` / ``jerk_band_z``.
    rms_jerk_x, rms_jerk_z
        RMS jerk from start to lock-up [m/s³].
    max_jerk_x_end, max_jerk_z_end
        Peak |jerk| in ``jerk_end_window`` after lock-up [m/s³] (the paper's "maximum jerk upon
        completion of starting").
    jerk_band_x, jerk_band_z
        Upper band limit of the jerk [Hz] (0 → this): the low-pass applied before
        differentiating, chosen from the signal's rate and resolution.
    speed_at_lockup
        Vehicle speed at ``end`` [m/s].
    response_delay
        Onset → acceleration rise [s].
    initial_kick
        First acceleration peak above the launch mean [m/s²].
    engine_flare
        Peak engine speed above the speed at lock-up [rad/s].
    shuffle_amplitude, shuffle_frequency
        Envelope peak of the 2–8 Hz ringing in a_x after lock-up [m/s²] and its damped natural
        frequency [Hz]; ``nan`` without a genuine spectral peak.
    awx_rms, awz_rms
        ISO 2631-1 Wd (x) / Wk (z) weighted RMS [m/s²].
    mtvv_x, mtvv_z
        Maximum transient vibration value (τ = 1 s) [m/s²].
    vdv_x, vdv_z
        Vibration dose value [m/s^1.75].
    crest_factor_x, crest_factor_z
        Peak / RMS of the weighted acceleration [1].
    jerk_source
        ``accelerometer``, ``vehicle_speed`` or ``none``.
    clutch_torque_source
        ``tcu``, ``estimated`` (engine torque − engine inertia × dω/dt) or ``none``.
    warnings
        What could not be computed and why, one entry each.
    """

    index: int = field(default=0, metadata={"unit": "1", "label": "launch number"})
    start: float = _kpi("s", "onset")
    end: float = _kpi("s", "lock-up or cut-off")
    lockup: bool = field(default=False, metadata={"unit": "bool", "label": "lock-up found"})
    onset: str = _text("onset marked by", "accelerator_pedal")
    lockup_evidence: str = _text("lock-up found from", "none")
    lockup_detail: str = _text("how lock-up was found")
    starting_time: float = _kpi("s", "starting time (onset → lock-up)")
    time_to_10kmh: float = _kpi("s", "time to 10 km/h")
    time_to_20kmh: float = _kpi("s", "time to 20 km/h")
    slip_work: float = _kpi("J", "clutch slip work")
    max_slip_power: float = _kpi("W", "peak slip power")
    max_slip_speed: float = _kpi("rad/s", "peak slip speed")
    slip_source: str = _text("slave speed of the slip from", "none")
    max_jerk_x: float = _kpi("m/s³", "peak longitudinal jerk")
    max_jerk_z: float = _kpi("m/s³", "peak vertical jerk")
    rms_jerk_x: float = _kpi("m/s³", "RMS longitudinal jerk")
    rms_jerk_z: float = _kpi("m/s³", "RMS vertical jerk")
    max_jerk_x_end: float = _kpi("m/s³", "peak longitudinal jerk after lock-up")
    max_jerk_z_end: float = _kpi("m/s³", "peak vertical jerk after lock-up")
    jerk_band_x: float = _kpi("Hz", "band of the longitudinal jerk (0 → f)")
    jerk_band_z: float = _kpi("Hz", "band of the vertical jerk (0 → f)")
    speed_at_lockup: float = _kpi("m/s", "vehicle speed at lock-up")
    response_delay: float = _kpi("s", "response delay (pedal → acceleration)")
    initial_kick: float = _kpi("m/s²", "initial kick")
    engine_flare: float = _kpi("rad/s", "engine flare")
    shuffle_amplitude: float = _kpi("m/s²", "shuffle amplitude")
    shuffle_frequency: float = _kpi("Hz", "shuffle frequency")
    awx_rms: float = _kpi("m/s²", "ISO 2631 weighted RMS a_x (Wd)")
    awz_rms: float = _kpi("m/s²", "ISO 2631 weighted RMS a_z (Wk)")
    mtvv_x: float = _kpi("m/s²", "ISO 2631 MTVV x")
    mtvv_z: float = _kpi("m/s²", "ISO 2631 MTVV z")
    vdv_x: float = _kpi("m/s^1.75", "ISO 2631 VDV x")
    vdv_z: float = _kpi("m/s^1.75", "ISO 2631 VDV z")
    crest_factor_x: float = _kpi("1", "crest factor x")
    crest_factor_z: float = _kpi("1", "crest factor z")
    jerk_source: str = _text("jerk from", "none")
    clutch_torque_source: str = _text("clutch torque from", "none")
    warnings: list[str] = field(default_factory=list,
                                metadata={"unit": "text", "label": "warnings"})

    # -- dict-like access ------------------------------------------------------------------
    def __getitem__(self, key: str) -> Any:
        if key not in _NAMES:
            raise KeyError(key)
        return getattr(self, key)

    def __setitem__(self, key: str, value: Any) -> None:
        if key not in _NAMES:
            raise KeyError(f"{key!r} is no launch KPI")
        setattr(self, key, value)

    def __iter__(self) -> Iterator[str]:
        return iter(_NAMES)

    def __len__(self) -> int:
        return len(_NAMES)

    def update(self, **values: Any) -> None:
        """Set several KPIs at once (keys must be fields)."""
        for key, value in values.items():
            self[key] = value

    def to_dict(self) -> dict[str, Any]:
        """JSON form: every field (``nan`` → ``None``), plus ``jerk_band`` [Hz] of each jerk
        KPI (``{"max_jerk_x": 6.5, …}``)."""
        out: dict[str, Any] = {}
        for key in _NAMES:
            value = getattr(self, key)
            if isinstance(value, float) and not math.isfinite(value):
                value = None
            elif isinstance(value, list):
                value = list(value)
            out[key] = value
        bands = {}
        for key in JERK_KPIS:
            band = self.jerk_band_x if key.endswith(("_x", "_x_end")) else self.jerk_band_z
            bands[key] = band if math.isfinite(band) else None
        out["jerk_band"] = bands
        return out


_FIELDS = {f.name: f for f in fields(LaunchKPIs)}
_NAMES: tuple[str, ...] = tuple(_FIELDS)

#: The jerk KPIs (each has a band, :attr:`LaunchKPIs.jerk_band_x` / ``jerk_band_z``).
JERK_KPIS = ("max_jerk_x", "rms_jerk_x", "max_jerk_x_end",
             "max_jerk_z", "rms_jerk_z", "max_jerk_z_end")

#: Every KPI key, in field order.
KPI_KEYS: tuple[str, ...] = _NAMES


def kpi_unit(key: str) -> str:
    """SI unit of a KPI (``"text"`` / ``"bool"`` for the non-numeric ones)."""
    return _FIELDS[key].metadata["unit"]


def kpi_label(key: str) -> str:
    """Label of a KPI for tables and reports."""
    return _FIELDS[key].metadata["label"]


def kpi_display(key: str) -> tuple[str, float]:
    """Unit a KPI is shown in and the factor SI → that unit (``("kJ", 1e-3)``), from the
    one display-unit table :mod:`dctval.core.display_units`."""
    return display_unit(kpi_unit(key))
