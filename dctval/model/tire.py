"""The tyre: radial-spring contact over the road profile (paper eqs. 13–14) and traction.

Radial-spring contact
---------------------
``N_t`` radial spring–damper elements (stiffness k_R [N/m], damping c_R [N·s/m] each) are spread
evenly over the lower half circle of radius R, element j at the angle

.. math:: \\alpha_j = \\pi + (j + \\tfrac12)\\,\\pi / N_t, \\qquad j = 0 … N_t - 1,

measured from the +x axis (forward), so its unit vector :math:`e_j = (\\cos\\alpha_j,
\\sin\\alpha_j)` points down-forward (cos > 0) or down-backward. The element's deflection
:math:`\\Delta\\delta_j = R - d_j` where :math:`d_j` is the distance from the wheel centre along
:math:`e_j` to where the ray meets the road profile (the classic radial-spring model, not the
vertical-height shortcut). The ray–profile intersection solves
:math:`g(d) = z_w + d \\sin\\alpha_j - h(x_w + d\\cos\\alpha_j) = 0` by safeguarded Newton
steps on the piecewise-linear profile (exact within one grid segment). An element is taken to be
in contact when its tip lies below the road; a bump that pierces the ray between the centre and
the tip but not at the tip (only possible for obstacles far steeper than road roughness) is
missed. The deflection rate follows from implicit differentiation of g(d) = 0:

.. math:: \\Delta v_j = -\\dot d_j = \\frac{\\dot z_w - h'(x_j)\\,\\dot x_w}{\\sin\\alpha_j -
   h'(x_j) \\cos\\alpha_j}.

Each element pushes the wheel centre away from the road along :math:`-e_j`; the contact force on
the wheel is

.. math::

    F_{x} = -\\sum_j F_j \\cos\\alpha_j, \\quad F_{z} = -\\sum_j F_j \\sin\\alpha_j, \\qquad
    F_j = \\max(k_R \\Delta\\delta_j + c_R \\Delta v_j,\\ 0)\\ \\text{if}\\ \\Delta\\delta_j > 0,
    \\ \\text{else}\\ 0,

which is eqs. (13)–(14) with the signs written out (F_z > 0 upward on the wheel).

**Deviation from the paper.** Eqs. (13)–(14) keep the damper term :math:`c_R \\Delta v_j` when
:math:`\\Delta\\delta_j \\le 0`, i.e. an element *off* the road still exerts a force; an element
leaving the road would pull the tyre back onto it, and a wheel in the air would feel damping
against an absent ground. Here an element carries force only while in contact, and its force is
clipped at zero (a damper in an element that unloads quickly cannot pull: the road can only
push). The contact force is therefore compressive only and vanishes when the wheel lifts off.

Traction
--------
:math:`F_x = \\mu(s)\\, F_z` with the longitudinal slip

.. math:: s = \\frac{\\omega R_e - v}{\\max(|\\omega R_e|, |v|, v_\\varepsilon)},

clipped to [−1, 1]. ``v_eps`` [m/s] keeps the slip finite at standstill (a launch starts at
ω = v = 0, where the textbook definition is 0/0); below it the slip is the relative speed over
v_eps, a linear viscous law. That law is stiff: a wheel of inertia I_w [kg·m²] has the
eigenvalue ≈ R_e² μ'(0) F_z / (I_w v_eps) [1/s] (μ'(0) = c1·c2 − c3 ≈ 20 on dry asphalt), about
1.5e4 s⁻¹ for R_e = 0.3 m, F_z = 4 kN, I_w = 1 kg·m² and the default v_eps = 0.5 m/s; an explicit
integrator must keep its step below ≈ 2.8 / eigenvalue.

Units: every kernel takes and returns SI ([m], [m/s], [rad/s], [N], [N/m], [N·s/m]).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from dctval.core.errors import InputError
from dctval.model.declare import (
    Array,
    Energy,
    Output,
    Param,
    ParamTable,
    Range,
    State,
    Subsystem,
)
from dctval.model.road import road_height_slope
from dctval.model.surfaces import adhesion_coefficient

#: Default regularising speed of the slip definition [m/s] (see the module docstring).
TRACTION_V_EPS = 0.5


@njit(cache=True, inline="always")
def _max_height(xa: float, xb: float, x0: float, dx: float, z: np.ndarray) -> float:
    """Maximum [m] of the piecewise-linear profile over [xa, xb] (samples and both ends)."""
    h, _ = road_height_slope(xa, x0, dx, z)
    hb, _ = road_height_slope(xb, x0, dx, z)
    if hb > h:
        h = hb
    n = z.shape[0]
    i0 = int(math.ceil((xa - x0) / dx))
    i1 = int(math.floor((xb - x0) / dx))
    if i0 < 0:
        i0 = 0
    if i1 > n - 1:
        i1 = n - 1
    for i in range(i0, i1 + 1):
        if z[i] > h:
            h = z[i]
    return h


@njit(cache=True, inline="always")
def _lookup(x: float, x0: float, dx: float, z: np.ndarray, i_prev: int, dz_prev: float,
            hs_prev: float) -> tuple[float, float, int, float]:
    """:func:`~dctval.model.road.road_height_slope` (height, slope) and the grid segment (−1
    beyond the ends) and its rise: in the segment ``i_prev`` of the previous lookup, its rise
    ``dz_prev`` and slope ``hs_prev`` are reused (the same numbers, one division fewer)."""
    u = (x - x0) / dx
    n = z.shape[0]
    if u <= 0.0:
        return z[0], 0.0, -1, 0.0
    if u >= n - 1:
        return z[n - 1], 0.0, -1, 0.0
    i = int(u)
    f = u - i
    if i == i_prev:
        dz = dz_prev
        hs = hs_prev
    else:
        dz = z[i + 1] - z[i]
        hs = dz / dx
    return z[i] + f * dz, hs, i, dz


@njit(cache=True, inline="always")
def _element_force(x_w: float, z_w: float, vx_w: float, vz_w: float, ca: float, sa: float,
                   radius: float, k_radial: float, c_radial: float, road_x0: float,
                   road_dx: float, road_z: np.ndarray, flat: bool,
                   h_flat: float) -> tuple[float, float, float]:
    """(f_x, f_z, deflection) of one radial element with direction (ca, sa); see the module.

    ``flat``: every grid sample the rays can reach holds the same height, so every road
    lookup inside the span returns ``h_flat`` (that height + 0.0, as the interpolation
    computes it) and the slope 0.0 (0.0 / dx): the same numbers without the lookups.
    """
    xt = x_w + radius * ca
    zt = z_w + radius * sa
    seg = -1
    dz = 0.0
    if flat:
        ht = h_flat
        hs = 0.0
    else:
        ht, hs, seg, dz = _lookup(xt, road_x0, road_dx, road_z, -1, 0.0, 0.0)
    if zt >= ht:
        return 0.0, 0.0, 0.0
    # g(d) = z_w + d*sa - h(x_w + d*ca): g(lo) >= 0 >= g(hi); Newton, kept in the bracket.
    # The first iterate d = R is the tip, whose road height and slope are known: g(R) < 0.
    lo = 0.0
    hi = radius
    d = radius
    g = zt - ht
    if abs(g) < 1e-10:
        return 0.0, 0.0, 0.0            # converged at the tip: no deflection
    dg = sa - hs * ca
    d_new = d - g / dg if dg < 0.0 else 0.5 * (lo + hi)
    if not (lo < d_new < hi):
        d_new = 0.5 * (lo + hi)
    d = d_new
    for _ in range(7):
        if flat:
            h = h_flat
            hs = 0.0
        else:
            h, hs, seg, dz = _lookup(x_w + d * ca, road_x0, road_dx, road_z, seg, dz, hs)
        g = z_w + d * sa - h
        if g > 0.0:
            lo = d
        else:
            hi = d
        if abs(g) < 1e-10:
            break
        dg = sa - hs * ca
        d_new = d - g / dg if dg < 0.0 else 0.5 * (lo + hi)
        if not (lo < d_new < hi):
            d_new = 0.5 * (lo + hi)
        d = d_new
    delta = radius - d
    if delta <= 0.0:
        return 0.0, 0.0, 0.0
    denom = sa - hs * ca
    rate = (vz_w - hs * vx_w) / denom if denom < 0.0 else 0.0
    force = k_radial * delta + c_radial * rate
    if force <= 0.0:
        return 0.0, 0.0, delta
    return -force * ca, -force * sa, delta


@njit(cache=True)
def element_directions(n_elements: int) -> tuple[float, float, float, float, float, float]:
    """cos, sin of the element spacing π/N_t and of the two bottom elements' angles (kernel).

    The element loop of :func:`radial_spring_tire` rotates from the bottom element outwards
    (two trig calls per direction, not two per element); these six values depend on N_t
    alone, so the model packs them once (``P_TYRE_CD`` …) instead of every call.
    """
    dalpha = math.pi / n_elements
    j0 = n_elements // 2
    alpha0 = math.pi + (j0 + 0.5) * dalpha
    return (math.cos(dalpha), math.sin(dalpha), math.cos(alpha0), math.sin(alpha0),
            math.cos(alpha0 - dalpha), math.sin(alpha0 - dalpha))


@njit(cache=True, inline="always")
def _contact(x_w: float, z_w: float, vx_w: float, vz_w: float, radius: float,
             n_elements: int, k_radial: float, c_radial: float, road_x0: float,
             road_dx: float, road_z: np.ndarray, h_max: float, cd: float, sd: float,
             ca0: float, sa0: float, ca1: float, sa1: float, flat: bool,
             h_flat: float) -> tuple[float, float, float]:
    """The element sum of :func:`radial_spring_tire` given an upper bound ``h_max`` [m] of the
    road under the rays' x-span (any bound gives the same result: an element whose tip lies
    above it cannot touch, one visited in vain adds exact zeros) and the element directions
    (:func:`element_directions`)."""
    fx = 0.0
    fz = 0.0
    deflection = 0.0
    if z_w - radius >= h_max:
        return 0.0, 0.0, 0.0
    j0 = n_elements // 2
    for direction in (1, -1):
        # cos/sin of alpha_j by rotation from the bottom element
        if direction == 1:
            ca = ca0
            sa = sa0
            count = n_elements - j0
        else:
            ca = ca1
            sa = sa1
            count = j0
        step_s = sd * direction
        for _j in range(count):
            c_now = ca
            s_now = sa
            ca = c_now * cd - s_now * step_s
            sa = s_now * cd + c_now * step_s
            zt = z_w + radius * s_now
            if zt >= h_max:
                break
            f = _element_force(x_w, z_w, vx_w, vz_w, c_now, s_now, radius, k_radial, c_radial,
                               road_x0, road_dx, road_z, flat, h_flat)
            if f[2] > deflection:
                deflection = f[2]
            fx += f[0]
            fz += f[1]
    return fx, fz, deflection


@njit(cache=True)
def radial_spring_tire(
    x_w: float,
    z_w: float,
    vx_w: float,
    vz_w: float,
    radius: float,
    n_elements: int,
    k_radial: float,
    c_radial: float,
    road_x0: float,
    road_dx: float,
    road_z: np.ndarray,
) -> tuple[float, float, float]:
    """Contact force of the radial-spring tyre on the wheel centre (eqs. 13–14, numba kernel).

    Parameters
    ----------
    x_w, z_w
        Wheel-centre position [m] (road distance, elevation).
    vx_w, vz_w
        Wheel-centre velocity [m/s].
    radius
        Unloaded tyre radius R [m].
    n_elements
        Number N_t of radial elements over the lower half circle.
    k_radial
        Stiffness k_R of one element [N/m] (see :func:`radial_stiffness_from_vertical`).
    c_radial
        Damping c_R of one element [N·s/m] (see :func:`radial_damping_from_vertical`).
    road_x0, road_dx, road_z
        The road arrays of :class:`~dctval.model.road.RoadProfile` (x0 [m], dx [m], z [m]).

    Returns
    -------
    f_x, f_z, deflection
        Contact force on the wheel [N] (f_z > 0 upward; f_x < 0 resists forward motion into a
        rise) and the largest element deflection [m] (geometric; 0 when the wheel is off the
        road).

    Notes
    -----
    Only the elements whose tips can reach the highest road point under the wheel are
    visited (outwards from the bottom element), so the cost grows with the contact patch,
    not with N_t: see the figures in the final report / ``tests``; N_t = 36…90 keeps 8…20
    elements in contact at a typical 1.5–2 cm static deflection of a 0.3 m tyre.
    The model's right-hand side calls :func:`radial_spring_tire_fast`, with the windowed road
    maximum precomputed in packing (the same result, bit for bit).
    """
    # Highest road point under the rays' x-span [x_w - R, x_w + R]: every point of a ray lies
    # at or above its tip, so an element whose tip is above it cannot touch, and tips rise
    # monotonically away from the bottom element: scan outwards from the bottom and stop.
    h_max = _max_height(x_w - radius, x_w + radius, road_x0, road_dx, road_z)
    cd, sd, ca0, sa0, ca1, sa1 = element_directions(n_elements)
    return _contact(x_w, z_w, vx_w, vz_w, radius, n_elements, k_radial, c_radial, road_x0,
                    road_dx, road_z, h_max, cd, sd, ca0, sa0, ca1, sa1, False, 0.0)


@njit(cache=True, inline="always")
def road_bound(x_w: float, road_x0: float, road_dx: float, road_z: np.ndarray,
               window: np.ndarray, width: int) -> tuple[float, bool]:
    """An upper bound [m] of the road over [x_w − R, x_w + R] from the windowed maximum, and
    whether the road is level there (every sample the rays can reach at one height).

    ``window[0, i]`` = max(z[i : i + width]), ``window[1, i]`` the minimum
    (:func:`window_maximum`, ``width`` ≥ 2R/dx + 1 samples): the samples a … b, with a grid
    step of margin on either side of the span, are covered by the two windows starting at a
    and at b − width + 1, so two reads replace the scan of the ~2R/dx samples under the tyre.
    The interpolated profile never exceeds its samples, so the bound holds between them too.
    Level only away from the grid's ends (where the lookups return the end sample as is).
    """
    n = road_z.shape[0]
    i = int(math.floor((x_w - road_x0) / road_dx))
    half = width // 2 + 1
    a = i - half - 1
    b = i + half + 2
    if a < 0:
        a = 0
    if b > n - 1:
        b = n - 1
    span = b - a + 1
    if span < width or 2 * width < span:
        h = road_z[a] if a <= n - 1 else road_z[n - 1]
        for k in range(a, b + 1):
            if road_z[k] > h:
                h = road_z[k]
        return h, False
    h = window[0, a]
    hb = window[0, b - width + 1]
    if hb > h:
        h = hb
    lo = window[1, a]
    lb = window[1, b - width + 1]
    if lb < lo:
        lo = lb
    return h, (lo == h and a > 0 and b < n - 1)


@njit(cache=True, inline="always")
def radial_spring_tire_fast(x_w: float, z_w: float, vx_w: float, vz_w: float, radius: float,
                            n_elements: int, k_radial: float, c_radial: float,
                            road_x0: float, road_dx: float, road_z: np.ndarray,
                            window: np.ndarray, width: int,
                            directions: tuple) -> tuple[float, float, float]:
    """:func:`radial_spring_tire` with the road's windowed maximum precomputed in packing
    (``AR_TYRE_HMAX``, ``P_TYRE_HW``; :func:`road_bound`) and the element ``directions``
    packed (:func:`element_directions`, ``P_TYRE_CD`` …): the same forces, bit for bit (numba
    kernel of the right-hand side)."""
    h_max, flat = road_bound(x_w, road_x0, road_dx, road_z, window, width)
    cd, sd, ca0, sa0, ca1, sa1 = directions
    return _contact(x_w, z_w, vx_w, vz_w, radius, n_elements, k_radial, c_radial, road_x0,
                    road_dx, road_z, h_max, cd, sd, ca0, sa0, ca1, sa1, flat, h_max + 0.0)


def window_width(radius: float, dx: float) -> int:
    """Samples [1] of the tyre's windowed road maximum: ≥ 2R/dx + 1 (:func:`road_bound`)."""
    return int(2.0 * radius / dx) + 2


