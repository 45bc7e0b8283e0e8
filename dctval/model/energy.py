"""Energy bookkeeping of a simulated launch: work in = kinetic + potential + dissipated.

The integrator carries the work of every non-conservative element as extra states
(:mod:`dctval.model.layout` ``E_*``): engine work ∫T_e ω dt, clutch slip work, damper losses
(DMF, meshes, half shafts, mounts, suspension), the tyres' radial-spring contact and
longitudinal slip, rolling resistance, aerodynamic drag, brake slip and the synchronisers'
friction (with the kinetic energy of the residual speed their dogs remove on engagement).
Three terms are inputs besides the engine: the work of the time-varying mesh stiffness
(½ k̇ δ², parametric excitation), of the free reciprocating force on the powertrain, and of
the driveline's reaction torque on the moving housing (the driveline angles are relative to
the housing, so its pitching does work that the internal inertias do not see).

Kinetic and potential energies are computed here independently from the states — from masses,
inertias and the spring laws — so a closing balance checks that every force in the right-hand
side has its reaction and that the integration is accurate.
"""

from __future__ import annotations

import numpy as np

from dctval.model.body import corner_forces
from dctval.model.dmf import dmf_spring_energy
from dctval.model.layout import (
    AR_MC,
    AR_MESH,
    AR_MESHCOEF,
    AR_MK,
    AR_MPOS,
    C1,
    C2,
    D_OFF1,
    D_OFF2,
    D_SEL1,
    D_SEL2,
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
    MESH_GAMMA,
    MESH_K,
    MESH_ROW_OF_GEAR,
    MESH_RP,
    MESH_RW,
    MESH_Z,
    NR,
    O1,
    O2,
    OM,
    P_A,
    P_CGX,
    P_CGY,
    P_CGZ,
    P_DMF_K1,
    P_DMF_K2,
    P_DMF_K3,
    P_DMF_PHI1,
    P_DMF_PHI2,
    P_F0_F,
    P_F0_R,
    P_G,
    P_HS_K,
    P_HS_LASH,
    P_HUBZ_F,
    P_HUBZ_R,
    P_IB,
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
    PB,
    PRX,
    PX,
    PZ,
    TH,
    W0,
    WX,
    WZ,
    XB,
    ZB,
    Q,
    V,
)
from dctval.model.mounts import mount_forces
from dctval.model.wheel import backlash_twist

DISSIPATED = (E_CLUTCH1, E_CLUTCH2, E_DAMPERS, E_TYRE_Z, E_TYRE_X, E_ROLLING, E_AERO, E_BRAKE,
              E_SYNC)
INPUTS = (E_ENGINE, E_MESH_PARAM, E_FREE_FORCE, E_REACTION)


def kinetic_energy(y: np.ndarray, data) -> np.ndarray:
    """Kinetic energy [J] of every inertia and mass for states ``y`` (n × NY)."""
    p = data.p
    y = np.atleast_2d(y)
    om = y[:, OM:OM + NR]
    e = 0.5 * (om**2 * data.inertia).sum(axis=1)
    v = y[:, V:]
    e += 0.5 * p[P_MB] * (v[:, XB] ** 2 + v[:, ZB] ** 2) + 0.5 * p[P_IB] * v[:, PB] ** 2
    e += 0.5 * p[P_MP] * (v[:, PX:PX + 3] ** 2).sum(axis=1)
    w = v[:, PRX:PRX + 3]
    e += 0.5 * np.einsum("ni,ij,nj->n", w, data.pt_inertia, w)
    masses = np.array([p[P_MW_F], p[P_MW_F], p[P_MW_R], p[P_MW_R]])
    e += 0.5 * ((v[:, WX:WX + 4] ** 2 + v[:, WZ:WZ + 4] ** 2) * masses).sum(axis=1)
    return e


