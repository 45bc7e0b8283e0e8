"""Launch analysis on production-car signals: lock-up from each kind of evidence, launch
boundaries on real driving, shifts, jerk from coarse signals. Synthetic logs with known
answers: the clutch of :mod:`conftest` locks up at ts + 1.5 s."""

import math

import numpy as np
import pytest
from conftest import OVERALL, RADIUS, clutch_torque, master_speed, slave_speed
from scipy.integrate import quad

from dctval.core.channels import ChannelMap
from dctval.core.recording import Recording, Signal
from dctval.launch.detect import detect_launches
from dctval.launch.jerk import band_limited_derivative, jerk_band, resolution
from dctval.launch.kpis import launch_kpis
from dctval.launch.lockup import DriveRatios, add_derived_signals
from dctval.launch.results import KPI_KEYS, LaunchKPIs, kpi_display, kpi_label, kpi_unit
from dctval.launch.shifts import detect_shifts

GEAR1 = 3.5                       # first gear [1]
FINAL = OVERALL / GEAR1           # final drive [1]
KMH_STEP = 0.01 / 3.6             # 0.01 km/h [m/s]
RATIOS = DriveRatios({1: GEAR1}, {1: FINAL}, RADIUS, "test car")


def _q(x, step):
    return np.round(x / step) * step


def production_log(starts=(1.0,), duration=8.0, *, engine=True, wheels=True, clutch=False,
                   input_shaft=False, output_shaft=False, flag=False, torque=False,
                   pedal=None, flag_delay=0.8, seed=0):
    """A DCT car's log as a production bus carries it: engine speed 100 Hz, wheel speeds
    50 Hz in 0.01 km/h steps, gear, optionally shaft speeds, slip flag, clutch torque."""
    rng = np.random.default_rng(seed)
    fs = 1000.0
    t = np.arange(int(duration * fs)) / fs
    wm = np.full_like(t, 85.0)
    ws = np.zeros_like(t)
    tq = np.zeros_like(t)
    ped = np.zeros_like(t)
    slipping = np.zeros(t.size, bool)
    for ts in starts:
        span = (t >= ts - 0.5) & (t < ts + 5.5)
        wm[span] = master_speed(t[span], ts)
        ws[span] = slave_speed(t[span], ts)
        tq[span] = clutch_torque(t[span], ts)
        ped[span] = np.clip((t[span] - ts) / 0.1, 0, 1) * 0.3 * (t[span] < ts + 4.0)
        slipping |= (t >= ts) & (t < ts + 1.5 + flag_delay)
    if pedal is not None:
        ped = pedal(t)
    v = ws / OVERALL * RADIUS
    e, w = slice(None, None, 10), slice(None, None, 20)
    sigs = [Signal("accelerator_pedal", t[e], _q(ped[e], 0.004), "1"),
            Signal("gear", t[w], np.ones(t[w].size), "1"),
            Signal("vehicle_speed", t[w], _q(v[w], KMH_STEP), "m/s")]
    if engine:
        sigs.append(Signal("engine_speed", t[e], _q(wm[e] + rng.normal(0, 0.2, t[e].size),
                                                    0.25 * np.pi / 30), "rad/s"))
    if wheels:
        for c in ("fl", "fr", "rl", "rr"):
            vw = v[w] * (1.01 if c.startswith("f") else 1.0)   # driven front: traction slip
            sigs.append(Signal(f"wheel_speed_{c}", t[w], _q(vw, KMH_STEP), "m/s"))
    if clutch:
        sigs.append(Signal("clutch1_speed", t[e], ws[e], "rad/s"))
    if input_shaft:
        sigs.append(Signal("input_shaft_speed", t[e], ws[e], "rad/s"))
    if output_shaft:
        sigs.append(Signal("output_shaft_speed", t[w], ws[w] / GEAR1, "rad/s"))
    if flag:
        sigs.append(Signal("clutch_slipping", t[w], slipping[w].astype(float), "1"))
    if torque:
        sigs.append(Signal("clutch1_torque", t[e], tq[e], "N·m"))
    return Recording(sigs)


