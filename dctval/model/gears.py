"""Gear meshes with time-varying stiffness (paper eqs. 3–5).

The mesh stiffness along the line of action is a periodic function of the pinion angle θ₁ with
period 2π/Z₁ (one tooth pitch):

.. math::

   k_{12}(\\theta_1) = \\bar k_{12}
       + \\sum_{l\\ge1} a_l \\cos[l(Z_1\\theta_1 + \\gamma_{12})] \\qquad (3)

Over one mesh cycle a pair with contact ratio ε_α (1 < ε_α < 2) has one tooth pair in contact for
the fraction 2 − ε_α of the cycle (stiffness k_s) and two pairs for ε_α − 1 (2 k_s). With the
single-tooth zone centred at phase 0 that rectangular wave has the mean and cosine coefficients

.. math:: \\bar k_{12} = \\varepsilon_\\alpha k_s, \\qquad
   a_l = -\\frac{2 k_s \\sin[l\\pi(2 - \\varepsilon_\\alpha)]}{l\\pi} \\qquad (4')

(:func:`mesh_stiffness_coefficients`). **What we implement and why.** The paper's eq. (4) prints
:math:`a_l = -1.5 k_s \\sin[l\\pi(2-\\varepsilon_a)] l/\\pi`. Neither the factor 1.5 nor the l/π
follows from the single/double-tooth wave: the Fourier integral
:math:`\\frac1\\pi\\int w(\\varphi)\\cos(l\\varphi)\\,d\\varphi` of a step of height k_s over
|φ| < π(2 − ε) gives exactly 2 k_s sin(lπ(2 − ε))/(lπ) — decaying like 1/l, as a step's series
must, whereas l/π would grow without bound. We therefore use (4'), which reproduces the FFT of the
wave (tests/model/test_gears.py); 1.5 would understate the fluctuation by 25 %.

Mesh damping (5): :math:`c_{12} = 2\\zeta\\sqrt{\\bar k_{12} m_1 m_2/(m_1 + m_2)}` with the
equivalent masses m_i = I_i / r_i² [kg] of the two gears on their base radii.

The mesh force on the line of action is F = k(θ₁) δ + c δ̇ with the mesh deflection
δ = r₁θ₁ − r₂θ₂ (angles in the drive sense, so the wheel turns the other way physically).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from dctval.core.errors import InputError
from dctval.model.declare import Array, Energy, Output, Param, ParamTable, Range, Subsystem


def mesh_stiffness_coefficients(k_single: float, contact_ratio: float,
                                harmonics: int) -> tuple[float, np.ndarray]:
    """Mean stiffness k̄ [N/m] and cosine coefficients a_l [N/m], l = 1 … ``harmonics``.

    Parameters
    ----------
    k_single
        Single-tooth-pair stiffness k_s [N/m].
    contact_ratio
        ε_α, 1 < ε_α < 2 [1].
    harmonics
        Number of coefficients.
    """
    order = np.arange(1, harmonics + 1, dtype=np.float64)
    a = -2.0 * k_single * np.sin(order * np.pi * (2.0 - contact_ratio)) / (order * np.pi)
    return contact_ratio * k_single, a


def stiffness_wave(phase: np.ndarray, k_single: float, contact_ratio: float) -> np.ndarray:
    """The rectangular single/double-tooth stiffness [N/m] at mesh phase ``phase`` [rad].

    k_s where the wrapped phase lies within ±π(2 − ε_α) (one pair in contact), 2 k_s elsewhere.
    """
    wrapped = np.angle(np.exp(1j * np.asarray(phase, dtype=np.float64)))
    single = np.abs(wrapped) < np.pi * (2.0 - contact_ratio)
    return np.where(single, k_single, 2.0 * k_single)


@njit(cache=True)
def mesh_stiffness(theta1: float, teeth: float, gamma: float, k_mean: float,
                   coeffs: np.ndarray) -> tuple[float, float]:
    """Mesh stiffness k(θ₁) [N/m] (eq. 3) and its derivative dk/dθ₁ [N/(m·rad)] (kernel).

    ``coeffs`` [N/m]: the Fourier coefficients a_l, l = 1 … n. The right-hand side's
    :func:`mesh_stiffness_row` on a one-row table (the same arithmetic, so tests of this
    function test the kernel the model runs).
    """
    return mesh_stiffness_row(theta1, teeth, gamma, k_mean,
                              np.ascontiguousarray(coeffs).reshape((1, coeffs.shape[0])), 0)


@njit(cache=True)
def mesh_stiffness_row(theta1: float, teeth: float, gamma: float, k_mean: float,
                       coeffs: np.ndarray, row: int) -> tuple[float, float]:
    """Mesh stiffness k(θ₁) [N/m] (eq. 3) and dk/dθ₁ [N/(m·rad)] with the Fourier coefficients
    [N/m] of row ``row`` of the 2-D ``coeffs`` (kernel; indexes the table in place, no row view).

    The harmonics cos(lφ), sin(lφ) come from the angle-addition recurrence, so one cosine and
    one sine are evaluated per call whatever the number of terms.
    """
    base = teeth * theta1 + gamma
    c1 = math.cos(base)
    s1 = math.sin(base)
    c = c1
    s = s1
    k = k_mean
    dk = 0.0
    for i in range(coeffs.shape[1]):
        lf = i + 1.0
        k += coeffs[row, i] * c
        dk -= coeffs[row, i] * lf * teeth * s
        c, s = c * c1 - s * s1, s * c1 + c * s1
    return k, dk


def mesh_damping(k_mean: float, m1: float, m2: float, zeta: float) -> float:
    """Mesh damping c₁₂ [N·s/m] of eq. 5 from k̄ [N/m], equivalent masses [kg] and ζ [1]."""
    return 2.0 * zeta * math.sqrt(k_mean * m1 * m2 / (m1 + m2))


#: row of ``AR_MESH`` of each speed gear (index: gear 1 … 3; entry 0 unused); rows: 0 first,
#: 1 second, 2 final drive 1, 3 final drive 2, 4 third
MESH_ROW_OF_GEAR = (0, 0, 1, 4)
#: columns of the ``AR_MESH`` rows
MESH_RP, MESH_RW, MESH_Z, MESH_GAMMA, MESH_K, MESH_C = range(6)
#: (pinion, wheel) inertias of the rows of ``AR_MESH``: 1st, 2nd, final drive 1, final drive 2,
#: 3rd (the rows of the gears: :data:`dctval.model.layout.MESH_ROW_OF_GEAR`)
MESH_PAIRS = (("G1", "O1"), ("G2", "O2"), ("O1", "DF"), ("O2", "DF"), ("G1", "O1"))
_MESH_INERTIA = {"G1": "P_I_G1", "G2": "P_I_G2", "O1": "P_I_O1", "O2": "P_I_O2",
                 "DF": "P_I_DF"}


def _derive(ctx) -> dict:
    """Mesh rows (r_p, r_w, z, γ, k̄, c) and stiffness harmonics of every mesh (eqs. 3–5)."""
    g = ctx.params.gears
    meshes = (g.first, g.second, g.final1, g.final2, g.third)
    n_h = max(m.harmonics for m in meshes)
    mesh = np.zeros((len(meshes), 6))
    coef = np.zeros((len(meshes), n_h))
    for j, (m, (ip, iw)) in enumerate(zip(meshes, MESH_PAIRS)):
        k_mean, a_l = mesh_stiffness_coefficients(m.single_tooth_stiffness, m.contact_ratio,
                                                  m.harmonics)
        rp, rw = m.pinion_radius, m.wheel_radius
        m1 = ctx[_MESH_INERTIA[ip]] / rp**2
        m2 = ctx[_MESH_INERTIA[iw]] / rw**2
        mesh[j] = (rp, rw, m.teeth_pinion, m.phase, k_mean,
                   mesh_damping(k_mean, m1, m2, m.damping_ratio))
        coef[j, :m.harmonics] = a_l
    return {"AR_MESH": mesh, "AR_MESHCOEF": coef}


def _potential(v) -> np.ndarray:
    """Mesh potential ½ k(θ) δ² of the gear engaged on each input shaft (none while
    synchronising, with the offset of its engagement) and of the two final drives."""
    n = v.states.shape[0]
    mesh = v.data.arrays[v.index("AR_MESH")]
    coef = v.data.arrays[v.index("AR_MESHCOEF")]
    order = np.arange(1, coef.shape[1] + 1)
    e = np.zeros(n)
    slots = (("G1", "O1", v.y("D_SEL1"), v.y("D_OFF1")), ("G2", "O2", v.y("D_SEL2"),
                                                           v.y("D_OFF2")),
             ("O1", "DF", None, None), ("O2", "DF", None, None))
    for j, (ip, iw, sel, off) in enumerate(slots):
        if sel is None:
            rows = np.full(n, j)
            off = np.zeros(n)
        else:
            rows = np.array(MESH_ROW_OF_GEAR)[np.clip(sel.astype(int), 0, 3)]
        engaged = np.ones(n, dtype=bool) if j >= 2 else sel > 0.5
        m = mesh[rows]
        base = m[:, MESH_Z] * v.th(ip) + m[:, MESH_GAMMA]
        k = m[:, MESH_K] + (coef[rows] * np.cos(base[:, None] * order)).sum(axis=1)
        delta = m[:, MESH_RP] * v.th(ip) - m[:, MESH_RW] * v.th(iw) - off
        e += np.where(engaged, 0.5 * k * delta**2, 0.0)
    return e


_ANGLE = Range(-100.0, 100.0, "rad", "an angle; beyond ±100 rad it is a typo")
_INERTIA_SHAFT = Range(1e-4, 1.0, "kg·m²", "shafts and gears of a car transmission "
                       "(Simscape 0.0009–0.008); 0 divides by zero")


@dataclass(frozen=True)
class MeshParams:
    """One gear mesh (paper eqs. 3–5).

    Attributes
    ----------
    teeth_pinion, teeth_wheel
        Z₁, Z₂ [1]; the ratio is Z₂/Z₁.
    pinion_radius
        Base radius of the pinion [m]; the wheel's is pinion_radius·Z₂/Z₁.
    single_tooth_stiffness
        k_s [N/m].
    contact_ratio
        Transverse contact ratio ε_α (1 < ε_α < 2) [1].
    damping_ratio
        ζ of eq. 5 [1].
    harmonics
        Number of Fourier terms of the stiffness [1].
    phase
        γ₁₂ [rad].
    """

    teeth_pinion: int
    teeth_wheel: int
    pinion_radius: float
    single_tooth_stiffness: float
    contact_ratio: float
    damping_ratio: float
    harmonics: int
    phase: float

    _signed: ClassVar[tuple[str, ...]] = ("phase",)

    @property
    def ratio(self) -> float:
        """Speed ratio Z₂/Z₁ [1]."""
        return self.teeth_wheel / self.teeth_pinion

    @property
    def wheel_radius(self) -> float:
        """Base radius of the wheel [m]."""
        return self.pinion_radius * self.ratio

    def validate(self, prefix: str, path: str | None) -> None:
        """Cross-field checks of the table read from TOML (each key's range is checked first)."""
        if not 1.0 < self.contact_ratio < 2.0:
            raise InputError(path, f"contact_ratio must lie in (1, 2), got {self.contact_ratio}",
                             f"key {prefix}contact_ratio")


@dataclass(frozen=True)
class GearParams:
    """The gear train of Fig. 6: 1st on clutch 1, 2nd pre-selected on clutch 2, two final drives.

    Attributes
    ----------
    first, second
        The engaged 1st and pre-selected 2nd gear meshes (input shaft → output shaft).
    third
        3rd gear on input shaft 1 → output shaft 1 (selected by the synchroniser when the
        shift strategy pre-selects it, :mod:`dctval.model.shift`).
    final1, final2
        Final-drive meshes of output shafts 1 and 2 onto the differential ring gear.
    input_inertia
        (input shaft 1, input shaft 2) with their pinions [kg·m²].
    output_inertia
        (output shaft 1, output shaft 2) with their gear wheels [kg·m²].
    differential_inertia
        Ring gear and differential [kg·m²].
    """

    first: MeshParams
    second: MeshParams
    third: MeshParams
    final1: MeshParams
    final2: MeshParams
    input_inertia: tuple[float, ...]
    output_inertia: tuple[float, ...]
    differential_inertia: float

    _signed: ClassVar[tuple[str, ...]] = ()


#: The physical range of every key of ``[gears]`` (:mod:`dctval.model.param_ranges`).
RANGES: dict[str, Range | tuple[Range, ...]] = {
    "gears.*.teeth_pinion": Range(5, 200, "1", "real pinions"),
    "gears.*.teeth_wheel": Range(5, 300, "1", "real gear wheels"),
    "gears.*.pinion_radius": Range(0.005, 0.3, "m", "base radii of car gears"),
    "gears.*.single_tooth_stiffness": Range(1e6, 1e10, "N/m", "mesh stiffness ~1e8 N/m "
                                            "(FIELD_NOTES); 0 disconnects the gear"),
    "gears.*.contact_ratio": Range(1.0, 2.0, "1", "spur and helical gears"),
    "gears.*.damping_ratio": Range(0.0, 1.0, "1", "mesh damping 0.03–0.17 (paper)"),
    "gears.*.harmonics": Range(1, 64, "1", "Fourier terms of eq. 3"),
    "gears.*.phase": _ANGLE,
    "gears.input_inertia": _INERTIA_SHAFT,
    "gears.output_inertia": _INERTIA_SHAFT,
    "gears.differential_inertia": Range(1e-3, 5.0, "kg·m²", "ring gear and case; 0 divides "
                                        "by zero"),
}


#: The gear meshes' declaration (:mod:`dctval.model.declare`).
SUBSYSTEM = Subsystem(
    "gears", "gear meshes with time-varying stiffness (eqs. 3–5), shafts and differential",
    params=(
        Param("P_I_G1", "kg·m²", "gears.input_inertia[0]", "input shaft 1 with its pinions"),
        Param("P_I_G2", "kg·m²", "gears.input_inertia[1]", "input shaft 2 with its pinions"),
        Param("P_I_O1", "kg·m²", "gears.output_inertia[0]"),
        Param("P_I_O2", "kg·m²", "gears.output_inertia[1]"),
        Param("P_I_DF", "kg·m²", "gears.differential_inertia"),
    ),
    outputs=(Output("A_MESH1", "N", "mesh force of the gear engaged on input shaft 1"),),
    energy=(Energy("E_MESH_PARAM", "mesh_parametric", "input",
                   "work of the time-varying mesh stiffness ½ k̇ δ²"),),
    arrays=(Array("AR_MESH", "mesh rows: r_p, r_w [m], z [1], γ [rad], k̄ [N/m], c [N·s/m]"),
            Array("AR_MESHCOEF", "mesh stiffness harmonics [N/m] per row")),
    derive=_derive, potential=_potential,
    signals=lambda v: [("mesh1_force", v.aux("A_MESH1"), "N")],
    tables=(ParamTable("gears", GearParams, RANGES),))