def potential_energy(y: np.ndarray, data) -> np.ndarray:
    """Potential energy [J]: gravity, DMF, meshes, half shafts, suspension, mounts."""
    p = data.p
    y = np.atleast_2d(y)
    q = y[:, Q:Q + 17]
    th = y[:, TH:TH + NR]
    g = p[P_G]
    masses = np.array([p[P_MW_F], p[P_MW_F], p[P_MW_R], p[P_MW_R]])
    e = g * (p[P_MB] * q[:, ZB] + p[P_MP] * q[:, PZ] + (q[:, WZ:WZ + 4] * masses).sum(axis=1))
    phi = th[:, F1] - th[:, F2]
    e += np.array([dmf_spring_energy(x, p[P_DMF_K1], p[P_DMF_K2], p[P_DMF_K3], p[P_DMF_PHI1],
                                     p[P_DMF_PHI2]) for x in phi])
    mesh = data.arrays[AR_MESH]
    coef = data.arrays[AR_MESHCOEF]
    order = np.arange(1, coef.shape[1] + 1)
    # mesh slots: the speed gear engaged on each input shaft (none while synchronising, with
    # the offset of its engagement), then the two final drives
    slots = ((G1, O1, y[:, D_SEL1], y[:, D_OFF1]), (G2, O2, y[:, D_SEL2], y[:, D_OFF2]),
             (O1, DF, None, None), (O2, DF, None, None))
    for j, (ip, iw, sel, off) in enumerate(slots):
        if sel is None:
            rows = np.full(len(y), j)
            off = np.zeros(len(y))
        else:
            rows = np.array(MESH_ROW_OF_GEAR)[np.clip(sel.astype(int), 0, 3)]
        engaged = np.ones(len(y), dtype=bool) if j >= 2 else sel > 0.5
        m = mesh[rows]
        base = m[:, MESH_Z] * th[:, ip] + m[:, MESH_GAMMA]
        k = m[:, MESH_K] + (coef[rows] * np.cos(base[:, None] * order)).sum(axis=1)
        delta = m[:, MESH_RP] * th[:, ip] - m[:, MESH_RW] * th[:, iw] - off
        e += np.where(engaged, 0.5 * k * delta**2, 0.0)
    for i in range(2):
        twist = np.array([backlash_twist(x, p[P_HS_LASH]) for x in th[:, DF] - th[:, W0 + i]])
        e += 0.5 * p[P_HS_K] * twist**2
    e += 0.5 * p[P_KS1] * (th[:, C1] - th[:, G1]) ** 2
    e += 0.5 * p[P_KS2] * (th[:, C2] - th[:, G2]) ** 2
    # suspension and mounts: the same kernels as the right-hand side
    a, L = p[P_A], p[P_L]
    vq = y[:, V:V + 17]
    cg = np.array([p[P_CGX], p[P_CGY], p[P_CGZ]])
    preload = np.array([p[P_MF0], p[P_MF1], p[P_MF2]])
    gen = np.empty(6)
    pos, km, cm = data.arrays[AR_MPOS], data.arrays[AR_MK], data.arrays[AR_MC]
    for n in range(len(q)):
        qn = q[n]
        vn = vq[n]
        for i in range(4):
            front = i < 2
            sx = a if front else a - L
            sz = p[P_HUBZ_F] if front else p[P_HUBZ_R]
            kz = p[P_KZ_F] if front else p[P_KZ_R]
            kx = p[P_KX_F] if front else p[P_KX_R]
            f0 = p[P_F0_F] if front else p[P_F0_R]
            e[n] += corner_forces(qn[XB], qn[ZB], qn[PB], vn[XB], vn[ZB], vn[PB], sx, sz,
                                  qn[WX + i], qn[WZ + i], vn[WX + i], vn[WZ + i], f0, kz, 0.0,
                                  kx, 0.0)[5]
        e[n] += mount_forces(np.ascontiguousarray(qn[PX:PX + 6]),
                             np.ascontiguousarray(vn[PX:PX + 6]), qn[XB], qn[ZB], qn[PB],
                             vn[XB], vn[ZB], vn[PB], cg, pos, km, cm, preload, gen,
                             p[P_MS_GAP], p[P_MS_K])[4]
    return e


def energy_balance(y: np.ndarray, data) -> dict[str, np.ndarray]:
    """Energy terms [J] over a run, relative to the first state.

    Returns
    -------
    dict
        ``input`` (engine + parametric + free force + housing reaction work), ``kinetic``,
        ``potential`` (changes since the start), ``dissipated``, ``residual`` = input −
        (kinetic + potential + dissipated), and ``engine``.
    """
    y = np.atleast_2d(y)
    ke = kinetic_energy(y, data)
    pe = potential_energy(y, data)
    work_in = y[:, list(INPUTS)].sum(axis=1)
    diss = y[:, list(DISSIPATED)].sum(axis=1)
    work_in = work_in - work_in[0]
    diss = diss - diss[0]
    d_ke = ke - ke[0]
    d_pe = pe - pe[0]
    return {
        "input": work_in,
        "engine": y[:, E_ENGINE] - y[0, E_ENGINE],
        "kinetic": d_ke,
        "potential": d_pe,
        "dissipated": diss,
        "residual": work_in - (d_ke + d_pe + diss),
    }