def _dct_ratios_wheel_only():
    # wheel speeds read the wheel's rotation × the ECU's radius: the front ones 1 % fast here
    return DriveRatios({1: GEAR1}, {1: FINAL}, RADIUS * 1.01, "test car")


@pytest.mark.parametrize("kind, options, ratios, evidence, tol", [
    ("mapped clutch speed", dict(clutch=True), None, "clutch_speed", 0.02),
    ("input shaft", dict(input_shaft=True), None, "derived_slave_speed", 0.02),
    ("output shaft × ratio", dict(output_shaft=True), RATIOS, "derived_slave_speed", 0.03),
    ("wheels × final × ratio", dict(), _dct_ratios_wheel_only(), "derived_slave_speed", 0.05),
    ("output shaft without ratios", dict(output_shaft=True), None, "speed_ratio", 0.05),
    ("speed ratio", dict(), None, "speed_ratio", 0.05),
    ("slip flag", dict(engine=False, wheels=False, flag=True), None, "slip_flag", 0.03),
])
def test_lockup_from_each_kind_of_evidence(kind, options, ratios, evidence, tol):
    rec = production_log(**options)
    (launch,) = detect_launches(rec, ratios=ratios)
    assert launch.lockup, kind
    assert launch.lockup_evidence == evidence
    # the slip flag clears 0.8 s after the clutch closed: that is all it can tell
    expected = 2.5 + (0.8 if evidence == "slip_flag" else 0.0)
    assert launch.end == pytest.approx(expected, abs=tol), kind
    k = launch_kpis(rec, launch, warn=False)
    assert k.lockup_evidence == evidence and k.lockup_detail
    assert k.starting_time == pytest.approx(launch.end - launch.start)


def test_the_preset_ratios_are_not_used_without_being_given():
    rec = production_log(output_shaft=True, wheels=False)
    (launch,) = detect_launches(rec)
    # no ratios, no wheel speeds: output-shaft speed alone proves nothing; the vehicle speed
    # ratio still settles
    assert launch.lockup_evidence == "speed_ratio"
    assert "vehicle_speed" in launch.lockup_detail


def test_slip_from_the_settled_ratio_matches_the_clutch():
    rec = production_log(torque=True)
    (launch,) = detect_launches(rec)
    assert launch.lockup_evidence == "speed_ratio"
    # the front wheels turn 1 % fast, so the settled ratio is the overall ratio / 1.01
    assert launch.settled_ratio == pytest.approx(OVERALL / RADIUS / 1.01, rel=0.005)
    k = launch_kpis(rec, launch, warn=False)
    assert k.slip_source == "speed_ratio" and k.clutch_torque_source == "tcu"

    def power(t):
        return clutch_torque(t, 1.0) * abs(master_speed(t, 1.0) - slave_speed(t, 1.0))
    expected, _ = quad(power, launch.start, launch.end, points=[1.2, 1.3, 1.5], limit=200)
    assert k.slip_work == pytest.approx(expected, rel=0.03)
    assert any("settled ratio" in w for w in k.warnings)


def test_two_launches_without_clutch_speeds():
    rec = production_log(starts=(1.0, 9.0), duration=16.0)
    launches = detect_launches(rec)
    assert [x.lockup for x in launches] == [True, True]
    for launch, ts in zip(launches, (1.0, 9.0), strict=True):
        assert launch.end - ts == pytest.approx(1.5, abs=0.05)


