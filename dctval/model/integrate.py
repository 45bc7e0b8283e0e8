"""Time integration of the coupled model: compiled fixed-step RK4 with stick–slip events.

The classical 4th-order Runge–Kutta method runs entirely in numba (``cache=True``, so the
compiled code is reused across processes). The stiffest modes are the gear meshes (0.95–1.6 kHz
with k̄ ≈ 1.2e8 N/m, :mod:`dctval.model.modal`): at the default step of 125 µs their
|λ|·h ≤ 1.3, inside RK4's stability limit of 2.8. The paper's 1 µs step is 125× smaller than
accuracy needs — the convergence test (tests/model/test_convergence.py) holds the default step
within 1e-3 (measured 3e-4) of a 10× finer one on the clutch speeds. The mesh deflection
r₁θ₁ − r₂θ₂ is formed from angles of at most a few thousand radians, so float64 keeps it to
~1e-12 m, far below its ~1e-5 m size.

Stick–slip events (:mod:`dctval.model.clutch`) are handled between steps, with the mode flags
fixed inside a step so that the right-hand side is smooth within it. The clutches and the
brakes are one element type: the declared table :data:`~dctval.model.layout.ELEMENTS` (one row
per :class:`~dctval.model.declare.StickSlip`: its inertias, lock and direction flags, torque
and capacity outputs, energy integral), which every check below loops over:

* at the start of each step, a locked element whose required torque exceeds its static
  capacity unlocks (and the first stage is re-evaluated);
* when an ``in_step`` element's (a clutch's) slip speed changes sign inside a step, the step is
  redone up to the interpolated crossing, the element locks there if the torque needed to stay
  locked is within its static capacity, and the step is completed in the new mode (the
  residual relative speed is removed conserving momentum and its kinetic energy booked as
  slip work); the other elements (brakes, against ground) switch at step ends.

:func:`solve_ivp_run` integrates the same right-hand side with :func:`scipy.integrate.solve_ivp`
(RK45 by default) and terminal events for the same switches, for the benchmark.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from dctval.model.assembly import NWS, rhs, rhs_ws
from dctval.model.declare import (
    EL_CAPACITY,
    EL_COUPLED,
    EL_DIR,
    EL_ENERGY,
    EL_I_COUPLED,
    EL_I_MASTER,
    EL_I_SLAVE,
    EL_IN_STEP,
    EL_KIND,
    EL_LOCK,
    EL_MASTER,
    EL_OFFSET,
    EL_RECORD_LOCKUP,
    EL_SELECTED,
    EL_SLAVE,
    EL_SYNCING,
    EL_TOLERANCE,
    EL_TORQUE,
    KIND_DOG,
    KIND_FRICTION,
)
from dctval.model.layout import (
    A_BCAP,
    A_CAP1,
    A_TC1,
    A_TOTHER,
    AR_MESH,
    C1,
    ELEMENTS,
    F2,
    M_DIR_B,
    M_DIR_C1,
    M_LOCK_B,
    M_LOCK_C1,
    MESH_ROW_OF_GEAR,
    MESH_RP,
    MESH_RW,
    MS_FAIL,
    MS_TLOCK,
    N_ELEMENTS,
    NAUX,
    NY,
    OM,
    TH,
)
from dctval.model.shift import gear_ratio, shift_update


@njit(cache=True)
def _sign(x: float) -> int:
    if x > 0.0:
        return 1
    if x < 0.0:
        return -1
    return 0


@njit(cache=True)
def unlock_check(aux: np.ndarray, mode: np.ndarray) -> bool:
    """Unlock every locked stick–slip element whose needed torque exceeds its static capacity.

    Loops over the declared elements (:data:`~dctval.model.layout.ELEMENTS`: the clutches, then
    the brakes). Returns whether a mode changed (the caller re-evaluates the right-hand side).
    """
    changed = False
    for k in range(N_ELEMENTS):
        el = ELEMENTS[k]
        if el[EL_KIND] != KIND_FRICTION:
            continue
        torque = aux[el[EL_TORQUE]]
        if mode[el[EL_LOCK]] == 1 and abs(torque) > aux[el[EL_CAPACITY]]:
            mode[el[EL_LOCK]] = 0
            mode[el[EL_DIR]] = _sign(torque)
            changed = True
    return changed


@njit(cache=True)
def element_slip(k: int, y: np.ndarray) -> float:
    """Slip speed [rad/s] of stick–slip element ``k``: master − slave (ground: master)."""
    el = ELEMENTS[k]
    if el[EL_SLAVE] < 0:
        return y[OM + el[EL_MASTER]]
    return y[OM + el[EL_MASTER]] - y[OM + el[EL_SLAVE]]


@njit(cache=True)
def try_lock(k: int, t: float, y: np.ndarray, mode: np.ndarray, ms: np.ndarray,
             p: np.ndarray, ar: tuple, work: np.ndarray, aux: np.ndarray) -> bool:
    """Lock stick–slip element ``k`` if the torque to stay locked is within its capacity.

    On success the residual slip is removed conserving momentum (against ground: the inertia
    stops), its kinetic energy is booked in the element's energy integral and, for the launch
    clutch, the first lock-up time is recorded; otherwise the mode is left unlocked. Returns
    whether it locked.
    """
    el = ELEMENTS[k]
    mode[el[EL_LOCK]] = 1
    rhs(t, y, work, aux, mode, ms, p, ar)
    cap = aux[el[EL_CAPACITY]]
    tc = aux[el[EL_TORQUE]]
    if cap > 0.0 and abs(tc) <= cap:
        master = OM + el[EL_MASTER]
        i_m = p[el[EL_I_MASTER]]
        if el[EL_SLAVE] < 0:
            slip = y[master]
            y[el[EL_ENERGY]] += 0.5 * i_m * slip * slip
            y[master] = 0.0
        else:
            slave = OM + el[EL_SLAVE]
            slip = y[master] - y[slave]
            i_s = p[el[EL_I_SLAVE]]
            w = (i_m * y[master] + i_s * y[slave]) / (i_m + i_s)
            y[master] = w
            y[slave] = w
            y[el[EL_ENERGY]] += 0.5 * i_m * i_s / (i_m + i_s) * slip * slip
        if el[EL_RECORD_LOCKUP] == 1 and ms[MS_TLOCK] > 1e8:
            ms[MS_TLOCK] = t
        return True
    mode[el[EL_LOCK]] = 0
    return False


@njit(cache=True)
def engage_dog(k: int, y: np.ndarray, p: np.ndarray, mesh: np.ndarray) -> bool:
    """Engage dog element ``k`` (a synchroniser) if its slip is within its tolerance.

    While its shaft is in neutral synchronising a gear, the slip is ω_input − i ω_output (i:
    that gear's ratio, :func:`~dctval.model.shift.gear_ratio`); within the tolerance the dog
    engages: the input shaft and its clutch disc take the exact ratio speed (their kinetic
    energy change is booked in the element's energy integral), the mesh deflection offset is
    set so the gear's mesh starts unloaded, and the gear becomes the shaft's engaged gear.
    Returns whether it engaged.
    """
    el = ELEMENTS[k]
    if y[el[EL_SELECTED]] >= 0.5 or int(y[el[EL_SYNCING]]) < 1:
        return False
    ig = el[EL_MASTER]
    io = el[EL_SLAVE]
    slip = y[OM + ig] - gear_ratio(int(y[el[EL_SYNCING]]), mesh) * y[OM + io]
    if abs(slip) >= p[el[EL_TOLERANCE]]:
        return False
    gear = int(y[el[EL_SYNCING]])
    ic = el[EL_COUPLED]
    i_c = p[el[EL_I_COUPLED]]
    i_g = p[el[EL_I_MASTER]]
    w_new = gear_ratio(gear, mesh) * y[OM + io]
    y[el[EL_ENERGY]] += 0.5 * i_c * (y[OM + ic] ** 2 - w_new**2) + 0.5 * i_g * (y[OM + ig] ** 2
                                                                                - w_new**2)
    y[OM + ic] = w_new
    y[OM + ig] = w_new
    row = MESH_ROW_OF_GEAR[gear]
    y[el[EL_OFFSET]] = mesh[row, MESH_RP] * y[TH + ig] - mesh[row, MESH_RW] * y[TH + io]
    y[el[EL_SELECTED]] = gear
    y[el[EL_SYNCING]] = 0.0
    return True


@njit(cache=True)
def rk4_step(t: float, y: np.ndarray, h: float, k1: np.ndarray, mode: np.ndarray,
             ms: np.ndarray, p: np.ndarray, ar: tuple, k2: np.ndarray, k3: np.ndarray,
             k4: np.ndarray, tmp: np.ndarray, aux: np.ndarray, ws: np.ndarray) -> None:
    """One classical RK4 step of size ``h`` [s] from (t, y) with the first stage ``k1`` given.

    ``ws`` is the right-hand side's scratch vector (:data:`~dctval.model.assembly.NWS`)."""
    n = y.shape[0]
    for i in range(n):
        tmp[i] = y[i] + 0.5 * h * k1[i]
    rhs_ws(t + 0.5 * h, tmp, k2, aux, mode, ms, p, ar, ws)
    for i in range(n):
        tmp[i] = y[i] + 0.5 * h * k2[i]
    rhs_ws(t + 0.5 * h, tmp, k3, aux, mode, ms, p, ar, ws)
    for i in range(n):
        tmp[i] = y[i] + h * k3[i]
    rhs_ws(t + h, tmp, k4, aux, mode, ms, p, ar, ws)
    for i in range(n):
        y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True)
def lock_check(t: float, y: np.ndarray, mode: np.ndarray, ms: np.ndarray, p: np.ndarray,
               ar: tuple, work: np.ndarray, aux: np.ndarray) -> bool:
    """After a step: lock slipping elements whose slip changed sign, if they can hold.

    ``work`` (NY) and ``aux`` (NAUX) are scratch arrays. Returns whether a mode changed.
    """
    changed = False
    mesh = ar[AR_MESH]
    for k in range(N_ELEMENTS):
        el = ELEMENTS[k]
        if el[EL_KIND] == KIND_DOG:
            if engage_dog(k, y, p, mesh):
                changed = True
            continue
        if mode[el[EL_LOCK]] == 1:
            continue
        new_dir = _sign(element_slip(k, y))
        old = mode[el[EL_DIR]]
        if old != 0 and new_dir != old:
            if not try_lock(k, t, y, mode, ms, p, ar, work, aux):
                mode[el[EL_DIR]] = new_dir if new_dir != 0 else -old
            changed = True
        elif old == 0:
            mode[el[EL_DIR]] = new_dir
    return changed


@njit(cache=True)
def rk4_chunk(t: float, y: np.ndarray, h: float, n_out: int, n_sub: int, mode: np.ndarray,
              ms: np.ndarray, p: np.ndarray, ar: tuple, out_t: np.ndarray, out_y: np.ndarray,
              out_aux: np.ndarray, start: int) -> float:
    """Advance ``n_out`` output intervals of ``n_sub`` RK4 steps of size ``h`` [s] (kernel).

    Stores the state and auxiliary signals at the start of each output interval in rows
    ``start`` … ``start + n_out − 1`` of ``out_t``/``out_y``/``out_aux``. ``y``, ``mode`` and
    ``ms`` are advanced in place; returns the new time [s]. When the state stops being finite
    the chunk returns at once with ``ms[MS_FAIL]`` set to the start of the failed step [s].
    """
    k1 = np.empty(NY)
    k2 = np.empty(NY)
    k3 = np.empty(NY)
    k4 = np.empty(NY)
    tmp = np.empty(NY)
    aux = np.empty(NAUX)
    aux_s = np.empty(NAUX)
    work = np.empty(NY)
    y_old = np.empty(NY)
    ws = np.empty(NWS)
    t_start = t
    for k in range(n_out):
        for s in range(n_sub):
            t = t_start + (k * n_sub + s) * h
            rhs_ws(t, y, k1, aux, mode, ms, p, ar, ws)
            if unlock_check(aux, mode):
                rhs_ws(t, y, k1, aux, mode, ms, p, ar, ws)
            if s == 0:
                row = start + k
                out_t[row] = t
                out_y[row, :] = y
                out_aux[row, :] = aux
            for i in range(NY):
                y_old[i] = y[i]
            rk4_step(t, y, h, k1, mode, ms, p, ar, k2, k3, k4, tmp, aux_s, ws)
            t_new = t_start + (k * n_sub + s + 1) * h
            # locate a clutch's slip reversal inside the step: step to it, lock, finish the step
            for j in range(N_ELEMENTS):
                el = ELEMENTS[j]
                if el[EL_IN_STEP] == 0 or mode[el[EL_LOCK]] == 1:
                    continue
                s_old = element_slip(j, y_old)
                s_new = element_slip(j, y)
                if s_old * s_new < 0.0 and mode[el[EL_DIR]] == _sign(s_old):
                    tau = s_old / (s_old - s_new)
                    for i in range(NY):
                        y[i] = y_old[i]
                    rk4_step(t, y, tau * h, k1, mode, ms, p, ar, k2, k3, k4, tmp, aux_s, ws)
                    t_mid = t + tau * h
                    try_lock(j, t_mid, y, mode, ms, p, ar, work, aux_s)
                    rhs_ws(t_mid, y, k1, aux_s, mode, ms, p, ar, ws)
                    rk4_step(t_mid, y, (1.0 - tau) * h, k1, mode, ms, p, ar, k2, k3, k4,
                             tmp, aux_s, ws)
                    break
            t = t_new
            lock_check(t, y, mode, ms, p, ar, work, aux_s)
            shift_update(t, y, mode, ms, p, ar, aux)
            # loud failure: a diverging run stops at once (a NaN or inf spreads into the sum)
            total = 0.0
            for i in range(NY):
                total += y[i]
            if not math.isfinite(total):
                ms[MS_FAIL] = t - h
                return t
    return t


@njit(cache=True)
def sample(t: float, y: np.ndarray, mode: np.ndarray, ms: np.ndarray, p: np.ndarray,
           ar: tuple, aux: np.ndarray) -> None:
    """Auxiliary signals at one state (after the unlock check), written to ``aux``."""
    dy = np.empty(NY)
    rhs(t, y, dy, aux, mode, ms, p, ar)
    if unlock_check(aux, mode):
        rhs(t, y, dy, aux, mode, ms, p, ar)


def solve_ivp_run(data, y0: np.ndarray, mode0: np.ndarray, ms0: np.ndarray, t_end: float,
                  rate: float = 1000.0, method: str = "RK45", rtol: float = 1e-6,
                  atol: float = 1e-9) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integrate the same right-hand side with :func:`scipy.integrate.solve_ivp` (benchmark).

    The clutch-1 lock-up (slip zero crossing), its unlocking and the brakes' release are
    terminal events after which the same mode switches as in :func:`rk4_chunk` are applied.

    Returns
    -------
    t, y, aux
        Output times [s] at ``rate`` [Hz], states and auxiliary signals.
    """
    from scipy.integrate import solve_ivp

    p, ar = data.p, data.arrays
    mode = mode0.copy()
    ms = ms0.copy()
    dy = np.empty(NY)
    aux = np.empty(NAUX)
    n = int(round(t_end * rate)) + 1
    t_out = np.arange(n) / rate
    y_out = np.empty((n, NY))
    work = np.empty(NY)
    aux_w = np.empty(NAUX)

    def f(t, y):
        rhs(t, y, dy, aux, mode, ms, p, ar)
        return dy.copy()

    def slip_event(t, y):
        return y[OM + F2] - y[OM + C1]

    def unlock_event(t, y):
        rhs(t, y, dy, aux, mode, ms, p, ar)
        margin = aux[A_CAP1] - abs(aux[A_TC1]) if mode[M_LOCK_C1] == 1 else 1.0
        for i in range(4):
            if mode[M_LOCK_B + i] == 1:
                margin = min(margin, aux[A_BCAP] - abs(aux[A_TOTHER + i]))
        return margin

    slip_event.terminal = True
    unlock_event.terminal = True
    unlock_event.direction = -1.0
    t = 0.0
    y = y0.copy()
    aux_out = np.empty((n, NAUX))
    filled = 0
    while t < t_end - 1e-12 and filled < n:
        rhs(t, y, dy, aux, mode, ms, p, ar)
        while unlock_check(aux, mode):    # everything already past its capacity lets go
            rhs(t, y, dy, aux, mode, ms, p, ar)
        events = [unlock_event]
        if mode[M_LOCK_C1] == 0 and ms[MS_TLOCK] > 1e8:
            slip_event.direction = -1.0 if mode[M_DIR_C1] > 0 else 1.0
            events.append(slip_event)
        t_eval = t_out[filled:]
        sol = solve_ivp(f, (t, t_end), y, method=method, rtol=rtol, atol=atol, t_eval=t_eval,
                        events=events)
        k = len(sol.t)
        if k:
            y_out[filled:filled + k] = np.asarray(sol.y).T
            for i in range(filled, filled + k):
                sample(t_out[i], y_out[i], mode.copy(), ms, p, ar, aux_out[i])
        filled += k
        if sol.status != 1:
            break
        which, t, y = _first_event(sol)
        if which == 0:
            # a locked clutch or brake reached its capacity: unlock the one with least margin
            rhs(t, y, dy, aux, mode, ms, p, ar)
            best, margin = -1, np.inf
            if mode[M_LOCK_C1] == 1:
                best, margin = -2, aux[A_CAP1] - abs(aux[A_TC1])
            for i in range(4):
                if mode[M_LOCK_B + i] == 1 and aux[A_BCAP] - abs(aux[A_TOTHER + i]) < margin:
                    best, margin = i, aux[A_BCAP] - abs(aux[A_TOTHER + i])
            if best == -2:
                mode[M_LOCK_C1] = 0
                mode[M_DIR_C1] = 1 if aux[A_TC1] > 0 else -1
            elif best >= 0:
                mode[M_LOCK_B + best] = 0
                mode[M_DIR_B + best] = 1 if aux[A_TOTHER + best] > 0 else -1
        else:
            # slip zero crossing of clutch 1: lock if it can hold, else the slip reverses
            if not try_lock(0, t, y, mode, ms, p, ar, work, aux_w):
                mode[M_DIR_C1] = -mode[M_DIR_C1]
    return t_out[:filled], y_out[:filled], aux_out[:filled]


def _first_event(sol) -> tuple[int, float, np.ndarray]:
    best = None
    for k, (te, ye) in enumerate(zip(sol.t_events, sol.y_events)):
        if len(te) and (best is None or te[0] < best[1]):
            best = (k, float(te[0]), np.array(ye[0], dtype=np.float64))
    return best
