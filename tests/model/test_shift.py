"""Shifting through the second clutch (dctval.model.shift): kinematics, energy, phases, replay.

References: after a shift the engine (clutch master) turns at the new gear's overall ratio ×
the differential's speed (kinematics of the locked clutch and meshes); the energy balance of
dctval.model.energy closes across the clutch handover and the synchroniser's engagement; the
torque phase lasts exactly ``torque_phase_time`` and the inertia phase about
``inertia_phase_time`` (the strategy's ramp).
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from dctval.model.control import ReplayInputs, replay_inputs_from_recording
from dctval.model.energy import energy_balance
from dctval.model.layout import A_VREF, D_PHASE, DF, OM, W0
from dctval.model.params_toml import load_params
from dctval.model.shift import PH_UP_INERTIA, PH_UP_TORQUE
from dctval.model.simulate import _integrate, build_recording, resolve, simulate

PARAMS = load_params()
RATIO = {1: PARAMS.gears.first.ratio * PARAMS.gears.final1.ratio,
         2: PARAMS.gears.second.ratio * PARAMS.gears.final2.ratio,
         3: PARAMS.gears.third.ratio * PARAMS.gears.final1.ratio}


def _run(params=PARAMS, duration=8.0, inputs=None):
    run = _integrate(params, resolve("flat", None), duration=duration, inputs=inputs,
                     rate=1000.0, step=None, road=None, progress=False)
    return run, build_recording(run.t, run.y, run.aux, run.data, params)


@pytest.fixture(scope="module")
def flat8():
    return _run()


def test_flat_launch_shifts_1_2_3_through_both_clutches(flat8):
    run, rec = flat8
    pairs = [(e["from"], e["to"]) for e in run.shifts]
    assert pairs == [(1, 2), (2, 3)]
    gear = rec["gear"].values
    t = rec["gear"].t
    e12 = run.shifts[0]
    # clutch 2 carries the torque in 2nd: its command is at full clamp, clutch 1's is zero
    sel = (t > e12["inertia_phase_end"] + 0.4) & (gear == 2) & (rec["shift_phase"].values == 0)
    assert sel.sum() > 500
    assert np.all(rec["clutch1_torque"].values[sel] == 0.0)
    assert np.all(rec["clutch2_torque"].values[sel] > 300.0)
    # shift points on the schedule (5.0 and 9.0 m/s at half pedal): the TCU's speed (from the
    # output, filtered) crosses them when the shift starts; the car's speed is a few % lower
    # (tyre slip, rolling radius)
    v = rec["vehicle_speed"]
    v_tcu = run.aux[:, A_VREF]
    for e, v_up in zip(run.shifts, (5.0, 9.0)):
        i = int(round(e["torque_phase_start"] * 1000.0))
        assert v_tcu[i] == pytest.approx(v_up, abs=0.05)
        assert float(np.interp(e["torque_phase_start"], v.t, v.values)) == pytest.approx(
            v_up, rel=0.08)


def test_engine_speed_after_each_shift_is_new_ratio_times_output(flat8):
    run, rec = flat8
    t = run.t
    w_e = rec["engine_speed"].values
    w_df = run.y[:, OM + DF]
    for e in run.shifts:
        sel = (t > e["inertia_phase_end"] + 0.3) & (t < e["inertia_phase_end"] + 0.8)
        ratio = w_e[sel] / w_df[sel]
        assert np.median(ratio) == pytest.approx(RATIO[e["to"]], rel=0.01)
        # before the shift the old gear's ratio held
        before = (t > e["torque_phase_start"] - 0.3) & (t < e["torque_phase_start"] - 0.05)
        assert np.median(w_e[before] / w_df[before]) == pytest.approx(RATIO[e["from"]],
                                                                      rel=0.01)


def test_energy_balance_closes_across_the_shifts(flat8):
    run, _ = flat8
    eb = energy_balance(run.y, run.data)
    engine = eb["engine"][-1]
    assert engine > 5e4
    assert np.max(np.abs(eb["residual"])) < 0.01 * engine
    # across each shift alone (torque phase start − 0.1 s … inertia end + 0.5 s) the residual
    # moves by less than 1 % of the work put in over that window
    for e in run.shifts:
        i0, i1 = np.searchsorted(run.t, [e["torque_phase_start"] - 0.1,
                                         e["inertia_phase_end"] + 0.5])
        d_res = abs(eb["residual"][i1] - eb["residual"][i0])
        d_in = eb["input"][i1] - eb["input"][i0]
        assert d_in > 1e3
        assert d_res < 0.01 * d_in


def test_shift_phases_last_as_the_strategy_says(flat8):
    run, rec = flat8
    sh = PARAMS.shift
    phase = run.y[:, D_PHASE]
    t = run.t
    for e in run.shifts:
        window = (t >= e["torque_phase_start"] - 0.01) & (t <= e["inertia_phase_end"] + 0.01)
        torque_t = np.sum(window & (phase == PH_UP_TORQUE)) / 1000.0
        inertia_t = np.sum(window & (phase == PH_UP_INERTIA)) / 1000.0
        assert torque_t == pytest.approx(sh.torque_phase_time, abs=0.002)
        assert inertia_t == pytest.approx(sh.inertia_phase_time, rel=0.25)
        total = e["inertia_phase_end"] - e["torque_phase_start"]
        assert total == pytest.approx(sh.torque_phase_time + sh.inertia_phase_time, rel=0.2)


def test_torque_phase_has_no_tie_up_and_no_flare(flat8):
    run, rec = flat8
    t = run.t
    w_e = rec["engine_speed"].values
    tc1 = rec["clutch1_torque_transmitted"].values
    tc2 = rec["clutch2_torque_transmitted"].values
    for e, (off, on) in zip(run.shifts, ((tc1, tc2), (tc2, tc1))):
        tp = (t >= e["torque_phase_start"]) & (t < e["torque_phase_start"]
                                               + PARAMS.shift.torque_phase_time)
        # tie-up would drive the off-going clutch's torque negative (braking the output); the
        # driveline's torsional ringing moves it by a few N·m
        t_e = rec["engine_torque"].values[tp]
        assert off[tp].min() > -0.1 * t_e.mean()
        # flare: the engine runs away from the off-going gear's speed (kinematic, from the
        # differential: the clutch discs ring on their shafts)
        # wheels (the differential rings on the half shafts)
        held = RATIO[e["from"]] * 0.5 * (run.y[tp, OM + W0] + run.y[tp, OM + W0 + 1])
        assert np.max(w_e[tp] - held) < 0.02 * held.mean() + 2.0
        # handed over: at the end of the torque phase the on-coming clutch carries the torque
        i1 = np.flatnonzero(tp)[-1]
        assert abs(off[i1]) < 0.15 * abs(on[i1])


def test_first_gear_only_and_unchanged_launch_before_the_first_shift(flat8):
    run, rec = flat8
    t_shift = run.shifts[0]["torque_phase_start"]
    first_only = replace(PARAMS, shift=replace(PARAMS.shift, max_gear=1))
    run1, rec1 = _run(first_only, duration=3.0)
    assert run1.shifts == [] and np.all(rec1["gear"].values == 1.0)
    n = int(t_shift * 1000.0) - 1
    # the launch (the paper's first-gear results) is bit-identical until the shift starts
    for name in ("engine_speed", "clutch1_speed", "vehicle_speed", "accel_x", "accel_z"):
        assert np.array_equal(rec1[name].values[:n], rec[name].values[:n]), name
    assert run1.lockup_time == run.lockup_time


def test_kickdown_downshifts_3_to_2_through_clutch_2():
    t = np.arange(0, 7601) / 1000.0
    pedal = np.clip((t - 0.3) / 0.15, 0.0, 1.0) * 0.5
    pedal = np.where(t > 6.0, 0.5 + 0.5 * np.clip((t - 6.0) / 0.1, 0.0, 1.0), pedal)
    run, rec = _run(duration=7.5, inputs=ReplayInputs(t, accelerator_pedal=pedal))
    pairs = [(e["from"], e["to"]) for e in run.shifts]
    assert pairs[:2] == [(1, 2), (2, 3)] and (3, 2) in pairs
    e = run.shifts[pairs.index((3, 2))]
    assert 6.0 < e["inertia_phase_end"] < 6.6
    # power-on downshift: the engine flares up to the 2nd-gear speed and holds it
    sel = (run.t > e["inertia_phase_end"] + 0.4) & (run.t < 7.5)
    w = rec["engine_speed"].values[sel] / run.y[sel, OM + DF]
    assert np.median(w) == pytest.approx(RATIO[2], rel=0.01)
    assert rec["gear"].values[-1] == 2.0


def test_replay_drives_the_gear_from_the_log(flat8):
    run, rec = flat8
    inputs = replay_inputs_from_recording(rec, 0.0, 5.0)
    assert inputs.gear is not None and set(np.unique(inputs.gear)) == {1.0, 2.0, 3.0}
    # the schedule is off in replay: a schedule that would never shift changes nothing
    never = replace(PARAMS, shift=replace(PARAMS.shift, upshift_speed=((90.0,) * 3,
                                                                       (95.0,) * 3)))
    run_r, _ = _run(never, duration=5.0, inputs=inputs)
    assert [(e["from"], e["to"]) for e in run_r.shifts] == [(1, 2), (2, 3)]
    for orig, rep in zip(run.shifts, run_r.shifts):
        assert rep["inertia_phase_end"] == pytest.approx(orig["inertia_phase_end"], abs=0.05)


def test_cli_simulate_8s_reports_the_shifts():
    proc = subprocess.run([sys.executable, "-m", "dctval", "simulate", "--scenario", "flat",
                           "--duration", "8"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    shifts = [ln for ln in proc.stdout.splitlines() if ln.startswith("shifts:")]
    assert shifts and "1→2" in shifts[0] and "2→3" in shifts[0]


def test_schedule_without_hysteresis_is_refused(tmp_path):
    from dctval.core.errors import InputError

    toml = tmp_path / "bad.toml"
    toml.write_text("[shift]\ndownshift_speed = [[6.0, 6.0, 6.0], [3.0, 4.5, 14.0]]\n")
    with pytest.raises(InputError, match="key shift.downshift_speed"):
        load_params(toml)


def test_simulate_metadata_carries_the_shift_events():
    rec = simulate("flat", duration=3.0)
    events = rec.metadata.extra["shift_events"]
    assert [(e["from"], e["to"]) for e in events] == [(1, 2)]
    assert events[0]["torque_phase_start"] < events[0]["inertia_phase_end"] < 3.0


def test_idle_shaft_preselects_the_next_gear_through_its_synchroniser(flat8):
    run, rec = flat8
    t = run.t
    sel1 = rec["shaft1_gear"].values
    e12 = run.shifts[0]
    end12 = e12["inertia_phase_end"] + PARAMS.shift.clamp_time
    # right after the 1→2 shift: shaft 1 opens 1st (0: synchronising) and engages 3rd
    sync = np.flatnonzero((sel1 == 0) & (t > e12["inertia_phase_end"]))
    assert sync.size and t[sync[0]] < end12 + 0.01
    engaged = np.flatnonzero((sel1 == 3) & (t > t[sync[0]]))
    assert engaged.size and t[engaged[0]] < run.shifts[1]["torque_phase_start"]
    # the cone carried its friction torque while synchronising, nothing otherwise
    syn = rec["synchroniser_torque_1"].values
    assert np.max(np.abs(syn[sync])) == pytest.approx(PARAMS.shift.synchro_torque, rel=0.05)
    assert np.all(syn[engaged] == 0.0)
    # once engaged the idle clutch-1 disc turns at 3rd's ratio × output shaft 1 (through the
    # input shaft's torsion: within 1 %)
    from dctval.model.layout import C1, O1

    i = engaged[engaged < np.searchsorted(t, run.shifts[1]["torque_phase_start"])]
    ratio = np.median(run.y[i, OM + C1] / run.y[i, OM + O1])
    assert ratio == pytest.approx(PARAMS.gears.third.ratio, rel=0.01)
