"""Vehicle body and suspension (paper eqs. 25–32, Fig. 8).

The body (sprung mass without the powertrain) moves longitudinally (x_b), vertically (z_b) and
in pitch (θ_b, positive nose-down, so a point at x ahead of the CG moves by −θ_b·x: eqs. 29–30's
z_b1 = z_b − aθ_b). Each of the four wheels has its own vertical (z_i) and longitudinal (x_i)
motion relative to its reference, joined to the body's hub point by

.. math::

    F_{bz,i} = F_{0,i} + k_{z,i}(z_i - z_{b,i}) + c_{z,i}(\\dot z_i - \\dot z_{b,i})
    \\qquad (27)

    F_{bx,i} = k_{x,i}(x_{b,i} - x_i) + c_{x,i}(\\dot x_{b,i} - \\dot x_i) \\qquad (28)

(F_bz upward on the body, F_bx forward on the wheel; F₀ the static preload), written along the
body's axes with the pitch rotation exact (:func:`corner_forces`) — on a 10 % slope the body
pitches 0.1 rad, where the small-angle form loses a third of the load transfer. The hub points sit
below the CG, so the longitudinal forces also pitch the body (anti-squat geometry of a real
suspension is not modelled). The wheel equations (25) take the tyre force from the radial-spring
contact (:func:`dctval.model.tire.radial_spring_tire`) instead of a point spring k_t(q_i − z_i),
and the body's longitudinal equation (32) m_b ẍ_b = F − F_load − F_mou gets F from the suspension
and F_mou from the mounts (:mod:`dctval.model.mounts`). Aerodynamic drag acts on the body;
rolling resistance acts at each tyre (:mod:`dctval.model.resistance`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from dctval.core.errors import InputError
from dctval.model.declare import Output, Param, ParamTable, Range, Subsystem
from dctval.model.resistance import GRAVITY


@njit(cache=True)
def corner_forces(xb: float, zb: float, pb: float, vxb: float, vzb: float, wb: float,
                  sx: float, sz: float, wx: float, wz: float, vwx: float, vwz: float,
                  preload: float, kz: float, cz: float, kx: float,
                  cx: float) -> tuple[float, float, float, float, float, float]:
    """Suspension forces of one corner (eqs. 27–28) with exact body pitch (numba kernel).

    :func:`corner_forces_rot` with cos/sin of the pitch ``pb`` [rad] taken here (the model's
    right-hand side takes them once for the four corners)."""
    return corner_forces_rot(math.cos(pb), math.sin(pb), xb, zb, vxb, vzb, wb, sx, sz, wx, wz,
                             vwx, vwz, preload, kz, cz, kx, cx)


@njit(cache=True)
def corner_forces_rot(c: float, s: float, xb: float, zb: float, vxb: float, vzb: float,
                      wb: float, sx: float, sz: float, wx: float, wz: float, vwx: float,
                      vwz: float, preload: float, kz: float, cz: float, kx: float,
                      cx: float) -> tuple[float, float, float, float, float, float]:
    """Suspension forces of one corner (eqs. 27–28) with exact body pitch (numba kernel).

    The spring and damper act along the body's axes: with the wheel centre W, the hub point
    H = C + R(θ_b) s (s = hub point in body axes relative to the body CG C, the wheel centre at
    rest) and e = R(θ_b)ᵀ (W − H), the compression is e_z and the fore-aft extension −e_x.
    Forces are the exact gradients of the spring energy, so the pitch moment has the lever
    s + e (the wheel centre), and rates are the exact time derivatives of e.

    Parameters
    ----------
    c, s
        cos and sin of the body pitch θ_b [rad] (positive nose-down).
    xb, zb, vxb, vzb, wb
        Body CG displacement [m] and the rates of displacement and pitch.
    sx, sz
        Hub point relative to the body CG in body axes [m].
    wx, wz, vwx, vwz
        Wheel-centre displacement from its rest position [m] and velocity [m/s].
    preload, kz, cz, kx, cx
        Static spring force F₀ [N]; vertical and fore-aft stiffness [N/m] and damping [N·s/m].

    Returns
    -------
    fx_wheel, fz_wheel, pitch_moment, f_up, power, energy
        Force on the wheel in earth axes [N] (the body gets the opposite); generalised force on
        the body pitch [N·m]; upward spring force on the body along its z axis [N]; damper power
        [W]; spring energy incl. preload [J].
    """
    dx = sx + wx - xb - (c * sx + s * sz)
    dz = sz + wz - zb - (-s * sx + c * sz)
    ex = c * dx - s * dz
    ez = s * dx + c * dz
    vx = vwx - vxb
    vz = vwz - vzb
    edx = c * vx - s * vz - wb * (sz + ez)
    edz = s * vx + c * vz + wb * (sx + ex)
    f_up = preload + kz * ez + cz * edz
    f_fwd = -kx * ex - cx * edx
    fx_w = c * f_fwd - s * f_up
    fz_w = -s * f_fwd - c * f_up
    moment = -f_fwd * (ez + sz) - f_up * (ex + sx)
    power = cz * edz * edz + cx * edx * edx
    energy = preload * ez + 0.5 * kz * ez * ez + 0.5 * kx * ex * ex
    return fx_w, fz_w, moment, f_up, power, energy


@njit(cache=True)
def sensor_acceleration(ax: float, az: float, alpha: float, pb: float, wb: float, sx: float,
                        sz: float, grav: float) -> tuple[float, float]:
    """Specific force [m/s²] an accelerometer at the body point (sx, sz) [m] measures.

    From the CG acceleration (ax, az) [m/s²] in earth axes, pitch acceleration ``alpha``
    [rad/s²], pitch ``pb`` [rad] (positive nose-down) and rate ``wb`` [rad/s], in the body's
    axes (x forward, z up, pitching with the body):
    :math:`f = R^T (a_C - g_v) + \\ddot\\theta J s - \\dot\\theta^2 s`, J s = (s_z, −s_x),
    with :math:`g_v = (0, -g)` and ``grav`` = g [m/s²]. This is what a real (MEMS or
    piezo-resistive DC) accelerometer reads: +g on z at rest on level ground, and at standstill
    on an uphill grade α (the body pitched nose-up with the road) x reads +g·sin α, z g·cos α.
    """
    return sensor_acceleration_rot(math.cos(pb), math.sin(pb), ax, az, alpha, wb, sx, sz,
                                   grav)


@njit(cache=True)
def sensor_acceleration_rot(c: float, s: float, ax: float, az: float, alpha: float, wb: float,
                            sx: float, sz: float, grav: float) -> tuple[float, float]:
    """:func:`sensor_acceleration` from cos ``c`` and sin ``s`` of the pitch (numba kernel)."""
    azg = az + grav
    a_x = c * ax - s * azg + alpha * sz - wb * wb * sx
    a_z = s * ax + c * azg - alpha * sx - wb * wb * sz
    return a_x, a_z


def _body_derive(ctx) -> dict:
    return {"P_G": GRAVITY}


def _body_signals(v) -> list:
    ax = v.aux("A_AX")
    az = v.aux("A_AZ")
    return [
        ("accel_x", ax, "m/s²"),
        ("accel_z", az, "m/s²"),
        ("vehicle_speed", v.v("XB"), "m/s"),
        ("jerk_x", np.gradient(ax, v.t), "m/s³"),
        ("jerk_z", np.gradient(az, v.t), "m/s³"),
        ("vehicle_position", v.q("XB"), "m"),
        ("body_z", v.q("ZB"), "m"),
        ("body_pitch", v.q("PB"), "rad"),
    ]


@dataclass(frozen=True)
class BodyParams:
    """Vehicle body (sprung mass without the powertrain), eqs. 26, 29–32.

    Attributes
    ----------
    mass
        Body mass m_b (with driver, without powertrain and wheels) [kg].
    pitch_inertia
        I_b about the body CG [kg·m²].
    wheelbase
        a + b [m].
    cg_to_front
        a: horizontal distance body CG → front axle [m].
    cg_height
        Body CG height above the road at rest [m].
    sensor
        Accelerometer position relative to the body CG (x, z) [m].
    drag_coefficient, frontal_area, air_density
        Aerodynamic drag C_d [1], A [m²], ρ [kg/m³].
    rolling_resistance
        f_r [1].
    """

    mass: float
    pitch_inertia: float
    wheelbase: float
    cg_to_front: float
    cg_height: float
    sensor: tuple[float, ...]
    drag_coefficient: float
    frontal_area: float
    air_density: float
    rolling_resistance: float

    _signed: ClassVar[tuple[str, ...]] = ("sensor",)

    def validate(self, prefix: str, path: str | None) -> None:
        """Cross-field checks of the table read from TOML (each key's range is checked first)."""
        if not 0.0 < self.cg_to_front < self.wheelbase:
            raise InputError(path, "cg_to_front must lie within the wheelbase",
                             f"key {prefix}cg_to_front")


#: The physical range of every key of ``[body]`` (:mod:`dctval.model.param_ranges`).
BODY_RANGES: dict[str, Range | tuple[Range, ...]] = {
    "body.mass": Range(100.0, 20000.0, "kg", "sprung masses of cars and vans; 0 divides by "
                       "zero, 1e30 turns the energies into NaN"),
    "body.pitch_inertia": Range(10.0, 50000.0, "kg·m²", "pitch inertias of cars and vans; 0 "
                                "divides by zero"),
    "body.wheelbase": Range(1.0, 6.0, "m", "city cars to long vans"),
    "body.cg_to_front": Range(0.05, 6.0, "m", "within the wheelbase"),
    "body.cg_height": Range(0.1, 2.5, "m", "above the road"),
    "body.sensor": Range(-5.0, 5.0, "m", "within the car"),
    "body.drag_coefficient": Range(0.0, 2.0, "1", "cars 0.2–0.4"),
    "body.frontal_area": Range(0.5, 15.0, "m²", "cars to vans"),
    "body.air_density": Range(0.5, 1.5, "kg/m³", "sea level to 5000 m, -40 to +50 °C"),
    "body.rolling_resistance": Range(0.0, 0.1, "1", "tyres on roads 0.006–0.05"),
}


#: The body's declaration (:mod:`dctval.model.declare`).
BODY = Subsystem(
    "body", "body bounce, pitch and longitudinal motion, the accelerometer (eqs. 26, 29–32)",
    params=(
        Param("P_MB", "kg", "body.mass"),
        Param("P_IB", "kg·m²", "body.pitch_inertia"),
        Param("P_A", "m", "body.cg_to_front"),
        Param("P_L", "m", "body.wheelbase"),
        Param("P_HCG", "m", "body.cg_height"),
        Param("P_SX", "m", "body.sensor[0]"),
        Param("P_SZ", "m", "body.sensor[1]"),
        Param("P_G", "m/s²", None, "gravity"),
    ),
    outputs=(
        Output("A_AX", "m/s²", "specific force at the sensor, body x"),
        Output("A_AZ", "m/s²", "specific force at the sensor, body z"),
    ),
    derive=_body_derive, signals=_body_signals,
    kinetic=lambda v: (0.5 * v.p("P_MB") * (v.v("XB") ** 2 + v.v("ZB") ** 2)
                       + 0.5 * v.p("P_IB") * v.v("PB") ** 2),
    potential=lambda v: v.p("P_G") * v.p("P_MB") * v.q("ZB"),
    tables=(ParamTable("body", BodyParams, BODY_RANGES),))


def _suspension_signals(v) -> list:
    return [
        ("suspension_force_f", v.aux("A_SUSP") + v.aux("A_SUSP", 1), "N"),
        ("suspension_force_r", v.aux("A_SUSP", 2) + v.aux("A_SUSP", 3), "N"),
    ]


def _wheel_masses(v) -> np.ndarray:
    return np.array([v.p("P_MW_F"), v.p("P_MW_F"), v.p("P_MW_R"), v.p("P_MW_R")])


def _suspension_kinetic(v) -> np.ndarray:
    return 0.5 * ((v.block("V", "WX", 4) ** 2 + v.block("V", "WZ", 4) ** 2)
                  * _wheel_masses(v)).sum(axis=1)


def _suspension_potential(v) -> np.ndarray:
    """Wheels' gravity and the corner springs' energy (the same kernel as the RHS)."""
    e = v.p("P_G") * (v.block("Q", "WZ", 4) * _wheel_masses(v)).sum(axis=1)
    q = v.block("Q", 0, 17)
    vq = v.block("V", 0, 17)
    xb, zb, pb = v.index("XB"), v.index("ZB"), v.index("PB")
    wx, wz = v.index("WX"), v.index("WZ")
    a, L = v.p("P_A"), v.p("P_L")
    for n in range(len(q)):
        qn = q[n]
        vn = vq[n]
        for i in range(4):
            front = i < 2
            sx = a if front else a - L
            sz = v.p("P_HUBZ_F") if front else v.p("P_HUBZ_R")
            kz = v.p("P_KZ_F") if front else v.p("P_KZ_R")
            kx = v.p("P_KX_F") if front else v.p("P_KX_R")
            f0 = v.p("P_F0_F") if front else v.p("P_F0_R")
            e[n] += corner_forces(qn[xb], qn[zb], qn[pb], vn[xb], vn[zb], vn[pb], sx, sz,
                                  qn[wx + i], qn[wz + i], vn[wx + i], vn[wz + i], f0, kz, 0.0,
                                  kx, 0.0)[5]
    return e


@dataclass(frozen=True)
class SuspensionParams:
    """Four wheels on springs/dampers with longitudinal compliance (eqs. 25, 27, 28).

    Attributes
    ----------
    unsprung_mass
        (front, rear) mass per wheel [kg].
    spring
        (front, rear) vertical wheel rate k_z [N/m].
    damper
        (front, rear) vertical damping c_z [N·s/m].
    longitudinal_stiffness
        (front, rear) fore-aft compliance k_x [N/m].
    longitudinal_damping
        (front, rear) c_x [N·s/m].
    """

    unsprung_mass: tuple[float, ...]
    spring: tuple[float, ...]
    damper: tuple[float, ...]
    longitudinal_stiffness: tuple[float, ...]
    longitudinal_damping: tuple[float, ...]

    _signed: ClassVar[tuple[str, ...]] = ()


#: The physical range of every key of ``[suspension]`` (:mod:`dctval.model.param_ranges`).
SUSPENSION_RANGES: dict[str, Range | tuple[Range, ...]] = {
    "suspension.unsprung_mass": Range(2.0, 500.0, "kg", "per corner; 0 divides by zero"),
    "suspension.spring": Range(1e3, 1e6, "N/m", "corner springs 15–60 kN/m; 0 leaves the "
                               "body unsupported"),
    "suspension.damper": Range(0.0, 1e5, "N·s/m", "corner dampers"),
    "suspension.longitudinal_stiffness": Range(1e3, 1e8, "N/m", "suspension bushings; 0 "
                                               "leaves the wheel free fore and aft"),
    "suspension.longitudinal_damping": Range(0.0, 1e6, "N·s/m", "bushing damping"),
}


#: The suspension's declaration (:mod:`dctval.model.declare`).
SUSPENSION = Subsystem(
    "suspension", "four wheels on vertical and longitudinal springs and dampers (Fig. 8)",
    params=(
        Param("P_MW_F", "kg", "suspension.unsprung_mass[0]"),
        Param("P_MW_R", "kg", "suspension.unsprung_mass[1]"),
        Param("P_KZ_F", "N/m", "suspension.spring[0]"),
        Param("P_KZ_R", "N/m", "suspension.spring[1]"),
        Param("P_CZ_F", "N·s/m", "suspension.damper[0]"),
        Param("P_CZ_R", "N·s/m", "suspension.damper[1]"),
        Param("P_KX_F", "N/m", "suspension.longitudinal_stiffness[0]"),
        Param("P_KX_R", "N/m", "suspension.longitudinal_stiffness[1]"),
        Param("P_CX_F", "N·s/m", "suspension.longitudinal_damping[0]"),
        Param("P_CX_R", "N·s/m", "suspension.longitudinal_damping[1]"),
    ),
    outputs=(Output("A_SUSP", "N", "upward suspension force on the body per wheel", size=4),),
    signals=_suspension_signals, kinetic=_suspension_kinetic,
    potential=_suspension_potential,
    tables=(ParamTable("suspension", SuspensionParams, SUSPENSION_RANGES),))
