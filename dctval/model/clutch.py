"""The two dry clutches: friction torque and the stick–slip state.

Friction torque while slipping, from the clamp (normal) force F_n [N]:

.. math:: T_c = \\mu_k F_n R_{eff} z\\,\\mathrm{sign}(\\omega_m - \\omega_s), \\qquad
   R_{eff} = \\tfrac23 \\frac{r_o^3 - r_i^3}{r_o^2 - r_i^2}

(z friction surfaces). A **locked** clutch is a state, not a steep function: the master and slave
move together and the clutch transmits exactly the torque that keeps them together,
:func:`locked_torque`, as long as it stays within the static capacity μ_s F_n R_eff z. The
integrator (:mod:`dctval.model.integrate`) switches the state after each step:

* slipping → locked when the slip speed changes sign and the torque needed to stay locked is
  within the static capacity (the small residual relative speed is removed momentum-
  conservingly and its kinetic energy booked as clutch slip work);
* locked → slipping when the needed torque exceeds the static capacity, in the direction of
  that torque.

No tanh smoothing: the locked state has no stiffness at all, so it adds no fast mode.

The kinetic friction coefficient depends on the slip speed Δω (:func:`friction_coefficient`):
μ(Δω) = μ_k [1 + γ (|Δω|/Δω_ref − 1)], limited to 0.5…1.5 μ_k. A falling μ (γ < 0) is a
negative damping of the slipping driveline, the root of clutch judder (Centea, Rahnejat &
Menday, "The influence of the interface coefficient of friction on the torsional dynamics of
a clutch", Proc. IMechE D 213 (1999) 245–258); organic dry facings are made with γ ≥ 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from numba import njit

from dctval.core.errors import InputError
from dctval.model.declare import Energy, Output, Param, ParamTable, Range, StickSlip, Subsystem


@njit(cache=True)
def clutch_capacity(normal_force: float, mu: float, r_eff: float, surfaces: float) -> float:
    """Torque capacity μ F_n R_eff z [N·m] for clamp force ``normal_force`` [N] (≥ 0)."""
    return mu * max(normal_force, 0.0) * r_eff * surfaces


@njit(cache=True)
def friction_coefficient(slip: float, mu_k: float, gradient: float, reference: float) -> float:
    """Kinetic friction coefficient [1] at slip speed ``slip`` [rad/s] (numba kernel).

    ``mu_k`` holds at ``reference`` [rad/s]; ``gradient`` γ [1] is the relative change per
    ``reference`` of slip; the result stays within 0.5…1.5 ``mu_k``.
    """
    mu = mu_k * (1.0 + gradient * (abs(slip) / reference - 1.0))
    return min(max(mu, 0.5 * mu_k), 1.5 * mu_k)


@njit(cache=True)
def locked_torque(i_master: float, t_master: float, i_slave: float, t_slave: float) -> float:
    """Torque [N·m] a locked clutch must transmit so master and slave accelerate alike.

    Parameters
    ----------
    i_master, i_slave
        Inertias [kg·m²] of the two sides.
    t_master, t_slave
        Sum of every other torque on each side [N·m] (drive sense).

    Returns
    -------
    float
        T with I_m α = t_master − T and I_s α = t_slave + T:
        :math:`T = (I_s t_m - I_m t_s) / (I_m + I_s)`.
    """
    return (i_slave * t_master - i_master * t_slave) / (i_master + i_slave)


def normal_force_for_torque(torque: float, mu: float, r_eff: float, surfaces: float) -> float:
    """Clamp force [N] that gives the slipping ``torque`` [N·m]."""
    return max(torque, 0.0) / (mu * r_eff * surfaces)


def _signals(v) -> list:
    cl = v.params.clutch
    slip1 = v.om("F2") - v.om("C1")
    slip2 = v.om("F2") - v.om("C2")
    tc1 = v.aux("A_TC1")
    tc2 = v.aux("A_TC2")
    return [
        # engine_speed is the clutch master's speed (what the TCU reports)
        ("engine_speed", v.om("F2"), "rad/s"),
        ("clutch1_speed", v.om("C1"), "rad/s"),
        ("clutch2_speed", v.om("C2"), "rad/s"),
        ("clutch1_pressure", cl.pressure(v.aux("A_FN1")), "Pa"),
        ("clutch2_pressure", cl.pressure(v.aux("A_FN2")), "Pa"),
        # the friction torque the clutches actually transmit (locked: the constraint torque)
        ("clutch1_torque_transmitted", tc1, "N·m"),
        ("clutch2_torque_transmitted", tc2, "N·m"),
        ("slip_speed", slip1, "rad/s"),
        ("slip_power", tc1 * slip1, "W"),
        ("slip_work", v.y("E_CLUTCH1"), "J"),
        ("clutch2_slip_speed", slip2, "rad/s"),
        ("clutch2_slip_power", tc2 * slip2, "W"),
        ("clutch2_slip_work", v.y("E_CLUTCH2"), "J"),
    ]


@dataclass(frozen=True)
class ClutchParams:
    """The two dry clutches (odd = clutch 1, even = clutch 2).

    Attributes
    ----------
    mu_kinetic, mu_static
        Friction coefficients while slipping / the static limit when locked [1].
    outer_radius, inner_radius
        Friction lining radii [m]; effective radius 2/3·(r_o³ − r_i³)/(r_o² − r_i²).
    surfaces
        Friction surfaces per clutch [1].
    max_normal_force
        Largest clamp force the actuator can apply [N].
    actuator_area
        Effective area of the hydraulic actuator including its lever ratio [m²]: the clamp
        force is (p − p_kiss)·area for an actuator pressure p [Pa].
    kiss_pressure
        Pressure that just overcomes the release springs [Pa].
    disc_inertia
        (clutch 1, clutch 2) disc (slave) inertias [kg·m²].
    friction_slip_gradient
        Relative change of the kinetic friction coefficient per ``friction_reference_slip``
        of slip speed [1] (:func:`~dctval.model.clutch.friction_coefficient`; < 0 is the root
        of judder).
    friction_reference_slip
        Slip speed at which ``mu_kinetic`` holds [rad/s].
    """

    mu_kinetic: float
    mu_static: float
    outer_radius: float
    inner_radius: float
    surfaces: int
    max_normal_force: float
    actuator_area: float
    kiss_pressure: float
    disc_inertia: tuple[float, ...]
    friction_slip_gradient: float
    friction_reference_slip: float

    _signed: ClassVar[tuple[str, ...]] = ("friction_slip_gradient",)

    @property
    def effective_radius(self) -> float:
        """Effective friction radius [m] (uniform pressure)."""
        ro, ri = self.outer_radius, self.inner_radius
        return 2.0 / 3.0 * (ro**3 - ri**3) / (ro**2 - ri**2)

    def clamp_force(self, pressure):
        """Clamp force [N] for actuator pressure(s) [Pa] (0 below the kiss pressure)."""
        import numpy as np

        return np.maximum(np.asarray(pressure, dtype=float) - self.kiss_pressure, 0.0) * (
            self.actuator_area)

    def pressure(self, normal_force):
        """Actuator pressure [Pa] that gives the clamp force(s) [N] (0 for an open clutch)."""
        import numpy as np

        f = np.asarray(normal_force, dtype=float)
        return np.where(f > 0.0, f / self.actuator_area + self.kiss_pressure, 0.0)

    def capacity(self, normal_force: float, static: bool = False) -> float:
        """Friction torque capacity μ·F·R_eff·z [N·m] for a clamp force [N]."""
        mu = self.mu_static if static else self.mu_kinetic
        return mu * normal_force * self.effective_radius * self.surfaces

    def validate(self, prefix: str, path: str | None) -> None:
        """Cross-field checks of the table read from TOML (each key's range is checked first)."""
        if not self.inner_radius < self.outer_radius:
            raise InputError(path, "inner_radius must be below outer_radius",
                             f"key {prefix}inner_radius")
        if self.mu_static < self.mu_kinetic:
            raise InputError(path, "mu_static must be ≥ mu_kinetic", f"key {prefix}mu_static")


#: The physical range of every key of ``[clutch]`` (:mod:`dctval.model.param_ranges`).
RANGES: dict[str, Range | tuple[Range, ...]] = {
    "clutch.mu_kinetic": Range(0.02, 1.0, "1", "wet 0.05–0.14, dry 0.2–0.4 (FIELD_NOTES); 0 "
                               "has no capacity and divides by zero"),
    "clutch.mu_static": Range(0.02, 1.0, "1", "as mu_kinetic"),
    "clutch.outer_radius": Range(0.03, 0.3, "m", "car and van clutches 60–600 mm"),
    "clutch.inner_radius": Range(0.01, 0.3, "m", "below the outer radius"),
    "clutch.surfaces": Range(1, 30, "1", "dry single plate 2, wet multi-plate up to ~20"),
    "clutch.max_normal_force": Range(100.0, 1e5, "N", "clamp forces of car clutches"),
    "clutch.actuator_area": Range(1e-5, 0.1, "m²", "an actuator piston; 0 divides by zero"),
    "clutch.kiss_pressure": Range(0.0, 2e6, "Pa", "0–20 bar"),
    "clutch.disc_inertia": Range(1e-4, 0.5, "kg·m²", "clutch discs; 0 divides by zero"),
    "clutch.friction_slip_gradient": Range(-0.5, 0.5, "1", "μ changes by a few % per "
                                           "reference slip; beyond ±50 % no lining"),
    "clutch.friction_reference_slip": Range(0.1, 1000.0, "rad/s", "the slip where "
                                            "mu_kinetic holds; 0 divides by zero"),
}


#: The clutches' declaration (:mod:`dctval.model.declare`): two stick–slip elements between
#: the clutch master F2 and the discs C1, C2.
SUBSYSTEM = Subsystem(
    "clutch", "two dry clutches with stick–slip",
    params=(
        Param("P_I_C1", "kg·m²", "clutch.disc_inertia[0]"),
        Param("P_I_C2", "kg·m²", "clutch.disc_inertia[1]"),
        Param("P_CL_MUK", "1", "clutch.mu_kinetic"),
        Param("P_CL_MUS", "1", "clutch.mu_static"),
        Param("P_CL_REFF", "m", "clutch.effective_radius"),
        Param("P_CL_Z", "1", "clutch.surfaces"),
        Param("P_CL_FMAX", "N", "clutch.max_normal_force"),
        Param("P_CL_GAMMA", "1", "clutch.friction_slip_gradient"),
        Param("P_CL_SREF", "rad/s", "clutch.friction_reference_slip"),
    ),
    outputs=(
        Output("A_TC1", "N·m", "clutch-1 transmitted torque (locked: constraint torque)"),
        Output("A_TC2", "N·m", "clutch-2 transmitted torque (locked: constraint torque)"),
        Output("A_CAP1", "N·m", "clutch-1 static capacity"),
        Output("A_CAP2", "N·m", "clutch-2 static capacity"),
        Output("A_FN1", "N", "clutch-1 clamp force"),
        Output("A_FN2", "N", "clutch-2 clamp force"),
    ),
    energy=(
        Energy("E_CLUTCH1", "clutch1_slip", "dissipated", "clutch-1 slip work"),
        Energy("E_CLUTCH2", "clutch2_slip", "dissipated", "clutch-2 slip work"),
    ),
    elements=(
        StickSlip("C1", "F2", "C1", "A_TC1", "A_CAP1", "E_CLUTCH1", "P_I_F2", "P_I_C1",
                  in_step=True, record_lockup=True),
        StickSlip("C2", "F2", "C2", "A_TC2", "A_CAP2", "E_CLUTCH2", "P_I_F2", "P_I_C2",
                  in_step=True),
    ),
    signals=_signals,
    tables=(ParamTable("clutch", ClutchParams, RANGES),))
