"""DMF three-stage stiffness (eq. 2) and the clutch's locked torque."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from dctval.model.clutch import clutch_capacity, locked_torque
from dctval.model.dmf import dmf_spring_energy, dmf_spring_torque
from dctval.model.params_toml import load_params

K = (172.0, 573.0, 20000.0, 0.436, 0.96)


def test_dmf_torque_is_odd_continuous_piecewise_linear():
    phi = np.linspace(-1.2, 1.2, 2401)
    t = np.array([dmf_spring_torque(x, *K) for x in phi])
    np.testing.assert_allclose(t, -t[::-1], atol=1e-9)
    slope = np.diff(t) / np.diff(phi)
    a = np.abs(0.5 * (phi[1:] + phi[:-1]))
    assert np.allclose(slope[a < 0.43], 172.0)
    assert np.allclose(slope[(a > 0.44) & (a < 0.95)], 573.0)
    assert np.allclose(slope[a > 0.97], 20000.0)
    assert np.max(np.abs(np.diff(t))) < 20000.0 * 0.002   # no jumps at the stage changes


@pytest.mark.parametrize("phi", [0.2, -0.7, 1.1])
def test_dmf_energy_is_integral_of_torque(phi):
    expected, _ = quad(lambda x: dmf_spring_torque(x, *K), 0.0, phi, points=[0.436, 0.96],
                       limit=200)
    assert dmf_spring_energy(phi, *K) == pytest.approx(expected, rel=1e-7)


def test_locked_torque_equalises_accelerations():
    rng = np.random.default_rng(3)
    for _ in range(20):
        i_m, i_s = rng.uniform(0.01, 0.5, 2)
        t_m, t_s = rng.uniform(-300, 300, 2)
        tc = locked_torque(i_m, t_m, i_s, t_s)
        assert (t_m - tc) / i_m == pytest.approx((t_s + tc) / i_s)


def test_clutch_capacity():
    c = load_params().clutch
    ro, ri = c.outer_radius, c.inner_radius
    r_eff = 2 / 3 * (ro**3 - ri**3) / (ro**2 - ri**2)
    assert c.effective_radius == pytest.approx(r_eff)
    assert clutch_capacity(5000.0, 0.3, r_eff, 2) == pytest.approx(0.3 * 5000 * r_eff * 2)
    assert clutch_capacity(-10.0, 0.3, r_eff, 2) == 0.0
    # the preset's actuator reaches 1.5 × the DQ200's rated 250 N·m
    assert c.capacity(c.max_normal_force) == pytest.approx(375.0, rel=0.01)