def window_maximum(z: np.ndarray, width: int) -> np.ndarray:
    """Rows max(z[i : i + width]) and min(z[i : i + width]) [m] for every i (shorter windows
    at the end): the tyre's road bound and level test (:func:`road_bound`)."""
    z = np.asarray(z, dtype=np.float64)
    hi = z.copy()
    lo = z.copy()
    for k in range(1, width):
        np.maximum(hi[:-k], z[k:], out=hi[:-k])
        np.minimum(lo[:-k], z[k:], out=lo[:-k])
    return np.vstack([hi, lo])


@njit(cache=True)
def wheel_slip(v_circ: float, v: float, v_eps: float) -> float:
    """Longitudinal slip s [1] from circumferential speed ω·R_e and ground speed [m/s] (kernel).

    :math:`s = (\\omega R_e - v) / \\max(|\\omega R_e|, |v|, v_\\varepsilon)`, clipped to [−1, 1].
    """
    den = max(abs(v_circ), abs(v), v_eps)
    s = (v_circ - v) / den
    if s > 1.0:
        return 1.0
    if s < -1.0:
        return -1.0
    return s


@njit(cache=True)
def traction_force(
    omega: float,
    v: float,
    r_eff: float,
    f_normal: float,
    c1: float,
    c2: float,
    c3: float,
    v_eps: float,
) -> tuple[float, float]:
    """Longitudinal tyre force F_x = μ(s)·F_z [N] and the slip s [1] (numba kernel).

    Parameters
    ----------
    omega
        Wheel speed ω [rad/s].
    v
        Ground speed of the wheel centre along the road [m/s].
    r_eff
        Effective rolling radius R_e [m].
    f_normal
        Normal load F_z [N]; negative (lift-off) counts as 0.
    c1, c2, c3
        Burckhardt coefficients of the surface [1].
    v_eps
        Regularising speed [m/s] (:data:`TRACTION_V_EPS`).

    Returns
    -------
    force, slip
        Traction force on the wheel along the road, forward positive [N]; slip [1].
    """
    slip = wheel_slip(omega * r_eff, v, v_eps)
    fn = f_normal if f_normal > 0.0 else 0.0
    return adhesion_coefficient(slip, c1, c2, c3) * fn, slip


