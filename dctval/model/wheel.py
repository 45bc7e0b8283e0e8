"""Transient longitudinal slip of the tyre (relaxation length), for standstill and launch.

The steady slip s = (ωR − v)/|v| is 0/0 at standstill, where a launch starts. A first-order
relaxation model (Pacejka, *Tyre and Vehicle Dynamics*, ch. 7) replaces it: the longitudinal
deflection u [m] of the contact patch obeys

.. math:: \\dot u = v_s - \\frac{|v|}{\\sigma} u, \\qquad v_s = \\omega R_l - v

(v_s slip speed [m/s], σ relaxation length [m]); the transient slip κ = u/σ → v_s/|v| in steady
rolling, so the traction is the adhesion curve of the surface at κ times the normal load from
the vertical model:

.. math:: F_x = \\mu\\!\\left(\\kappa + \\tau_d \\dot u/\\sigma\\right) F_z

with a damping time τ_d active at low speed only (it keeps the standstill tyre spring from
ringing). At standstill the tyre is a spring of stiffness ≈ μ'(0) F_z / σ, so braked wheels hold a
car on a slope exactly; |u| is held at σ (|κ| ≤ 1) while the wheel spins up.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from dctval.model.declare import Output, Param, ParamTable, Range, Subsystem
from dctval.model.surfaces import adhesion_coefficient

#: Speed [m/s] below which the low-speed damping of the tyre deflection fades in.
LOW_SPEED = 1.0


@njit(cache=True)
def deflection_rate(u: float, v_slip: float, v: float, sigma: float) -> float:
    """du/dt [m/s] of the tyre deflection ``u`` [m], saturating at |u| = σ."""
    rate = v_slip - abs(v) * u / sigma
    if u >= sigma and rate > 0.0:
        return 0.0
    if u <= -sigma and rate < 0.0:
        return 0.0
    return rate


@njit(cache=True)
def longitudinal_force(u: float, u_rate: float, v: float, f_normal: float, sigma: float,
                       tau_d: float, c1: float, c2: float, c3: float) -> tuple[float, float]:
    """Traction F_x [N] and the transient slip κ [1] (numba kernel).

    Parameters
    ----------
    u, u_rate
        Tyre deflection [m] and its rate [m/s].
    v
        Speed of the wheel centre along the road [m/s].
    f_normal
        Normal load [N] (≤ 0 when lifted off gives no force).
    sigma, tau_d
        Relaxation length [m]; low-speed damping time [s].
    c1, c2, c3
        Burckhardt coefficients of the surface [1].
    """
    w = 1.0 - abs(v) / LOW_SPEED
    if w < 0.0:
        w = 0.0
    kappa = u / sigma
    arg = kappa + w * tau_d * u_rate / sigma
    fn = f_normal if f_normal > 0.0 else 0.0
    return adhesion_coefficient(arg, c1, c2, c3) * fn, kappa


@njit(cache=True)
def backlash_twist(twist: float, lash: float) -> float:
    """Twist [rad] that loads a shaft with total ``lash`` [rad] in its drive (numba kernel).

    Dead zone: 0 while |twist| ≤ lash/2 (the teeth or splines are apart), twist ∓ lash/2 in
    contact. The shaft's spring and damper act only in contact, so closing the gap is an
    impact (the spring takes the relative speed up at once) and the potential energy is
    ½ k (twist ∓ lash/2)². Lumping the lash between gearbox and wheel in the half shaft
    follows Lagerberg & Egardt, "Backlash estimation with application to automotive
    powertrains", IEEE Trans. Control Syst. Technol. 15 (2007) 483–493.
    """
    half = 0.5 * lash
    if twist > half:
        return twist - half
    if twist < -half:
        return twist + half
    return 0.0


def _derive(ctx) -> dict:
    """The rotational inertias [kg·m²] in the topology's order (F1 … W3)."""
    names = ("P_I_F1", "P_I_F2", "P_I_C1", "P_I_C2", "P_I_G1", "P_I_G2", "P_I_O1", "P_I_O2",
             "P_I_DF")
    return {"inertia": np.array([ctx[n] for n in names] + [ctx["P_I_W"]] * 4)}


def _signals(v) -> list:
    # wheel speed sensors: ω times the rolling radius under the static load (what an ESP's
    # calibrated dynamic radius gives)
    r_front, r_rear = v.data.reference[0, 1], v.data.reference[2, 1]
    return [
        ("wheel_speed_fl", v.om("W0") * r_front, "m/s"),
        ("wheel_speed_fr", v.om("W1") * r_front, "m/s"),
        ("wheel_speed_rl", v.om("W2") * r_rear, "m/s"),
        ("wheel_speed_rr", v.om("W3") * r_rear, "m/s"),
        ("wheel_slip_f", 0.5 * (v.aux("A_SLIP") + v.aux("A_SLIP", 1)), "1"),
        ("wheel_slip_r", 0.5 * (v.aux("A_SLIP", 2) + v.aux("A_SLIP", 3)), "1"),
        ("halfshaft_torque", v.aux("A_THS") + v.aux("A_THS", 1), "N·m"),
        ("traction_force_f", v.aux("A_TRAC") + v.aux("A_TRAC", 1), "N"),
        ("traction_force_r", v.aux("A_TRAC", 2) + v.aux("A_TRAC", 3), "N"),
    ]