def test_creep_that_stops_again_then_a_launch():
    fs = 1000.0
    t = np.arange(int(14 * fs)) / fs
    # creep: light pedal 1-3 s, the car rolls to 0.8 m/s and stops again by 4 s; no lock-up
    creep_v = np.where((t > 1.2) & (t < 4.0), 0.8 * np.sin(np.pi * (t - 1.2) / 2.8), 0.0)
    launch_v = np.where(t >= 8.2, np.minimum((t - 8.2) * 2.0, 6.0), 0.0)
    v = creep_v + launch_v
    lock = 8.0 + 1.5
    engine = np.where((t >= 8.0) & (t < lock), 190.0, 85.0)
    engine = np.where(t >= lock, v / RADIUS * OVERALL, engine)
    engine = np.where((t > 1.0) & (t < 3.0), 110.0, engine)
    pedal = np.where((t > 1.0) & (t < 3.0), 0.08, 0.0) + np.where(t > 8.0, 0.3, 0.0)
    rec = Recording([Signal("engine_speed", t[::10], engine[::10], "rad/s"),
                     Signal("vehicle_speed", t[::20], _q(v[::20], KMH_STEP), "m/s"),
                     Signal("accelerator_pedal", t[::10], pedal[::10], "1")])
    creep, launch = detect_launches(rec)
    assert not creep.lockup and creep.start == pytest.approx(1.0, abs=0.02)
    # it ends where the car stands again (speed under 0.3 m/s for 0.5 s)
    assert 3.5 < creep.end < 4.0
    assert launch.lockup and launch.end == pytest.approx(lock, abs=0.05)


def test_lift_off_and_press_again_is_one_launch():
    def pedal(t):
        on = np.clip((t - 1.0) / 0.1, 0, 1) * 0.3 * (t < 5.0)
        return np.where((t > 1.6) & (t < 1.9), 0.0, on)      # lifts off for 0.3 s
    for options in (dict(), dict(engine=False, wheels=False)):
        rec = production_log(pedal=pedal, **options)
        launches = detect_launches(rec)
        assert len(launches) == 1
        if options:
            # no lock-up evidence at all: the launch lasts until the driver lifts off for good
            assert launches[0].lockup_evidence == "none"
            assert launches[0].end == pytest.approx(5.0, abs=0.02)
        else:
            assert launches[0].end == pytest.approx(2.5, abs=0.05)


def _rolling(t, v, gear, pedal, engine):
    return Recording([Signal("vehicle_speed", t[::20], v[::20], "m/s"),
                      Signal("wheel_speed_fl", t[::20], v[::20], "m/s"),
                      Signal("wheel_speed_fr", t[::20], v[::20], "m/s"),
                      Signal("gear", t[::20], gear[::20], "1"),
                      Signal("accelerator_pedal", t[::10], pedal[::10], "1"),
                      Signal("engine_speed", t[::10], engine[::10], "rad/s")])


def _ratio(gear):
    """Overall ratio over radius of gears 2 and 4 [rad/m]."""
    return {2: 2.087 * 4.8 / RADIUS, 4: 0.933 * 4.8 / RADIUS}[gear]


def test_a_rolling_kickdown_is_a_shift_not_a_launch():
    fs = 1000.0
    t = np.arange(int(8 * fs)) / fs
    v = 15.0 + 0.5 * np.clip(t - 3.0, 0, None)
    pedal = np.where(t > 3.0, 1.0, 0.2)
    gear = np.where(t < 3.2, 4.0, 2.0)
    # engine speed: ratio of gear 4 until 3.1 s, rises to gear 2's by 3.5 s
    r = np.interp(t, [0, 3.1, 3.5, 8], [_ratio(4), _ratio(4), _ratio(2), _ratio(2)])
    rec = _rolling(t, v, gear, pedal, r * v)
    assert detect_launches(rec) == []
    (shift,) = detect_shifts(rec)
    assert (shift.from_gear, shift.to_gear, shift.kind) == (4, 2, "kickdown")
    assert shift.time == pytest.approx(3.2, abs=0.02)
    assert shift.duration == pytest.approx(0.4, abs=0.04)


