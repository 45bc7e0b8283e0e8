"""The coupled longitudinal–vertical model: parameter packing and the compiled right-hand side.

Subsystems and their equations (each in its own module):

* engine (eq. 1) — :mod:`dctval.model.engine`; dual-mass flywheel (eq. 2) —
  :mod:`dctval.model.dmf`; two clutches with stick–slip — :mod:`dctval.model.clutch`;
* gear meshes with time-varying stiffness (eqs. 3–5) — :mod:`dctval.model.gears`: 1st
  (clutch 1 → output shaft 1), 2nd pre-selected (clutch 2 → output shaft 2), final drives 1 and
  2 onto the ring gear, the differential, two half shafts, the wheels (Fig. 6, eq. 24);
* the powertrain on three mounts (eqs. 6–12, 19–23) — :mod:`dctval.model.mounts`;
* body bounce/pitch/longitudinal and four wheels with suspension (eqs. 25–32, Fig. 8) —
  :mod:`dctval.model.body`;
* the radial-spring tyre over the road profile (eqs. 13–14) — :mod:`dctval.model.tire`, traction
  through the transient slip and the surface's adhesion curve — :mod:`dctval.model.wheel`,
  :mod:`dctval.model.surfaces`; road — :mod:`dctval.model.road`.

Frames: x is the distance along the road (front axle's contact point at x = 0 at rest), z is
elevation, gravity acts along −z. The ramp's elevation enters through the tyre contact, so the
contact forces tilt with the road and the grade resistance arises from them and from the
traction force acting along the macro slope under each wheel: no separate m g sin α term (which
would count it twice). The body pitch angle is positive nose-down.

Simplifications (stated, not hidden): the open differential is taken as symmetric (both half
shafts twist against the ring gear, exact for straight-line launches with equal wheel speeds);
the driveline angles are relative to the powertrain housing, so the housing's pitching does
work the internal inertias do not see (booked as ``housing_reaction`` in the energy balance);
powertrain roll and yaw are small angles and its inertia tensor is not rotated with its pitch.

Coupling: the normal load of each tyre comes from its vertical motion (longitudinal–vertical
coupling); the half-shaft and engine reaction torques drive the powertrain on its mounts, whose
forces act on the body; the body's motion moves the mounts' and suspensions' attachment points.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from dctval.model.body import corner_forces_rot, sensor_acceleration_rot
from dctval.model.clutch import clutch_capacity, friction_coefficient
from dctval.model.control import launch_controls, traction_control
from dctval.model.dmf import dmf_hysteresis_torque, dmf_spring_torque
from dctval.model.engine import harmonic_factor_rows, mean_torque_map, reciprocating_torque_force
from dctval.model.gears import mesh_stiffness_row
from dctval.model.layout import (
    A_AX,
    A_AZ,
    A_BCAP,
    A_CAP1,
    A_CAP2,
    A_FN1,
    A_FN2,
    A_FREE,
    A_GRADE,
    A_LOAD,
    A_MESH1,
    A_MOUNT_FX,
    A_MOUNT_FZ,
    A_PEDAL,
    A_PT_MY,
    A_ROAD,
    A_SLIP,
    A_SUSP,
    A_SYNC1,
    A_TB,
    A_TC1,
    A_TC1CMD,
    A_TC2,
    A_TC2CMD,
    A_TE,
    A_TEM,
    A_THS,
    A_TOTHER,
    A_TRAC,
    A_VREF,
    A_WTARGET,
    AR_ENGMAP,
    AR_HARM,
    AR_MC,
    AR_MESH,
    AR_MESHCOEF,
    AR_MK,
    AR_MPOS,
    AR_PTINV,
    AR_REPLAY,
    AR_ROAD,
    AR_TYRE_HMAX,
    C1,
    C2,
    D0,
    D_OFF1,
    D_OFF2,
    D_SEL1,
    D_SEL2,
    D_SYNC1,
    D_SYNC2,
    D_VREF,
    DF,
    E_AERO,
    E_BRAKE,
    E_CLUTCH1,
    E_CLUTCH2,
    E_DAMPERS,
    E_ENGINE,
    E_FREE_FORCE,
    E_MESH_PARAM,
    E_REACTION,
    E_ROLLING,
    E_SYNC,
    E_TYRE_X,
    E_TYRE_Z,
    F1,
    F2,
    G1,
    G2,
    M_DIR_B,
    M_DIR_C1,
    M_DIR_C2,
    M_LOCK_B,
    M_LOCK_C1,
    M_LOCK_C2,
    MESH_C,
    MESH_GAMMA,
    MESH_K,
    MESH_ROW_OF_GEAR,
    MESH_RP,
    MESH_RW,
    MESH_Z,
    MS_TLOCK,
    N_INTERNAL,
    NR,
    NY,
    O1,
    O2,
    OM,
    P_A,
    P_ASR_GAIN,
    P_ASR_SLIP,
    P_C1,
    P_C2,
    P_C3,
    P_CDA,
    P_CGX,
    P_CGY,
    P_CGZ,
    P_CL_FMAX,
    P_CL_GAMMA,
    P_CL_MUK,
    P_CL_MUS,
    P_CL_REFF,
    P_CL_SREF,
    P_CL_Z,
    P_CR,
    P_CS1,
    P_CS2,
    P_CX_F,
    P_CX_R,
    P_CZ_F,
    P_CZ_R,
    P_DMF_C,
    P_DMF_K1,
    P_DMF_K2,
    P_DMF_K3,
    P_DMF_PHI1,
    P_DMF_PHI2,
    P_DMF_TH,
    P_DMF_WH,
    P_E_FPX,
    P_E_FPY,
    P_E_FPZ,
    P_E_INST,
    P_E_LAM,
    P_E_MREC,
    P_E_NCYL,
    P_E_PEXP,
    P_E_R,
    P_F0_F,
    P_F0_R,
    P_FR,
    P_G,
    P_HS_C,
    P_HS_K,
    P_HS_LASH,
    P_HUBZ_F,
    P_HUBZ_R,
    P_I_C1,
    P_I_C2,
    P_I_DF,
    P_I_F1,
    P_I_F2,
    P_I_G1,
    P_I_G2,
    P_I_O1,
    P_I_O2,
    P_I_W,
    P_IB,
    P_KR,
    P_KS1,
    P_KS2,
    P_KX_F,
    P_KX_R,
    P_KZ_F,
    P_KZ_R,
    P_L,
    P_MB,
    P_MF0,
    P_MF1,
    P_MF2,
    P_MP,
    P_MS_GAP,
    P_MS_K,
    P_MW_F,
    P_MW_R,
    P_NT,
    P_R,
    P_REPLAY,
    P_ROAD_DX,
    P_ROAD_X0,
    P_RP_TE,
    P_SIGMA,
    P_STATIC,
    P_SX,
    P_SZ,
    P_TAU_D,
    P_TYRE_CA0,
    P_TYRE_CA1,
    P_TYRE_CD,
    P_TYRE_HW,
    P_TYRE_SA0,
    P_TYRE_SA1,
    P_TYRE_SD,
    P_ZW_F,
    P_ZW_R,
    PB,
    PI_STATE,
    PRX,
    PX,
    ROTATION_SIGN,
    TH,
    W0,
    WX,
    WZ,
    XB,
    ZB,
    Q,
    U,
    V,
)
from dctval.model.mounts import mount_forces_rot
from dctval.model.packing import MESH_PAIRS, ModelData, pack
from dctval.model.resistance import rolling_resistance_force
from dctval.model.road import road_height_pair
from dctval.model.shift import shift_controls, synchro_torque
from dctval.model.tire import radial_spring_tire_fast
from dctval.model.wheel import backlash_twist, deflection_rate, longitudinal_force

__all__ = ["MESH_PAIRS", "NWS", "ModelData", "pack", "rhs", "rhs_ws"]

#: Smoothing speed of the rolling-resistance sign at standstill [m/s].
ROLLING_V_SMOOTH = 0.05
_SIGN = np.array(ROTATION_SIGN)
#: Offsets in the scratch vector of :func:`rhs_ws` (indexed in place: an array view costs two
#: atomic reference-count operations): torques and inertias of the rotational states, the
#: mounts' CG offset, preloads and generalised force; its size.
WS_TORQUE = 0
WS_INERTIA = NR
WS_CG = 2 * NR
WS_PRELOAD = 2 * NR + 3
WS_GEN = 2 * NR + 6
NWS = 2 * NR + 12


@njit(cache=True)
def rhs(t: float, y: np.ndarray, dy: np.ndarray, aux: np.ndarray, mode: np.ndarray,
        ms: np.ndarray, p: np.ndarray, ar: tuple) -> None:
    """Right-hand side dy/dt of the coupled model (numba kernel; writes ``dy`` and ``aux``).

    :func:`rhs_ws` with its scratch vector allocated here (the integrator's loop passes one).
    """
    rhs_ws(t, y, dy, aux, mode, ms, p, ar, np.empty(NWS))


@njit(cache=True)
def rhs_ws(t: float, y: np.ndarray, dy: np.ndarray, aux: np.ndarray, mode: np.ndarray,
           ms: np.ndarray, p: np.ndarray, ar: tuple, ws: np.ndarray) -> None:
    """Right-hand side dy/dt of the coupled model (numba kernel; writes ``dy`` and ``aux``).

    Parameters
    ----------
    t
        Time [s].
    y
        State (:mod:`dctval.model.layout`).
    dy
        Output: its time derivative.
    aux
        Output: auxiliary signals (``A_*``): torques [N·m], forces [N], accelerations [m/s²].
    mode
        Lock states and slip directions of the clutches and brakes (``M_*``), fixed during a
        step.
    ms
        Float mode state (``MS_TLOCK``).
    p
        Parameter vector.
    ar
        Tuple of 2-D arrays (``AR_*``).
    ws
        Scratch vector of :data:`NWS` floats (overwritten; no allocation per call).
    """
    engmap = ar[AR_ENGMAP]
    harm = ar[AR_HARM]
    mesh = ar[AR_MESH]
    coef = ar[AR_MESHCOEF]
    road = ar[AR_ROAD]
    road_z = road[0]
    road_g = road[1]
    road_hmax = ar[AR_TYRE_HMAX]
    hmax_width = int(p[P_TYRE_HW])
    tyre_dir = (p[P_TYRE_CD], p[P_TYRE_SD], p[P_TYRE_CA0], p[P_TYRE_SA0], p[P_TYRE_CA1],
                p[P_TYRE_SA1])
    x0 = p[P_ROAD_X0]
    rdx = p[P_ROAD_DX]
    grav = p[P_G]
    ws[WS_INERTIA + 0] = p[P_I_F1]
    ws[WS_INERTIA + 1] = p[P_I_F2]
    ws[WS_INERTIA + 2] = p[P_I_C1]
    ws[WS_INERTIA + 3] = p[P_I_C2]
    ws[WS_INERTIA + G1] = p[P_I_G1]
    ws[WS_INERTIA + G2] = p[P_I_G2]
    ws[WS_INERTIA + O1] = p[P_I_O1]
    ws[WS_INERTIA + O2] = p[P_I_O2]
    ws[WS_INERTIA + DF] = p[P_I_DF]
    for i in range(4):
        ws[WS_INERTIA + W0 + i] = p[P_I_W]
    for k in range(NR):
        ws[WS_TORQUE + k] = 0.0
    p_damp = 0.0
    e_sync = 0.0

    # --- controls -------------------------------------------------------------------------
    pedal, t_em, tc1_cmd, _, bcap, pi_rate, w_target = launch_controls(
        t, y[OM + F1], y[PI_STATE], ms[MS_TLOCK], p, engmap, ar[AR_REPLAY])

    # traction control cuts the requested torque when the driven wheels spin (not when the
    # engine torque is replayed: a measured torque already holds the ECU's cut)
    if p[P_ASR_GAIN] > 0.0 and not (p[P_REPLAY] > 0.5 and p[P_RP_TE] > 0.5):
        t_drag = mean_torque_map(y[OM + F1], 0.0, engmap, p[P_E_PEXP])
        t_em = traction_control(t_em, 0.5 * (y[OM + W0] + y[OM + W0 + 1]) * p[P_R],
                                0.5 * (y[OM + W0 + 2] + y[OM + W0 + 3]) * p[P_R], t_drag,
                                p[P_ASR_SLIP], p[P_ASR_GAIN])

    # --- shift strategy: clutch commands and the engine torque intervention ----------------
    tc1_cmd, tc2_cmd, t_em = shift_controls(t, y, t_em, tc1_cmd, p, mesh)
    denom = p[P_CL_MUK] * p[P_CL_REFF] * p[P_CL_Z]
    fn1 = min(tc1_cmd / denom, p[P_CL_FMAX])
    fn2 = min(tc2_cmd / denom, p[P_CL_FMAX])

    # --- engine (eq. 1) -------------------------------------------------------------------
    if p[P_STATIC] > 0.5:
        te = 0.0
        f_free = 0.0
        t_em = 0.0
    else:
        ncyl = int(p[P_E_NCYL])
        t_rec, f_free = reciprocating_torque_force(y[TH + F1], y[OM + F1], p[P_E_MREC], p[P_E_R],
                                                   p[P_E_LAM], ncyl)
        te = t_em * (1.0 + harmonic_factor_rows(y[TH + F1], harm)) + t_rec

    # --- dual-mass flywheel (eq. 2) -------------------------------------------------------
    phi_d = y[OM + F1] - y[OM + F2]
    t_hyst = dmf_hysteresis_torque(phi_d, p[P_DMF_TH], p[P_DMF_WH])
    t_dmf = (dmf_spring_torque(y[TH + F1] - y[TH + F2], p[P_DMF_K1], p[P_DMF_K2], p[P_DMF_K3],
                               p[P_DMF_PHI1], p[P_DMF_PHI2]) + p[P_DMF_C] * phi_d + t_hyst)
    p_damp += p[P_DMF_C] * phi_d * phi_d + t_hyst * phi_d
    ws[WS_TORQUE + F1] += te - t_dmf

    # --- input shafts (k4, k5): clutch disc → pinion -------------------------------------
    ts1 = p[P_KS1] * (y[TH + C1] - y[TH + G1]) + p[P_CS1] * (y[OM + C1] - y[OM + G1])
    ts2 = p[P_KS2] * (y[TH + C2] - y[TH + G2]) + p[P_CS2] * (y[OM + C2] - y[OM + G2])
    p_damp += p[P_CS1] * (y[OM + C1] - y[OM + G1]) ** 2 + p[P_CS2] * (y[OM + C2] - y[OM + G2]) ** 2
    ws[WS_TORQUE + C1] -= ts1
    ws[WS_TORQUE + G1] += ts1
    ws[WS_TORQUE + C2] -= ts2
    ws[WS_TORQUE + G2] += ts2

    # --- gear meshes (eqs. 3–5) -----------------------------------------------------------
    # speed gears: the gear each shaft's synchroniser has engaged (none while synchronising,
    # when the synchroniser's cone friction acts instead), with the offset that made the
    # mesh deflection zero at engagement; final drives: fixed rows
    p_param = 0.0
    mesh1_force = 0.0
    for j in range(4):
        off = 0.0
        row = j
        if j == 0:
            ip, iw = G1, O1
            sel = int(y[D_SEL1])
            off = y[D_OFF1]
        elif j == 1:
            ip, iw = G2, O2
            sel = int(y[D_SEL2])
            off = y[D_OFF2]
        elif j == 2:
            ip, iw = O1, DF
            sel = -1
        else:
            ip, iw = O2, DF
            sel = -1
        if sel == 0:
            shaft = j + 1
            t_syn = synchro_torque(shaft, y, p, mesh)
            sync_gear = int(y[D_SYNC1]) if shaft == 1 else int(y[D_SYNC2])
            ratio = mesh[MESH_ROW_OF_GEAR[sync_gear], MESH_RW] / mesh[
                MESH_ROW_OF_GEAR[sync_gear], MESH_RP]
            ws[WS_TORQUE + ip] -= t_syn
            ws[WS_TORQUE + iw] += t_syn * ratio
            e_sync += t_syn * (y[OM + ip] - ratio * y[OM + iw])
            aux[A_SYNC1 + j] = t_syn
            continue
        if j < 2:
            row = MESH_ROW_OF_GEAR[sel]
            aux[A_SYNC1 + j] = 0.0
        rp = mesh[row, MESH_RP]
        rw = mesh[row, MESH_RW]
        k, dk = mesh_stiffness_row(y[TH + ip], mesh[row, MESH_Z], mesh[row, MESH_GAMMA],
                                   mesh[row, MESH_K], coef, row)
        delta = rp * y[TH + ip] - rw * y[TH + iw] - off
        delta_d = rp * y[OM + ip] - rw * y[OM + iw]
        c = mesh[row, MESH_C]
        force = k * delta + c * delta_d
        ws[WS_TORQUE + ip] -= rp * force
        ws[WS_TORQUE + iw] += rw * force
        p_damp += c * delta_d * delta_d
        p_param += 0.5 * dk * y[OM + ip] * delta * delta
        if j == 0:
            mesh1_force = force

    # --- half shafts ----------------------------------------------------------------------
    # (with the driveline's lash: spring and damper act only in contact)
    lash = p[P_HS_LASH]
    tw0 = backlash_twist(y[TH + DF] - y[TH + W0], lash)
    tw1 = backlash_twist(y[TH + DF] - y[TH + W0 + 1], lash)
    c0 = p[P_HS_C] if tw0 != 0.0 or lash <= 0.0 else 0.0
    c1 = p[P_HS_C] if tw1 != 0.0 or lash <= 0.0 else 0.0
    t_hs0 = p[P_HS_K] * tw0 + c0 * (y[OM + DF] - y[OM + W0])
    t_hs1 = p[P_HS_K] * tw1 + c1 * (y[OM + DF] - y[OM + W0 + 1])
    p_damp += c0 * (y[OM + DF] - y[OM + W0]) ** 2 + c1 * (y[OM + DF] - y[OM + W0 + 1]) ** 2
    ws[WS_TORQUE + DF] -= t_hs0 + t_hs1
    ws[WS_TORQUE + W0] += t_hs0
    ws[WS_TORQUE + W0 + 1] += t_hs1

    # --- clutches: slipping friction or the locked constraint torque ----------------------
    muk = p[P_CL_MUK]
    reff = p[P_CL_REFF]
    zc = p[P_CL_Z]
    # kinetic friction over slip speed (the commanded torque holds at the reference slip)
    mu1 = friction_coefficient(y[OM + F2] - y[OM + C1], muk, p[P_CL_GAMMA], p[P_CL_SREF])
    mu2 = friction_coefficient(y[OM + F2] - y[OM + C2], muk, p[P_CL_GAMMA], p[P_CL_SREF])
    cap1 = clutch_capacity(fn1, mu1, reff, zc)
    cap1s = clutch_capacity(fn1, p[P_CL_MUS], reff, zc)
    cap2 = clutch_capacity(fn2, mu2, reff, zc)
    cap2s = clutch_capacity(fn2, p[P_CL_MUS], reff, zc)
    lock1 = mode[M_LOCK_C1] == 1
    lock2 = mode[M_LOCK_C2] == 1
    tc1 = 0.0 if lock1 else cap1 * mode[M_DIR_C1]
    tc2 = 0.0 if lock2 else cap2 * mode[M_DIR_C2]
    t_master = t_dmf
    if lock1 or lock2:
        i_group = ws[WS_INERTIA + F2]
        t_group = t_master - tc1 - tc2
        if lock1:
            i_group += ws[WS_INERTIA + C1]
            t_group += ws[WS_TORQUE + C1]
        if lock2:
            i_group += ws[WS_INERTIA + C2]
            t_group += ws[WS_TORQUE + C2]
        alpha = t_group / i_group
        if lock1:
            tc1 = ws[WS_INERTIA + C1] * alpha - ws[WS_TORQUE + C1]
        if lock2:
            tc2 = ws[WS_INERTIA + C2] * alpha - ws[WS_TORQUE + C2]
    ws[WS_TORQUE + F2] += t_master - tc1 - tc2
    ws[WS_TORQUE + C1] += tc1
    ws[WS_TORQUE + C2] += tc2

    # --- body, wheels, suspension, tyres --------------------------------------------------
    xb = y[Q + XB]
    zb = y[Q + ZB]
    pb = y[Q + PB]
    vxb = y[V + XB]
    vzb = y[V + ZB]
    wb = y[V + PB]
    # cos/sin of the body and powertrain pitch, shared by the corners, mounts, free force
    # and the accelerometer
    cpb = math.cos(pb)
    spb = math.sin(pb)
    cpt = math.cos(y[Q + PX + 4])
    spt = math.sin(y[Q + PX + 4])
    fx_body = 0.0
    fz_body = -p[P_MB] * grav
    my_body = 0.0
    a_len = p[P_A]
    wheelbase = p[P_L]
    radius = p[P_R]
    sigma = p[P_SIGMA]
    e_tyre_z = 0.0
    e_tyre_x = 0.0
    e_roll = 0.0
    e_brake = 0.0
    for i in range(4):
        front = i < 2
        if front:
            sx = a_len
            sz = p[P_HUBZ_F]
            x_ref = 0.0
            z_ref = p[P_ZW_F]
            mw = p[P_MW_F]
            kz, cz, kx, cx, f0 = p[P_KZ_F], p[P_CZ_F], p[P_KX_F], p[P_CX_F], p[P_F0_F]
        else:
            sx = a_len - wheelbase
            sz = p[P_HUBZ_R]
            x_ref = -wheelbase
            z_ref = p[P_ZW_R]
            mw = p[P_MW_R]
            kz, cz, kx, cx, f0 = p[P_KZ_R], p[P_CZ_R], p[P_KX_R], p[P_CX_R], p[P_F0_R]
        wx = y[Q + WX + i]
        wz = y[Q + WZ + i]
        vwx = y[V + WX + i]
        vwz = y[V + WZ + i]
        fsx, fsz, m_s, f_up, pw, _ = corner_forces_rot(cpb, spb, xb, zb, vxb, vzb, wb, sx, sz,
                                                       wx, wz, vwx, vwz, f0, kz, cz, kx, cx)
        p_damp += pw
        fx_body -= fsx
        fz_body -= fsz
        my_body += m_s
        xw = x_ref + wx
        zw = z_ref + wz
        fcx, fcz, _ = radial_spring_tire_fast(xw, zw, vwx, vwz, radius, int(p[P_NT]), p[P_KR],
                                              p[P_CR], x0, rdx, road_z, road_hmax, hmax_width,
                                              tyre_dir)
        h_road, grade = road_height_pair(xw, x0, rdx, road_z, road_g)
        cgr = 1.0 / math.sqrt(1.0 + grade * grade)
        sgr = grade * cgr
        f_normal = -fcx * sgr + fcz * cgr
        r_l = (zw - h_road) * cgr
        if r_l > radius:
            r_l = radius
        elif r_l < 0.5 * radius:
            r_l = 0.5 * radius
        v_t = (vwx + grade * vwz) * cgr
        v_s = y[OM + W0 + i] * r_l - v_t
        u = y[U + i]
        u_rate = deflection_rate(u, v_s, v_t, sigma)
        f_t, kappa = longitudinal_force(u, u_rate, v_t, f_normal, sigma, p[P_TAU_D], p[P_C1],
                                        p[P_C2], p[P_C3])
        t_roll = rolling_resistance_force(p[P_FR], f_normal, y[OM + W0 + i] * r_l,
                                          ROLLING_V_SMOOTH) * r_l
        ws[WS_TORQUE + W0 + i] += -f_t * r_l - t_roll
        # brake: locked (holds whatever acts) or slipping at its capacity
        t_other = ws[WS_TORQUE + W0 + i]
        if mode[M_LOCK_B + i] == 1:
            t_brake = t_other
        else:
            t_brake = bcap * mode[M_DIR_B + i]
        ws[WS_TORQUE + W0 + i] -= t_brake
        # the calliper reacts on the knuckle: the body feels +t_brake about y (load transfer)
        my_body += t_brake
        e_brake += t_brake * (y[OM + W0 + i] - wb)
        dy[V + WX + i] = (fcx + f_t * cgr + fsx) / mw
        dy[V + WZ + i] = (fcz + f_t * sgr + fsz) / mw - grav
        dy[U + i] = u_rate
        e_tyre_z -= fcx * vwx + fcz * vwz
        e_tyre_x += f_t * v_s
        e_roll += t_roll * y[OM + W0 + i]
        aux[A_SUSP + i] = f_up
        aux[A_LOAD + i] = f_normal
        aux[A_SLIP + i] = kappa
        aux[A_ROAD + i] = h_road
        aux[A_TRAC + i] = f_t
        aux[A_TB + i] = t_brake
        aux[A_TOTHER + i] = t_other
        if i == 0:
            aux[A_GRADE] = grade

    # --- rotational accelerations and the reaction on the powertrain housing -------------
    dl_int = 0.0
    for k in range(NR):
        alpha_k = ws[WS_TORQUE + k] / ws[WS_INERTIA + k]
        dy[TH + k] = y[OM + k]
        dy[OM + k] = alpha_k
        if k < N_INTERNAL:
            dl_int += _SIGN[k] * ws[WS_INERTIA + k] * alpha_k
    m_react = -(t_hs0 + t_hs1) - dl_int

    # --- powertrain on its mounts (eqs. 6–12, 19–23) --------------------------------------
    ws[WS_CG + 0] = p[P_CGX]
    ws[WS_CG + 1] = p[P_CGY]
    ws[WS_CG + 2] = p[P_CGZ]
    ws[WS_PRELOAD + 0] = p[P_MF0]
    ws[WS_PRELOAD + 1] = p[P_MF1]
    ws[WS_PRELOAD + 2] = p[P_MF2]
    fxm, fzm, mym, pdm, _ = mount_forces_rot(cpb, spb, cpt, spt, y, Q + PX, y, V + PX, xb, zb,
                                             vxb, vzb, wb, ws, WS_CG, ar[AR_MPOS], ar[AR_MK],
                                             ar[AR_MC], ws, WS_PRELOAD, ws, WS_GEN,
                                             p[P_MS_GAP], p[P_MS_K])
    p_damp += pdm
    mp = p[P_MP]
    ws[WS_GEN + 2] -= mp * grav
    # free reciprocating force along the cylinder axis, which pitches with the powertrain
    inst = p[P_E_INST] + y[Q + PX + 4]
    ffx = f_free * math.sin(inst)
    ffz = f_free * math.cos(inst)
    rfx = p[P_E_FPX]
    rfy = p[P_E_FPY]
    rfz = p[P_E_FPZ]
    jfx = -spt * rfx + cpt * rfz
    jfz = -cpt * rfx - spt * rfz
    ws[WS_GEN + 0] += ffx
    ws[WS_GEN + 2] += ffz
    ws[WS_GEN + 3] += rfy * ffz
    ws[WS_GEN + 4] += ffx * jfx + ffz * jfz
    ws[WS_GEN + 5] += -rfy * ffx
    ws[WS_GEN + 4] += m_react
    ptinv = ar[AR_PTINV]
    for k in range(3):
        dy[V + PX + k] = ws[WS_GEN + k] / mp
        dy[V + PRX + k] = (ptinv[k, 0] * ws[WS_GEN + 3] + ptinv[k, 1] * ws[WS_GEN + 4]
                           + ptinv[k, 2] * ws[WS_GEN + 5])
    # work of the free force at its point and of the housing reaction
    vfx = y[V + PX + 0] + y[V + PX + 4] * jfx - y[V + PX + 5] * rfy
    vfz = y[V + PX + 2] + y[V + PX + 4] * jfz + y[V + PX + 3] * rfy
    p_free = ffx * vfx + ffz * vfz
    p_react = m_react * y[V + PX + 4]

    # --- body (eqs. 26, 29–32) ------------------------------------------------------------
    f_aero = p[P_CDA] * vxb * abs(vxb)
    fx_body += fxm - f_aero
    fz_body += fzm
    my_body += mym
    ax_b = fx_body / p[P_MB]
    az_b = fz_body / p[P_MB]
    alpha_b = my_body / p[P_IB]
    dy[V + XB] = ax_b
    dy[V + ZB] = az_b
    dy[V + PB] = alpha_b
    for k in range(17):
        dy[Q + k] = y[V + k]
    dy[PI_STATE] = pi_rate

    # --- energy integrals -----------------------------------------------------------------
    dy[E_ENGINE] = te * y[OM + F1]
    dy[E_CLUTCH1] = tc1 * (y[OM + F2] - y[OM + C1])
    dy[E_CLUTCH2] = tc2 * (y[OM + F2] - y[OM + C2])
    dy[E_DAMPERS] = p_damp
    dy[E_TYRE_Z] = e_tyre_z
    dy[E_TYRE_X] = e_tyre_x
    dy[E_ROLLING] = e_roll
    dy[E_AERO] = f_aero * vxb
    dy[E_BRAKE] = e_brake
    dy[E_MESH_PARAM] = p_param
    dy[E_FREE_FORCE] = p_free
    dy[E_REACTION] = p_react
    dy[E_SYNC] = e_sync
    for k in range(D0, NY):
        dy[k] = 0.0

    # --- auxiliary outputs ----------------------------------------------------------------
    aux[A_TE] = te
    aux[A_TEM] = t_em
    aux[A_TC1] = tc1
    aux[A_TC2] = tc2
    aux[A_CAP1] = cap1s
    aux[A_CAP2] = cap2s
    aux[A_BCAP] = bcap
    aux[A_PEDAL] = pedal
    a_sx, a_sz = sensor_acceleration_rot(cpb, spb, ax_b, az_b, alpha_b, wb, p[P_SX], p[P_SZ],
                                         grav)
    aux[A_AX] = a_sx
    aux[A_AZ] = a_sz
    aux[A_MOUNT_FX] = fxm
    aux[A_MOUNT_FZ] = fzm
    aux[A_THS] = t_hs0
    aux[A_THS + 1] = t_hs1
    aux[A_MESH1] = mesh1_force
    aux[A_PT_MY] = m_react
    aux[A_WTARGET] = w_target
    aux[A_TC1CMD] = tc1_cmd
    aux[A_FREE] = f_free
    aux[A_FN1] = fn1
    aux[A_FN2] = fn2
    aux[A_TC2CMD] = tc2_cmd
    aux[A_VREF] = y[D_VREF]
