"""Engine torque (paper eq. 1): mean torque map, firing harmonics, reciprocating inertia.

.. math::

    T_e = T_{em}(\\omega, p) \\left[1 + \\sum_n A_n \\sin(n\\theta + \\phi_n)\\right]
          + T_{reci}(\\theta, \\omega)

* :math:`T_{em}` — mean (indicated minus friction) torque from a map over engine speed ω [rad/s]
  and pedal p [1]: :func:`mean_torque`.
* :math:`\\sum_n A_n \\sin(n\\theta + \\phi_n)` — gas-torque harmonics of the phased firing. A
  4-cylinder 4-stroke fires twice per crank revolution, so order 2 dominates (50–60 Hz at
  1500–1800 rpm) with orders 4, 6 … decaying: :func:`harmonic_torque`.
* :math:`T_{reci}` — inertia torque of the crank-slider (oscillating mass m₂ per cylinder, crank
  radius r, λ = r/l) from the exact piston kinematics, summed over the cylinders' crank throws:
  :func:`reciprocating_torque`. Its free force on the block (eq. 20's 4 m₂ r λ ω² cos 2θ for an
  inline four) is :func:`reciprocating_force`.

The crank angle θ [rad] is measured from TDC of cylinder 1. Reference: Crowther & Zhang (the
paper's ref. 27) for the harmonic form; any combustion-engine text for the crank-slider.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from dctval.core.errors import InputError
from dctval.model.declare import Array, Energy, Output, Param, ParamTable, Range, Subsystem


@njit(cache=True)
def interp_table(x: float, xs: np.ndarray, ys: np.ndarray) -> float:
    """Linear interpolation of a table, held constant beyond its ends (numba kernel)."""
    n = xs.shape[0]
    if x <= xs[0]:
        return ys[0]
    if x >= xs[n - 1]:
        return ys[n - 1]
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xs[mid] <= x:
            lo = mid
        else:
            hi = mid
    f = (x - xs[lo]) / (xs[hi] - xs[lo])
    return ys[lo] + f * (ys[hi] - ys[lo])


@njit(cache=True)
def mean_torque(omega: float, pedal: float, map_speed: np.ndarray, full_load: np.ndarray,
                drag: np.ndarray, exponent: float) -> float:
    """Mean engine torque T_em [N·m] at speed ``omega`` [rad/s] and ``pedal`` [1].

    :math:`T_{em} = T_{drag}(\\omega) + (T_{full}(\\omega) - T_{drag}(\\omega))\\,p^{e}` with the
    full-load and motored (drag) curves interpolated linearly over ``map_speed``.
    """
    p = min(max(pedal, 0.0), 1.0)
    t_full = interp_table(omega, map_speed, full_load)
    t_drag = interp_table(omega, map_speed, drag)
    return t_drag + (t_full - t_drag) * p**exponent


@njit(cache=True)
def map_torques(omega: float, engmap: np.ndarray) -> tuple[float, float]:
    """Full-load and drag torque [N·m] at ``omega`` [rad/s] from the rows (speed, full load,
    drag) of ``engmap``: :func:`interp_table` of both curves with one search (kernel)."""
    n = engmap.shape[1]
    if omega <= engmap[0, 0]:
        return engmap[1, 0], engmap[2, 0]
    if omega >= engmap[0, n - 1]:
        return engmap[1, n - 1], engmap[2, n - 1]
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if engmap[0, mid] <= omega:
            lo = mid
        else:
            hi = mid
    f = (omega - engmap[0, lo]) / (engmap[0, hi] - engmap[0, lo])
    return (engmap[1, lo] + f * (engmap[1, hi] - engmap[1, lo]),
            engmap[2, lo] + f * (engmap[2, hi] - engmap[2, lo]))


@njit(cache=True, inline="always")
def pedal_torque(t_full: float, t_drag: float, pedal: float, exponent: float) -> float:
    """:func:`mean_torque` from the curves' values at the speed (:func:`map_torques`): the
    drag plus the pedal's share p^e of the span (p^1 taken as p: the same number, no pow)."""
    p = min(max(pedal, 0.0), 1.0)
    pe = p if exponent == 1.0 else p**exponent
    return t_drag + (t_full - t_drag) * pe


@njit(cache=True)
def mean_torque_map(omega: float, pedal: float, engmap: np.ndarray, exponent: float) -> float:
    """:func:`mean_torque` from the map rows (speed, full load, drag) of ``engmap`` (kernel)."""
    t_full, t_drag = map_torques(omega, engmap)
    return pedal_torque(t_full, t_drag, pedal, exponent)


