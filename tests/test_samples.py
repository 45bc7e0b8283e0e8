"""The virtual test vehicle and the sample recordings of logs_sample/."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from dctval.core.errors import InputError
from dctval.core.recording import Recording, Signal
from dctval.model.virtual_vehicle import (
    SensorEffects,
    accelerometer,
    apply_sensor_effects,
    load_virtual_vehicle,
    perturb_params,
)

SAMPLES_DIR = Path(__file__).resolve().parent.parent / "logs_sample"
TOLERANCES = SAMPLES_DIR / "virtual_vehicle.toml"


def _generator():
    spec = importlib.util.spec_from_file_location("generate_samples",
                                                  SAMPLES_DIR / "generate_samples.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("generate_samples", module)  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


# -- virtual vehicle --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def params():
    load_params = pytest.importorskip("dctval.model.params_toml").load_params
    return load_params()


def test_tolerance_file_names_real_parameters_and_stays_in_band(params):
    vehicle = load_virtual_vehicle(TOLERANCES)
    assert vehicle.tolerances["body.mass"] == 0.03
    assert vehicle.idle == pytest.approx(1.0)
    perturbed, factors = perturb_params(params, vehicle.tolerances, seed=5)
    assert {"body.mass", "clutch.mu_kinetic", "clutch.mu_static", "mounts.stiffness",
            "tyre.vertical_stiffness", "dmf.stiffness",
            "engine.harmonic_amplitudes"} <= set(factors)
    for path, factor in factors.items():
        key = next(k for k in vehicle.tolerances
                   if k == path or (k.endswith("*") and path.startswith(k[:-1])))
        assert abs(factor - 1.0) <= vehicle.tolerances[key] + 1e-12, path
    assert perturbed.body.mass == pytest.approx(params.body.mass * factors["body.mass"])
    # one draw per key: the static/kinetic friction ratio is kept
    assert (perturbed.clutch.mu_static / perturbed.clutch.mu_kinetic
            == pytest.approx(params.clutch.mu_static / params.clutch.mu_kinetic))
    # tuples (nested too) are scaled element by element with the one factor
    k0 = np.array(params.mounts.stiffness, dtype=float)
    k1 = np.array(perturbed.mounts.stiffness, dtype=float)
    np.testing.assert_allclose(k1, k0 * factors["mounts.stiffness"])
    # untouched parameters stay
    assert perturbed.gears == params.gears


def test_perturbation_is_seeded(params):
    tol = load_virtual_vehicle(TOLERANCES).tolerances
    a = perturb_params(params, tol, seed=3)[1]
    b = perturb_params(params, tol, seed=3)[1]
    c = perturb_params(params, tol, seed=4)[1]
    assert a == b
    assert a != c
    # the spread over many vehicles fills the band: uniform in [1 - tol, 1 + tol]
    masses = [perturb_params(params, {"body.mass": 0.03}, seed=s)[1]["body.mass"]
              for s in range(400)]
    assert min(masses) < 0.975 and max(masses) > 1.025
    assert np.std(masses) == pytest.approx(0.03 / math.sqrt(3), rel=0.15)


def test_unknown_parameter_key_is_an_input_error(params):
    with pytest.raises(InputError, match="tolerances.body.massive"):
        perturb_params(params, {"body.massive": 0.03}, seed=0)


def test_bad_tolerance_file(tmp_path):
    path = tmp_path / "vv.toml"
    path.write_text('[tolerances]\n"body.mass" = -0.1\n')
    with pytest.raises(InputError, match="tolerances.body.mass"):
        load_virtual_vehicle(path)
    path.write_text("[sensors]\naccel_nois = 0.1\n")
    with pytest.raises(InputError, match="sensors.accel_nois"):
        load_virtual_vehicle(path)
    path.write_text("[tolerances\n")
    with pytest.raises(InputError, match="TOML syntax"):
        load_virtual_vehicle(path)


def test_accelerometer_noise_bias_and_quantisation():
    sensors = SensorEffects(accel_noise=0.02, accel_bias=0.03, accel_step=0.0049,
                            accel_rate=1000.0)
    t = np.linspace(0.0, 20.0, 2001)  # 100 Hz truth, resampled to 1 kHz
    ts, a = accelerometer(t, np.zeros_like(t), sensors, bias=0.025,
                          rng=np.random.default_rng(0))
    assert ts.size == 20001
    np.testing.assert_allclose(np.diff(ts), 1e-3, atol=1e-12)
    steps = a / 0.0049
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-9)
    assert a.mean() == pytest.approx(0.025, abs=0.002)
    assert a.std() == pytest.approx(math.sqrt(0.02**2 + 0.0049**2 / 12), rel=0.03)


def test_sensor_effects_keep_model_signals_and_add_lateral_axis():
    t = np.arange(0.0, 2.0, 1e-3)
    rec = Recording([Signal("accel_x", t, np.sin(t), "m/s²"),
                     Signal("engine_speed", t, 100 + 0 * t, "rad/s"),
                     Signal("jerk_x", t, np.cos(t), "m/s³")])
    out = apply_sensor_effects(rec, SensorEffects(), seed=1)
    assert np.array_equal(out["jerk_x"].values, rec["jerk_x"].values)
    assert "accel_y" in out.names
    assert not np.array_equal(out["accel_x"].values, rec["accel_x"].values)
    assert np.abs(out["accel_x"].values - np.sin(t)).max() < 0.03 + 5 * 0.02
    assert out["engine_speed"].values.std() == pytest.approx(0.05, rel=0.1)
    again = apply_sensor_effects(rec, SensorEffects(), seed=1)
    assert np.array_equal(again["accel_x"].values, out["accel_x"].values)


# -- the committed sample files ---------------------------------------------------------------
def _sample_paths() -> list[Path]:
    return sorted(SAMPLES_DIR.glob("launch_*.blf")) + sorted(SAMPLES_DIR.glob("launch_*.asc")) \
        + sorted(SAMPLES_DIR.glob("launch_*.mf4"))


def test_all_four_conditions_are_there_and_small():
    stems = {p.stem for p in SAMPLES_DIR.glob("launch_*.blf")}
    assert stems == {"launch_dry_asphalt", "launch_road_b", "launch_wet", "launch_slope_10"}
    assert (SAMPLES_DIR / "launch_dry_asphalt.asc").is_file()
    assert (SAMPLES_DIR / "launch_dry_asphalt.mf4").is_file()
    total = sum(p.stat().st_size for p in SAMPLES_DIR.iterdir() if p.is_file())
    assert total < 10 * 2**20


@pytest.mark.parametrize("path", _sample_paths(), ids=lambda p: p.name)
def test_samples_decode_without_unknown_ids_or_lost_frames(path):
    from dctval.io.decode import load_recording

    rec = load_recording(path)
    counts = rec.metadata.counts
    assert counts["frames_read"] > 5000
    assert counts.get("unknown_id", 0) == 0
    assert counts.get("error_frames", 0) == 0
    assert counts.get("truncated", 0) == 0
    assert counts["frames_decoded"] == counts["frames_read"]
    # the 1 kHz accelerometer's rolling counter never skips: no frame was lost
    counter = rec["ACC_Body.ACC_Counter"].values.astype(int)
    assert np.all(np.diff(counter) % 16 == 1)
    for quantity in ("engine_speed", "clutch1_speed", "accel_x", "accel_z", "vehicle_speed"):
        assert rec.has_quantity(quantity)
        assert np.all(np.isfinite(rec.quantity(quantity).values))
    # a launch: the car ends up moving, after about a second of standstill
    v = rec.quantity("vehicle_speed")
    assert v.values[: int(0.1 * len(v))].max() < 0.1
    assert v.values[-1] > 1.0
    from dctval.launch.detect import detect_launches

    t0 = rec.metadata.start_time
    launches = detect_launches(rec)
    assert len(launches) == 1 and launches[0].lockup
    assert launches[0].start - t0 == pytest.approx(1.0, abs=0.05)
    # the sensor is no model: lateral acceleration at idle is the accelerometer's noise
    # (virtual_vehicle.toml, 1 σ, plus ADC and DBC steps of 0.0049 m/s²) around its bias
    sensors = load_virtual_vehicle(TOLERANCES).sensors
    y = rec.quantity("accel_y")
    idle = (y.t - t0) < 0.9
    expected = math.sqrt(sensors.accel_noise**2 + 2 * sensors.accel_step**2 / 12)
    assert y.values[idle].std() == pytest.approx(expected, rel=0.1)
    assert abs(y.values[idle].mean()) <= sensors.accel_bias + 0.005
    # the brake is the brake light switch: pressed at idle, open once the car rolls
    brake = rec.quantity("brake")
    assert set(np.unique(brake.values)) == {0.0, 1.0}
    assert brake.values[0] == 1.0 and brake.values[-1] == 0.0


@pytest.mark.parametrize("stem", ["launch_dry_asphalt", "launch_road_b", "launch_wet",
                                  "launch_slope_10"])
def test_sidecar_scenario_loads(stem):
    from dctval.model.scenarios import load_scenario

    expected = {"launch_dry_asphalt": ("I", "dry-asphalt", 0.0),
                "launch_road_b": ("B", "dry-asphalt", 0.0),
                "launch_wet": ("I", "wet", 0.0),
                "launch_slope_10": ("I", "dry-asphalt", 0.10)}[stem]
    scenario = load_scenario(SAMPLES_DIR / f"{stem}.scenario.toml")
    assert (scenario.road_class, scenario.surface, scenario.grade) == pytest.approx(expected)


def test_stale_check_finds_a_changed_sample(tmp_path):
    """The CI step ``generate_samples.py --check`` names a sample whose bytes changed and a
    source fingerprint that no longer matches (the freshness check itself runs in CI)."""
    import json
    import shutil

    gen = _generator()
    manifest = json.loads((SAMPLES_DIR / "MANIFEST.json").read_text())
    for name in [*manifest["files"], "MANIFEST.json"]:
        shutil.copy(SAMPLES_DIR / name, tmp_path / name)
    first = next(iter(manifest["files"]))
    data = bytearray((tmp_path / first).read_bytes())
    data[len(data) // 2] ^= 0x01
    (tmp_path / first).write_bytes(bytes(data))
    manifest["sources"] = "0" * 64
    (tmp_path / "MANIFEST.json").write_text(json.dumps(manifest))
    problems = gen.check(tmp_path)
    assert any(p.startswith(f"{first}: differs") for p in problems)
    assert any("fingerprint mismatch" in p for p in problems)
    assert sum("differs" in p for p in problems) == 1


def _regenerate(gen, stem: str, out: Path, monkeypatch) -> None:
    import time

    monkeypatch.setenv("TZ", "UTC")
    time.tzset()
    try:
        index, sample = next((i, s) for i, s in enumerate(gen.SAMPLES) if s.stem == stem)
        gen.generate(sample, index, out, progress=False)
    finally:
        monkeypatch.undo()
        time.tzset()


@pytest.mark.slow
def test_regeneration_from_the_seed_is_identical(tmp_path, monkeypatch):
    """Regenerate one sample; if the sources are those it was made from, bytes match."""
    import hashlib
    import json

    gen = _generator()
    _regenerate(gen, "launch_wet", tmp_path / "a", monkeypatch)
    _regenerate(gen, "launch_wet", tmp_path / "b", monkeypatch)
    fresh = (tmp_path / "a" / "launch_wet.blf").read_bytes()
    assert fresh == (tmp_path / "b" / "launch_wet.blf").read_bytes()  # deterministic
    manifest = json.loads((SAMPLES_DIR / "MANIFEST.json").read_text())
    for name, sha in manifest["files"].items():  # the manifest describes the committed files
        assert hashlib.sha256((SAMPLES_DIR / name).read_bytes()).hexdigest() == sha, name
    if manifest["sources"] != gen.source_fingerprint():
        pytest.skip("the sources changed since the samples were made; the CI step "
                    "`generate_samples.py --check` fails on that, this test needs current ones")
    if manifest.get("libraries") != gen.library_versions():
        pytest.skip(f"bit-identical output needs the libraries the samples were made with "
                    f"({manifest.get('libraries')}); installed: {gen.library_versions()}")
    for name in ("launch_wet.blf", "launch_wet.scenario.toml"):
        assert (tmp_path / "a" / name).read_bytes() == (SAMPLES_DIR / name).read_bytes(), name