@njit(cache=True)
def to_road_frame(f_x: float, f_z: float, grade: float) -> tuple[float, float]:
    """Rotate a force (f_x, f_z) [N] into road axes: (tangential, normal) on a slope ``grade``."""
    c = 1.0 / math.sqrt(1.0 + grade * grade)
    s = grade * c
    return f_x * c + f_z * s, -f_x * s + f_z * c


@njit(cache=True)
def from_road_frame(f_t: float, f_n: float, grade: float) -> tuple[float, float]:
    """Rotate a (tangential, normal) road-axis force [N] on a slope ``grade`` into (f_x, f_z)."""
    c = 1.0 / math.sqrt(1.0 + grade * grade)
    s = grade * c
    return f_t * c - f_n * s, f_t * s + f_n * c


# --- static helpers on a flat road (initial equilibrium, parameter matching) -----------------


def element_angles(n_elements: int) -> np.ndarray:
    """Angles α_j [rad] of the radial elements (lower half circle, from the +x axis)."""
    if n_elements < 1:
        raise InputError(None, f"the tyre needs at least one radial element, got {n_elements}")
    return np.pi + (np.arange(n_elements) + 0.5) * np.pi / n_elements


def _thresholds(radius: float, n_elements: int) -> np.ndarray:
    """Deflection [m] at which each element touches a flat road: R (1 − |sin α_j|)."""
    return radius * (1.0 - np.abs(np.sin(element_angles(n_elements))))