@njit(cache=True)
def harmonic_factor_rows(theta: float, harm: np.ndarray) -> float:
    """:func:`harmonic_factor` from the rows (orders, amplitudes, phases) of ``harm``."""
    s = 0.0
    for k in range(harm.shape[1]):
        s += harm[1, k] * math.sin(harm[0, k] * theta + harm[2, k])
    return s


@njit(cache=True)
def harmonic_factor(theta: float, orders: np.ndarray, amplitudes: np.ndarray,
                    phases: np.ndarray) -> float:
    """:math:`\\sum_n A_n \\sin(n\\theta + \\phi_n)` [1] at crank angle ``theta`` [rad]: the
    right-hand side's :func:`harmonic_factor_rows` on the three rows (one law, one kernel)."""
    return harmonic_factor_rows(theta, np.vstack((orders, amplitudes, phases)))


@njit(cache=True)
def harmonic_torque(theta: float, t_mean: float, orders: np.ndarray, amplitudes: np.ndarray,
                    phases: np.ndarray) -> float:
    """Gas-torque fluctuation :math:`T_{em}\\sum_n A_n \\sin(n\\theta+\\phi_n)` [N·m]."""
    return t_mean * harmonic_factor(theta, orders, amplitudes, phases)


@njit(cache=True)
def piston_derivatives(theta: float, r: float, lam: float) -> tuple[float, float]:
    """dx/dθ [m/rad] and d²x/dθ² [m/rad²] of the piston position of one crank-slider.

    :math:`x(\\theta) = r\\cos\\theta + l\\sqrt{1 - \\lambda^2\\sin^2\\theta}`, l = r/λ.
    """
    s = math.sin(theta)
    c = math.cos(theta)
    d = math.sqrt(1.0 - lam * lam * s * s)
    x1 = -r * (s + lam * s * c / d)
    x2 = -r * (c + lam * ((c * c - s * s) / d + lam * lam * s * s * c * c / (d * d * d)))
    return x1, x2


@njit(cache=True)
def reciprocating_torque(theta: float, omega: float, mass: float, r: float, lam: float,
                         cylinders: int) -> float:
    """Inertia torque of the oscillating masses on the crank [N·m] (eq. 1's T_reci).

    For each cylinder k (crank throw at θ + 4πk/z for a 4-stroke): the piston's kinetic energy
    ½ m (x'ω)² changes at the rate m x' x'' ω³, taken from the crank, so

    .. math:: T_{reci} = -m\\,\\omega^2 \\sum_k x'(\\theta_k)\\,x''(\\theta_k).

    Its mean over a revolution is zero; for an inline four the first and odd orders cancel and
    the 2nd order dominates.
    """
    total = 0.0
    for k in range(cylinders):
        x1, x2 = piston_derivatives(theta + 4.0 * math.pi * k / cylinders, r, lam)
        total += x1 * x2
    return -mass * omega * omega * total


@njit(cache=True)
def reciprocating_torque_force(theta: float, omega: float, mass: float, r: float, lam: float,
                               cylinders: int) -> tuple[float, float]:
    """:func:`reciprocating_torque` [N·m] and :func:`reciprocating_force` [N] in one pass."""
    tq = 0.0
    fc = 0.0
    for k in range(cylinders):
        x1, x2 = piston_derivatives(theta + 4.0 * math.pi * k / cylinders, r, lam)
        tq += x1 * x2
        fc += x2
    w2 = mass * omega * omega
    return -w2 * tq, -w2 * fc


@njit(cache=True)
def reciprocating_force(theta: float, omega: float, mass: float, r: float, lam: float,
                        cylinders: int) -> float:
    """Free inertia force of the oscillating masses on the block along the cylinder axis [N].

    :math:`F = -m\\,\\omega^2 \\sum_k x''(\\theta_k)`; an inline four gives
    ≈ 4 m r λ ω² cos 2θ (eq. 20).
    """
    total = 0.0
    for k in range(cylinders):
        _, x2 = piston_derivatives(theta + 4.0 * math.pi * k / cylinders, r, lam)
        total += x2
    return -mass * omega * omega * total


