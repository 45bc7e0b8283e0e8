"""Radial-spring tyre (eqs. 13–14), its static helpers, traction from slip and adhesion."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from dctval.core.errors import InputError
from dctval.model.road import make_road, road_height_slope
from dctval.model.surfaces import SURFACES
from dctval.model.tire import (
    contact_elements,
    effective_vertical_stiffness,
    element_angles,
    element_directions,
    flat_road_force,
    from_road_frame,
    radial_damping_from_vertical,
    radial_spring_tire,
    radial_spring_tire_fast,
    radial_stiffness_from_vertical,
    static_deflection,
    to_road_frame,
    traction_force,
    wheel_slip,
    window_maximum,
    window_width,
)

R = 0.3  # tyre radius [m]
NT = 72  # radial elements
LOAD = 4000.0  # static wheel load [N]
KV = 2.0e5  # vertical tyre stiffness [N/m]
KR = radial_stiffness_from_vertical(KV, LOAD, R, NT)
X0, DX = -5.0, 0.01
XG = X0 + DX * np.arange(3001)


def _plane(grade: float) -> np.ndarray:
    return np.ascontiguousarray(grade * XG)


def _reference_plane_force(x_w, z_w, vx, vz, grade, k, c):
    """Independent per-element sum on the plane h = grade·x (closed-form ray intersection)."""
    fx = fz = 0.0
    for a in element_angles(NT):
        ca, sa = math.cos(a), math.sin(a)
        d = (z_w - grade * x_w) / (grade * ca - sa)  # z_w + d sa = grade (x_w + d ca)
        delta = R - d
        if delta <= 0 or d <= 0:  # no contact, or the plane is met behind the centre
            continue
        rate = (vz - grade * vx) / (sa - grade * ca)
        f = max(k * delta + c * rate, 0.0)
        fx -= f * ca
        fz -= f * sa
    return fx, fz


def test_flat_road_longitudinal_components_cancel_and_vertical_matches_analytic_sum():
    z = _plane(0.0)
    for delta in (0.002, 0.01, 0.02, 0.04):
        fx, fz, deflection = radial_spring_tire(0.0, R - delta, 0.0, 0.0, R, NT, KR, 0.0,
                                                X0, DX, z)
        t = R * (1.0 - np.abs(np.sin(element_angles(NT))))
        analytic = KR * np.clip(delta - t, 0.0, None).sum()
        assert fz == pytest.approx(analytic, rel=1e-9)
        assert abs(fx) < 1e-9 * fz
        assert 0.0 < deflection <= delta
        assert flat_road_force(delta, R, NT, KR)[1] == pytest.approx(fz, rel=1e-9)


def test_off_the_road_there_is_no_force_even_when_moving():
    z = _plane(0.0)
    assert radial_spring_tire(0.0, R + 0.01, 3.0, -2.0, R, NT, KR, 500.0, X0, DX, z) == (
        0.0, 0.0, 0.0)


def test_ray_intersection_on_a_slope_matches_the_closed_form():
    for grade in (0.05, 0.15, -0.1):
        z = _plane(grade)
        x_w = 1.3
        z_w = grade * x_w + (R - 0.012) * math.sqrt(1 + grade**2)
        got = radial_spring_tire(x_w, z_w, 2.0, -0.1, R, NT, KR, 300.0, X0, DX, z)
        ref = _reference_plane_force(x_w, z_w, 2.0, -0.1, grade, KR, 300.0)
        assert got[0] == pytest.approx(ref[0], rel=1e-7, abs=1e-6)
        assert got[1] == pytest.approx(ref[1], rel=1e-7)


def test_on_a_uniform_slope_the_force_is_normal_to_the_road():
    for grade in (0.1, 0.3):
        z = _plane(grade)
        z_w = (R - 0.015) * math.sqrt(1 + grade**2)
        fx, fz, _ = radial_spring_tire(0.0, z_w, 0.0, 0.0, R, NT, KR, 0.0, X0, DX, z)
        assert fx / fz == pytest.approx(-grade, rel=0.05)
        ft, fn = to_road_frame(fx, fz, grade)
        assert abs(ft) < 0.05 * fn


def test_force_tilts_backwards_at_a_ramp_and_rear_wheel_later():
    road = make_road("I", 30.0, grade=0.1, ramp_start=0.45, ramp_transition=0.0, x0=X0)
    z_w = R - static_deflection(LOAD, R, NT, KR)
    # before the ramp: symmetric, no longitudinal force
    fx0, fz0, _ = radial_spring_tire(0.0, z_w, 0.0, 0.0, R, NT, KR, 0.0, road.x0, road.dx, road.z)
    assert abs(fx0) < 1e-6 * fz0
    # the contact patch reaches the kink: front elements compress, the force points backwards
    x_w = 0.45 - 0.05
    fx, fz, _ = radial_spring_tire(x_w, z_w, 0.0, 0.0, R, NT, KR, 0.0, road.x0, road.dx, road.z)
    assert fx < -0.01 * fz and fz > fz0


def test_rolling_onto_a_rise_compresses_the_damper():
    # a wheel moving forward into a rise sees a positive deflection rate: extra vertical force
    z = _plane(0.1)
    z_w = (R - 0.012) * math.sqrt(1.01)
    still = radial_spring_tire(0.0, z_w, 0.0, 0.0, R, NT, KR, 400.0, X0, DX, z)
    moving = radial_spring_tire(0.0, z_w, 5.0, 0.0, R, NT, KR, 400.0, X0, DX, z)
    assert moving[1] > still[1]
    assert moving[0] < still[0]


def test_vertical_damping_equals_contact_elements_times_element_damping():
    z = _plane(0.0)
    delta = 0.015
    c = 200.0
    n = contact_elements(delta, R, NT)
    static = radial_spring_tire(0.0, R - delta, 0.0, 0.0, R, NT, KR, c, X0, DX, z)[1]
    down = radial_spring_tire(0.0, R - delta, 0.0, -0.1, R, NT, KR, c, X0, DX, z)[1]
    assert down - static == pytest.approx(n * c * 0.1, rel=1e-9)
    assert radial_damping_from_vertical(n * c, delta, R, NT) == pytest.approx(c)


def test_a_fast_unloading_damper_never_pulls_the_tyre_onto_the_road():
    # paper eqs. 13-14 would give a negative (pulling) force here; the contact only pushes
    z = _plane(0.0)
    fx, fz, d = radial_spring_tire(0.0, R - 0.005, 0.0, 10.0, R, NT, KR, 5000.0, X0, DX, z)
    assert fz == 0.0 and fx == 0.0
    assert d == pytest.approx(0.005, rel=0.02)  # still geometrically deflected
    fz_mid = radial_spring_tire(0.0, R - 0.02, 0.0, 0.3, R, NT, KR, 5000.0, X0, DX, z)[1]
    assert fz_mid >= 0.0


def test_enveloping_a_short_bump_is_smoother_than_a_point_follower():
    # a 1 cm high, 5 cm long cosine bump at x = 1 m; wheel centre at its static height
    x = 0.001 * np.arange(2001)  # finer grid: 1 mm from 0 to 2 m
    bump = np.where(np.abs(x - 1.0) < 0.025, 0.005 * (1 + np.cos(np.pi * (x - 1.0) / 0.025)), 0.0)
    bump = np.ascontiguousarray(bump)
    delta0 = static_deflection(LOAD, R, NT, KR)
    xs = np.linspace(0.5, 1.5, 2001)
    radial = np.array([radial_spring_tire(xw, R - delta0, 0.0, 0.0, R, NT, KR, 0.0, 0.0,
                                          0.001, bump)[1] for xw in xs]) - LOAD
    point = KV * np.interp(xs, x, bump)  # linear point follower of the same static stiffness
    assert radial.max() < point.max()
    slope_r = np.abs(np.diff(radial)).max()
    slope_p = np.abs(np.diff(point)).max()
    assert slope_r < 0.5 * slope_p
    width_r = np.ptp(xs[radial > 0.1 * radial.max()])
    width_p = np.ptp(xs[point > 0.1 * point.max()])
    assert width_r > 2.0 * width_p  # the contact patch spreads the bump out


def test_static_helpers_are_consistent():
    delta = static_deflection(LOAD, R, NT, KR)
    assert delta == pytest.approx(LOAD / KV, rel=1e-12)  # secant match
    assert flat_road_force(delta, R, NT, KR)[1] == pytest.approx(LOAD, rel=1e-12)
    # tangent stiffness = k_R x contact elements, and = finite difference of F_z(delta)
    h = 1e-7
    fd = (flat_road_force(delta + h, R, NT, KR)[1] - flat_road_force(delta - h, R, NT, KR)[1]) / (
        2 * h)
    assert effective_vertical_stiffness(delta, R, NT, KR) == pytest.approx(fd, rel=1e-5)
    # the radial-spring tyre is progressive: tangent stiffness above the secant
    assert effective_vertical_stiffness(delta, R, NT, KR) > KV
    for load in (500.0, 3000.0, 9000.0):
        d = static_deflection(load, R, NT, KR)
        assert flat_road_force(d, R, NT, KR)[1] == pytest.approx(load, rel=1e-10)
    assert static_deflection(0.0, R, NT, KR) == 0.0
    with pytest.raises(InputError):
        radial_stiffness_from_vertical(-1.0, LOAD, R, NT)


def test_wheel_slip_definition():
    assert wheel_slip(1.1, 1.0, 0.5) == pytest.approx(0.1 / 1.1)
    assert wheel_slip(1.0, 1.1, 0.5) == pytest.approx(-0.1 / 1.1)
    assert wheel_slip(0.0, 0.0, 0.5) == 0.0  # standstill: finite
    assert wheel_slip(0.1, 0.0, 0.5) == pytest.approx(0.2)  # below v_eps: relative speed / v_eps
    assert wheel_slip(5.0, -1.0, 0.5) == 1.0  # clipped
    assert wheel_slip(-5.0, 1.0, 0.5) == -1.0


def test_traction_force_is_mu_of_slip_times_load():
    s = SURFACES["dry-asphalt"]
    omega = 10.0
    v = omega * 0.3 * (1 - s.slip_at_peak)
    force, slip = traction_force(omega, v, 0.3, LOAD, s.c1, s.c2, s.c3, 0.5)
    assert slip == pytest.approx(s.slip_at_peak)
    assert force == pytest.approx(s.mu_peak * LOAD, rel=1e-9)
    # braking is antisymmetric, lift-off carries nothing, free rolling carries nothing
    fb, _ = traction_force(omega, omega * 0.3 / (1 - s.slip_at_peak), 0.3, LOAD, s.c1, s.c2,
                           s.c3, 0.5)
    assert fb == pytest.approx(-force, rel=1e-6)
    assert traction_force(omega, 4.0, 0.3, -100.0, s.c1, s.c2, s.c3, 0.5)[0] == 0.0
    assert traction_force(omega, 3.0, 0.3, LOAD, s.c1, s.c2, s.c3, 0.5)[0] == pytest.approx(0.0)
    # lower adhesion, lower maximum traction
    forces = [max(traction_force(omega, omega * 0.3 * (1 - x), 0.3, LOAD, *srf.coefficients,
                                 0.5)[0] for x in np.linspace(0, 0.99, 200))
              for srf in (SURFACES["dry-asphalt"], SURFACES["wet"], SURFACES["snow"])]
    assert forces[0] > forces[1] > forces[2]


def test_road_frame_rotation_round_trip():
    for grade in (0.0, 0.1, -0.2):
        ft, fn = to_road_frame(123.0, 4567.0, grade)
        assert np.allclose(from_road_frame(ft, fn, grade), (123.0, 4567.0))
        assert math.hypot(ft, fn) == pytest.approx(math.hypot(123.0, 4567.0))
    # gravity on a 10 % slope: downhill component m g sin(alpha)
    ft, fn = to_road_frame(0.0, -1000.0, 0.1)
    assert ft == pytest.approx(-1000.0 * 0.1 / math.sqrt(1.01))
    assert fn == pytest.approx(-1000.0 / math.sqrt(1.01))


def test_rough_road_matches_a_brute_force_sum_over_all_elements():
    # every element, ray sampled densely: checks the intersection and the outward early exit
    road = make_road("E", 20.0, seed=8, x0=X0)
    d = np.linspace(0.0, R, 30001)
    for x_w in (0.3, 2.0, 5.5):
        z_w = road.height(x_w) + R - 0.015
        fx_ref = fz_ref = 0.0
        for a in element_angles(NT):
            ca, sa = math.cos(a), math.sin(a)
            g = z_w + d * sa - road.height(x_w + d * ca)
            below = np.nonzero(g <= 0.0)[0]
            if below.size == 0:
                continue
            delta = R - d[below[0]]
            fx_ref -= KR * delta * ca
            fz_ref -= KR * delta * sa
        fx, fz, _ = radial_spring_tire(x_w, z_w, 0.0, 0.0, R, NT, KR, 0.0, road.x0, road.dx,
                                       road.z)
        assert fz == pytest.approx(fz_ref, rel=2e-3)
        assert fx == pytest.approx(fx_ref, abs=2e-3 * fz_ref)


@pytest.mark.parametrize(("road_class", "grade"), [("I", 0.0), ("I", -0.08), ("B", 0.08),
                                                   ("E", 0.0)])
def test_fast_contact_is_bit_identical(road_class, grade):
    """The right-hand side's tyre (windowed road maximum and level test from packing) gives
    exactly the forces of :func:`radial_spring_tire`, on level and rough stretches, also at and
    beyond the ends of the road grid."""
    road = make_road(road_class, length=30.0, x0=X0, dx=DX, seed=3, grade=grade)
    width = window_width(R, road.dx)
    directions = element_directions(NT)
    hmax = window_maximum(road.z, width)
    rng = np.random.default_rng(7)
    xs = np.r_[rng.uniform(X0 - 0.5, X0 + road.length + 0.5, 400), X0, X0 + road.length,
               X0 + 0.1, X0 + road.length - 0.1]
    for x in xs:
        h = float(road.height(x))
        for depth in (-0.01, 0.0, 0.005, 0.02, 0.05):
            args = (x, h + R - depth, 0.3, -0.05, R, NT, KR, 500.0, road.x0, road.dx, road.z)
            fast = radial_spring_tire_fast(*args, hmax, width, directions)
            assert fast == radial_spring_tire(*args)


# The contact kernel as it was before the speed work of issue 13 (one road lookup per Newton
# iterate, the road maximum scanned sample by sample, the element directions by trig): the
# optimised kernels must reproduce it bit for bit.
@njit(inline="always")
def _ref_max_height(xa: float, xb: float, x0: float, dx: float, z: np.ndarray) -> float:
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


@njit(inline="always")
def _ref_element_force(x_w: float, z_w: float, vx_w: float, vz_w: float, ca: float, sa: float,
                   radius: float, k_radial: float, c_radial: float, road_x0: float,
                   road_dx: float, road_z: np.ndarray) -> tuple[float, float, float]:
    xt = x_w + radius * ca
    zt = z_w + radius * sa
    ht, _ = road_height_slope(xt, road_x0, road_dx, road_z)
    if zt >= ht:
        return 0.0, 0.0, 0.0
    lo = 0.0
    hi = radius
    d = radius
    hs = 0.0
    for _ in range(8):
        h, hs = road_height_slope(x_w + d * ca, road_x0, road_dx, road_z)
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


@njit
def _reference_tire(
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
    fx = 0.0
    fz = 0.0
    deflection = 0.0
    h_max = _ref_max_height(x_w - radius, x_w + radius, road_x0, road_dx, road_z)
    if z_w - radius >= h_max:
        return 0.0, 0.0, 0.0
    dalpha = math.pi / n_elements
    cd = math.cos(dalpha)
    sd = math.sin(dalpha)
    j0 = n_elements // 2
    alpha0 = math.pi + (j0 + 0.5) * dalpha
    for direction in (1, -1):
        # cos/sin of alpha_j by rotation: two trig calls per direction, not two per element
        if direction == 1:
            ca = math.cos(alpha0)
            sa = math.sin(alpha0)
            count = n_elements - j0
        else:
            ca = math.cos(alpha0 - dalpha)
            sa = math.sin(alpha0 - dalpha)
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
            f = _ref_element_force(x_w, z_w, vx_w, vz_w, c_now, s_now, radius, k_radial, c_radial,
                               road_x0, road_dx, road_z)
            if f[2] > deflection:
                deflection = f[2]
            fx += f[0]
            fz += f[1]
    return fx, fz, deflection


@pytest.mark.parametrize(("road_class", "grade"), [("I", 0.0), ("B", 0.08), ("E", 0.0)])
def test_contact_matches_the_reference_kernel(road_class, grade):
    road = make_road(road_class, length=30.0, x0=X0, dx=DX, seed=5, grade=grade)
    width = window_width(R, road.dx)
    hmax = window_maximum(road.z, width)
    directions = element_directions(NT)
    rng = np.random.default_rng(11)
    for x in rng.uniform(X0 - 0.5, X0 + road.length + 0.5, 300):
        h = float(road.height(x))
        for depth in (0.0, 0.01, 0.03):
            args = (x, h + R - depth, 0.4, 0.07, R, NT, KR, 500.0, road.x0, road.dx, road.z)
            ref = _reference_tire(*args)
            assert radial_spring_tire(*args) == ref
            assert radial_spring_tire_fast(*args, hmax, width, directions) == ref