def flat_road_force(deflection: float, radius: float, n_elements: int,
                    k_radial: float) -> tuple[float, float]:
    """Static contact force (f_x, f_z) [N] on a flat road with the centre ``deflection`` [m] low.

    With the centre at R − δ above the road, element j reaches the road at
    d_j = (R − δ)/|sin α_j|, so Δδ_j = R − d_j and

    .. math::

        F_z = k_R \\sum_{\\Delta\\delta_j > 0} \\left(\\delta - R (1 - |\\sin\\alpha_j|)\\right),

    while the longitudinal components of symmetric elements cancel.
    """
    alpha = element_angles(n_elements)
    s = np.abs(np.sin(alpha))
    dd = radius - (radius - deflection) / s
    f = np.where(dd > 0.0, k_radial * dd, 0.0)
    return float(-(f * np.cos(alpha)).sum()), float((f * s).sum())


def contact_elements(deflection: float, radius: float, n_elements: int) -> int:
    """Number of elements in contact on a flat road at centre ``deflection`` [m]."""
    return int((_thresholds(radius, n_elements) < deflection).sum())


def effective_vertical_stiffness(deflection: float, radius: float, n_elements: int,
                                 k_radial: float) -> float:
    """Tangent vertical stiffness dF_z/dδ [N/m] of the radial-spring tyre on a flat road.

    From :func:`flat_road_force`: dF_z/dδ = k_R × (number of elements in contact), so the tyre
    stiffens as the contact patch grows.
    """
    return float(k_radial * contact_elements(deflection, radius, n_elements))


