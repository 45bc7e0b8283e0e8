"""The launch's nonlinearities: DMF hysteresis, clutch μ over slip, driveline lash, end stops.

Each is checked against its analytic law (loop energy 4 T_h A of a Coulomb friction; μ's
linear law and limits; the lash's dead zone; the end stop's force as the derivative of its
energy) and in the coupled model (judder with a falling μ, the lash delaying the torque at the
wheels, the end stops limiting the powertrain's travel) with the energy balance closing.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from dctval.model.clutch import friction_coefficient
from dctval.model.control import ReplayInputs
from dctval.model.dmf import dmf_hysteresis_torque
from dctval.model.energy import energy_balance
from dctval.model.layout import DF, TH, W0
from dctval.model.mounts import end_stop_force
from dctval.model.params_toml import load_params
from dctval.model.simulate import simulate, simulate_states
from dctval.model.wheel import backlash_twist

P = load_params()
FIRST = replace(P, shift=replace(P.shift, max_gear=1))


def test_dmf_hysteresis_loop_dissipates_4_th_a():
    t_h, w_h = P.dmf.hysteresis_torque, P.dmf.hysteresis_speed
    amp, omega = 0.3, 2 * math.pi * 5.0            # peak twist rate 9.4 rad/s ≫ w_h
    t = np.linspace(0.0, 2 * math.pi / omega, 200001)
    rate = amp * omega * np.cos(omega * t)
    torque = np.array([dmf_hysteresis_torque(r, t_h, w_h) for r in rate])
    loss = np.trapezoid(torque * rate, t)
    assert loss == pytest.approx(4.0 * t_h * amp, rel=0.02)
    assert dmf_hysteresis_torque(-3.0, t_h, w_h) == -dmf_hysteresis_torque(3.0, t_h, w_h)
    assert dmf_hysteresis_torque(3.0, 0.0, w_h) == 0.0


def test_clutch_mu_follows_its_slip_law_within_limits():
    mu, g, ref = 0.3, 0.03, 50.0
    assert friction_coefficient(ref, mu, g, ref) == pytest.approx(mu)
    assert friction_coefficient(-2 * ref, mu, g, ref) == pytest.approx(mu * (1 + g))
    assert friction_coefficient(0.0, mu, g, ref) == pytest.approx(mu * (1 - g))
    assert friction_coefficient(0.0, mu, -0.9, ref) == pytest.approx(1.5 * mu)   # limited
    assert friction_coefficient(1e4, mu, -0.9, ref) == pytest.approx(0.5 * mu)


def _torque_ripple(rec) -> float:
    """RMS [N·m] of clutch 1's transmitted torque about its cubic trend while it slips
    after 0.7 s."""
    t = rec["slip_speed"].t
    lock = rec.metadata.extra["lockup_time"] or t[-1]
    sel = (t > 0.7) & (t < lock - 0.02)
    tc = rec["clutch1_torque_transmitted"].values[sel]
    return float(np.std(tc - np.polyval(np.polyfit(t[sel], tc, 3), t[sel])))


def test_falling_clutch_mu_makes_the_launch_judder():
    stable = simulate("flat", FIRST, duration=1.8)
    falling = replace(FIRST, clutch=replace(FIRST.clutch, friction_slip_gradient=-0.8))
    judder = simulate("flat", falling, duration=1.8)
    # a falling μ is a negative damping c = T γ/(μ Δω_ref) ≈ −1.4 N·m·s/rad on the slipping
    # driveline: the clutch torque rings (measured 2.9 vs 1.3 N·m RMS)
    assert _torque_ripple(judder) > 1.8 * _torque_ripple(stable)


def test_backlash_dead_zone_and_takeup_at_the_wheels():
    lash = P.driveline.backlash
    assert backlash_twist(0.4 * lash, lash) == 0.0
    assert backlash_twist(-0.4 * lash, lash) == 0.0
    assert backlash_twist(lash, lash) == pytest.approx(0.5 * lash)
    assert backlash_twist(-lash, lash) == pytest.approx(-0.5 * lash)
    no_lash = replace(FIRST, driveline=replace(FIRST.driveline, backlash=0.0))
    runs = {}
    for name, params in (("lash", FIRST), ("none", no_lash)):
        t, y, aux, data, _ = simulate_states("flat", params, duration=1.2)
        twist = y[:, TH + DF] - y[:, TH + W0]
        rec = simulate("flat", params, duration=1.2)
        runs[name] = (t, twist, rec["halfshaft_torque"].values, y, data,
                      rec["clutch1_torque_transmitted"].values)
    t, twist, ths, y, data, _ = runs["lash"]
    # the half shafts carry nothing while the lash is open, k (|θ| − lash/2) in contact
    inside = np.abs(twist) < 0.45 * lash
    assert inside.any() and np.all(np.abs(ths[inside]) < 1e-9)
    contact = np.abs(twist) > 0.6 * lash
    k = P.driveline.halfshaft_stiffness
    spring = 2 * k * (np.abs(twist[contact]) - 0.5 * lash) * np.sign(twist[contact])
    assert np.corrcoef(spring, ths[contact])[0, 1] > 0.99
    # taking up the lash: the clutch already transmits while the half shafts carry nothing
    # (measured 16 ms with the lash, 2 ms without: the shafts' own wind-up)
    gaps = {}
    for name, (_, _, h_torque, _, _, tc) in runs.items():
        gaps[name] = (np.argmax(np.abs(h_torque) > 1.0) - np.argmax(tc > 1.0)) * 1e-3
    assert gaps["lash"] > 0.010 and gaps["none"] < 0.005
    eb = energy_balance(y, data)
    assert np.max(np.abs(eb["residual"])) < 0.01 * max(eb["engine"][-1], 1.0)


def test_end_stop_force_is_the_derivative_of_its_energy():
    gap, k = P.mounts.end_stop_gap, P.mounts.end_stop_stiffness
    assert end_stop_force(0.5 * gap, gap, k) == (0.0, 0.0)
    for d in (gap + 1e-3, -(gap + 4e-3), gap + 8e-3):
        f, e = end_stop_force(d, gap, k)
        h = 1e-7
        de = (end_stop_force(d + h, gap, k)[1] - end_stop_force(d - h, gap, k)[1]) / (2 * h)
        assert f == pytest.approx(de, rel=1e-5)
        assert f == pytest.approx(k * (abs(d) - gap) ** 3 * np.sign(d))
    # progressive: the stiffness grows with penetration
    assert end_stop_force(gap + 8e-3, gap, k)[0] > 8 * end_stop_force(gap + 4e-3, gap, k)[0] * 0.99


def test_end_stops_limit_the_powertrain_travel_in_a_full_pedal_launch():
    t = np.arange(0, 2601) / 1000.0
    inputs = ReplayInputs(t, accelerator_pedal=np.clip((t - 0.3) / 0.1, 0.0, 1.0))
    soft = replace(P, mounts=replace(P.mounts, end_stop_stiffness=0.0))
    travel = {}
    for name, params in (("stops", P), ("none", soft)):
        _, y, _, data, _ = simulate_states("flat", params, duration=2.5, inputs=inputs)
        rec = simulate("flat", params, duration=2.5, inputs=inputs)
        travel[name] = np.abs(rec["powertrain_pitch"].values - rec["body_pitch"].values).max()
        eb = energy_balance(y, data)
        assert np.max(np.abs(eb["residual"])) < 0.01 * eb["engine"][-1], name
    assert travel["stops"] < 0.95 * travel["none"]
