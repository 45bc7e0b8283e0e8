"""simulate(): the Recording contract, determinism, static start and replay."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from dctval.core.channels import QUANTITIES
from dctval.core.errors import InputError
from dctval.model.control import ReplayInputs, replay_inputs_from_recording
from dctval.model.params_toml import load_params
from dctval.model.simulate import simulate


@pytest.fixture(scope="module")
def flat():
    return simulate("flat", duration=2.5)


def test_recording_has_canonical_quantities_in_si(flat):
    for name in ("engine_speed", "clutch1_speed", "clutch2_speed", "clutch1_torque",
                 "clutch2_torque", "engine_torque", "accel_x", "accel_z", "vehicle_speed",
                 "wheel_speed_fl", "wheel_speed_fr", "wheel_speed_rl", "wheel_speed_rr",
                 "accelerator_pedal", "gear"):
        sig = flat.quantity(name)
        assert sig.unit == QUANTITIES[name]
    for name, unit in (("jerk_x", "m/s³"), ("jerk_z", "m/s³"), ("slip_speed", "rad/s"),
                       ("slip_power", "W"), ("slip_work", "J"), ("mount_force_x", "N"),
                       ("mount_force_z", "N"), ("suspension_force_f", "N"),
                       ("tyre_load_r", "N"), ("wheel_slip_f", "1"), ("road_height_r", "m")):
        assert flat[name].unit == unit
    t = flat["engine_speed"].t
    assert t[0] == 0.0 and len(t) == 2501
    np.testing.assert_allclose(np.diff(t), 1e-3, atol=1e-12)
    extra = flat.metadata.extra
    assert extra["scenario"]["name"] == "flat" and extra["seed"] == 0
    assert len(extra["params_sha256"]) == 64 and extra["launch_delay"] == 0.3
    assert flat.provenance and "simulate" in flat.provenance[0]


def test_static_start_and_launch_sequence(flat):
    t = flat["engine_speed"].t
    before = t < 0.3
    # held on the brakes at idle: the car does not move and nothing jumps
    assert np.abs(flat["vehicle_speed"].values[before]).max() < 1e-3
    assert np.abs(flat["accel_x"].values[before]).max() < 0.05
    assert np.abs(flat["engine_speed"].values[before] - 83.78).max() < 1.0
    assert flat["accelerator_pedal"].values[before].max() == 0.0
    # clutch 1 slips, then locks: engine (master) and slave speeds meet and stay together
    lock = flat.metadata.extra["lockup_time"]
    assert 0.8 < lock < 2.2
    after = t > lock + 0.01
    slip = flat["engine_speed"].values[after] - flat["clutch1_speed"].values[after]
    assert np.abs(slip).max() < 1e-6
    # slip work is the integral of slip power
    sp = flat["slip_power"].values
    work = np.concatenate([[0], np.cumsum(0.5 * (sp[1:] + sp[:-1]) * np.diff(t))])
    assert work[-1] == pytest.approx(flat["slip_work"].values[-1], rel=0.01)
    # clutch 2 (2nd pre-selected, open) turns with the car at the 2nd/1st ratio
    g = load_params().gears
    ratio = (g.second.ratio * g.final2.ratio) / (g.first.ratio * g.final1.ratio)
    c1 = flat["clutch1_speed"].values[after]
    c2 = flat["clutch2_speed"].values[after]
    assert np.median(c2 / c1) == pytest.approx(ratio, rel=0.01)
    assert np.abs(flat["clutch2_torque"].values).max() == 0.0
    # rolling without much slip after lock-up: wheel speed ≈ vehicle speed
    v = flat["vehicle_speed"].values[-1]
    assert flat["wheel_speed_rl"].values[-1] == pytest.approx(v, rel=0.03)


def test_same_seed_same_road_other_seed_other_road():
    a = simulate("road-C", duration=0.6, seed=1)
    b = simulate("road-C", duration=0.6, seed=1)
    c = simulate("road-C", duration=0.6, seed=2)
    np.testing.assert_array_equal(a["accel_z"].values, b["accel_z"].values)
    assert not np.allclose(a["road_height_f"].values, c["road_height_f"].values)
    # the rear wheels see the road one wheelbase behind the front wheels (in distance)
    hf = a["road_height_f"].values
    hr = a["road_height_r"].values
    assert hf[0] != hr[0]


def test_replay_of_its_own_inputs_reproduces_the_run(flat):
    inputs = replay_inputs_from_recording(flat, 0.0, 2.5)
    assert inputs.engine_torque is not None and inputs.clutch1_torque is not None
    rep = simulate("flat", duration=2.5, inputs=inputs)
    assert rep.metadata.extra["mode"] == "replay"
    for name in ("engine_speed", "clutch1_speed"):
        a = flat[name].values
        b = rep[name].values
        assert np.max(np.abs(a - b)) < 0.03 * np.max(np.abs(a)), name
    assert rep["slip_work"].values[-1] == pytest.approx(flat["slip_work"].values[-1], rel=0.05)


def test_reported_torques_are_what_ecu_and_tcu_report(flat):
    t = flat["engine_speed"].t
    lock = flat.metadata.extra["lockup_time"]
    cap = flat["clutch1_torque"].values
    sent = flat["clutch1_torque_transmitted"].values
    slipping = (t > 0.45) & (t < lock - 0.01)
    locked = t > lock + 0.05
    # slipping: the friction torque is the TCU's capacity (its command, valid at the reference
    # slip) × μ(slip)/μ_k, the facing's friction over slip speed; locked: capacity above need
    cl = load_params().clutch
    slip = flat["slip_speed"].values[slipping]
    mu = cl.mu_kinetic * np.clip(1.0 + cl.friction_slip_gradient * (np.abs(slip)
                                                               / cl.friction_reference_slip - 1.0),
                                 0.5, 1.5)
    np.testing.assert_allclose(sent[slipping], cap[slipping] * mu / cl.mu_kinetic, rtol=1e-9)
    assert not np.allclose(sent[slipping], cap[slipping], rtol=1e-3)   # μ does vary
    assert np.all(cap[locked] > np.abs(sent[locked]))
    # the ECU's engine torque is the mean: no firing orders, unlike the crank torque
    total = flat["engine_torque_total"].values
    win = (t > lock + 0.3) & (t < lock + 0.8)
    assert np.std(np.diff(flat["engine_torque"].values[win])) < 0.01 * np.std(np.diff(total[win]))
    assert np.mean(total[win]) == pytest.approx(np.mean(flat["engine_torque"].values[win]),
                                                rel=0.05)


def test_accelerometer_reads_gravity(flat):
    t = flat["accel_z"].t
    before = t < 0.3
    g = 9.80665
    assert np.abs(flat["accel_z"].values[before] - g).max() < 0.05
    # uphill, both axles on the ramp: at standstill x reads +g sin α, z g cos α
    from dctval.model.layout import A_AX, A_AZ, PB, Q
    from dctval.model.road import make_road
    from dctval.model.simulate import simulate_states

    road = make_road("I", 60.0, grade=0.10, ramp_start=-9.0, ramp_transition=0.0)
    _, y, aux, _, _ = simulate_states("flat", duration=0.1, road=road)
    alpha = np.arctan(0.10)
    # the body pitches with the road plus its suspension's squat under the load transfer
    pitch = -np.median(y[:, Q + PB])
    assert pitch == pytest.approx(alpha, rel=0.1)
    assert np.median(aux[:, A_AX]) == pytest.approx(g * np.sin(pitch), rel=5e-3)
    assert np.median(aux[:, A_AZ]) == pytest.approx(g * np.cos(pitch), rel=5e-3)


def test_replay_holds_lockup_and_reproduces_the_launch():
    """Replaying a launch from its own recording: same starting time, ISO 18571 R > 0.9."""
    from dctval.launch.detect import detect_launches
    from dctval.launch.kpis import launch_kpis
    from dctval.validate.iso18571 import iso18571

    run = simulate("flat", duration=3.0)
    inputs = replay_inputs_from_recording(run, 0.0, 3.0)
    rep = simulate("flat", duration=3.0, inputs=inputs)
    assert rep.metadata.extra["lockup_time"] is not None
    # once locked it stays locked: the logged capacity exceeds the torque it carries
    t = rep["engine_speed"].t
    # (until the replayed 1→2 shift opens clutch 1)
    shift = rep.metadata.extra["shift_events"][0]["torque_phase_start"]
    after = (t > rep.metadata.extra["lockup_time"] + 0.01) & (t < shift)
    assert after.sum() > 300
    slip = rep["engine_speed"].values[after] - rep["clutch1_speed"].values[after]
    assert np.abs(slip).max() < 1e-6
    k_run = launch_kpis(run, detect_launches(run)[0], warn=False)
    k_rep = launch_kpis(rep, detect_launches(rep)[0], warn=False)
    assert k_rep["starting_time"] == pytest.approx(k_run["starting_time"], rel=0.02)
    # the launch (up to the shift: after it the open clutch-1 disc is synchronised to 3rd, a
    # free-wheeling part whose timing is not the launch's) and the engine through the shift
    n = int(shift * 1000.0)
    for name, end in (("engine_speed", None), ("clutch1_speed", n)):
        r = iso18571(run[name].values[:end], rep[name].values[:end], 1e-3)
        assert r.overall > 0.9, (name, r)


def test_replay_from_actuator_pressure(flat):
    clutch = load_params().clutch
    force = np.array([0.0, 10.0, 2500.0, 6500.0])
    np.testing.assert_allclose(clutch.clamp_force(clutch.pressure(force)), force)
    t = flat["engine_speed"].t
    inputs = ReplayInputs(t, flat["accelerator_pedal"].values,
                          flat["engine_torque"].values,
                          clutch1_pressure=flat["clutch1_pressure"].values)
    np.testing.assert_allclose(inputs.clutch_torque(clutch),
                               np.minimum(flat["clutch1_torque"].values,
                                          clutch.capacity(clutch.max_normal_force)), atol=1e-6)
    rep = simulate("flat", duration=2.5, inputs=inputs)
    a = flat["clutch1_speed"].values
    assert np.max(np.abs(rep["clutch1_speed"].values - a)) < 0.03 * np.max(np.abs(a))


def test_bad_arguments():
    with pytest.raises(InputError):
        simulate("flat", duration=-1.0)
    with pytest.raises(InputError):
        simulate("flat", duration=0.1, step=3e-4)   # does not divide 1 ms
    with pytest.raises(InputError):
        simulate("no-such-scenario", duration=0.1)
    with pytest.raises(InputError):
        ReplayInputs(np.array([0.0, 0.0, 1.0]), np.zeros(3))


def test_after_lockup_the_engine_delivers_the_drivers_demand():
    """A 1st-gear launch keeps accelerating at a steady rate after lock-up (no upshift)."""
    from dctval.model.engine import mean_torque

    p = load_params()
    p = replace(p, shift=replace(p.shift, max_gear=1))      # first gear only
    rec = simulate("flat", p, duration=3.5)
    t = rec["accel_x"].t
    lock = rec.metadata.extra["lockup_time"]
    ax = rec["accel_x"].values - 9.80665 * np.sin(-rec["body_pitch"].values)
    early = np.mean(ax[(t > lock + 0.3) & (t < lock + 0.6)])
    late = np.mean(ax[t > 3.2])
    assert 2.0 < early < 3.2 and 2.0 < late < 3.2
    assert late == pytest.approx(early, rel=0.15)
    # the ECU's torque is the map's torque at the pedal and engine speed once blended
    e = p.engine
    sel = t > lock + p.driver.torque_blend_time + 0.05
    w = rec["crank_speed"].values[sel]
    demand = [mean_torque(wi, pi, np.asarray(e.map_speed), np.asarray(e.full_load_torque),
                          np.asarray(e.drag_torque), e.pedal_exponent)
              for wi, pi in zip(w, rec["accelerator_pedal"].values[sel], strict=True)]
    np.testing.assert_allclose(rec["engine_torque"].values[sel], demand, rtol=1e-9)


def test_traction_control_stops_the_wheelspin_on_snow():
    from dataclasses import replace

    from dctval.model.control import ASR_MARGIN, traction_control

    # the kernel: no cut within the threshold, proportional cut above, never below drag
    assert traction_control(100.0, 2.2, 2.0, -10.0, 0.1, 100.0) == 100.0
    assert traction_control(100.0, 2.2 + ASR_MARGIN + 0.3, 2.0, -10.0, 0.1, 100.0) == \
        pytest.approx(70.0)
    assert traction_control(100.0, 9.0, 2.0, -10.0, 0.1, 100.0) == -10.0
    p = load_params()
    off = replace(p, driver=replace(p.driver, traction_gain=0.0))
    spin = {}
    for label, params in (("asr", p), ("off", off)):
        rec = simulate("snow", params, duration=2.5)
        t = rec["vehicle_speed"].t
        sel = t > 1.5
        front = 0.5 * (rec["wheel_speed_fl"].values + rec["wheel_speed_fr"].values)
        spin[label] = float(np.max(front[sel] - rec["vehicle_speed"].values[sel]))
    assert spin["asr"] < 1.5 < 3.0 < spin["off"], spin


# -- brake replay -----------------------------------------------------------------------------
def test_brake_application_from_a_continuous_signal_and_from_a_switch():
    from dctval.model.control import brake_application, is_switch

    t = np.arange(0.0, 2.0, 1e-3)
    # continuous: interpolated and clipped
    app = brake_application(np.array([0.0, 1.0, 1.08, 1.2]), np.array([1.0, 1.0, 0.6, 0.0]), t)
    assert app[t < 1.0].min() == 1.0 and app[t >= 1.2].max() == 0.0
    assert app[np.searchsorted(t, 1.1)] == pytest.approx(0.5, abs=1e-9)
    # a switch at 20 ms that opens between 1.18 and 1.20 s: without a pedal the 0.2 s ramp
    # ends at the midpoint 1.19 s
    tb = np.arange(0.0, 2.0, 0.02)
    sw = (tb < 1.19).astype(float)
    assert is_switch(sw) and not is_switch(np.array([1.0, 0.5, 0.0]))
    app = brake_application(tb, sw, t, brake_release=0.2)
    assert app[t < 0.99].min() == 1.0
    assert app[np.searchsorted(t, 1.09)] == pytest.approx(0.5, abs=1e-6)
    assert app[t >= 1.19].max() == 0.0
    # with the pedal onset at 1.0 s the release (1.0…1.2 s) holds the opening: the ramp
    # starts at the onset and runs past the first released sample (1.20 s) to its end
    app = brake_application(tb, sw, t, brake_release=0.2, pedal_onset=1.0)
    assert app[np.searchsorted(t, 1.1)] == pytest.approx(0.5, abs=1e-6)
    assert 0.0 < app[np.searchsorted(t, 1.199)] < 0.01
    # a switch that opened half a second before the tip-in keeps its own timing
    app = brake_application(tb, sw, t, brake_release=0.2, pedal_onset=1.6)
    assert app[np.searchsorted(t, 1.09)] == pytest.approx(0.5, abs=1e-6)


def test_pedal_onset_is_back_extrapolated_from_can_samples():
    from dctval.model.control import pedal_onset_time

    rng = np.random.default_rng(4)
    for onset in (1.0003, 1.0051, 1.0097):
        t = np.arange(0.0, 2.0, 0.01) + rng.uniform(0, 0.01)  # 10 ms frames, random phase
        pedal = np.round(np.clip((t - onset) / 0.15, 0.0, 1.0) * 0.5 / 0.004) * 0.004
        # within the time the pedal takes to rise by one 0.4 % step (1.2 ms)
        assert pedal_onset_time(t, pedal) == pytest.approx(onset, abs=1.5e-3)
        # the old rule, first sample above 5 %, is 15–25 ms late
        assert t[np.argmax(pedal > 0.05)] - onset > 0.014
    assert pedal_onset_time(t, np.zeros_like(t)) is None


def test_replayed_brake_holds_the_car_and_its_release_is_followed(flat):
    inputs = replay_inputs_from_recording(flat, 0.0, 2.5)
    assert inputs.brake is not None            # the model logs its brake application
    np.testing.assert_allclose(inputs.brake, flat["brake"].values, atol=1e-12)
    from dataclasses import replace

    # before lock-up the clutch carries at most its 85 N·m launch torque, 1.4 kN·m at the
    # wheels: the held brakes (4 × 1.2 kN·m) keep the car standing
    short = replay_inputs_from_recording(flat, 0.0, 1.2)
    held = simulate("flat", duration=1.2, inputs=replace(short, brake=np.ones_like(short.t)))
    # the braked wheels do not turn; the body only rocks on the tyres and suspension (wind-up
    # of the driveline: ~1 cm/s, 0.26 mm)
    for name in ("wheel_speed_fl", "wheel_speed_fr", "wheel_speed_rl", "wheel_speed_rr"):
        assert np.abs(held[name].values).max() < 1e-9
    assert np.abs(held["vehicle_position"].values).max() < 5e-4
    assert np.abs(held["vehicle_speed"].values).max() < 0.02
    assert np.abs(flat["vehicle_speed"].values[:1201]).max() > 0.3
    # replaying the brake reproduces the run's breakaway to the millisecond
    rep = simulate("flat", duration=2.5, inputs=inputs)
    v0, v1 = flat["vehicle_speed"].values, rep["vehicle_speed"].values
    t = flat["vehicle_speed"].t
    assert abs(t[np.argmax(v1 > 0.01)] - t[np.argmax(v0 > 0.01)]) <= 1e-3
    with pytest.raises(InputError, match="brake"):
        ReplayInputs(inputs.t, brake=np.full(inputs.t.shape, 1.5))