def static_deflection(load: float, radius: float, n_elements: int, k_radial: float) -> float:
    """Centre deflection δ [m] at which the flat-road vertical force equals ``load`` [N].

    Exact: F_z(δ) is piecewise linear and increasing, with a kink where each element touches.
    """
    if load <= 0.0:
        return 0.0
    t = np.sort(_thresholds(radius, n_elements))
    target = load / k_radial
    for m in range(1, t.size + 1):
        # with the first m elements in contact: F/k = m δ − Σ t[:m]
        delta = (target + t[:m].sum()) / m
        upper = t[m] if m < t.size else np.inf
        if delta <= upper:
            return float(delta)
    raise AssertionError("unreachable: the last interval is unbounded")


def radial_stiffness_from_vertical(k_vertical: float, load: float, radius: float,
                                   n_elements: int) -> float:
    """Element stiffness k_R [N/m] that gives a tyre of vertical stiffness ``k_vertical`` [N/m].

    Secant match at the static ``load`` [N]: the radial-spring tyre deflects δ_s = load /
    k_vertical under that load, as the linear tyre would. Because F_z(δ) is linear in k_R,
    k_R = load / Σ(δ_s − t_j) over the elements in contact. The tangent stiffness at δ_s
    (:func:`effective_vertical_stiffness`) is higher: the radial-spring tyre is progressive.
    """
    if not (k_vertical > 0.0 and load > 0.0 and radius > 0.0):
        raise InputError(None, "tyre vertical stiffness, load and radius must be positive")
    delta = load / k_vertical
    t = _thresholds(radius, n_elements)
    active = t < delta
    if not active.any():
        raise InputError(None, f"static deflection {delta:.2e} m is too small for {n_elements} "
                         "elements to touch the road; use more elements")
    return float(load / (delta - t[active]).sum())


