"""Mounts, suspension corners and tyre slip: forces are the exact gradients of their energy."""

from __future__ import annotations

import numpy as np
import pytest

from dctval.model.body import corner_forces, sensor_acceleration
from dctval.model.mounts import mount_forces, mount_preloads
from dctval.model.params_toml import load_params
from dctval.model.wheel import deflection_rate, longitudinal_force


@pytest.fixture(scope="module")
def mounts():
    m = load_params().mounts
    return (np.array(m.cg), np.array(m.positions), np.array(m.stiffness),
            np.array(m.damping), mount_preloads(np.array(m.positions), m.mass * 9.80665))


def _mount(q, body, qd, bodyd, mounts, damping=True):
    cg, pos, k, c, pre = mounts
    gen = np.empty(6)
    out = mount_forces(q, qd, body[0], body[1], body[2], bodyd[0], bodyd[1], bodyd[2], cg, pos,
                       k, c if damping else 0.0 * c, pre, gen)
    return gen, out


def test_preloads_carry_the_weight_without_moment(mounts):
    cg, pos, *_ , pre = mounts
    assert pre.sum() == pytest.approx(load_params().mounts.mass * 9.80665)
    assert np.dot(pre, pos[:, 0]) == pytest.approx(0.0, abs=1e-9)
    assert np.dot(pre, pos[:, 1]) == pytest.approx(0.0, abs=1e-9)


def test_mount_forces_are_energy_gradients_with_large_pitch(mounts):
    rng = np.random.default_rng(7)
    zero6 = np.zeros(6)
    for _ in range(5):
        q = rng.normal(0, [0.01, 0.005, 0.01, 0.01, 0.12, 0.01])
        body = np.array([rng.normal(0, 0.01), rng.normal(0, 0.01), rng.normal(0, 0.12)])
        gen, out = _mount(q, body, zero6, np.zeros(3), mounts)
        h = 1e-7
        for j in range(6):
            dq = np.zeros(6)
            dq[j] = h
            e_p = _mount(q + dq, body, zero6, np.zeros(3), mounts)[1][4]
            e_m = _mount(q - dq, body, zero6, np.zeros(3), mounts)[1][4]
            assert gen[j] == pytest.approx(-(e_p - e_m) / (2 * h), rel=1e-5, abs=1e-3)
        for j, idx in enumerate((0, 1, 2)):          # body x, z, pitch
            db = np.zeros(3)
            db[j] = h
            e_p = _mount(q, body + db, zero6, np.zeros(3), mounts)[1][4]
            e_m = _mount(q, body - db, zero6, np.zeros(3), mounts)[1][4]
            assert out[idx] == pytest.approx(-(e_p - e_m) / (2 * h), rel=1e-5, abs=1e-3)


def test_mount_damping_power_matches_generalised_forces(mounts):
    rng = np.random.default_rng(8)
    cg, pos, k, c, pre = mounts
    q = rng.normal(0, 0.01, 6)
    qd = rng.normal(0, 0.1, 6)
    body = np.array([0.0, 0.0, 0.1])
    bodyd = rng.normal(0, 0.1, 3)
    gen, out = _mount(q, body, qd, bodyd, (cg, pos, 0.0 * k, c, 0.0 * pre))
    power_in = gen @ qd + out[0] * bodyd[0] + out[1] * bodyd[1] + out[2] * bodyd[2]
    assert power_in == pytest.approx(-out[3], rel=1e-9)


