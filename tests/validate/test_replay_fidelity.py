"""Replay fidelity: a simulated launch, logged through the rig's CAN bus, replays to itself.

The car is the nominal model (no parameter scatter, no sensor noise) driven by the virtual
test vehicle's idle and brake light switch; the log is real python-can BLF through the bundled
rig DBC (each ECU at its cycle time with jitter, DBC quantisation, sample-and-hold). Whatever
``dctval compare`` then finds is the replay's own error.
"""

from __future__ import annotations

import pytest


@pytest.fixture(scope="module")
def logged_launch(tmp_path_factory):
    from dctval.core.channels import load_channel_map
    from dctval.core.resources import default_channel_map, default_dbc
    from dctval.io.dbc import load_dbc
    from dctval.io.decode import load_recording
    from dctval.io.encode import encode_recording, write_log
    from dctval.model.virtual_vehicle import SensorEffects, VirtualVehicle, virtual_test_drive

    exact = SensorEffects(accel_noise=0.0, accel_bias=0.0, accel_step=0.0, speed_noise=0.0,
                          wheel_speed_noise=0.0)
    vehicle = VirtualVehicle(tolerances={}, sensors=exact, idle=1.0, jitter=1e-4)
    rec = virtual_test_drive("flat", vehicle, seed=1, duration=3.0, progress=False)
    frames = encode_recording(rec, load_dbc(default_dbc()),
                              load_channel_map(default_channel_map()), seed=1, jitter=1e-4,
                              start_time=1.7e9, sampling="hold")
    path = tmp_path_factory.mktemp("fidelity") / "launch.blf"
    write_log(frames, path)
    return load_recording(path)


def _compare(rec):
    from dctval.app.compare import compare_launch
    from dctval.launch.detect import detect_launches
    from dctval.model.params_toml import load_params
    from dctval.model.scenarios import resolve_scenario
    from dctval.validate.tolerances import load_tolerances

    launches = detect_launches(rec)
    assert len(launches) == 1 and launches[0].lockup
    return compare_launch(rec, launches[0], resolve_scenario("flat"), load_params(),
                          load_tolerances(None))


def _mount_error(comparison, jq):
    m = comparison.scores.spectra_measured[jq]["mount_peak_amplitude"]
    s = comparison.scores.spectra_simulated[jq]["mount_peak_amplitude"]
    return abs(s - m) / m


@pytest.mark.slow
def test_a_logged_launch_replays_to_its_own_mount_peak_and_jerk(logged_launch, monkeypatch):
    assert logged_launch.has_quantity("brake")
    good = _compare(logged_launch)
    for jq in ("jerk_x", "jerk_z"):
        assert _mount_error(good, jq) < 0.20, jq
        assert good.scores.iso[jq].grade in ("good", "excellent"), (jq, good.scores.iso[jq])
    for q in ("engine_speed", "clutch1_speed"):
        assert good.scores.iso[q].grade == "excellent"
    # the old replay released the brake when the pedal passed 5 %: without the logged brake
    # the breakaway comes late and the model's ~10 Hz ringing is far too strong
    import dataclasses

    import dctval.model.control as control

    original = control.replay_inputs_from_recording

    def without_brake(*args, **kwargs):
        return dataclasses.replace(original(*args, **kwargs), brake=None)

    monkeypatch.setattr(control, "replay_inputs_from_recording", without_brake)
    bad = _compare(logged_launch)
    assert _mount_error(bad, "jerk_x") > 2 * _mount_error(good, "jerk_x") + 0.2