def radial_damping_from_vertical(c_vertical: float, deflection: float, radius: float,
                                 n_elements: int) -> float:
    """Element damping c_R [N·s/m] that gives vertical damping ``c_vertical`` [N·s/m].

    On a flat road each element in contact adds c_R to the vertical damping (its rate is
    ż/|sin α_j| and its vertical lever |sin α_j|), so c_R = c_vertical / n_contact at the static
    ``deflection`` [m].
    """
    n = contact_elements(deflection, radius, n_elements)
    if n == 0:
        raise InputError(None, "no tyre element is in contact at this deflection")
    return float(c_vertical / n)


def _derive(ctx) -> dict:
    """Static corner loads on a level road, the radial-spring tyre's elements, the wheel
    centres' reference heights and the low-speed damping of the transient slip."""
    from dctval.model.resistance import GRAVITY

    params = ctx.params
    b, mo, s, ty = params.body, params.mounts, params.suspension, params.tyre
    L = b.wheelbase
    a = b.cg_to_front
    grav = GRAVITY
    # static corner loads on a level road: body and powertrain over the axles
    d_pt = a - mo.cg[0]                     # powertrain CG behind the front axle [m]
    front_sprung = b.mass * grav * (L - a) / L + mo.mass * grav * (L - d_pt) / L
    rear_sprung = b.mass * grav * a / L + mo.mass * grav * d_pt / L
    f0_f, f0_r = front_sprung / 2.0, rear_sprung / 2.0
    load_f = f0_f + s.unsprung_mass[0] * grav
    load_r = f0_r + s.unsprung_mass[1] * grav
    nt = ty.elements
    k_r = radial_stiffness_from_vertical(ty.vertical_stiffness, ty.nominal_load, ty.radius, nt)
    c_r = radial_damping_from_vertical(ty.vertical_damping,
                                       ty.nominal_load / ty.vertical_stiffness, ty.radius, nt)
    zw_f = ty.radius - static_deflection(load_f, ty.radius, nt, k_r)
    zw_r = ty.radius - static_deflection(load_r, ty.radius, nt, k_r)
    width = window_width(ty.radius, ctx.road.dx)
    c1, c2, c3 = ctx.surface.coefficients
    slope0 = max(c1 * c2 - c3, 1e-6)          # μ'(0) of the adhesion curve
    return {
        "P_F0_F": f0_f, "P_F0_R": f0_r, "P_ZW_F": zw_f, "P_ZW_R": zw_r,
        "P_HUBZ_F": zw_f - b.cg_height, "P_HUBZ_R": zw_r - b.cg_height,
        "P_KR": k_r, "P_CR": c_r,
        "P_TAU_D": ty.low_speed_damping * ty.relaxation_length / (ty.nominal_load * slope0),
        "reference": np.array([[0.0, zw_f], [0.0, zw_f], [-L, zw_r], [-L, zw_r]]),
        "P_TYRE_HW": float(width),
        **dict(zip(("P_TYRE_CD", "P_TYRE_SD", "P_TYRE_CA0", "P_TYRE_SA0", "P_TYRE_CA1",
                    "P_TYRE_SA1"), element_directions(int(nt)))),
        "AR_TYRE_HMAX": window_maximum(ctx.road.z, width),
    }


