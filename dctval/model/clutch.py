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
