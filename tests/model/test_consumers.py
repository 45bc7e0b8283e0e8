"""Consumers of simulated recordings: signal semantics seen by diagnosis, inference, detection."""

from __future__ import annotations

import numpy as np
import pytest

from dctval.launch.detect import detect_launches
from dctval.model.scenarios import Scenario
from dctval.model.simulate import simulate


@pytest.fixture(scope="module")
def uphill():
    """A launch with both axles already on an 8 % ramp (so the standstill sees the grade)."""
    return simulate(Scenario("uphill-8", grade=0.08, ramp_start=-9.0), duration=2.5)


def test_standstill_grade_inferred_from_the_simulated_accelerometer(uphill):
    from dctval.app.scenario_infer import infer_scenario

    launches = detect_launches(uphill)
    assert launches and launches[0].lockup
    inferred = infer_scenario(uphill, launches)
    # g·sin(pitch) with the body's squat on its springs: within 10 % of the road's grade
    assert inferred.grade == pytest.approx(0.08, rel=0.1)
    assert "standstill" in " ".join(inferred.notes)


def test_diagnosis_analyses_the_crank_torque_with_its_firing_order():
    from dctval.app.diagnosis import diagnose

    rec = simulate("flat", duration=2.5)
    diag = diagnose(rec)
    spectra = [s for w in diag.windows for s in w.spectra]
    names = {s.quantity for s in spectra}
    assert "engine_torque_total" in names and "engine_torque" not in names
    spec = next(s for s in spectra if s.quantity == "engine_torque_total")
    w = diag.windows[0]
    es = rec["engine_speed"]
    sel = (es.t >= w.t0) & (es.t <= w.t1)
    lo, hi = 2 * es.values[sel].min() / (2 * np.pi), 2 * es.values[sel].max() / (2 * np.pi)
    band = spec.f > 20.0
    f_peak = spec.f[band][np.argmax(spec.amplitude[band])]
    assert lo - 2.0 <= f_peak <= hi + 2.0, (f_peak, lo, hi)


def _launch_log(dip: float):
    """Pedal at 1 s, speed up to 0.6 m/s, back to 0.05 m/s for ``dip`` s, lock-up at 4 s."""
    from dctval.core.recording import Recording, Signal

    t = np.arange(0.0, 6.0, 1e-3)
    pedal = np.where(t >= 1.0, 0.4, 0.0)
    v = np.interp(t, [0, 1.2, 1.6, 1.7, 1.7 + dip, 1.8 + dip, 6.0],
                  [0, 0, 0.6, 0.05, 0.05, 0.6, 3.0])
    slave = np.interp(t, [0, 1.0, 4.0, 6.0], [0, 0, 150.0, 200.0])
    master = np.where(t < 4.0, slave + 40.0, slave)
    return Recording([Signal("accelerator_pedal", t, pedal, "1"),
                      Signal("vehicle_speed", t, v, "m/s"),
                      Signal("engine_speed", t, master, "rad/s"),
                      Signal("clutch1_speed", t, slave, "rad/s")])


def test_a_speed_dip_before_lockup_does_not_end_the_launch():
    launches = detect_launches(_launch_log(0.2))
    assert len(launches) == 1
    assert launches[0].lockup and launches[0].end == pytest.approx(4.0, abs=0.01)
    # standing again for longer than restop_hold (0.5 s) ends it there, without lock-up
    launches = detect_launches(_launch_log(1.0))
    assert not launches[0].lockup
    assert launches[0].end == pytest.approx(1.6 + 0.1 * 0.3 / 0.55, abs=0.005)   # v = 0.3 m/s


def test_launch_kpis_do_not_see_the_gravity_offset():
    """A DC accelerometer's +g on z (and any constant) changes no launch KPI."""
    from dctval.core.recording import Recording, Signal
    from dctval.launch.kpis import launch_kpis

    rec = simulate("flat", duration=2.5)
    offset = Recording([Signal(s.name, s.t, s.values - (9.80665 if s.name == "accel_z" else 0.0)
                               + (0.7 if s.name == "accel_x" else 0.0), s.unit) for s in rec],
                       metadata=rec.metadata)
    a = launch_kpis(rec, detect_launches(rec)[0], warn=False)
    b = launch_kpis(offset, detect_launches(offset)[0], warn=False)
    for key in ("awz_rms", "mtvv_z", "vdv_z", "crest_factor_z", "awx_rms", "max_jerk_z",
                "max_jerk_z_end", "max_jerk_x", "response_delay", "initial_kick"):
        assert a[key] == pytest.approx(b[key], rel=1e-6, abs=1e-9), key


def test_ramp_ahead_of_the_car_found_by_the_resistance_balance():
    """Standstill on the flat reads no grade; the balance after lock-up finds the 8 % ramp."""
    from dataclasses import replace

    from dctval.app.scenario_infer import infer_scenario
    from dctval.model.params_toml import load_params

    # first gear only: the balance reads first-gear driving (a shift would end its window)
    p = load_params()
    rec = simulate("slope-8", replace(p, shift=replace(p.shift, max_gear=1)), duration=5.0)
    inferred = infer_scenario(rec, detect_launches(rec))
    assert inferred.grade == pytest.approx(0.08, abs=0.01)
    assert any("driving-resistance balance" in n for n in inferred.notes)


def test_resistance_balance_reads_through_the_first_upshift():
    """With the 1→2 shift 1.4 s after lock-up, the balance uses each sample's engaged gear
    (ratio and inertias) and leaves the shift out: it reads the 8 % slope in 1st and 2nd
    gear (a window through the shift with the 1st-gear ratio read 5.5 %)."""
    from dctval.app.scenario_infer import grade_from_balance
    from dctval.model.params_toml import load_params

    rec = simulate("slope-8", duration=6.0)
    events = rec.metadata.extra["shift_events"]
    assert events and events[0]["to"] == 2
    assert events[0]["inertia_phase_end"] - rec.metadata.extra["lockup_time"] < 2.0
    grade, evidence = grade_from_balance(rec, detect_launches(rec)[0], load_params())
    assert evidence["balance_gears"] == [1, 2]
    assert grade == pytest.approx(0.08, abs=0.01)