def _signals(v) -> list:
    return [
        ("tyre_load_f", v.aux("A_LOAD") + v.aux("A_LOAD", 1), "N"),
        ("tyre_load_r", v.aux("A_LOAD", 2) + v.aux("A_LOAD", 3), "N"),
    ]


@dataclass(frozen=True)
class TyreParams:
    """Radial-spring tyre (eqs. 13–14) and transient longitudinal slip.

    Attributes
    ----------
    radius
        Unloaded radius R [m].
    elements
        N_t radial elements over the lower half circle [1].
    vertical_stiffness
        Secant vertical stiffness at the nominal load [N/m] (sets k_R).
    vertical_damping
        Vertical damping [N·s/m] (sets c_R).
    nominal_load
        Load at which ``vertical_stiffness`` holds [N].
    relaxation_length
        σ of the transient slip [m].
    low_speed_damping
        Damping of the tyre's longitudinal deflection at standstill [N·s/m].
    """

    radius: float
    elements: int
    vertical_stiffness: float
    vertical_damping: float
    nominal_load: float
    relaxation_length: float
    low_speed_damping: float

    _signed: ClassVar[tuple[str, ...]] = ()


#: The physical range of every key of ``[tyre]`` (:mod:`dctval.model.param_ranges`).
RANGES: dict[str, Range | tuple[Range, ...]] = {
    "tyre.radius": Range(0.15, 1.0, "m", "car to light-truck tyres"),
    "tyre.elements": Range(4, 360, "1", "radial springs around the tyre (1° at most); each "
                           "costs time in every step"),
    "tyre.vertical_stiffness": Range(1e4, 5e6, "N/m", "car tyres ~200 kN/m (FIELD_NOTES)"),
    "tyre.vertical_damping": Range(0.0, 1e5, "N·s/m", "tyres damp little"),
    "tyre.nominal_load": Range(100.0, 1e5, "N", "wheel loads of cars and vans"),
    "tyre.relaxation_length": Range(0.01, 3.0, "m", "passenger tyres 0.3–0.5 m (Pacejka); 0 "
                                    "divides by zero"),
    "tyre.low_speed_damping": Range(0.0, 1e6, "N·s/m", "standstill damping"),
}


