"""The TCU's shift strategy: schedule, pre-selection, torque and inertia phases (issue 13).

A dual-clutch transmission hands the torque from one clutch to the other. Odd gears (1, 3) sit
on input shaft 1 behind clutch 1, even gears (2) on input shaft 2 behind clutch 2
(:mod:`dctval.model.assembly`); each shaft engages one gear at a time through its
synchroniser. The strategy, evaluated between integrator steps (:func:`shift_update`, so the
right-hand side is smooth inside a step) and applied inside it (:func:`shift_controls`):

* **schedule** — over the pedal, the vehicle speed (the TCU's: ring-gear speed × tyre radius,
  low-passed over :data:`OUTPUT_SPEED_TIME`) above which the TCU upshifts (1→2, 2→3) and
  below which it downshifts (2→1, 3→2; high pedal = kickdown), with hysteresis between them
  and ``min_interval`` between shifts; the first shift waits until the launch has clamped
  clutch 1. In replay the gear of a log (its value ``torque_phase_time + inertia_phase_time``
  ahead, the strategy's nominal shift duration) replaces the schedule.
* **pre-selection** — the idle shaft keeps the next gear engaged (the gear above, or below in
  the top gear). Changing it opens that shaft's gear (no mesh), and the synchroniser's cone
  friction ``synchro_torque`` (a tanh of the slip over 2 × ``synchro_tolerance``) brings the
  shaft to the new gear's speed; below ``synchro_tolerance`` the dog engages (the residual
  speed is set to the exact ratio, its kinetic energy booked as synchroniser work): the two
  synchronisers are ``"dog"`` stick–slip elements (:mod:`dctval.model.shift_decl`) that the
  integrator's lock loop engages (:func:`dctval.model.integrate.engage_dog`).
* **upshift**: *torque phase* (``torque_phase_time``): the off-going clutch's capacity drops to
  ``torque_reserve`` × the engine torque and ramps to 0 while the on-coming's ramps from 0 to the
  engine torque — the on-coming clutch takes the engine torque less the torque that accelerates
  the engine side (the TCU's 20 ms low-passed engine-speed gradient × its inertia), which is
  what passes through the off-going clutch, so the two never fight (no tie-up) and the
  off-going clutch stays locked until it has handed over (no flare); *inertia phase*: the
  engine torque is cut by ``torque_cut`` and the on-coming clutch slips the engine down to its
  new speed along a ramp of ``inertia_phase_time`` (clutch torque = engine torque + inertia ×
  the ramp's deceleration + ``speed_gain`` × the speed error); it ends when the on-coming
  clutch locks; *clamping*: the on-coming clutch ramps to full clamp and the engine torque
  back to the demand over ``clamp_time``.
* **kickdown (power-on downshift)**: *inertia phase* first: the off-going clutch slips, its
  capacity held below the engine torque so the engine flares up along the ramp to the lower
  gear's speed; then the *torque phase* hands over to the on-coming clutch; then clamping.

Events: each shift's gears, the start of its torque phase and the end of its inertia phase
are recorded in ``ms`` (:data:`~dctval.model.layout.MS_EV`), :func:`shift_events` reads them.
Reference for the phases: Goetz, Levesley & Crolla, "Dynamics and control of gearshifts on
twin-clutch transmissions", Proc. IMechE D 219 (2005) 951–963.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from dctval.model.layout import (
    A_PEDAL,
    A_TC1CMD,
    A_TC2CMD,
    AR_GEAR,
    AR_MESH,
    AR_SCHED,
    D_AENG,
    D_GEAR,
    D_NSHIFT,
    D_PHASE,
    D_SEL1,
    D_SEL2,
    D_SYNC1,
    D_SYNC2,
    D_TARGET,
    D_TEND,
    D_TON,
    D_TPHASE,
    D_TPREV,
    D_VREF,
    D_WPREV,
    D_WSTART,
    DF,
    F2,
    G1,
    G2,
    LAYOUT,
    M_LOCK_C1,
    M_LOCK_C2,
    MAX_SHIFTS,
    MESH_ROW_OF_GEAR,
    MESH_RP,
    MESH_RW,
    MS_EV,
    MS_NEV,
    MS_TLOCK,
    O1,
    O2,
    OM,
    P_CL_FMAX,
    P_CL_MUK,
    P_CL_REFF,
    P_CL_Z,
    P_I_F1,
    P_I_F2,
    P_R,
    P_REPLAY,
    P_RP_GEAR,
    P_RP_TE,
    P_SH_CUT,
    P_SH_KP,
    P_SH_MAX,
    P_SH_MINT,
    P_SH_RES,
    P_SH_STOL,
    P_SH_SYNC,
    P_SH_TCL,
    P_SH_TIP,
    P_SH_TTP,
    P_TCLAMP,
)
from dctval.model.shift_decl import SUBSYSTEM as SHIFT

# shift phases (y[D_PHASE])
PH_NONE = 0
PH_UP_TORQUE = 1
PH_UP_INERTIA = 2
PH_UP_CLAMP = 3
PH_DOWN_INERTIA = 4
PH_DOWN_TORQUE = 5
PH_DOWN_CLAMP = 6
#: Time constant of the TCU's engine-speed gradient estimate [s].
ENGINE_GRADIENT_TIME = 0.02
#: Time constant of the TCU's output-speed filter [s]: the differential rings by ±10 % on the
#: half shafts (~10–15 Hz) in a launch, and a shift must not start on a peak of that ringing.
OUTPUT_SPEED_TIME = 0.05
PHASE_NAMES = ("none", "upshift torque phase", "upshift inertia phase", "upshift clamping",
               "downshift inertia phase", "downshift torque phase", "downshift clamping")


@njit(cache=True)
def _clip01(x: float) -> float:
    return min(max(x, 0.0), 1.0)


@njit(cache=True)
def shaft_of_gear(gear: int) -> int:
    """Input shaft (1: odd gears, clutch 1; 2: even gears, clutch 2) of ``gear``."""
    return 1 if gear % 2 == 1 else 2


@njit(cache=True)
def gear_ratio(gear: int, mesh: np.ndarray) -> float:
    """Speed ratio input shaft / output shaft of ``gear`` [1] (wheel over pinion radius)."""
    row = MESH_ROW_OF_GEAR[gear]
    return mesh[row, MESH_RW] / mesh[row, MESH_RP]


@njit(cache=True)
def sync_speed(gear: int, y: np.ndarray, mesh: np.ndarray) -> float:
    """Engine (clutch master) speed at which ``gear``'s clutch stops slipping [rad/s].

    From the output shaft (i_gear ω_output), not the clutch disc: the disc and its input shaft
    ring at ~235 Hz on the shaft's torsional stiffness, the output shaft does not.
    """
    io = O1 if gear % 2 == 1 else O2
    return gear_ratio(gear, mesh) * y[OM + io]


@njit(cache=True)
def max_clutch_torque(p: np.ndarray) -> float:
    """Full-clamp clutch torque μ_k F_max R_eff z [N·m]."""
    return p[P_CL_FMAX] * p[P_CL_MUK] * p[P_CL_REFF] * p[P_CL_Z]


@njit(cache=True)
def synchro_torque(shaft: int, y: np.ndarray, p: np.ndarray, mesh: np.ndarray) -> float:
    """Synchroniser friction torque on input shaft ``shaft`` [N·m] (positive: slows it).

    Non-zero only while the shaft is in neutral bringing a gear in: T = T_syn tanh(s / (2 s₀))
    with s = ω_input − i_gear ω_output [rad/s] and s₀ = ``synchro_tolerance``.
    """
    sel = y[D_SEL1] if shaft == 1 else y[D_SEL2]
    sync = int(y[D_SYNC1] if shaft == 1 else y[D_SYNC2])
    if sel > 0.5 or sync < 1:
        return 0.0
    ig, io = (G1, O1) if shaft == 1 else (G2, O2)
    slip = y[OM + ig] - gear_ratio(sync, mesh) * y[OM + io]
    return p[P_SH_SYNC] * math.tanh(slip / (2.0 * p[P_SH_STOL]))


@njit(cache=True)
def shift_controls(t: float, y: np.ndarray, t_em: float, tc1_launch: float, p: np.ndarray,
                   mesh: np.ndarray) -> tuple[float, float, float]:
    """Clutch torque commands and engine torque during the shift phases (numba kernel).

    Parameters
    ----------
    t
        Time [s].
    y
        State (the discrete shift states ``D_*`` and the speeds).
    t_em
        The driver's mean engine torque demand [N·m] (launch strategy / replay).
    tc1_launch
        Clutch-1 torque command of the launch strategy [N·m] (used while the launch is in 1st
        gear before any shift).

    Returns
    -------
    tc1_cmd, tc2_cmd, t_em
        Torque capacity commands of clutches 1 and 2 [N·m] and the engine torque after the
        shift's intervention [N·m].
    """
    tmax = max_clutch_torque(p)
    gear = int(y[D_GEAR])
    phase = int(y[D_PHASE])
    if gear == 1 and y[D_NSHIFT] < 0.5 and phase == PH_NONE:
        return tc1_launch, 0.0, t_em
    if phase == PH_NONE:
        if gear % 2 == 1:
            return tmax, 0.0, t_em
        return 0.0, tmax, t_em
    target = int(y[D_TARGET])
    on_is_1 = target % 2 == 1
    w_e = y[OM + F2]
    w_sync = sync_speed(target, y, mesh)
    i_eng = p[P_I_F1] + p[P_I_F2]
    t_ref = max(t_em, 10.0)
    # torque to hand over: the engine torque less what accelerates the engine side itself
    t_hand = max(t_em - i_eng * y[D_AENG], 10.0)
    elapsed = t - y[D_TPHASE]
    cut_ok = not (p[P_REPLAY] > 0.5 and p[P_RP_TE] > 0.5)   # a replayed torque holds its cut
    t_on = 0.0
    t_off = 0.0
    if phase == PH_UP_TORQUE:
        s = _clip01(elapsed / p[P_SH_TTP])
        t_off = p[P_SH_RES] * t_ref * (1.0 - s)
        t_on = s * t_hand
    elif phase == PH_UP_INERTIA:
        s = _clip01(elapsed / p[P_SH_TIP])
        w0 = y[D_WSTART]
        w_ref = w0 + (w_sync - w0) * s
        if cut_ok:
            t_em = t_em * (1.0 - p[P_SH_CUT])
        decel = (w0 - w_sync) / p[P_SH_TIP] if s < 1.0 else 0.0
        t_on = min(max(t_em + i_eng * decel + p[P_SH_KP] * (w_e - w_ref), 0.0), tmax)
    elif phase == PH_UP_CLAMP or phase == PH_DOWN_CLAMP:
        s = _clip01(elapsed / p[P_SH_TCL])
        t_on = y[D_TON] + (tmax - y[D_TON]) * s
        if phase == PH_UP_CLAMP and cut_ok:
            t_em = t_em * (1.0 - p[P_SH_CUT] * (1.0 - s))
    elif phase == PH_DOWN_INERTIA:
        s = _clip01(elapsed / p[P_SH_TIP])
        w0 = y[D_WSTART]
        w_ref = w0 + (w_sync - w0) * s
        accel = (w_sync - w0) / p[P_SH_TIP] if s < 1.0 else 0.0
        t_off = min(max(t_em - i_eng * accel - p[P_SH_KP] * (w_ref - w_e), 0.0), tmax)
    elif phase == PH_DOWN_TORQUE:
        s = _clip01(elapsed / p[P_SH_TTP])
        t_off = y[D_TON] * (1.0 - s)
        t_on = s * p[P_SH_RES] * t_ref
    if on_is_1:
        return t_on, t_off, t_em
    return t_off, t_on, t_em


@njit(cache=True)
def _schedule_speed(row: int, pedal: float, sched: np.ndarray) -> float:
    return np.interp(pedal, sched[0], sched[row])


@njit(cache=True)
def desired_gear(t: float, gear: int, v: float, pedal: float, p: np.ndarray,
                 ar: tuple) -> int:
    """Gear the schedule (or the replayed gear) asks for at vehicle speed ``v`` [m/s]."""
    max_gear = int(p[P_SH_MAX])
    if p[P_RP_GEAR] > 0.5:
        tab = ar[AR_GEAR]
        look = t + p[P_SH_TTP] + p[P_SH_TIP]
        k = np.searchsorted(tab[0], look, side="right") - 1
        k = min(max(k, 0), tab.shape[1] - 1)
        return min(max(int(round(tab[1, k])), 1), max_gear)
    sched = ar[AR_SCHED]
    if gear < max_gear and v > _schedule_speed(gear, pedal, sched):
        return gear + 1
    if gear > 1 and v < _schedule_speed(2 + gear - 1, pedal, sched):
        return gear - 1
    return gear


@njit(cache=True)
def _select(shaft: int, gear: int, y: np.ndarray) -> None:
    """Open the shaft's gear and let its synchroniser bring ``gear`` in (if not already)."""
    sel_i = D_SEL1 if shaft == 1 else D_SEL2
    sync_i = D_SYNC1 if shaft == 1 else D_SYNC2
    if int(y[sel_i]) == gear or int(y[sync_i]) == gear:
        return
    y[sel_i] = 0.0
    y[sync_i] = gear


