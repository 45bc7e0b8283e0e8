"""Declaration of the shift: TCU strategy and synchronisers (:mod:`~dctval.model.declare`).

Kept apart from :mod:`dctval.model.shift` because that module's kernels index the generated
layout (``D_GEAR``, ``P_SH_*`` …): the layout imports this declaration, the kernels import the
layout (no import cycle).
"""

from __future__ import annotations

import numpy as np

from dctval.model.declare import Array, Energy, Output, Param, State, StickSlip, Subsystem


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
    derive=_derive, signals=_signals)
