"""``dctval vehicle``: a params file from data-sheet values, with known conversions."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from dctval.app.vehicle_sheet import resample_curve, tooth_counts, tyre_radius
from dctval.core.errors import InputError

SHEET = """\
[vehicle]
mass_kg = 1620
wheelbase_mm = 2680
cg_height_mm = 560
tyre = "225/45 R17"
front_axle_load = 0.61

[engine]
cylinders = 4
displacement_l = 2.0
idle_speed_rpm = 780
full_load_speed_rpm = [1000, 1750, 3000, 4500, 5000]
full_load_torque_nm = [200, 340, 340, 250, 180]

[transmission]
gear_ratios = [3.5, 2.087, 1.343, 0.933, 0.974, 0.778, 0.653]
final_drives = [4.1, 3.2]

[dmf]
stage_stiffness_nm_per_deg = [3.5, 12.0]
"""


def test_tyre_size_to_radius():
    # 17" rim: 215.9 mm radius, + 225 mm × 0.45 sidewall
    assert tyre_radius("225/45 R17") == pytest.approx((0.31715, 0.225))
    assert tyre_radius("205/55ZR16 91W")[0] == pytest.approx(0.2032 + 0.11275)
    with pytest.raises(InputError, match="225/45 R17"):
        tyre_radius("P225-45-17")


def test_tooth_counts_and_curve_resampling():
    z1, z2 = tooth_counts(4.1, 15)
    assert abs(z2 / z1 - 4.1) < 0.01
    x, y = resample_curve([0.0, 1.0, 3.0], [0.0, 10.0, 30.0], 6)
    assert len(x) == 6 and np.allclose(np.interp(x, [0, 1, 3], [0, 10, 30]), y)
    x, y = resample_curve(list(range(12)), [float(v * v) for v in range(12)], 10)
    assert len(x) == 10 and x[0] == 0 and x[-1] == 11


@pytest.fixture(scope="module")
def car(tmp_path_factory):
    from dctval.cli import main

    tmp = tmp_path_factory.mktemp("vehicle")
    (tmp / "sheet.toml").write_text(SHEET, encoding="utf-8")
    assert main(["vehicle", str(tmp / "sheet.toml"), "-o", str(tmp / "car.toml")]) == 0
    return tmp / "car.toml"


def test_sheet_values_reach_the_model_in_si(car):
    from dctval.model.params_toml import load_params

    p = load_params(car)                       # usable with --params
    assert p.total_mass == pytest.approx(1620.0)
    assert p.body.wheelbase == pytest.approx(2.68)
    assert p.tyre.radius == pytest.approx(0.31715)
    assert p.engine.idle_speed == pytest.approx(780 * 2 * math.pi / 60)
    assert max(p.engine.full_load_torque) == pytest.approx(340.0)
    # the curve keeps the sheet's points (in rad/s)
    assert np.interp(1750 * 2 * math.pi / 60, p.engine.map_speed,
                     p.engine.full_load_torque) == pytest.approx(340.0)
    assert abs(p.gears.first.ratio / 3.5 - 1) < 0.01
    assert abs(p.gears.final1.ratio / 4.1 - 1) < 0.01
    assert abs(p.gears.final2.ratio / 3.2 - 1) < 0.01
    assert p.dmf.stiffness[0] == pytest.approx(3.5 * 180 / math.pi)
    # static front axle load: moments of body, powertrain, wheels about the rear axle
    g_front = (p.body.mass * (p.body.wheelbase - p.body.cg_to_front)
               + p.mounts.mass * (p.body.wheelbase - p.body.cg_to_front + p.mounts.cg[0])
               + 2 * p.suspension.unsprung_mass[0] * p.body.wheelbase) / p.body.wheelbase
    assert g_front / p.total_mass == pytest.approx(0.61, abs=1e-9)
    text = car.read_text()
    assert "preset ×" in text and "data sheet" in text and "mount modes" in text


@pytest.mark.slow
def test_mount_modes_are_kept_by_the_scaling_rule(car):
    from dctval.app.vehicle_sheet import mount_modes
    from dctval.model.params_toml import load_params

    preset, p = load_params(), load_params(car)
    assert p.mounts.mass > 1.1 * preset.mounts.mass      # a heavier powertrain
    kept = [fb / fa - 1 for (fa, _, _), (fb, _, _) in zip(mount_modes(preset), mount_modes(p))]
    # without the rule (preset mount stiffness under the heavier powertrain) they drop
    unscaled = replace(p, mounts=replace(p.mounts, stiffness=preset.mounts.stiffness))
    dropped = [fb / fa - 1 for (fa, _, _), (fb, _, _) in zip(mount_modes(preset),
                                                              mount_modes(unscaled))]
    assert max(abs(v) for v in kept) < 0.06
    assert np.mean(np.abs(kept)) < 0.5 * np.mean(np.abs(dropped))


def test_bad_sheet_names_the_key(tmp_path, capsys):
    from dctval.cli import main

    bad = tmp_path / "bad.toml"
    bad.write_text(SHEET.replace("wheelbase_mm = 2680", "wheelbase_mm = -1"), encoding="utf-8")
    assert main(["vehicle", str(bad), "-o", str(tmp_path / "x.toml")]) == 2
    assert "key vehicle.wheelbase_mm" in capsys.readouterr().err
    bad.write_text(SHEET.replace("mass_kg = 1620", "weight = 1620"), encoding="utf-8")
    assert main(["vehicle", str(bad), "-o", str(tmp_path / "x.toml")]) == 2
    assert "key vehicle.weight" in capsys.readouterr().err
    assert not (tmp_path / "x.toml").exists()


@pytest.mark.slow
def test_the_new_car_launches(car):
    """The file drives the model: a 2.5 s launch pulls away with the new gearing."""
    from dctval.model.params_toml import load_params
    from dctval.model.simulate import simulate

    p = load_params(car)
    rec = simulate("flat", p, duration=2.5, progress=False)
    v = rec.quantity("vehicle_speed").values
    w = rec.quantity("engine_speed").values
    assert np.all(np.isfinite(v)) and v[-1] > 1.0
    assert np.all(w > 0.5 * p.engine.idle_speed)          # the engine does not stall
