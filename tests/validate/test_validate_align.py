"""Alignment: two clocks, jittered vs uniform samples, one time base; jerk of a known accel."""

from __future__ import annotations

import numpy as np
import pytest

from dctval.core.recording import Recording, Signal
from dctval.validate.align import align_launch, time_base

T_ON_LOG = 1718184600.0 + 12.0  # onset in the log's POSIX clock [s]
T_ON_SIM = 0.3  # onset in the simulation clock [s]


def _speed(tau):
    return 80.0 + 40.0 * np.clip(tau, 0, None) ** 2  # [rad/s]


def _accel(tau):
    return np.where(tau >= 0, 2.0 * np.sin(2 * np.pi * 5.0 * tau), 0.0)  # [m/s²]


def _recordings(with_accel_z: bool = True) -> tuple[Recording, Recording]:
    rng = np.random.default_rng(0)
    t_log = np.sort(T_ON_LOG - 2.0 + np.cumsum(rng.uniform(0.0008, 0.0012, 6000)))
    t_sim = np.arange(0, 4.0, 1e-3)
    log = Recording([Signal("engine_speed", t_log, _speed(t_log - T_ON_LOG), "rad/s"),
                     Signal("clutch1_speed", t_log, 0.5 * _speed(t_log - T_ON_LOG), "rad/s"),
                     Signal("accel_x", t_log, _accel(t_log - T_ON_LOG), "m/s²"),
                     Signal("accel_z", t_log, 0.1 * _accel(t_log - T_ON_LOG), "m/s²")])
    sims = [Signal("engine_speed", t_sim, _speed(t_sim - T_ON_SIM), "rad/s"),
            Signal("clutch1_speed", t_sim, 0.5 * _speed(t_sim - T_ON_SIM), "rad/s"),
            Signal("accel_x", t_sim, _accel(t_sim - T_ON_SIM), "m/s²")]
    if with_accel_z:
        sims.append(Signal("accel_z", t_sim, 0.1 * _accel(t_sim - T_ON_SIM), "m/s²"))
    return log, Recording(sims)


def test_time_base_is_uniform_from_onset():
    t = time_base(2.0, 500.0)
    assert t[0] == 0.0 and t[-1] == pytest.approx(2.0) and t.size == 1001
    np.testing.assert_allclose(np.diff(t), 0.002)


def test_both_clocks_land_on_one_base():
    log, sim = _recordings()
    a = align_launch(log, sim, T_ON_LOG, T_ON_SIM, 2.0, rate=500.0)
    np.testing.assert_allclose(a.measured["engine_speed"], _speed(a.t), rtol=1e-4)
    np.testing.assert_allclose(a.simulated["engine_speed"], _speed(a.t), rtol=1e-6)
    np.testing.assert_allclose(a.measured["clutch1_speed"], a.simulated["clutch1_speed"],
                               rtol=1e-4)
    assert not a.missing


def test_jerk_of_a_known_acceleration():
    log, sim = _recordings()
    a = align_launch(log, sim, T_ON_LOG, T_ON_SIM, 2.0, rate=500.0)
    expected = 2.0 * 2 * np.pi * 5.0 * np.cos(2 * np.pi * 5.0 * a.t)  # d/dt of 2 sin(2π5t)
    inner = slice(25, -25)  # away from the kink at the onset and the end of the grid
    np.testing.assert_allclose(a.simulated["jerk_x"][inner], expected[inner], atol=0.8)
    np.testing.assert_allclose(a.measured["jerk_x"][inner], expected[inner], atol=0.8)
    # the same processing on both sides: they agree much closer than either with the formula
    assert np.max(np.abs(a.measured["jerk_x"] - a.simulated["jerk_x"])[inner]) < 0.8


def test_missing_quantity_is_reported_not_dropped():
    log, sim = _recordings(with_accel_z=False)
    a = align_launch(log, sim, T_ON_LOG, T_ON_SIM, 2.0, rate=500.0)
    assert "jerk_z" not in a.measured
    assert a.missing == {"jerk_z": "accel_z not in the simulation"}


def test_gravity_in_one_accelerometer_only_changes_no_jerk_score():
    # the model's accelerometer senses gravity (specific force: +g on z, g·sin α on x on a
    # grade), a gravity-compensated logger does not: jerk, its ratings and its spectra must
    # not see the constant
    from validate_synthetic import KPI_MEASURED, KPI_SIMULATED

    from dctval.validate.score import score_launch
    from dctval.validate.tolerances import default_tolerances

    g, grade_x = 9.80665, 9.80665 * np.sin(np.arctan(0.1))
    log, sim = _recordings()
    shifted = Recording([Signal(s.name, s.t, s.values + {"accel_z": g, "accel_x": grade_x}
                                .get(s.name, 0.0), s.unit) for s in sim])
    a = align_launch(log, sim, T_ON_LOG, T_ON_SIM, 2.0, rate=500.0)
    b = align_launch(log, shifted, T_ON_LOG, T_ON_SIM, 2.0, rate=500.0)
    for q in ("jerk_x", "jerk_z"):
        np.testing.assert_allclose(b.simulated[q], a.simulated[q], atol=1e-9)
    np.testing.assert_allclose(b.simulated["accel_z"] - a.simulated["accel_z"], g)
    tol = default_tolerances()
    sa = score_launch(0, a, KPI_MEASURED, KPI_SIMULATED, tol)
    sb = score_launch(0, b, KPI_MEASURED, KPI_SIMULATED, tol)
    for q in ("jerk_x", "jerk_z"):
        assert sb.iso[q].overall == pytest.approx(sa.iso[q].overall, abs=1e-9)
        for feat, value in sa.spectra_simulated[q].items():
            assert sb.spectra_simulated[q][feat] == pytest.approx(value, rel=1e-6, nan_ok=True)
