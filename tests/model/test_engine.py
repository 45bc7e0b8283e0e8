"""Engine torque (eq. 1): firing order, crank-slider inertia, torque map."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import find_peaks

from dctval.model.engine import (
    engine_torque,
    mean_torque,
    reciprocating_force,
    reciprocating_torque,
)
from dctval.model.params_toml import load_params


@pytest.fixture(scope="module")
def engine():
    return load_params().engine


@pytest.mark.parametrize("rpm", [1500.0, 1800.0])
def test_constant_speed_torque_spectrum_peaks_at_firing_order(engine, rpm):
    omega = rpm * 2 * np.pi / 60
    fs = 5000.0
    t = np.arange(int(2.0 * fs)) / fs
    torque = engine_torque(omega * t, np.full_like(t, omega), np.full_like(t, 0.5), engine)
    x = (torque - torque.mean()) * np.hanning(t.size)
    amp = np.abs(np.fft.rfft(x))
    f = np.fft.rfftfreq(t.size, 1 / fs)
    f_peak = f[np.argmax(amp)]
    assert f_peak == pytest.approx(2 * rpm / 60, abs=0.6)
    # higher harmonics of the firing order (4th, 6th) are present and smaller
    peaks, _ = find_peaks(amp, height=0.02 * amp.max())
    orders = f[peaks] / (rpm / 60)
    assert any(abs(o - 4) < 0.05 for o in orders)
    assert not any(abs(o - 1) < 0.05 for o in orders)   # no first order in an inline four


def test_reciprocating_torque_zero_mean_and_free_force(engine):
    omega = 200.0
    theta = np.linspace(0, 2 * np.pi, 4001)[:-1]
    m, r, lam = engine.reciprocating_mass, engine.crank_radius, engine.rod_ratio
    t_rec = np.array([reciprocating_torque(x, omega, m, r, lam, 4) for x in theta])
    assert abs(t_rec.mean()) < 1e-9 * np.abs(t_rec).max()
    # the kinetic energy of the pistons is periodic: ∫T dθ over a revolution vanishes, and the
    # torque is ≈ 2 m r² ω² sin 2θ (second order, inline four)
    fit = 2 * np.mean(t_rec * np.sin(2 * theta))
    assert fit == pytest.approx(-2 * m * r**2 * omega**2, rel=0.05)
    f = np.array([reciprocating_force(x, omega, m, r, lam, 4) for x in theta])
    second = 2 * np.mean(f * np.cos(2 * theta))
    # eq. 20's 4 m r λ ω² cos 2θ; the exact crank-slider adds λ³/4 (2.4 % at λ = 0.307)
    assert second == pytest.approx(4 * m * r * (lam + lam**3 / 4) * omega**2, rel=0.003)
    first = 2 * np.mean(f * np.cos(theta))
    assert abs(first) < 1e-9 * abs(second)


def test_torque_map_interpolates_and_is_monotone_in_pedal(engine):
    ms = np.asarray(engine.map_speed)
    fl = np.asarray(engine.full_load_torque)
    dr = np.asarray(engine.drag_torque)
    for i in range(ms.size):
        assert mean_torque(ms[i], 1.0, ms, fl, dr, 1.0) == pytest.approx(fl[i])
        assert mean_torque(ms[i], 0.0, ms, fl, dr, 1.0) == pytest.approx(dr[i])
    w = 0.5 * (ms[3] + ms[4])
    assert mean_torque(w, 1.0, ms, fl, dr, 1.0) == pytest.approx(0.5 * (fl[3] + fl[4]))
    values = [mean_torque(250.0, p, ms, fl, dr, 1.0) for p in np.linspace(0, 1, 11)]
    assert np.all(np.diff(values) > 0)


@pytest.mark.parametrize("exponent", [1.0, 1.3])
def test_map_kernels_match_mean_torque_bit_for_bit(exponent):
    """The right-hand side's map kernels (one search for both curves, 2-D rows in place) give
    exactly :func:`mean_torque`, inside and beyond the map."""
    from dctval.model.engine import mean_torque_map

    e = load_params().engine
    engmap = np.ascontiguousarray(np.vstack([e.map_speed, e.full_load_torque, e.drag_torque]),
                                  dtype=np.float64)
    speeds = np.r_[np.linspace(engmap[0, 0] - 50.0, engmap[0, -1] + 50.0, 301), engmap[0]]
    for w in speeds:
        for pedal in (-0.1, 0.0, 0.12, 0.37, 1.0, 1.2):
            assert mean_torque_map(w, pedal, engmap, exponent) == mean_torque(
                w, pedal, engmap[0], engmap[1], engmap[2], exponent)