def test_shifts_with_their_durations():
    fs = 1000.0
    t = np.arange(int(12 * fs)) / fs
    v = np.full_like(t, 12.0)
    gear = np.select([t < 3.0, t < 8.0], [2.0, 4.0], 2.0)
    pedal = np.full_like(t, 0.2)
    # upshift 2 → 4: ratio leaves gear 2 at 2.9 s and reaches gear 4 at 3.15 s (0.25 s);
    # coasting downshift 4 → 2: 7.8 s → 8.4 s (0.6 s)
    pts = [0, 2.9, 3.15, 7.8, 8.4, 12]
    r = np.interp(t, pts, [_ratio(2), _ratio(2), _ratio(4), _ratio(4), _ratio(2), _ratio(2)])
    rec = _rolling(t, v, gear, pedal, r * v)
    up, down = detect_shifts(rec)
    assert (up.from_gear, up.to_gear, up.kind) == (2, 4, "upshift")
    assert (down.from_gear, down.to_gear, down.kind) == (4, 2, "downshift")
    # the 3 % band is crossed a little after the ratio starts to move and before it ends
    assert up.duration == pytest.approx(0.25, abs=0.04)
    assert down.duration == pytest.approx(0.6, abs=0.06)
    assert up.ratio_left == pytest.approx(2.9, abs=0.04)
    d = down.to_dict(origin=1.0)
    assert d["time"] == pytest.approx(7.0, abs=0.03) and set(d) >= {
        "time", "from_gear", "to_gear", "duration", "kind"}
    # neutral and the reverse / invalid codes are no gears to shift between
    gear_n = np.where((t > 5) & (t < 5.5), 0.0, np.where(t > 10, 15.0, 4.0))
    assert detect_shifts(_rolling(t, v, gear_n, pedal, _ratio(4) * v)) == []


@pytest.mark.parametrize("signed", [True, False])
def test_a_car_rolling_back_on_a_hill_still_launches(signed):
    fs = 1000.0
    t = np.arange(int(8 * fs)) / fs
    # brake released at 1 s: rolls back up to 0.5 m/s until the pedal at 2 s catches it
    back = -0.5 * np.sin(np.pi * np.clip(t - 1.0, 0, 1.5) / 1.5) * (t < 2.5)
    fwd = np.where(t > 2.3, np.minimum((t - 2.3) * 1.5, 5.0), 0.0)
    v = back + fwd
    v = v if signed else np.abs(v)
    pedal = np.where(t > 2.0, 0.3, 0.0)
    rec = Recording([Signal("vehicle_speed", t[::20], v[::20], "m/s"),
                     Signal("accelerator_pedal", t[::10], pedal[::10], "1")])
    (launch,) = detect_launches(rec)
    assert launch.start == pytest.approx(2.0, abs=0.02)


def test_jerk_of_a_coarse_esp_accelerometer_holds_its_band():
    fs = 1000.0
    t = np.arange(int(8 * fs)) / fs
    # acceleration rises 0 → 2 m/s² as a half cosine over 1 s from 2 s: peak jerk π m/s³
    a = np.where(t < 2, 0.0, np.where(t < 3, 1 - np.cos(np.pi * (t - 2)), 2.0))
    v = np.cumsum(a) / fs
    pedal = np.where(t > 1.9, 0.3, 0.0)
    coarse = Recording([Signal("accel_x", t[::20], _q(a[::20], 0.15), "m/s²"),
                        Signal("vehicle_speed", t[::20], _q(v[::20], KMH_STEP), "m/s"),
                        Signal("accelerator_pedal", t[::10], pedal[::10], "1")])
    launch = detect_launches(coarse)[0]
    launch = type(launch)(launch.start, 3.5, True, 0, launch.onset)
    k = launch_kpis(coarse, launch, warn=False)
    band = jerk_band(50.0, 0.15, 1)
    assert k.jerk_band_x == pytest.approx(band) and 3.0 < band < 6.0
    # the half cosine is at 0.5 Hz: its jerk passes the band whole; 0.15 m/s² steps stay small
    assert k.max_jerk_x == pytest.approx(np.pi, rel=0.15)
    # differentiating the steps at full band, as before, makes them spikes
    _, raw = band_limited_derivative(t[::20], _q(a[::20], 0.15), 20.0, 4, 1)
    assert np.max(np.abs(raw)) > 2 * np.pi
    assert k.to_dict()["jerk_band"]["max_jerk_x"] == pytest.approx(band)
    # the same car's speed alone: jerk over its (wider) band, still near π
    speed_only = Recording([s for s in coarse if s.name != "accel_x"])
    k2 = launch_kpis(speed_only, launch, warn=False)
    assert k2.jerk_source == "vehicle_speed"
    # (the measured noise of the rounding — uniform, not Gaussian — narrows it a little)
    assert 0.85 * jerk_band(50.0, KMH_STEP, 2) < k2.jerk_band_x <= jerk_band(50.0, KMH_STEP, 2)
    assert k2.max_jerk_x == pytest.approx(np.pi, rel=0.2)


