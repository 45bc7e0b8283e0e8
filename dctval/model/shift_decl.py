"""Declaration of the shift: TCU strategy and synchronisers (:mod:`~dctval.model.declare`),
with its parameter table ``[shift]`` (:class:`ShiftParams`, its ranges and checks).

Kept apart from :mod:`dctval.model.shift` because that module's kernels index the generated
layout (``D_GEAR``, ``P_SH_*`` …): the layout imports this declaration, the kernels import the
layout (no import cycle).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from dctval.core.errors import InputError
from dctval.model.declare import (
    Array,
    Energy,
    Output,
    Param,
    ParamTable,
    Range,
    State,
    StickSlip,
    Subsystem,
)


def _derive(ctx) -> dict:
    sh, replay = ctx.params.shift, ctx.replay
    out = {"AR_SCHED": np.vstack([sh.schedule_pedal, *sh.upshift_speed, *sh.downshift_speed]),
           "P_RP_GEAR": 0.0, "AR_GEAR": np.array([[0.0], [1.0]])}
    if replay is not None and replay.gear is not None:
        out["P_RP_GEAR"] = 1.0
        out["AR_GEAR"] = np.vstack([replay.t, replay.gear])
    return out


def _signals(v) -> list:
    return [
        ("clutch2_torque", v.aux("A_TC2CMD"), "N·m"),
        ("gear", v.y("D_GEAR"), "1"),
        ("shift_phase", v.y("D_PHASE"), "1"),
        ("target_gear", v.y("D_TARGET"), "1"),
        ("shaft1_gear", v.y("D_SEL1"), "1"),
        ("shaft2_gear", v.y("D_SEL2"), "1"),
        ("synchroniser_torque_1", v.aux("A_SYNC1"), "N·m"),
        ("synchroniser_torque_2", v.aux("A_SYNC1", 1), "N·m"),
        # the TCU's vehicle speed (output speed, 50 ms low-pass) the schedule compares
        ("shift_vehicle_speed", v.aux("A_VREF"), "m/s"),
    ]


def _d(name: str, unit: str, description: str, initial: float = 0.0) -> State:
    return State(name, unit, description, discrete=True, initial=initial)


@dataclass(frozen=True)
class ShiftParams:
    """The TCU's shift strategy (:mod:`dctval.model.shift`): schedule, phases, synchronisers.

    Attributes
    ----------
    max_gear
        Highest gear the schedule uses (1: a first-gear-only launch, the paper's runs; 2 or 3).
    schedule_pedal
        Pedal positions [1] of the schedule's columns (increasing).
    upshift_speed
        Rows 1→2, 2→3: vehicle speed [m/s] above which the TCU upshifts, over pedal.
    downshift_speed
        Rows 2→1, 3→2: vehicle speed [m/s] below which it downshifts (kickdown at high pedal).
    torque_phase_time
        Duration of the torque phase [s]: the off-going clutch's capacity ramps down while the
        on-coming's ramps up.
    inertia_phase_time
        Target duration of the inertia phase [s]: the on-coming clutch slips the engine to the
        new gear's speed.
    clamp_time
        Ramp of the on-coming clutch to full clamp (and of the engine torque back) [s].
    torque_reserve
        Off-going clutch capacity over the engine torque during the torque phase [1] (> 1:
        the off-going clutch stays locked until it hands over: no flare).
    torque_cut
        Engine torque intervention during an upshift's inertia phase: fraction of the demand
        taken away [1].
    speed_gain
        Gain of the clutch torque on the engine-speed error in the inertia phase [N·m·s/rad].
    min_interval
        Least time between the end of one shift and the start of the next [s].
    synchro_torque
        Friction torque of a synchroniser cone pre-selecting a gear on the idle shaft [N·m].
    synchro_tolerance
        Slip speed under which the synchroniser's dog engages [rad/s].
    """

    max_gear: int
    schedule_pedal: tuple[float, ...]
    upshift_speed: tuple[tuple[float, ...], ...]
    downshift_speed: tuple[tuple[float, ...], ...]
    torque_phase_time: float
    inertia_phase_time: float
    clamp_time: float
    torque_reserve: float
    torque_cut: float
    speed_gain: float
    min_interval: float
    synchro_torque: float
    synchro_tolerance: float

    _signed: ClassVar[tuple[str, ...]] = ()

    def validate(self, prefix: str, path: str | None) -> None:
        """Cross-field checks of the table read from TOML (each key's range is checked first)."""
        n = len(self.schedule_pedal)
        if not 1 <= self.max_gear <= 3:
            raise InputError(path, f"max_gear must be 1, 2 or 3, got {self.max_gear}",
                             f"key {prefix}max_gear")
        if n < 1 or any(b <= a for a, b in zip(self.schedule_pedal, self.schedule_pedal[1:])):
            raise InputError(path, "schedule_pedal must increase", f"key {prefix}schedule_pedal")
        for key in ("upshift_speed", "downshift_speed"):
            rows = getattr(self, key)
            if len(rows) != 2 or any(len(r) != n for r in rows):
                raise InputError(path, f"{key} needs 2 rows (gears 1/2 and 2/3) of "
                                 f"{n} speeds, one per schedule_pedal", f"key {prefix}{key}")
        for k in range(2):
            if any(d >= u for d, u in zip(self.downshift_speed[k], self.upshift_speed[k])):
                raise InputError(path, "each downshift speed must lie below the upshift "
                                 "speed of the same gear pair (hysteresis)",
                                 f"key {prefix}downshift_speed")


#: The physical range of every key of ``[shift]`` (:mod:`dctval.model.param_ranges`).
RANGES: dict[str, Range | tuple[Range, ...]] = {
    "shift.max_gear": Range(1, 3, "1", "the model has gears 1 to 3"),
    "shift.schedule_pedal": Range(0.0, 1.0, "1", "pedal positions"),
    "shift.upshift_speed": Range(0.0, 80.0, "m/s", "vehicle speeds up to 288 km/h"),
    "shift.downshift_speed": Range(0.0, 80.0, "m/s", "vehicle speeds up to 288 km/h"),
    "shift.torque_phase_time": Range(0.01, 5.0, "s", "DCT torque phases take 0.1–0.3 s; 0 "
                                     "divides by zero"),
    "shift.inertia_phase_time": Range(0.01, 5.0, "s", "0.2–0.6 s; 0 divides by zero"),
    "shift.clamp_time": Range(0.01, 5.0, "s", "ramp to full clamp; 0 divides by zero"),
    "shift.torque_reserve": Range(1.0, 5.0, "1", "< 1 lets the off-going clutch slip (flare)"),
    "shift.torque_cut": Range(0.0, 1.0, "1", "a fraction of the demand"),
    "shift.speed_gain": Range(0.0, 100.0, "N·m·s/rad", "engine-speed control of the inertia "
                              "phase; far above it the loop rings at the step"),
    "shift.min_interval": Range(0.0, 60.0, "s", "least time between shifts"),
    "shift.synchro_torque": Range(0.1, 1000.0, "N·m", "synchroniser cone torque; 0 never "
                                  "pre-selects"),
    "shift.synchro_tolerance": Range(1e-3, 100.0, "rad/s", "dog engagement slip; 0 never "
                                     "engages"),
}


#: The shift's declaration: discrete states of the TCU's state machine and the synchronisers.
SUBSYSTEM = Subsystem(
    "shift", "TCU shift strategy (schedule, pre-selection, torque and inertia phases) and the "
             "synchronisers (issue 13)",
    states=(
        _d("D_GEAR", "1", "engaged gear (its clutch carries the torque)", 1.0),
        _d("D_TARGET", "1", "target gear of the shift under way (0: none)"),
        _d("D_PHASE", "1", "shift phase (dctval.model.shift PH_*)"),
        _d("D_TPHASE", "s", "start of the current phase"),
        _d("D_SEL1", "1", "gear selected on input shaft 1 (odd gears; 0: synchronising)", 1.0),
        _d("D_SEL2", "1", "gear selected on input shaft 2 (even gears; 0: synchronising)",
           2.0),
        _d("D_SYNC1", "1", "gear the synchroniser of shaft 1 is bringing in (0: none)"),
        _d("D_SYNC2", "1", "the same on shaft 2"),
        _d("D_OFF1", "m", "mesh deflection offset of the gear engaged on shaft 1"),
        _d("D_OFF2", "m", "the same on shaft 2"),
        _d("D_WSTART", "rad/s", "engine speed at the start of the inertia phase"),
        _d("D_TON", "N·m", "on-coming clutch torque at the end of its slipping phase"),
        _d("D_TEND", "s", "end of the last shift (−1e9 before)", -1e9),
        _d("D_NSHIFT", "1", "number of shifts completed"),
        _d("D_AENG", "rad/s²", "the TCU's engine-speed gradient estimate (20 ms low-pass)"),
        _d("D_WPREV", "rad/s", "engine speed at the previous step"),
        _d("D_TPREV", "s", "time of the previous step"),
        _d("D_VREF", "m/s", "the TCU's vehicle speed: output speed, 50 ms low-pass"),
    ),
    params=(
        Param("P_SH_MAX", "1", "shift.max_gear"),
        Param("P_SH_TTP", "s", "shift.torque_phase_time"),
        Param("P_SH_TIP", "s", "shift.inertia_phase_time"),
        Param("P_SH_TCL", "s", "shift.clamp_time"),
        Param("P_SH_RES", "1", "shift.torque_reserve"),
        Param("P_SH_CUT", "1", "shift.torque_cut"),
        Param("P_SH_KP", "N·m·s/rad", "shift.speed_gain"),
        Param("P_SH_MINT", "s", "shift.min_interval"),
        Param("P_SH_SYNC", "N·m", "shift.synchro_torque"),
        Param("P_SH_STOL", "rad/s", "shift.synchro_tolerance"),
        Param("P_RP_GEAR", "1", None, "1: the gear is replayed"),
    ),
    outputs=(
        Output("A_TC2CMD", "N·m", "clutch-2 torque command"),
        Output("A_SYNC1", "N·m", "synchroniser torque on input shafts 1/2", size=2),
        Output("A_VREF", "m/s", "vehicle speed the shift schedule uses"),
    ),
    energy=(Energy("E_SYNC", "synchroniser", "dissipated",
                   "synchroniser friction and dog engagement"),),
    arrays=(Array("AR_SCHED", "schedule: pedal [1], upshift 1→2, 2→3, downshift 2→1, 3→2 "
                              "[m/s]"),
            Array("AR_GEAR", "replayed gear: times [s], gears [1] (one row of (0, 1) when "
                             "not replayed)")),
    elements=tuple(
        StickSlip(f"S{j}", f"G{j}", f"O{j}", f"A_SYNC1[{j - 1}]", "P_SH_SYNC", "E_SYNC",
                  f"P_I_G{j}", None, in_step=False, kind="dog", coupled=f"C{j}",
                  coupled_inertia=f"P_I_C{j}", tolerance="P_SH_STOL", selected=f"D_SEL{j}",
                  syncing=f"D_SYNC{j}", offset=f"D_OFF{j}") for j in (1, 2)),
    derive=_derive, signals=_signals,
    tables=(ParamTable("shift", ShiftParams, RANGES),))