@njit(cache=True)
def shift_update(t: float, y: np.ndarray, mode: np.ndarray, ms: np.ndarray, p: np.ndarray,
                 ar: tuple, aux: np.ndarray) -> None:
    """Advance the shift strategy's state machine between steps (numba kernel).

    ``aux`` holds the auxiliary signals of the latest right-hand side evaluation (pedal,
    clutch commands). Changes the discrete states ``y[D_*]`` and records events in ``ms``.
    The synchronisers' dogs engage just before, in the integrator's stick–slip loop
    (:func:`dctval.model.integrate.engage_dog`: they are declared ``"dog"`` elements).
    """
    mesh = ar[AR_MESH]
    # the TCU's engine-speed gradient: a 20 ms low-pass of the difference quotient (below the
    # 100–170 Hz tooth-mesh ringing)
    dt = t - y[D_TPREV]
    if dt > 0.0 and y[D_TPREV] > 0.0:     # (no previous step at the first)
        rate = (y[OM + F2] - y[D_WPREV]) / dt
        y[D_AENG] += (rate - y[D_AENG]) * min(dt / ENGINE_GRADIENT_TIME, 1.0)
        y[D_VREF] += (y[OM + DF] * p[P_R] - y[D_VREF]) * min(dt / OUTPUT_SPEED_TIME, 1.0)
    y[D_WPREV] = y[OM + F2]
    y[D_TPREV] = t
    phase = int(y[D_PHASE])
    gear = int(y[D_GEAR])
    elapsed = t - y[D_TPHASE]
    w_e = y[OM + F2]
    if phase == PH_NONE:
        if ms[MS_TLOCK] > 1e8 or t < ms[MS_TLOCK] + p[P_TCLAMP]:
            return
        want = desired_gear(t, gear, y[D_VREF], aux[A_PEDAL], p, ar)
        idle = 2 if gear % 2 == 1 else 1
        # a new shift waits min_interval after the last; the pre-selection does not
        if want != gear and t - y[D_TEND] >= p[P_SH_MINT]:
            target = gear + 1 if want > gear else gear - 1
            sel = int(y[D_SEL1] if idle == 1 else y[D_SEL2])
            if sel != target:
                _select(idle, target, y)
                return
            y[D_TARGET] = target
            y[D_TPHASE] = t
            y[D_WSTART] = w_e
            y[D_PHASE] = PH_UP_TORQUE if target > gear else PH_DOWN_INERTIA
            k = int(ms[MS_NEV])
            if k < MAX_SHIFTS:
                ms[MS_EV + 3 * k] = 10 * gear + target
                ms[MS_EV + 3 * k + 1] = t if target > gear else -1.0
                ms[MS_EV + 3 * k + 2] = -1.0
                ms[MS_NEV] = k + 1
            return
        # pre-selection: the idle shaft holds the next gear up (the one below in the top gear)
        nxt = gear + 1 if gear + 1 <= int(p[P_SH_MAX]) else gear - 1
        if nxt >= 1 and shaft_of_gear(nxt) == idle:
            _select(idle, nxt, y)
        return
    target = int(y[D_TARGET])
    k = int(ms[MS_NEV]) - 1
    on_lock = mode[M_LOCK_C1] == 1 if target % 2 == 1 else mode[M_LOCK_C2] == 1
    on_cmd = aux[A_TC1CMD] if target % 2 == 1 else aux[A_TC2CMD]
    off_cmd = aux[A_TC2CMD] if target % 2 == 1 else aux[A_TC1CMD]
    if phase == PH_UP_TORQUE:
        if elapsed >= p[P_SH_TTP]:
            y[D_PHASE] = PH_UP_INERTIA
            y[D_TPHASE] = t
            y[D_WSTART] = w_e
    elif phase == PH_UP_INERTIA:
        if on_lock or elapsed >= 3.0 * p[P_SH_TIP]:
            if 0 <= k < MAX_SHIFTS:
                ms[MS_EV + 3 * k + 2] = t
            y[D_GEAR] = target
            y[D_TON] = on_cmd
            y[D_PHASE] = PH_UP_CLAMP
            y[D_TPHASE] = t
    elif phase == PH_DOWN_INERTIA:
        if w_e >= sync_speed(target, y, mesh) or elapsed >= 3.0 * p[P_SH_TIP]:
            if 0 <= k < MAX_SHIFTS:
                ms[MS_EV + 3 * k + 1] = t
                ms[MS_EV + 3 * k + 2] = t
            y[D_TON] = off_cmd
            y[D_PHASE] = PH_DOWN_TORQUE
            y[D_TPHASE] = t
    elif phase == PH_DOWN_TORQUE:
        if elapsed >= p[P_SH_TTP]:
            y[D_GEAR] = target
            y[D_TON] = on_cmd
            y[D_PHASE] = PH_DOWN_CLAMP
            y[D_TPHASE] = t
    elif phase == PH_UP_CLAMP or phase == PH_DOWN_CLAMP:
        if elapsed >= p[P_SH_TCL]:
            y[D_PHASE] = PH_NONE
            y[D_TARGET] = 0.0
            y[D_TEND] = t
            y[D_NSHIFT] += 1.0


def shift_events(ms: np.ndarray) -> list[dict]:
    """The recorded shifts: ``[{"from": 1, "to": 2, "torque_phase_start": s,
    "inertia_phase_end": s}, …]`` (times [s]; ``None`` when the phase did not happen)."""
    events = []
    for k in range(min(int(ms[MS_NEV]), MAX_SHIFTS)):
        code = int(round(ms[MS_EV + 3 * k]))
        t_tp, t_ie = ms[MS_EV + 3 * k + 1], ms[MS_EV + 3 * k + 2]
        events.append({"from": code // 10, "to": code % 10,
                       "torque_phase_start": float(t_tp) if t_tp >= 0 else None,
                       "inertia_phase_end": float(t_ie) if t_ie >= 0 else None})
    return events


def initial_shift_states(y: np.ndarray) -> None:
    """1st gear engaged on shaft 1, 2nd pre-selected on shaft 2, no shift under way: the
    declared initial values of the shift's discrete states (:mod:`dctval.model.shift_decl`)."""
    for st in SHIFT.states:
        first = LAYOUT[st.name]
        y[first:first + st.size] = st.initial