def engine_torque(theta: np.ndarray, omega: np.ndarray, pedal: np.ndarray, params) -> np.ndarray:
    """Total engine torque T_e [N·m] (eq. 1) for arrays of crank angle [rad], speed [rad/s]
    and pedal [1], with ``params`` an :class:`~dctval.model.params.EngineParams`."""
    e = params
    ms = np.asarray(e.map_speed, float)
    fl = np.asarray(e.full_load_torque, float)
    dr = np.asarray(e.drag_torque, float)
    orders = np.asarray(e.harmonic_orders, float)
    amps = np.asarray(e.harmonic_amplitudes, float)
    phases = np.asarray(e.harmonic_phases, float)
    theta, omega, pedal = np.broadcast_arrays(np.asarray(theta, float), np.asarray(omega, float),
                                              np.asarray(pedal, float))
    out = np.empty(theta.shape)
    for i in np.ndindex(theta.shape):
        tm = mean_torque(omega[i], pedal[i], ms, fl, dr, e.pedal_exponent)
        out[i] = (tm * (1.0 + harmonic_factor(theta[i], orders, amps, phases))
                  + reciprocating_torque(theta[i], omega[i], e.reciprocating_mass,
                                         e.crank_radius, e.rod_ratio, e.cylinders))
    return out


def _derive(ctx) -> dict:
    e = ctx.params.engine
    return {
        "P_I_F1": e.inertia + ctx.params.dmf.primary_inertia,
        "AR_ENGMAP": [e.map_speed, e.full_load_torque, e.drag_torque],
        "AR_HARM": [e.harmonic_orders, e.harmonic_amplitudes, e.harmonic_phases],
    }


def _signals(v) -> list:
    return [
        # what the ECU reports: the mean ("actual") torque, no firing harmonics
        ("engine_torque", v.aux("A_TEM"), "N·m"),
        ("crank_speed", v.om("F1"), "rad/s"),
        # instantaneous crank torque: mean × (1 + firing harmonics) + reciprocating inertia
        ("engine_torque_total", v.aux("A_TE"), "N·m"),
        ("reciprocating_force", v.aux("A_FREE"), "N"),
    ]


_ANGLE = Range(-100.0, 100.0, "rad", "an angle; beyond ±100 rad it is a typo")


@dataclass(frozen=True)
class EngineParams:
    """Engine (paper eq. 1): mean torque map, firing harmonics, crank-slider inertia.

    Attributes
    ----------
    inertia
        Crank train inertia (crankshaft, rods' rotating part, pulley) [kg·m²].
    idle_speed
        Idle speed [rad/s].
    map_speed
        Speeds of the torque map [rad/s], increasing.
    full_load_torque
        Full-load mean torque at ``map_speed`` [N·m].
    drag_torque
        Motored (zero-pedal) mean torque at ``map_speed`` [N·m], ≤ 0.
    pedal_exponent
        Shape of the part-load map: T = T_drag + (T_full − T_drag)·pedal^exponent [1].
    harmonic_orders
        Orders n of the gas-torque harmonics (2 = firing order of a 4-cylinder 4-stroke) [1].
    harmonic_amplitudes
        A_n relative to the mean torque [1].
    harmonic_phases
        φ_n [rad].
    cylinders
        Number of cylinders (inline, 4-stroke).
    reciprocating_mass
        Oscillating mass per cylinder (piston, pin, rod small end) m₂ [kg].
    crank_radius
        Crank radius r [m].
    rod_ratio
        λ = r / l [1].
    installation_angle
        Tilt of the cylinder axis from vertical in the x–z plane [rad] (θ of eq. 20).
    force_point
        Where the free reciprocating forces act, relative to the powertrain CG (x, y, z) [m]
        (centre between cylinders 2 and 3; A of eq. 20 is its lateral offset).
    speed_kp
        Engine speed controller proportional gain [N·m·s/rad].
    speed_ki
        Integral gain [N·m/rad].
    """

    inertia: float
    idle_speed: float
    map_speed: tuple[float, ...]
    full_load_torque: tuple[float, ...]
    drag_torque: tuple[float, ...]
    pedal_exponent: float
    harmonic_orders: tuple[float, ...]
    harmonic_amplitudes: tuple[float, ...]
    harmonic_phases: tuple[float, ...]
    cylinders: int
    reciprocating_mass: float
    crank_radius: float
    rod_ratio: float
    installation_angle: float
    force_point: tuple[float, ...]
    speed_kp: float
    speed_ki: float

    _signed: ClassVar[tuple[str, ...]] = ("drag_torque", "harmonic_phases", "installation_angle",
                                          "force_point")

    def validate(self, prefix: str, path: str | None) -> None:
        """Cross-field checks of the table read from TOML (each key's range is checked first)."""
        n = len(self.map_speed)
        if n < 2 or len(self.full_load_torque) != n or len(self.drag_torque) != n:
            raise InputError(path, "map_speed, full_load_torque and drag_torque need the same "
                             "length ≥ 2", f"key {prefix}map_speed")
        if any(b <= a for a, b in zip(self.map_speed, self.map_speed[1:])):
            raise InputError(path, "map_speed must increase", f"key {prefix}map_speed")
        if not (len(self.harmonic_orders) == len(self.harmonic_amplitudes)
                == len(self.harmonic_phases)):
            raise InputError(path, "harmonic_orders, harmonic_amplitudes and harmonic_phases "
                             "need the same length", f"key {prefix}harmonic_orders")
        if not self.rod_ratio < 1.0:
            raise InputError(path, "rod_ratio r/l must be < 1", f"key {prefix}rod_ratio")
        if len(self.force_point) != 3:
            raise InputError(path, "force_point needs (x, y, z)", f"key {prefix}force_point")


