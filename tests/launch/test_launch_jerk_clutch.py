"""Jerk and clutch slip functions against analytic answers."""

import numpy as np
import pytest

from dctval.launch.clutch import (
    estimate_clutch_torque,
    slip_power,
    slip_speed,
    slip_work,
    slip_work_cumulative,
)
from dctval.launch.jerk import jerk, jerk_from_speed, jerk_stats, to_uniform


def test_jerk_of_analytic_acceleration():
    fs = 1000.0
    t = np.arange(int(3 * fs)) / fs
    a = 2.0 * np.sin(2 * np.pi * 3.0 * t) + 0.3 * np.sin(2 * np.pi * 55.0 * t)
    expected = (2.0 * 2 * np.pi * 3.0 * np.cos(2 * np.pi * 3.0 * t)
                + 0.3 * 2 * np.pi * 55.0 * np.cos(2 * np.pi * 55.0 * t))
    j = jerk(t, a, cutoff=100.0)
    inner = slice(200, -200)          # away from the filter's edge transients
    err = np.max(np.abs(j[inner] - expected[inner]))
    # the 55 Hz part carries 104 m/s³; the 100 Hz low-pass keeps it within 2 %
    assert err < 0.025 * np.max(np.abs(expected))


def test_jerk_low_pass_removes_noise_above_cutoff():
    fs = 1000.0
    t = np.arange(int(2 * fs)) / fs
    a = 1.0 * t + 0.05 * np.sin(2 * np.pi * 300.0 * t)   # jerk 1 m/s³ + a 300 Hz rattle
    j = jerk(t, a, cutoff=80.0)
    assert np.allclose(j[300:-300], 1.0, atol=0.05)
    j_raw = jerk(t, a, cutoff=None)
    assert np.max(np.abs(j_raw[300:-300] - 1.0)) > 40


def test_jerk_from_speed_warns_about_bandwidth():
    fs = 50.0
    t = np.arange(int(10 * fs)) / fs
    v = 0.5 * 1.2 * t ** 2 / 2 * 2            # v = 0.6 t² → a = 1.2 t, jerk 1.2 m/s³
    with pytest.warns(UserWarning, match="Nyquist 25 Hz"):
        j, text = jerk_from_speed(t, v, name="ESP_1.VehSpeed")
    assert "ESP_1.VehSpeed" in text
    # the spline derivative passes the 20 Hz band the central difference damped: the low-pass's
    # edge transient shows as 1e-4 ripple 1 s in
    assert np.allclose(j[50:-50], 1.2, atol=1e-3)


def test_jerk_stats_window():
    t = np.linspace(0, 1, 1001)
    j = np.where(t < 0.5, 1.0, -3.0)
    mx, rms = jerk_stats(t, j, 0.0, 0.4)
    assert mx == 1.0 and rms == pytest.approx(1.0)
    mx, _ = jerk_stats(t, j, 0.0, 1.0)
    assert mx == 3.0
    assert np.isnan(jerk_stats(t, j, 2.0, 3.0)[0])


def test_to_uniform_from_jittered_times():
    rng = np.random.default_rng(1)
    t = np.arange(0, 1, 0.01) + rng.uniform(-1e-3, 1e-3, 100)
    t.sort()
    grid, v, rate = to_uniform(t, 3 * t + 1)
    assert rate == pytest.approx(100.0, rel=0.05)
    assert np.allclose(v, 3 * grid + 1)
    assert np.allclose(np.diff(grid), 1 / rate)


def test_slip_work_of_linear_slip_and_constant_torque():
    # T = 120 N·m, slip falls linearly 150 → 0 rad/s over 1.6 s: W = T·Δω0·T_s/2 = 14400 J
    t = np.linspace(0.0, 1.6, 1601)
    omega_in = np.full_like(t, 150.0)
    omega_out = 150.0 * t / 1.6
    p = slip_power(np.full_like(t, 120.0), omega_in, omega_out)
    assert p[0] == pytest.approx(18000.0)
    assert slip_work(t, p) == pytest.approx(14400.0, rel=1e-6)
    assert slip_work_cumulative(t, p)[-1] == pytest.approx(14400.0, rel=1e-6)


def test_slip_work_of_ramped_torque_and_quadratic_slip():
    # T = 200·t, Δω = 100(1 − t)²: W = ∫ 200 t·100 (1−t)² dt = 20000·(1/12) on [0, 1]
    t = np.linspace(0.0, 1.0, 20001)
    p = slip_power(200 * t, 100 * (1 - t) ** 2 + 50.0, np.full_like(t, 50.0))
    assert slip_work(t, p) == pytest.approx(20000.0 / 12.0, rel=1e-6)
    assert np.all(slip_speed([3.0], [1.0]) == 2.0)


def test_slip_power_is_dissipation_whatever_the_sign():
    assert slip_power([-10.0], [100.0], [120.0])[0] == pytest.approx(200.0)


def test_clutch_torque_estimate_recovers_inertia_term():
    fs = 100.0
    t = np.arange(int(4 * fs)) / fs
    omega = 80.0 + 40.0 * t                 # 40 rad/s² engine acceleration
    te = np.full_like(t, 150.0)
    tc = estimate_clutch_torque(t, te, omega, inertia=0.2)
    assert np.allclose(tc[20:-20], 150.0 - 0.2 * 40.0, atol=1e-6)