#: The tyres' declaration (:mod:`dctval.model.declare`).
SUBSYSTEM = Subsystem(
    "tyre", "radial-spring tyre over the road, transient slip (eqs. 13–14)",
    states=(State("U", "m", "longitudinal tyre deflection per wheel", size=4),),
    params=(
        Param("P_R", "m", "tyre.radius"),
        Param("P_NT", "1", "tyre.elements"),
        Param("P_SIGMA", "m", "tyre.relaxation_length"),
        Param("P_KR", "N/m", None, "radial element stiffness"),
        Param("P_CR", "N·s/m", None, "radial element damping"),
        Param("P_TAU_D", "s", None, "low-speed damping time of the transient slip"),
        Param("P_F0_F", "N", None, "static sprung load per front corner"),
        Param("P_F0_R", "N", None, "static sprung load per rear corner"),
        Param("P_ZW_F", "m", None, "front wheel centre height at rest"),
        Param("P_ZW_R", "m", None, "rear wheel centre height at rest"),
        Param("P_HUBZ_F", "m", None, "front hub height over the body CG"),
        Param("P_HUBZ_R", "m", None, "rear hub height over the body CG"),
        Param("P_TYRE_HW", "1", None, "samples per window of the windowed road maximum"),
        Param("P_TYRE_CD", "1", None, "cos of the element spacing π/N_t"),
        Param("P_TYRE_SD", "1", None, "sin of the element spacing π/N_t"),
        Param("P_TYRE_CA0", "1", None, "cos of the angle of element N_t // 2"),
        Param("P_TYRE_SA0", "1", None, "sin of the angle of element N_t // 2"),
        Param("P_TYRE_CA1", "1", None, "cos of the angle of element N_t // 2 − 1"),
        Param("P_TYRE_SA1", "1", None, "sin of the angle of element N_t // 2 − 1"),
    ),
    outputs=(Output("A_LOAD", "N", "tyre normal load per wheel", size=4),),
    arrays=(Array("AR_TYRE_HMAX", "road maximum and minimum [m] over the P_TYRE_HW samples "
                  "from each grid point (the tyre's contact search)"),),
    energy=(Energy("E_TYRE_Z", "tyre_vertical", "dissipated", "radial-spring contact work"),
            Energy("E_TYRE_X", "tyre_longitudinal", "dissipated", "longitudinal slip work")),
    derive=_derive, signals=_signals,
    tables=(ParamTable("tyre", TyreParams, RANGES),))