#: The physical range of every key of ``[engine]`` (:mod:`dctval.model.param_ranges`).
RANGES: dict[str, Range | tuple[Range, ...]] = {
    "engine.inertia": Range(0.01, 2.0, "kg·m²", "crank trains 0.02–0.3 kg·m²; 0 divides by "
                            "zero"),
    "engine.idle_speed": Range(30.0, 200.0, "rad/s", "idle 300–1900 rpm"),
    "engine.map_speed": Range(0.0, 1500.0, "rad/s", "0 to 14 000 rpm"),
    "engine.full_load_torque": Range(0.0, 5000.0, "N·m", "car and van engines up to a few "
                                     "kN·m"),
    "engine.drag_torque": Range(-1000.0, 0.0, "N·m", "motored friction opposes rotation"),
    "engine.pedal_exponent": Range(0.1, 10.0, "1", "a part-load map shape"),
    "engine.harmonic_orders": Range(0.5, 24.0, "1", "half order to order 24 (12 cylinders)"),
    "engine.harmonic_amplitudes": Range(0.0, 10.0, "1", "gas torque harmonics relative to the "
                                        "mean (paper eq. 20: 1.3)"),
    "engine.harmonic_phases": _ANGLE,
    "engine.cylinders": Range(1, 16, "1", "1 to 16 cylinders"),
    "engine.reciprocating_mass": Range(0.0, 10.0, "kg", "piston, pin and rod small end per "
                                       "cylinder"),
    "engine.crank_radius": Range(0.005, 0.2, "m", "half the stroke of a car or van engine"),
    "engine.rod_ratio": Range(0.1, 0.5, "1", "λ = r/l of real crank trains 0.25–0.35"),
    "engine.installation_angle": Range(-math.pi / 2, math.pi / 2, "rad", "cylinder tilt "
                                       "within ±90°"),
    "engine.force_point": Range(-3.0, 3.0, "m", "within the powertrain"),
    "engine.speed_kp": Range(0.0, 100.0, "N·m·s/rad", "speed controller gain"),
    "engine.speed_ki": Range(0.0, 1000.0, "N·m/rad", "speed controller gain"),
}


#: The engine's declaration (:mod:`dctval.model.declare`).
SUBSYSTEM = Subsystem(
    "engine", "mean torque map, firing harmonics, crank-slider inertia (eq. 1)",
    params=(
        Param("P_I_F1", "kg·m²", None, "crank train + DMF primary inertia"),
        Param("P_E_PEXP", "1", "engine.pedal_exponent"),
        Param("P_E_MREC", "kg", "engine.reciprocating_mass"),
        Param("P_E_R", "m", "engine.crank_radius"),
        Param("P_E_LAM", "1", "engine.rod_ratio"),
        Param("P_E_NCYL", "1", "engine.cylinders"),
        Param("P_E_INST", "rad", "engine.installation_angle"),
        Param("P_E_FPX", "m", "engine.force_point[0]"),
        Param("P_E_FPY", "m", "engine.force_point[1]"),
        Param("P_E_FPZ", "m", "engine.force_point[2]"),
        Param("P_E_KP", "N·m·s/rad", "engine.speed_kp"),
        Param("P_E_KI", "N·m/rad", "engine.speed_ki"),
        Param("P_E_IDLE", "rad/s", "engine.idle_speed"),
    ),
    outputs=(
        Output("A_TE", "N·m", "instantaneous crank torque (mean × harmonics + reciprocating)"),
        Output("A_TEM", "N·m", "mean engine torque after the controls"),
        Output("A_FREE", "N", "free reciprocating force along the cylinder axis"),
    ),
    energy=(
        Energy("E_ENGINE", "engine", "input", "engine work ∫T_e ω dt"),
        Energy("E_FREE_FORCE", "free_force", "input", "work of the free reciprocating force"),
    ),
    arrays=(
        Array("AR_ENGMAP", "map speed [rad/s], full-load and drag torque [N·m]"),
        Array("AR_HARM", "harmonic orders [1], amplitudes [1], phases [rad]"),
    ),
    derive=_derive, signals=_signals,
    tables=(ParamTable("engine", EngineParams, RANGES),))