def _potential(v) -> np.ndarray:
    """Half shafts through the lash ½ k (θ ∓ lash/2)² and the input shafts ½ k θ²."""
    e = np.zeros(v.states.shape[0])
    for wheel in ("W0", "W1"):
        twist = np.array([backlash_twist(x, v.p("P_HS_LASH"))
                          for x in v.th("DF") - v.th(wheel)])
        e += 0.5 * v.p("P_HS_K") * twist**2
    e += 0.5 * v.p("P_KS1") * (v.th("C1") - v.th("G1")) ** 2
    e += 0.5 * v.p("P_KS2") * (v.th("C2") - v.th("G2")) ** 2
    return e


@dataclass(frozen=True)
class DrivelineParams:
    """Input shafts, half shafts and wheels (eq. 24).

    Attributes
    ----------
    input_shaft_stiffness
        Torsional stiffness k₄, k₅ of input shafts 1 and 2 between disc and pinion [N·m/rad].
    input_shaft_damping
        Their damping [N·m·s/rad].
    halfshaft_stiffness
        Torsional stiffness k₉ of each half shaft [N·m/rad].
    halfshaft_damping
        c₁₀ of each half shaft [N·m·s/rad].
    wheel_inertia
        Spin inertia of one wheel with tyre [kg·m²].
    backlash
        Total lash of the driveline between the gearbox and each wheel, lumped in the half
        shaft [rad] (:func:`~dctval.model.wheel.backlash_twist`).
    """

    input_shaft_stiffness: tuple[float, ...]
    input_shaft_damping: tuple[float, ...]
    halfshaft_stiffness: float
    halfshaft_damping: float
    wheel_inertia: float
    backlash: float

    _signed: ClassVar[tuple[str, ...]] = ()


#: The physical range of every key of ``[driveline]`` (:mod:`dctval.model.param_ranges`).
RANGES: dict[str, Range | tuple[Range, ...]] = {
    "driveline.input_shaft_stiffness": Range(100.0, 1e7, "N·m/rad", "transmission shafts "
                                             "~1e4 N·m/rad; 0 disconnects them"),
    "driveline.input_shaft_damping": Range(0.0, 1e4, "N·m·s/rad", "structural damping"),
    "driveline.halfshaft_stiffness": Range(100.0, 1e6, "N·m/rad", "half-shafts 5–10 kN·m/rad "
                                           "(FIELD_NOTES); 0 disconnects the wheels"),
    "driveline.halfshaft_damping": Range(0.0, 1e4, "N·m·s/rad", "structural damping"),
    "driveline.wheel_inertia": Range(0.05, 50.0, "kg·m²", "car to light-truck wheels; 0 "
                                     "divides by zero"),
    "driveline.backlash": Range(0.0, 0.2, "rad", "a few mrad per side; 0.2 rad is a broken "
                                "spline"),
}


#: The driveline's declaration (:mod:`dctval.model.declare`): input shafts, half shafts with
#: the lash, wheels and their traction.
SUBSYSTEM = Subsystem(
    "driveline", "input shafts, half shafts with backlash, wheels, traction (eq. 24)",
    params=(
        Param("P_KS1", "N·m/rad", "driveline.input_shaft_stiffness[0]"),
        Param("P_KS2", "N·m/rad", "driveline.input_shaft_stiffness[1]"),
        Param("P_CS1", "N·m·s/rad", "driveline.input_shaft_damping[0]"),
        Param("P_CS2", "N·m·s/rad", "driveline.input_shaft_damping[1]"),
        Param("P_I_W", "kg·m²", "driveline.wheel_inertia"),
        Param("P_HS_K", "N·m/rad", "driveline.halfshaft_stiffness"),
        Param("P_HS_C", "N·m·s/rad", "driveline.halfshaft_damping"),
        Param("P_HS_LASH", "rad", "driveline.backlash", "total lash, lumped in the half shaft",
              linearised=0.0),                      # linearised with the lash closed
    ),
    outputs=(
        Output("A_THS", "N·m", "half-shaft torques left/right", size=2),
        Output("A_TRAC", "N", "traction force per wheel", size=4),
        Output("A_SLIP", "1", "transient slip per wheel", size=4),
    ),
    derive=_derive, signals=_signals, potential=_potential,
    tables=(ParamTable("driveline", DrivelineParams, RANGES),))
