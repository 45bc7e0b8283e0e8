"""Scenario inference: grade from the standstill accelerometer, road class from accel_z."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy import signal as sps

from dctval.app.scenario_infer import (
    CLASS_GQ0,
    QuarterCar,
    body_accel_response,
    classify_gq0,
    infer_scenario,
    road_class_thresholds,
)
from dctval.core.recording import Recording, Signal

G0 = 9.80665
RATE = 500.0


class _Launch:
    def __init__(self, start: float, end: float) -> None:
        self.start, self.end, self.lockup, self.index = start, end, True, 0


def _quarter_car_accel(q: np.ndarray, t: np.ndarray, car: QuarterCar) -> np.ndarray:
    ms, mu, ks, cs, kt = (car.sprung_mass, car.unsprung_mass, car.spring, car.damper,
                          car.tyre)
    a = np.array([[0, 1, 0, 0], [-ks / ms, -cs / ms, ks / ms, cs / ms], [0, 0, 0, 1],
                  [ks / mu, cs / mu, -(ks + kt) / mu, -cs / mu]])
    b = np.array([[0], [0], [0], [kt / mu]])
    c = a[1:2, :]
    d = np.zeros((1, 1))
    _, y, _ = sps.lsim((a, b, c, d), q, t)
    return y


def _log(grade: float, road_class: str, speed: float = 4.0, seed: int = 1) -> Recording:
    from dctval.model.road import make_road

    rng = np.random.default_rng(seed)
    t = np.arange(0, 3.0 + 8.0, 1 / RATE)
    moving = t >= 3.0
    v = np.where(moving, speed, 0.0)
    x = np.concatenate(([0.0], np.cumsum(v[:-1]) / RATE))
    road = make_road(road_class, length=x[-1] + 20, grade=0.0, seed=seed, x0=-5.0)
    q = road.height(x) if road_class != "I" else np.zeros_like(x)
    q = q - q[0]
    az = _quarter_car_accel(q, t, QuarterCar()) + 0.005 * rng.standard_normal(t.size)
    alpha = math.atan(grade)
    ax = G0 * math.sin(alpha) + 0.02 * rng.standard_normal(t.size)
    return Recording([Signal("accel_x", t, ax, "m/s²"), Signal("accel_z", t, az, "m/s²"),
                      Signal("vehicle_speed", t, v, "m/s")])


def test_grade_from_standstill_accelerometer():
    inferred = infer_scenario(_log(0.10, "I"), [_Launch(3.0, 11.0)])
    assert inferred.grade == pytest.approx(0.10, abs=0.002)
    assert inferred.road_class == "I"
    assert inferred.names == ["flat"]
    assert any("grade 10.0 %" in n and "g·sin α" in n for n in inferred.notes)
    assert any("adhesion" in n for n in inferred.notes)


@pytest.mark.parametrize("road_class", ["B", "D"])
def test_road_class_from_vertical_acceleration(road_class):
    # the road team's ISO 8608 profile under the quarter-car: the class comes back
    inferred = infer_scenario(_log(0.0, road_class), [_Launch(3.0, 11.0)],
                              car=QuarterCar(full_car_factor=1.0))
    assert inferred.road_class == road_class
    assert inferred.names == [f"road-{road_class}"]
    gq = inferred.evidence["gq0_estimate"]
    assert CLASS_GQ0[road_class] / 2 <= gq <= CLASS_GQ0[road_class] * 2


def test_classify_and_thresholds_double_per_class():
    assert classify_gq0(0.0) == "I"
    assert classify_gq0(7e-6) == "I"
    assert classify_gq0(16e-6) == "A"
    assert classify_gq0(100e-6) == "B"
    assert classify_gq0(1e-3) == "D"
    th = road_class_thresholds(3.0)
    assert th["B"] / th["A"] == pytest.approx(2.0)
    assert th["H"] / th["G"] == pytest.approx(2.0)


def test_quarter_car_response_limits():
    car = QuarterCar()
    # far below the body mode the body follows the road: |H| → ω²
    f = np.array([0.05])
    assert body_accel_response(f, car)[0] == pytest.approx((2 * np.pi * 0.05) ** 2, rel=0.02)
    # the body mode sits near √(k_eff/ms)/2π ≈ 1.4 Hz: response peaks between 1 and 2 Hz
    ff = np.linspace(0.3, 5, 500)
    h = body_accel_response(ff, car) / (2 * np.pi * ff) ** 2
    assert 1.0 < ff[np.argmax(h)] < 2.0


def test_no_launch_keeps_default():
    inferred = infer_scenario(_log(0.0, "I"), [])
    assert inferred.names == ["flat"] and inferred.grade == 0.0


@pytest.mark.slow
def test_road_class_of_model_launches():
    # the bundled model: a smooth road reads smooth, a class-C road within one class of C
    simulate = pytest.importorskip("dctval.model.simulate").simulate
    from dataclasses import replace

    from dctval.launch.detect import detect_launches
    from dctval.model.params_toml import load_params

    # first gear only: the body motion of the 1→2 shift (2.3–2.8 s) falls inside the 3 s read
    # after lock-up and reads as class A on a smooth road
    p = load_params()
    p = replace(p, shift=replace(p.shift, max_gear=1))
    order = "IABCDEFGH"
    flat = simulate("flat", p, duration=5.0, seed=3, progress=False)
    assert infer_scenario(flat, detect_launches(flat)).road_class == "I"
    rough = simulate("road-C", p, duration=5.0, seed=3, progress=False)
    found = infer_scenario(rough, detect_launches(rough))
    assert abs(order.index(found.road_class) - order.index("C")) <= 1
    assert "after lock-up" in found.notes[1]


SAMPLES = Path(__file__).resolve().parents[2] / "logs_sample"


@pytest.mark.slow
@pytest.mark.skipif(not (SAMPLES / "launch_slope_10.blf").is_file(), reason="no sample logs")
def test_grade_of_the_sample_ramp_from_the_resistance_balance():
    # the sample's accelerometer does not sense gravity and its ramp begins ahead of the car:
    # the standstill reads 0, the balance after lock-up finds the 10 % ramp
    from dctval.io.decode import load_recording
    from dctval.launch.detect import detect_launches

    ramp = load_recording(SAMPLES / "launch_slope_10.blf")
    found = infer_scenario(ramp, detect_launches(ramp))
    assert found.grade == pytest.approx(0.10, abs=0.01)
    assert any("driving-resistance balance" in n for n in found.notes)
    level = load_recording(SAMPLES / "launch_dry_asphalt.blf")
    found = infer_scenario(level, detect_launches(level))
    assert found.grade == 0.0 and found.names == ["flat"]
    assert abs(found.evidence["balance_grade"]) < 0.03
