"""The powertrain as a 6-DOF rigid body on three mounts (paper eqs. 6–12, 19–23).

Generalised coordinates q = (x_p, y_p, z_p, θ_xp, θ_yp, θ_zp) of the powertrain CG (small
rotations). Lagrange's equation (6) with the kinetic energy ½ q̇ᵀ M q̇ (7–8, M = diag(m_p) ⊕ the
inertia tensor with its products), the mount potential ½ Σ Δᵢᵀ Kᵢ Δᵢ (9–10) and the dissipation
½ Σ Δ̇ᵢᵀ Cᵢ Δ̇ᵢ (11–12) gives

.. math:: M\\ddot q = \\sum_i T_i^\\mathsf{T} f_i + F_{exc}, \\qquad
   f_i = f_{0,i} - K_i \\Delta_i - C_i \\dot\\Delta_i

where Δᵢ is the deflection of mount i — the motion of its powertrain-side point
(x_p, y_p, z_p) + θ × rᵢ minus that of its body-side point (the body moves in x, z and pitch) —
and f₀ the static preload that carries the powertrain's weight. The body receives −fᵢ at the same
point: this is the coupling of eqs. (21)–(23) (F_mou, the mount force on the vehicle).

The excitation F_exc of eqs. (19)–(20): the reaction of the driveline on the housing about the
crank axis y (engine torque, gear reactions, half-shaft torques: eq. 22's
T_p = T_e' + Σ T_gear + T_B, computed in :mod:`dctval.model.assembly` as the half-shaft torques
minus the rate of change of the internal angular momentum) and the free reciprocating force
:func:`~dctval.model.engine.reciprocating_force` along the tilted cylinder axis, acting at the
centre of cylinders 2–3 (its lever A gives the moments of eq. 20).

**Deviation from the paper's eq. 20/23.** The paper writes the reaction torque about x and uses
sin/cos of the installation angle for y/z forces; for a transverse engine the crank axis is the
vehicle's y axis, so here the reaction torque acts about y and the installation angle tilts the
cylinder axis in the x–z plane. The moments follow from r × F rather than the paper's F·A terms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from dctval.model.declare import Array, Energy, Output, Param, ParamTable, Range, Subsystem


def mount_preloads(positions: np.ndarray, weight: float) -> np.ndarray:
    """Static vertical mount forces [N] carrying ``weight`` [N] with no moment about the CG.

    Solves Σ fᵢ = W, Σ fᵢ yᵢ = 0, Σ fᵢ xᵢ = 0 for the three mounts at ``positions`` (3×3, [m],
    relative to the powertrain CG).
    """
    p = np.asarray(positions, dtype=np.float64)
    a = np.vstack([np.ones(3), p[:, 1], p[:, 0]])
    return np.linalg.solve(a, np.array([weight, 0.0, 0.0]))


def inertia_tensor(ixx: float, iyy: float, izz: float, ixy: float, iyz: float,
                   izx: float) -> np.ndarray:
    """The 3×3 inertia matrix [kg·m²] of eq. 8 (products enter with a minus sign)."""
    return np.array([[ixx, -ixy, -izx], [-ixy, iyy, -iyz], [-izx, -iyz, izz]])


@njit(cache=True)
def end_stop_force(deflection: float, gap: float, stiffness: float) -> tuple[float, float]:
    """Progressive end stop: restoring force [N] and energy [J] at ``deflection`` [m].

    k_e (|Δ| − gap)³ sign Δ beyond ``gap`` [m], 0 inside (``stiffness`` k_e [N/m³]); the energy
    is k_e (|Δ| − gap)⁴ / 4. The cubic law is the snubber's hardening (force grows with the
    cube of the penetration, stiffness with its square) — the progressive end stops of
    engine mounts in Yu, Peelamedu, Naganathan & Dukkipati, "Automotive vehicle engine
    mounting systems: a survey", J. Dyn. Sys. Meas. Control 123 (2001) 186–194.
    """
    over = abs(deflection) - gap
    if over <= 0.0:
        return 0.0, 0.0
    f = stiffness * over * over * over
    return (f if deflection > 0.0 else -f), 0.25 * stiffness * over**4


@njit(cache=True)
def mount_forces(q: np.ndarray, qd: np.ndarray, xb: float, zb: float, pb: float, vxb: float,
                 vzb: float, wb: float, cg: np.ndarray, positions: np.ndarray,
                 stiffness: np.ndarray, damping: np.ndarray, preload: np.ndarray,
                 gen: np.ndarray, stop_gap: float = 1.0, stop_stiffness: float = 0.0
                 ) -> tuple[float, float, float, float, float]:
    """Mount forces on the powertrain and the body (numba kernel): :func:`mount_forces_rot`
    with cos/sin of the body pitch ``pb`` and of the powertrain pitch ``q[4]`` taken here (the
    model's right-hand side shares them with the corners and the free force)."""
    return mount_forces_rot(math.cos(pb), math.sin(pb), math.cos(q[4]), math.sin(q[4]), q, 0,
                            qd, 0, xb, zb, vxb, vzb, wb, cg, 0, positions, stiffness, damping,
                            preload, 0, gen, 0, stop_gap, stop_stiffness)


@njit(cache=True)
def mount_forces_rot(cb: float, sb: float, cp: float, sp: float, q: np.ndarray, iq: int,
                     qd: np.ndarray, iv: int, xb: float, zb: float, vxb: float, vzb: float,
                     wb: float, cg: np.ndarray, icg: int, positions: np.ndarray,
                     stiffness: np.ndarray, damping: np.ndarray, preload: np.ndarray, ipre: int,
                     gen: np.ndarray, ig: int, stop_gap: float,
                     stop_stiffness: float) -> tuple[float, float, float, float, float]:
    """Mount forces on the powertrain and the body (numba kernel).

    Pitch rotations are exact (the powertrain and the body pitch with the road by up to the
    grade's angle); the powertrain's roll and yaw are small angles. The deflection of mount i in
    body axes is Δᵢ = R(θ_b)ᵀ (P + rᵢ' − C) − sᵢ (P, C the powertrain and body CGs, rᵢ' the mount
    point rotated with the powertrain, sᵢ = cg + rᵢ its body-side point) and every generalised
    force is f·∂Δ/∂q, so the mount energy ½ Δᵀ K Δ − f₀·Δ is exactly conserved.

    Parameters
    ----------
    cb, sb, cp, sp
        cos and sin of the body pitch θ_b and of the powertrain pitch θ_yp = ``q[4]`` [rad].
    q, qd
        Powertrain displacement (x, y, z [m], θx, θy, θz [rad]) and velocity.
    xb, zb, vxb, vzb, wb
        Body CG displacement [m], its rates and the pitch rate [rad/s].
    cg
        Powertrain CG relative to the body CG at rest [m] (3).
    positions, stiffness, damping
        Mount points relative to the powertrain CG [m], per-axis K [N/m], C [N·s/m] (3×3 each),
        axes fixed in the body.
    preload
        Static preload of each mount along the body's z axis [N] (3).
    iq, iv, icg, ipre, ig
        Offsets of the six coordinates in ``q`` and of the velocities in ``qd``, of the CG
        offset in ``cg``, the preloads in ``preload`` and the generalised force in ``gen``
        (the right-hand side passes its state and scratch vectors whole: no array views).
    stop_gap, stop_stiffness
        Progressive end stop of every mount axis: beyond |Δ| = ``stop_gap`` [m] a force
        k_e (|Δ| − gap)³ [N] (``stop_stiffness`` k_e [N/m³]) adds to the linear spring, with the
        energy k_e (|Δ| − gap)⁴ / 4 (:func:`end_stop_force`).
    gen
        Output: generalised force on the powertrain (Fx, Fy, Fz [N], Mx, My, Mz [N·m]) (6),
        overwritten.

    Returns
    -------
    fx_body, fz_body, my_body, power_damping, energy
        Force [N] and generalised pitch moment [N·m] of the mounts on the body, the power
        dissipated in the mount dampers [W] and the potential energy of the mounts [J].
    """
    for k in range(6):
        gen[ig + k] = 0.0
    fxb = 0.0
    fzb = 0.0
    myb = 0.0
    pdiss = 0.0
    energy = 0.0
    for i in range(3):
        rx = positions[i, 0]
        ry = positions[i, 1]
        rz = positions[i, 2]
        sx = cg[icg + 0] + rx
        sy = cg[icg + 1] + ry
        sz = cg[icg + 2] + rz
        # mount point on the powertrain: R_y(θy) r + (θx, 0, θz) × r, and its rate
        rpx = cp * rx + sp * rz - q[iq + 5] * ry
        rpy = ry + q[iq + 5] * rx - q[iq + 3] * rz
        rpz = -sp * rx + cp * rz + q[iq + 3] * ry
        jx = -sp * rx + cp * rz          # ∂r'/∂θy
        jz = -cp * rx - sp * rz
        vrx = qd[iv + 4] * jx - qd[iv + 5] * ry
        vry = qd[iv + 5] * rx - qd[iv + 3] * rz
        vrz = qd[iv + 4] * jz + qd[iv + 3] * ry
        dx = cg[icg + 0] + q[iq + 0] - xb + rpx
        dy = cg[icg + 1] + q[iq + 1] + rpy
        dz = cg[icg + 2] + q[iq + 2] - zb + rpz
        ddx = qd[iv + 0] - vxb + vrx
        ddy = qd[iv + 1] + vry
        ddz = qd[iv + 2] - vzb + vrz
        bx = cb * dx - sb * dz - sx
        by = dy - sy
        bz = sb * dx + cb * dz - sz
        vbx = cb * ddx - sb * ddz - wb * (bz + sz)
        vby = ddy
        vbz = sb * ddx + cb * ddz + wb * (bx + sx)
        fbx = -stiffness[i, 0] * bx - damping[i, 0] * vbx
        fby = -stiffness[i, 1] * by - damping[i, 1] * vby
        fbz = preload[ipre + i] - stiffness[i, 2] * bz - damping[i, 2] * vbz
        if stop_stiffness > 0.0:
            sx_f, sx_e = end_stop_force(bx, stop_gap, stop_stiffness)
            sy_f, sy_e = end_stop_force(by, stop_gap, stop_stiffness)
            sz_f, sz_e = end_stop_force(bz, stop_gap, stop_stiffness)
            fbx -= sx_f
            fby -= sy_f
            fbz -= sz_f
            energy += sx_e + sy_e + sz_e
        pdiss += damping[i, 0] * vbx * vbx + damping[i, 1] * vby * vby + damping[i, 2] * vbz * vbz
        energy += (0.5 * (stiffness[i, 0] * bx * bx + stiffness[i, 1] * by * by
                          + stiffness[i, 2] * bz * bz) - preload[ipre + i] * bz)
        fx = cb * fbx + sb * fbz
        fy = fby
        fz = -sb * fbx + cb * fbz
        gen[ig + 0] += fx
        gen[ig + 1] += fy
        gen[ig + 2] += fz
        gen[ig + 3] += ry * fz - rz * fy
        gen[ig + 4] += fx * jx + fz * jz
        gen[ig + 5] += rx * fy - ry * fx
        fxb -= fx
        fzb -= fz
        myb += -fbx * (bz + sz) + fbz * (bx + sx)
    return fxb, fzb, myb, pdiss, energy


def _derive(ctx) -> dict:
    """Mount preloads of the powertrain at rest, the mount arrays and the inertia tensor."""
    from dctval.model.resistance import GRAVITY

    mo = ctx.params.mounts
    positions = np.asarray(mo.positions, dtype=np.float64)
    preload = mount_preloads(positions, mo.mass * GRAVITY)
    pt_i = inertia_tensor(*mo.inertia)
    return {"P_MF0": preload[0], "P_MF1": preload[1], "P_MF2": preload[2],
            "AR_MPOS": positions, "AR_MK": mo.stiffness, "AR_MC": mo.damping,
            "AR_PTINV": np.linalg.inv(pt_i), "pt_inertia": pt_i}


def _signals(v) -> list:
    return [
        ("mount_force_x", v.aux("A_MOUNT_FX"), "N"),
        ("mount_force_z", v.aux("A_MOUNT_FZ"), "N"),
        ("housing_reaction_torque", v.aux("A_PT_MY"), "N·m"),
        ("powertrain_x", v.q("PX"), "m"),
        ("powertrain_z", v.q("PZ"), "m"),
        ("powertrain_pitch", v.q("PRY"), "rad"),
    ]


def _kinetic(v) -> np.ndarray:
    w = v.block("V", "PRX", 3)
    return (0.5 * v.p("P_MP") * (v.block("V", "PX", 3) ** 2).sum(axis=1)
            + 0.5 * np.einsum("ni,ij,nj->n", w, v.data.pt_inertia, w))


def _potential(v) -> np.ndarray:
    """Powertrain gravity and the mounts' spring energy (the same kernel as the RHS)."""
    e = v.p("P_G") * v.p("P_MP") * v.q("PZ")
    q = v.block("Q", 0, 17)
    vq = v.block("V", 0, 17)
    xb, zb, pb, px = v.index("XB"), v.index("ZB"), v.index("PB"), v.index("PX")
    cg = np.array([v.p("P_CGX"), v.p("P_CGY"), v.p("P_CGZ")])
    preload = np.array([v.p("P_MF0"), v.p("P_MF1"), v.p("P_MF2")])
    gen = np.empty(6)
    arrays = v.data.arrays
    pos, km, cm = (arrays[v.index("AR_MPOS")], arrays[v.index("AR_MK")],
                   arrays[v.index("AR_MC")])
    for n in range(len(q)):
        qn = q[n]
        vn = vq[n]
        e[n] += mount_forces(np.ascontiguousarray(qn[px:px + 6]),
                             np.ascontiguousarray(vn[px:px + 6]), qn[xb], qn[zb], qn[pb],
                             vn[xb], vn[zb], vn[pb], cg, pos, km, cm, preload, gen,
                             v.p("P_MS_GAP"), v.p("P_MS_K"))[4]
    return e


@dataclass(frozen=True)
class MountParams:
    """The powertrain as a 6-DOF rigid body on three mounts (eqs. 6–12, 19–23).

    Attributes
    ----------
    mass
        Powertrain mass m_p (engine + DCT) [kg].
    inertia
        Inertia tensor about its CG (Ixx, Iyy, Izz, Ixy, Iyz, Izx) [kg·m²].
    cg
        Powertrain CG relative to the body CG (x forward, y left, z up) [m].
    positions
        Mount points relative to the powertrain CG, one (x, y, z) per mount [m].
    stiffness
        Per-axis stiffness (k_u, k_v, k_w) per mount [N/m].
    damping
        Per-axis damping (c_u, c_v, c_w) per mount [N·s/m].
    end_stop_gap
        Deflection at which each mount's end stop (snubber) starts [m].
    end_stop_stiffness
        Cubic coefficient of the progressive end stop, F = k_e (|Δ| − gap)³ [N/m³].
    """

    mass: float
    inertia: tuple[float, ...]
    cg: tuple[float, ...]
    positions: tuple[tuple[float, ...], ...]
    stiffness: tuple[tuple[float, ...], ...]
    damping: tuple[tuple[float, ...], ...]
    end_stop_gap: float
    end_stop_stiffness: float

    _signed: ClassVar[tuple[str, ...]] = ("inertia", "cg", "positions")


#: The physical range of every key of ``[mounts]`` (:mod:`dctval.model.param_ranges`).
RANGES: dict[str, Range | tuple[Range, ...]] = {
    "mounts.mass": Range(10.0, 2000.0, "kg", "powertrains 100–300 kg; 0 divides by zero"),
    "mounts.inertia": (
        *(Range(0.05, 500.0, "kg·m²", "principal moments of a powertrain (a few kg·m²); 0 "
                "divides by zero"),) * 3,
        *(Range(-500.0, 500.0, "kg·m²", "products of inertia"),) * 3),
    "mounts.cg": Range(-5.0, 5.0, "m", "within the car"),
    "mounts.positions": Range(-3.0, 3.0, "m", "within the powertrain's reach"),
    "mounts.stiffness": Range(100.0, 1e8, "N/m", "rubber mounts 16–400 kN/m per axis; 0 "
                              "leaves the powertrain unsupported"),
    "mounts.damping": Range(0.0, 1e6, "N·s/m", "mount damping"),
    "mounts.end_stop_gap": Range(1e-4, 0.1, "m", "snubber clearance, mm to a few cm"),
    "mounts.end_stop_stiffness": Range(0.0, 1e14, "N/m³", "cubic snubber coefficient "
                                       "(0: no end stop)"),
}


#: The powertrain mounts' declaration (:mod:`dctval.model.declare`).
SUBSYSTEM = Subsystem(
    "mounts", "the powertrain on three mounts with end stops (eqs. 6–12, 19–23)",
    params=(
        Param("P_MP", "kg", "mounts.mass"),
        Param("P_CGX", "m", "mounts.cg[0]"),
        Param("P_CGY", "m", "mounts.cg[1]"),
        Param("P_CGZ", "m", "mounts.cg[2]"),
        Param("P_MS_GAP", "m", "mounts.end_stop_gap"),
        Param("P_MS_K", "N/m", "mounts.end_stop_stiffness"),
        Param("P_MF0", "N", None, "static preload of mount 1"),
        Param("P_MF1", "N", None, "static preload of mount 2"),
        Param("P_MF2", "N", None, "static preload of mount 3"),
    ),
    outputs=(
        Output("A_MOUNT_FX", "N", "mount force on the body, x"),
        Output("A_MOUNT_FZ", "N", "mount force on the body, z"),
        Output("A_PT_MY", "N·m", "driveline reaction torque on the housing about y"),
    ),
    energy=(Energy("E_REACTION", "housing_reaction", "input",
                   "work of the driveline's reaction on the moving housing"),),
    arrays=(Array("AR_MPOS", "mount positions [m]"), Array("AR_MK", "mount stiffness [N/m]"),
            Array("AR_MC", "mount damping [N·s/m]"),
            Array("AR_PTINV", "inverse inertia tensor of the powertrain [1/(kg·m²)]")),
    derive=_derive, signals=_signals, kinetic=_kinetic, potential=_potential,
    tables=(ParamTable("mounts", MountParams, RANGES),))
