"""Dual-mass flywheel (paper eq. 2, Fig. 1): three-stage piecewise-linear stiffness with end stop.

.. math::

    I_{f1}\\ddot\\theta_{f1} = T_1 - K_2(\\varphi) - C_2\\dot\\varphi, \\qquad
    I_{f2}\\ddot\\theta_{f2} = K_2(\\varphi) + C_2\\dot\\varphi - T_2, \\qquad
    \\varphi = \\theta_{f1} - \\theta_{f2}

with the spring torque K₂(φ) [N·m] odd in φ and piecewise linear (Fig. 1b): stiffness k₁ up to
|φ| = φ₁, k₂ up to φ₂, then the end stop k_stop. In the coupled model the primary mass carries the
crank train and the secondary mass the dual-clutch housing (the clutch master).

Hysteresis: the arc springs rub in their guides, so the measured torque–twist curve is a loop,
not a line. :func:`dmf_hysteresis_torque` adds that friction, T_h tanh(φ̇/ω_h), opposing the
twist rate: over a twist cycle of amplitude A it dissipates 4 T_h A (a Coulomb loop of height
2 T_h) — Schaper, Sawodny, Mahl & Blessing, "Modelling and torque estimation of an automotive
dual mass flywheel", American Control Conference 2009.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from dctval.core.errors import InputError
from dctval.model.declare import Param, ParamTable, Range, Subsystem


@njit(cache=True)
def dmf_spring_torque(phi: float, k1: float, k2: float, k3: float, phi1: float,
                      phi2: float) -> float:
    """Spring torque K₂(φ) [N·m] of the three-stage DMF at twist ``phi`` [rad].

    Stiffnesses k1, k2, k3 [N·m/rad], stage angles 0 < phi1 < phi2 [rad]; continuous and odd.
    """
    a = abs(phi)
    if a <= phi1:
        t = k1 * a
    elif a <= phi2:
        t = k1 * phi1 + k2 * (a - phi1)
    else:
        t = k1 * phi1 + k2 * (phi2 - phi1) + k3 * (a - phi2)
    return t if phi >= 0.0 else -t


@njit(cache=True)
def dmf_hysteresis_torque(rate: float, torque: float, speed: float) -> float:
    """Arc-spring friction torque [N·m] at twist rate ``rate`` [rad/s] (numba kernel).

    ``torque`` T_h [N·m] (half the loop's height), ``speed`` ω_h [rad/s] the reversal width:
    T_h tanh(φ̇/ω_h), odd in the rate, so it always dissipates.
    """
    if torque <= 0.0:
        return 0.0
    return torque * math.tanh(rate / speed)


@njit(cache=True)
def dmf_spring_energy(phi: float, k1: float, k2: float, k3: float, phi1: float,
                      phi2: float) -> float:
    """Potential energy [J] of the DMF springs at twist ``phi`` [rad]: ∫₀^φ K₂ dφ."""
    a = abs(phi)
    if a <= phi1:
        return 0.5 * k1 * a * a
    e1 = 0.5 * k1 * phi1 * phi1
    t1 = k1 * phi1
    if a <= phi2:
        d = a - phi1
        return e1 + t1 * d + 0.5 * k2 * d * d
    d2 = phi2 - phi1
    e2 = e1 + t1 * d2 + 0.5 * k2 * d2 * d2
    t2 = t1 + k2 * d2
    d = a - phi2
    return e2 + t2 * d + 0.5 * k3 * d * d


def _signals(v) -> list:
    return [("dmf_twist", v.th("F1") - v.th("F2"), "rad")]


@dataclass(frozen=True)
class DMFParams:
    """Dual-mass flywheel (paper eq. 2, Fig. 1): three-stage stiffness with an end stop.

    Attributes
    ----------
    primary_inertia
        I_f1 [kg·m²] (engine side, with the starter ring).
    secondary_inertia
        I_f2 [kg·m²] (with the dual-clutch housing: the clutch master side).
    stiffness
        Stage stiffnesses K₂ = (k₁, k₂, k_stop) [N·m/rad].
    stage_angles
        Twist where stage 2 and the end stop begin (φ₁, φ₂) [rad].
    damping
        C₂ [N·m·s/rad].
    hysteresis_torque
        Friction torque of the arc springs in their guides [N·m]: the hysteresis of the DMF's
        torque–twist curve (:func:`~dctval.model.dmf.dmf_hysteresis_torque`).
    hysteresis_speed
        Twist rate over which that friction reverses (tanh width) [rad/s].
    """

    primary_inertia: float
    secondary_inertia: float
    stiffness: tuple[float, ...]
    stage_angles: tuple[float, ...]
    damping: float
    hysteresis_torque: float
    hysteresis_speed: float

    _signed: ClassVar[tuple[str, ...]] = ()

    def validate(self, prefix: str, path: str | None) -> None:
        """Cross-field checks of the table read from TOML (each key's range is checked first)."""
        if len(self.stiffness) != 3 or len(self.stage_angles) != 2:
            raise InputError(path, "the DMF needs 3 stiffnesses and 2 stage angles",
                             f"key {prefix}stiffness")
        if not 0.0 < self.stage_angles[0] < self.stage_angles[1]:
            raise InputError(path, "stage angles must satisfy 0 < φ₁ < φ₂",
                             f"key {prefix}stage_angles")


#: The physical range of every key of ``[dmf]`` (:mod:`dctval.model.param_ranges`).
RANGES: dict[str, Range | tuple[Range, ...]] = {
    "dmf.primary_inertia": Range(0.01, 2.0, "kg·m²", "flywheel primary 0.05–0.3 kg·m²; 0 "
                                 "divides by zero"),
    "dmf.secondary_inertia": Range(0.005, 2.0, "kg·m²", "flywheel secondary with the clutch "
                                   "housing; 0 divides by zero"),
    "dmf.stiffness": Range(1.0, 1e6, "N·m/rad", "arc springs to the end stop; 0 leaves the "
                           "engine unconnected"),
    "dmf.stage_angles": Range(1e-3, math.pi, "rad", "within half a turn"),
    "dmf.damping": Range(0.0, 1000.0, "N·m·s/rad", "viscous equivalent of the arc springs' "
                         "friction"),
    "dmf.hysteresis_torque": Range(0.0, 200.0, "N·m", "arc-spring friction, a few to ~30 N·m "
                                   "(0: none)"),
    "dmf.hysteresis_speed": Range(1e-3, 100.0, "rad/s", "tanh width of the friction "
                                  "reversal; 0 divides by zero"),
}


#: The dual-mass flywheel's declaration (:mod:`dctval.model.declare`).
SUBSYSTEM = Subsystem(
    "dmf", "dual-mass flywheel: three-stage arc spring, damping, hysteresis (eq. 2)",
    params=(
        Param("P_I_F2", "kg·m²", "dmf.secondary_inertia", "DMF secondary + clutch housing"),
        Param("P_DMF_K1", "N·m/rad", "dmf.stiffness[0]"),
        Param("P_DMF_K2", "N·m/rad", "dmf.stiffness[1]"),
        Param("P_DMF_K3", "N·m/rad", "dmf.stiffness[2]"),
        Param("P_DMF_PHI1", "rad", "dmf.stage_angles[0]"),
        Param("P_DMF_PHI2", "rad", "dmf.stage_angles[1]"),
        Param("P_DMF_C", "N·m·s/rad", "dmf.damping"),
        Param("P_DMF_TH", "N·m", "dmf.hysteresis_torque", linearised=0.0),   # friction sliding
        Param("P_DMF_WH", "rad/s", "dmf.hysteresis_speed"),
    ),
    signals=_signals,
    potential=lambda v: np.array([dmf_spring_energy(x, v.p("P_DMF_K1"), v.p("P_DMF_K2"),
                                                    v.p("P_DMF_K3"), v.p("P_DMF_PHI1"),
                                                    v.p("P_DMF_PHI2"))
                                  for x in v.th("F1") - v.th("F2")]),
    tables=(ParamTable("dmf", DMFParams, RANGES),))
