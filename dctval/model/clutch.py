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

from numba import njit

from dctval.model.declare import Energy, Output, Param, StickSlip, Subsystem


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
    signals=_signals)
