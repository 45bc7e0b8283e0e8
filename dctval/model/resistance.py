"""Driving resistances: rolling, aerodynamic and grade (numba kernels, SI units).

.. math::

    F_{roll} = f_r F_z \\tanh(v / v_s), \\qquad
    F_{aero} = \\tfrac12 \\rho C_d A\\, v |v|, \\qquad
    F_{grade} = m g \\sin\\alpha, \\ \\sin\\alpha = g_r / \\sqrt{1 + g_r^2}

with the grade g_r = dz/dx [1] (rise/run) of :attr:`~dctval.model.road.RoadProfile.grade`.
The tanh replaces sign(v): at standstill the rolling resistance is zero instead of
discontinuous; ``v_s`` = 0.05 m/s by default (the force reaches 76 % of f_r F_z at 0.05 m/s).
Rolling resistance is not a holding force: a car held on a slope is held by its brakes or
driveline, not by f_r.

Do not count the grade twice: a model that integrates the body in a global frame over the
elevation ``z`` (which includes the ramp) and lets gravity act vertically already feels the
grade through the tilted contact forces; :func:`grade_resistance_force` is for models that
work in road axes.
"""

from __future__ import annotations

import math

from numba import njit

from dctval.core.constants import STANDARD_GRAVITY
from dctval.model.declare import Energy, Param, Subsystem

#: Standard gravity [m/s²].
GRAVITY = STANDARD_GRAVITY
#: Density of air at 20 °C, 1013 hPa [kg/m³].
AIR_DENSITY = 1.204


@njit(cache=True)
def rolling_resistance_force(f_r: float, f_normal: float, v: float, v_smooth: float) -> float:
    """Rolling resistance [N] opposing ``v`` [m/s]: f_r [1] · F_z [N] · tanh(v / v_smooth [m/s])."""
    fn = f_normal if f_normal > 0.0 else 0.0
    return f_r * fn * math.tanh(v / v_smooth)


@njit(cache=True)
def aerodynamic_drag_force(rho: float, c_d: float, area: float, v: float) -> float:
    """Aerodynamic drag [N] opposing ``v`` [m/s]: ½ ρ [kg/m³] C_d [1] A [m²] v|v|."""
    return 0.5 * rho * c_d * area * v * abs(v)


@njit(cache=True)
def grade_resistance_force(mass: float, grade: float, g: float) -> float:
    """Downhill component of gravity [N] for ``mass`` [kg] on ``grade`` [1], g [m/s²]."""
    return mass * g * grade / math.sqrt(1.0 + grade * grade)


def _derive(ctx) -> dict:
    b = ctx.params.body
    return {"P_CDA": 0.5 * b.air_density * b.drag_coefficient * b.frontal_area}


#: The driving resistances' declaration (:mod:`dctval.model.declare`).
SUBSYSTEM = Subsystem(
    "resistance", "rolling resistance and aerodynamic drag",
    params=(Param("P_FR", "1", "body.rolling_resistance"),
            Param("P_CDA", "kg/m", None, "½ ρ c_d A")),
    energy=(Energy("E_ROLLING", "rolling", "dissipated", "rolling resistance work"),
            Energy("E_AERO", "aero", "dissipated", "aerodynamic drag work")),
    derive=_derive)
