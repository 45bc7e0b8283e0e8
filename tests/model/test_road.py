"""Road generation: ISO 8608 PSD, class ratios, reproducibility, the ramp and the numba kernels."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import welch

from dctval.core.errors import InputError
from dctval.model.road import (
    N_MAX,
    N_MIN,
    ROAD_CLASSES,
    RoadProfile,
    make_road,
    road_height,
    road_height_slope,
    roughness_psd,
)


def _band_ratios(road_class: str, seeds: range, dx: float = 0.01, length: float = 1300.0,
                 nperseg: int = 2**16, bands: int = 8) -> np.ndarray:
    """Welch PSD of generated roads / Gq(n), averaged over seeds and log-spaced bands."""
    spectra = []
    for seed in seeds:
        road = make_road(road_class, length, dx=dx, seed=seed, x0=0.0)
        f, p = welch(road.z, fs=1.0 / dx, nperseg=nperseg, window="hann", detrend="constant")
        spectra.append(p)
    p = np.mean(spectra, axis=0)
    edges = np.geomspace(N_MIN, N_MAX, bands + 1)
    ratios = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = (f >= lo) & (f < hi)
        assert m.sum() >= 3, "each band needs several Welch bins"
        ratios.append(p[m].mean() / roughness_psd(f[m], road_class).mean())
    return np.array(ratios)


@pytest.mark.parametrize("road_class", ["B", "D"])
def test_welch_psd_matches_gq_within_25_percent(road_class):
    ratios = _band_ratios(road_class, range(4))
    assert np.all(np.abs(ratios - 1.0) <= 0.25), ratios


def test_psd_at_reference_frequency_is_the_class_geometric_mean():
    # Gq(n0) of class B is 64e-6 m^3 (geometric mean), not the upper bound 128e-6.
    assert roughness_psd(0.1, "B") == pytest.approx(64e-6)
    assert roughness_psd(0.2, "B") == pytest.approx(16e-6)  # w = 2
    assert roughness_psd(0.005, "B") == 0.0 and roughness_psd(3.0, "B") == 0.0
    # one band of the generated road at n0 agrees with it too (coarse grid, long road)
    road = make_road("B", 6000.0, dx=0.05, seed=11, x0=0.0)
    f, p = welch(road.z, fs=20.0, nperseg=2**14)
    m = (f > 0.08) & (f < 0.125)
    assert p[m].mean() == pytest.approx(roughness_psd(f[m], "B").mean(), rel=0.25)


def test_class_ratio_b_is_four_times_a_in_psd():
    a = make_road("A", 200.0, seed=5)
    b = make_road("B", 200.0, seed=5)
    c = make_road("C", 200.0, seed=5)
    assert np.var(b.z) / np.var(a.z) == pytest.approx(4.0, rel=1e-9)
    assert np.var(c.z) / np.var(b.z) == pytest.approx(4.0, rel=1e-9)
    # and over the class ladder Gq(n0) quadruples
    values = [ROAD_CLASSES[k] for k in "ABCDEFGH"]
    assert np.allclose(np.array(values[1:]) / np.array(values[:-1]), 4.0)


def test_rms_height_matches_the_integral_of_the_psd():
    # sigma^2 = integral of Gq(n) dn over the band = Gq(n0) n0^2 (1/n_min - 1/n_max)
    road = make_road("C", 1300.0, seed=3, x0=0.0)
    expected = ROAD_CLASSES["C"] * 0.1**2 * (1 / N_MIN - 1 / N_MAX)
    assert np.var(road.z) == pytest.approx(expected, rel=0.2)


def test_same_seed_same_road_bit_for_bit_and_different_seeds_differ():
    r1 = make_road("B", 100.0, seed=42)
    r2 = make_road("B", 100.0, seed=42)
    r3 = make_road("B", 100.0, seed=43)
    assert np.array_equal(r1.z, r2.z)
    assert not np.allclose(r1.z, r3.z)
    assert np.corrcoef(r1.z, r3.z)[0, 1] < 0.9
    # a longer request extends the same road
    r4 = make_road("B", 150.0, seed=42)
    assert np.array_equal(r4.z[: r1.z.size], r1.z)


def test_smooth_road_and_datum():
    flat = make_road("I", 50.0)
    assert np.all(flat.z == 0.0) and np.all(flat.grade == 0.0)
    rough = make_road("E", 50.0, seed=2)
    assert rough.height(0.0) == pytest.approx(0.0, abs=1e-12)  # front contact at t=0 is datum
    assert np.ptp(rough.z) > 0.01


def test_rear_wheel_sees_the_front_profile_one_wheelbase_later_in_distance():
    road = make_road("C", 60.0, seed=9)
    wheelbase = 2.6
    front_x = np.linspace(0.0, 20.0, 401)
    rear_x = front_x - wheelbase
    # the rear wheel at distance s + wheelbase travelled sees what the front saw at s
    assert np.allclose(road.height(rear_x + wheelbase), road.height(front_x))
    assert road.x0 < -wheelbase - 0.5  # the profile covers the rear axle's start


def test_ramp_elevation_continuous_slope_reaches_grade():
    g, xs, lt = 0.10, 0.45, 0.5
    road = make_road("I", 40.0, grade=g, ramp_start=xs, ramp_transition=lt)
    x = road.x
    # elevation is continuous: the largest step between samples is bounded by grade * dx
    assert np.max(np.abs(np.diff(road.z))) <= g * road.dx + 1e-12
    # slope: 0 before, linear ramp through the transition, g after
    assert np.all(road.grade[x < xs] == 0.0)
    assert np.allclose(road.grade[x >= xs + lt], g)
    mid = xs + lt / 2
    assert road.slope(mid) == pytest.approx(g / 2)
    # elevation after the curve is the straight line g (x - xs - lt/2)
    after = x > xs + lt
    assert np.allclose(road.z[after], g * (x[after] - xs - lt / 2))
    # the grade array is the derivative of the ramp elevation
    assert np.allclose(np.gradient(road.z, road.dx)[5:-5], road.grade[5:-5], atol=g * road.dx)
    assert np.allclose(road.ramp_height(x), road.z, atol=1e-12)


def test_rear_wheel_reaches_the_ramp_one_wheelbase_later():
    wheelbase = 2.6
    road = make_road("I", 60.0, grade=0.1, ramp_start=0.45)
    s = np.linspace(0.0, 10.0, 10001)  # distance travelled
    front = road.height(s)
    rear = road.height(s - wheelbase)
    s_front = s[np.argmax(front > 1e-6)]
    s_rear = s[np.argmax(rear > 1e-6)]
    assert s_rear - s_front == pytest.approx(wheelbase, abs=2e-3)


def test_ramp_and_roughness_superpose():
    smooth = make_road("I", 60.0, grade=0.08)
    rough = make_road("B", 60.0, grade=0.08, seed=4)
    bare = make_road("B", 60.0, seed=4)
    assert np.allclose(rough.z, smooth.z + bare.z)
    assert np.array_equal(rough.grade, smooth.grade)
    assert np.allclose(rough.roughness(rough.x), bare.z, atol=1e-12)


def test_downhill_and_kink():
    road = make_road("I", 30.0, grade=-0.05, ramp_transition=0.0, ramp_start=1.0)
    assert road.height(11.0) == pytest.approx(-0.5)
    assert road.slope(0.99) == 0.0 and road.slope(1.01) == pytest.approx(-0.05)


def test_numba_kernels_match_numpy_interpolation():
    road = make_road("D", 30.0, seed=1, grade=0.05)
    rng = np.random.default_rng(0)
    xs = rng.uniform(road.x0 - 1.0, road.x0 + road.length + 1.0, 500)
    got = np.array([road_height(x, road.x0, road.dx, road.z) for x in xs])
    assert np.allclose(got, road.height(xs), rtol=0, atol=1e-13)
    got_grade = np.array([road_height(x, road.x0, road.dx, road.grade) for x in xs])
    assert np.allclose(got_grade, road.slope(xs), atol=1e-13)
    slopes = np.array([road_height_slope(x, road.x0, road.dx, road.z)[1] for x in xs])
    assert np.allclose(slopes, road.local_slope(xs), atol=1e-9)
    # a segment's slope is the finite difference of its ends
    x = road.x0 + 100.5 * road.dx
    assert road_height_slope(x, road.x0, road.dx, road.z)[1] == pytest.approx(
        (road.z[101] - road.z[100]) / road.dx)


def test_profile_arrays_are_numba_friendly():
    road = make_road("B", 20.0)
    assert isinstance(road, RoadProfile)
    for arr in (road.z, road.grade):
        assert arr.dtype == np.float64 and arr.flags.c_contiguous
    with pytest.raises(AttributeError):
        road.dx = 1.0  # frozen


@pytest.mark.parametrize("kwargs, word", [
    ({"road_class": "Z"}, "road class"),
    ({"grade": 1.5}, "grade"),
    ({"dx": 0.0}, "dx"),
    ({"ramp_transition": -1.0}, "ramp_transition"),
])
def test_bad_road_arguments_are_input_errors(kwargs, word):
    with pytest.raises(InputError, match=word):
        make_road(**kwargs)