def test_corner_forces_are_energy_gradients():
    args = dict(preload=3500.0, kz=20600.0, cz=0.0, kx=3e5, cx=0.0)
    sx, sz = 1.2, -0.26

    def call(xb, zb, pb, wx, wz):
        return corner_forces(xb, zb, pb, 0.0, 0.0, 0.0, sx, sz, wx, wz, 0.0, 0.0, *args.values())

    x = np.array([0.01, -0.02, 0.11, -0.004, 0.03])
    h = 1e-7
    f = call(*x)
    grads = []
    for j in range(5):
        d = np.zeros(5)
        d[j] = h
        grads.append((call(*(x + d))[5] - call(*(x - d))[5]) / (2 * h))
    # force on the wheel = −∂V/∂(wheel), pitch moment = −∂V/∂θ, body force = −(wheel force)
    assert f[0] == pytest.approx(-grads[3], rel=1e-6)
    assert f[1] == pytest.approx(-grads[4], rel=1e-6)
    assert f[2] == pytest.approx(-grads[2], rel=1e-6)
    assert -f[0] == pytest.approx(-grads[0], rel=1e-6)
    assert -f[1] == pytest.approx(-grads[1], rel=1e-6)
    # at rest the spring carries its preload upward on the body
    rest = call(0.0, 0.0, 0.0, 0.0, 0.0)
    assert rest[3] == pytest.approx(3500.0) and rest[1] == pytest.approx(-3500.0)


def test_sensor_acceleration_of_a_pure_pitch_rotation():
    # rotating about the CG at constant rate: centripetal acceleration −ω² s along body axes
    ax, az = sensor_acceleration(0.0, 0.0, 0.0, 0.3, 2.0, -0.3, -0.2, 0.0)
    assert (ax, az) == pytest.approx((-4.0 * -0.3, -4.0 * -0.2))
    # level body, pitch acceleration only: a = θ̈ (s_z, −s_x)
    ax, az = sensor_acceleration(1.0, 0.5, 3.0, 0.0, 0.0, -0.3, -0.2, 0.0)
    assert (ax, az) == pytest.approx((1.0 + 3.0 * -0.2, 0.5 - 3.0 * -0.3))


def test_sensor_measures_specific_force_with_gravity():
    g = 9.80665
    # at rest on level ground an accelerometer reads +g on its z axis, nothing on x
    assert sensor_acceleration(0.0, 0.0, 0.0, 0.0, 0.0, -0.3, -0.2, g) == pytest.approx((0, g))
    # standing on an uphill grade: the body pitches nose-up (pitch = −α) and x reads +g sin α
    alpha = np.arctan(0.10)
    ax, az = sensor_acceleration(0.0, 0.0, 0.0, -alpha, 0.0, -0.3, -0.2, g)
    assert ax == pytest.approx(g * np.sin(alpha)) and az == pytest.approx(g * np.cos(alpha))
    # free fall reads zero
    assert sensor_acceleration(0.0, -g, 0.0, 0.0, 0.0, 0.0, 0.0, g) == pytest.approx((0, 0))


def test_transient_slip_settles_to_steady_slip_and_saturates():
    sigma = 0.3
    v, v_s = 5.0, 0.5                        # 10 % slip at 5 m/s
    u = 0.0
    dt = 1e-4
    for _ in range(20000):
        u += dt * deflection_rate(u, v_s, v, sigma)
    assert u / sigma == pytest.approx(v_s / v, rel=1e-6)
    # at standstill with a spinning wheel the deflection stops at σ (|κ| ≤ 1)
    assert deflection_rate(sigma, 3.0, 0.0, sigma) == 0.0
    assert deflection_rate(-sigma, -3.0, 0.0, sigma) == 0.0
    # at standstill the tyre is a spring: force ∝ deflection at small κ, with the load
    f1, _ = longitudinal_force(0.001, 0.0, 0.0, 4000.0, sigma, 0.0, 1.28, 23.99, 0.52)
    f2, _ = longitudinal_force(0.002, 0.0, 0.0, 4000.0, sigma, 0.0, 1.28, 23.99, 0.52)
    f3, _ = longitudinal_force(0.002, 0.0, 0.0, 8000.0, sigma, 0.0, 1.28, 23.99, 0.52)
    assert f2 / f1 == pytest.approx(2.0, rel=0.05) and f3 == pytest.approx(2 * f2)