def test_resolution_and_band_of_rig_and_production_signals():
    rng = np.random.default_rng(1)
    x = np.cumsum(rng.normal(0, 1, 2000))
    assert resolution(_q(x, 0.15)) == pytest.approx(0.15)
    assert resolution(_q(np.linspace(0, 3, 500), KMH_STEP)) == pytest.approx(KMH_STEP)
    assert resolution(x) == 0.0                       # a float channel has no step
    # the rig accelerometer (1 kHz, 0.0049 m/s² steps) keeps the 100 Hz cut-off
    assert jerk_band(1000.0, 0.0049, 1, cap=100.0) == 100.0
    # a coarser step holds a narrower band: σ_j ∝ q·f^(k+1/2)
    assert jerk_band(50.0, 2 * KMH_STEP, 2) == pytest.approx(
        jerk_band(50.0, KMH_STEP, 2) * 2 ** (-2 / 5), rel=1e-9)


def test_derived_signals_carry_their_provenance():
    rec = production_log(output_shaft=True)
    rec.add(Signal("x", [0.0, 1.0], [0.0, 0.0], "1"))
    assert add_derived_signals(Recording(list(production_log(output_shaft=True)))) == \
        ["accel_x_from_speed"]                       # no ratios: no slave speed
    added = add_derived_signals(rec, RATIOS)
    assert added == ["clutch1_speed", "accel_x_from_speed"]
    slave = rec["clutch1_speed"]
    assert slave.source.signal.startswith("derived from output_shaft_speed")
    assert "test car" in slave.source.signal
    assert any(line.startswith("clutch1_speed: derived from") for line in rec.provenance)
    (launch,) = detect_launches(rec)
    assert launch.lockup_evidence == "derived_slave_speed"
    # vehicle speed from the wheels: the non-driven (rear) axle
    wheels_only = Recording([s for s in production_log() if s.name != "vehicle_speed"])
    assert "vehicle_speed" in add_derived_signals(wheels_only)
    assert "rear" in wheels_only["vehicle_speed"].source.signal
    np.testing.assert_allclose(wheels_only.quantity("vehicle_speed").values[-1],
                               slave_speed(np.array([7.98]), 1.0)[0] / OVERALL * RADIUS,
                               atol=0.01)


def test_launch_kpis_is_typed_and_reads_like_a_dict():
    rec = production_log(clutch=True, torque=True)
    k = launch_kpis(rec, detect_launches(rec)[0], warn=False)
    assert isinstance(k, LaunchKPIs)
    assert k["starting_time"] == k.starting_time and k.get("nope", 1) == 1
    assert dict(k.items())["slip_work"] == k.slip_work and list(k) == list(KPI_KEYS)
    with pytest.raises(KeyError):
        k["nope"] = 1.0
    assert kpi_unit("slip_work") == "J" and kpi_display("slip_work") == ("kJ", 1e-3)
    assert kpi_unit("jerk_band_x") == "Hz" and "jerk" in kpi_label("max_jerk_x")
    d = k.to_dict()
    assert d["max_jerk_z"] is None and math.isnan(k.max_jerk_z)       # no accelerometer
    assert isinstance(d["warnings"], list) and set(d["jerk_band"]) == {
        "max_jerk_x", "rms_jerk_x", "max_jerk_x_end", "max_jerk_z", "rms_jerk_z",
        "max_jerk_z_end"}


