"""The rig samples (1 kHz accelerometer, clutch speeds) through the production-car machinery:
their KPIs stay those the samples' README lists, and the jerk from their ESP vehicle speed
agrees with the accelerometer's over the band the speed holds."""

import re
import warnings
from pathlib import Path

import pytest

SAMPLES = Path(__file__).resolve().parents[2] / "logs_sample"
STEMS = ("launch_dry_asphalt", "launch_road_b", "launch_wet", "launch_slope_10")


def _readme_rows() -> dict[str, list[float]]:
    """starting time [s], slip work [kJ], speed at lock-up [km/h], max jerk z end [m/s³]
    per sample, as generate_samples.py wrote them (2 decimals)."""
    rows = {}
    for line in (SAMPLES / "README.md").read_text(encoding="utf-8").splitlines():
        m = re.match(r"\| `(launch_\w+)\.blf`.*", line)
        if m:
            cells = [c.strip() for c in line.strip("|").split("|")]
            rows[m.group(1)] = [float(c) for c in cells[4:8]]
    return rows


@pytest.fixture(scope="module")
def rig():
    from dctval.io.decode import load_recording
    from dctval.launch.detect import detect_launches

    out = {}
    for stem in STEMS:
        rec = load_recording(SAMPLES / f"{stem}.blf")
        out[stem] = (rec, detect_launches(rec)[0])
    return out


@pytest.mark.parametrize("stem", STEMS)
def test_rig_sample_kpis_are_the_readme_table(rig, stem):
    from dctval.launch.kpis import launch_kpis

    rec, launch = rig[stem]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        k = launch_kpis(rec, launch, warn=False)
    assert k.lockup_evidence == "clutch_speed" and k.slip_source == "clutch_speed"
    assert k.jerk_source == "accelerometer" and k.jerk_band_x == 100.0 == k.jerk_band_z
    starting, work, speed, jerk_z_end = _readme_rows()[stem]
    assert k.starting_time == pytest.approx(starting, abs=0.0051)
    assert k.slip_work * 1e-3 == pytest.approx(work, abs=0.0051)
    assert k.speed_at_lockup * 3.6 == pytest.approx(speed, abs=0.0051)
    assert k.max_jerk_z_end == pytest.approx(jerk_z_end, abs=0.0051)


@pytest.mark.parametrize("stem", STEMS)
def test_speed_jerk_agrees_with_the_accelerometer_over_its_band(rig, stem):
    from dctval.launch.kpis import launch_kpis

    rec, launch = rig[stem]
    speed = launch_kpis(rec, launch, warn=False, jerk_source="vehicle_speed")
    # the ESP speed's 0.01 m/s noise at 50 Hz holds only a few Hz of jerk
    assert speed.jerk_source == "vehicle_speed" and 1.5 < speed.jerk_band_x < 4.0
    accel = launch_kpis(rec, launch, warn=False, jerk_bands={"x": speed.jerk_band_x})
    assert accel.jerk_band_x == speed.jerk_band_x
    assert speed.max_jerk_x == pytest.approx(accel.max_jerk_x, rel=0.15)
    assert speed.rms_jerk_x == pytest.approx(accel.rms_jerk_x, rel=0.15)


@pytest.mark.parametrize("stem", STEMS)
def test_without_clutch_speeds_the_speed_ratio_finds_the_same_lockup(rig, stem):
    """Unmap the TCU's clutch speeds: engine / driven-wheel speed settles at the lock-up the
    clutch speeds show (±20 ms on dry, class-B road, wet and a 10 % slope), and the slip from
    the settled ratio gives the slip work within 5 %."""
    from dctval.core.channels import ChannelMap
    from dctval.launch.detect import detect_launches
    from dctval.launch.kpis import launch_kpis

    rec, launch = rig[stem]
    full = rec.channel_map
    reference = launch_kpis(rec, launch, warn=False)
    try:
        rec.channel_map = ChannelMap({k: v for k, v in full.channels.items()
                                      if k not in ("clutch1_speed", "clutch2_speed")})
        (blind,) = detect_launches(rec)
        k = launch_kpis(rec, blind, warn=False)
    finally:
        rec.channel_map = full
    assert blind.lockup_evidence == "speed_ratio" and k.slip_source == "speed_ratio"
    assert k.starting_time == pytest.approx(reference.starting_time, abs=0.02)
    assert k.slip_work == pytest.approx(reference.slip_work, rel=0.05)