def test_a_map_naming_missing_signals_is_no_evidence():
    rec = production_log(engine=False, wheels=False)
    rec.channel_map = ChannelMap({"clutch_slipping": "TCM.Flag"})
    (launch,) = detect_launches(rec)
    assert launch.lockup_evidence == "none" and not launch.lockup


def test_tyre_size_gives_the_etrto_rolling_radius():
    from dctval.launch.lockup import tyre_rolling_radius

    # 225/45 R17: D = 431.8 + 2·101.25 mm = 634.3 mm; rolling circumference 3.05·D
    assert tyre_rolling_radius("225/45 R17") == pytest.approx(3.05 * 0.6343 / (2 * np.pi))
    assert tyre_rolling_radius("205/55ZR16") == pytest.approx(
        3.05 * (16 * 0.0254 + 2 * 0.205 * 0.55) / (2 * np.pi))
    with pytest.raises(ValueError, match="225/45 R17"):
        tyre_rolling_radius("225/45")


def test_production_map_names_dbc_signals_with_convertible_units():
    from pathlib import Path

    from dctval.core.channels import QUANTITIES, load_channel_map, si_conversion
    from dctval.io.dbc import load_dbc

    root = Path(__file__).resolve().parents[2] / "dbc"
    dbc = load_dbc(root / "production_dct.dbc")
    cmap = load_channel_map(root / "production_dct.map.toml")
    signals = {f"{m.name}.{s.name}": (m, s) for m in dbc.messages for s in m.signals}
    for quantity, name in cmap.channels.items():
        message, sig = signals[name]
        assert si_conversion(sig.unit or "", name, quantity)[0] == QUANTITIES[quantity], quantity
        # TCM_Status arrives with 7 of its 8 bytes: what is mapped must fit in them
        if message.name == "TCM_Status":
            assert sig.start + sig.length <= 56, name
    # the profile of a production car: no clutch speeds, clutch torques or accelerometer
    assert not {"clutch1_speed", "clutch2_speed", "clutch1_torque", "accel_x",
                "accel_z"} & set(cmap.channels)
    assert {m.cycle_time for m in dbc.messages} == {10, 20}


def test_an_esp_accelerometer_with_the_opposite_sign_is_named():
    fs = 1000.0
    t = np.arange(int(8 * fs)) / fs
    a = np.where(t < 2, 0.0, np.where(t < 3, 1 - np.cos(np.pi * (t - 2)), 2.0))
    v = np.cumsum(a) / fs
    pedal = np.where(t > 1.9, 0.3, 0.0)

    def log(sign):
        return Recording([Signal("accel_x", t[::20], _q(sign * a[::20], 0.15), "m/s²"),
                          Signal("vehicle_speed", t[::20], _q(v[::20], KMH_STEP), "m/s"),
                          Signal("accelerator_pedal", t[::10], pedal[::10], "1")])
    launch = detect_launches(log(1))[0]
    launch = type(launch)(launch.start, 3.5, True, 0, launch.onset)
    assert not any("sign looks inverted" in w for w in launch_kpis(log(1), launch).warnings)
    flipped = launch_kpis(log(-1), launch, warn=False)
    assert any("accel_x falls while the vehicle speed rises" in w for w in flipped.warnings)


def test_a_derived_slave_speed_with_a_wrong_tyre_radius_falls_back_to_the_ratio():
    rec = production_log()
    wrong = DriveRatios({1: GEAR1}, {1: FINAL}, RADIUS * 0.95, "wrong radius")
    (launch,) = detect_launches(rec, ratios=wrong)
    # 5 % off: the derived slave never comes within 1.5 % of the engine speed
    assert launch.lockup and launch.lockup_evidence == "speed_ratio"
    assert "never met engine_speed" in launch.lockup_detail
    assert launch.end == pytest.approx(2.5, abs=0.05)
