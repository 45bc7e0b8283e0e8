"""Declaration of the launch strategy, the replay inputs and the brakes (:mod:`.declare`),
with the launch strategy's parameter table ``[driver]`` (:class:`DriverParams`, its ranges).

Kept apart from :mod:`dctval.model.control` because that module's kernels index the generated
layout (``P_T0`` …): the layout imports this declaration, the kernels import the layout, and
neither imports the other's importer (no import cycle).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from dctval.model.declare import (
    Array,
    Energy,
    Output,
    Param,
    ParamTable,
    Range,
    State,
    StickSlip,
    Subsystem,
)


def _derive(ctx) -> dict:
    """Replay flags and arrays (the pedal onset of a replay replaces the launch delay)."""
    replay, cl = ctx.replay, ctx.params.clutch
    out = {"P_STATIC": 1.0 if ctx.static else 0.0}
    if replay is not None:
        out["P_REPLAY"] = 1.0
        out["P_RP_PEDAL"] = float(replay.accelerator_pedal is not None)
        out["P_RP_TE"] = float(replay.engine_torque is not None)
        out["P_RP_TC1"] = float(replay.clutch_torque(cl) is not None)
        out["P_T0"] = replay.pedal_onset()
        out["AR_REPLAY"] = replay.as_array(cl)
    else:
        out.update({"P_REPLAY": 0.0, "P_RP_PEDAL": 0.0, "P_RP_TE": 0.0, "P_RP_TC1": 0.0,
                    "P_T0": ctx.params.driver.launch_delay})
        replay_arr = np.zeros((4, 2))
        replay_arr[0] = (0.0, 1.0)
        out["AR_REPLAY"] = replay_arr
    return out


def _signals(v) -> list:
    brake_max = v.p("P_TBRAKE")
    bcap = v.aux("A_BCAP")
    return [
        # what the TCU reports: the commanded torque capacity (= the transmitted torque while
        # slipping, above it when locked)
        ("clutch1_torque", v.aux("A_TC1CMD"), "N·m"),
        ("accelerator_pedal", v.aux("A_PEDAL"), "1"),
        ("brake", bcap / brake_max if brake_max > 0 else bcap * 0, "1"),
        ("engine_speed_target", v.aux("A_WTARGET"), "rad/s"),
        ("brake_torque_f", v.aux("A_TB") + v.aux("A_TB", 1), "N·m"),
        ("brake_torque_r", v.aux("A_TB", 2) + v.aux("A_TB", 3), "N·m"),
    ]


_DRIVER = (
    ("P_PEDAL", "1", "pedal"), ("P_PRISE", "s", "pedal_rise"),
    ("P_PAFTER", "1", "pedal_after_lockup"), ("P_PSETTLE", "s", "pedal_settle"),
    ("P_WLAUNCH", "rad/s", "launch_speed"), ("P_TAUW", "s", "speed_time_constant"),
    ("P_TKISS", "N·m", "clutch_kiss_torque"), ("P_TRATE", "N·m/s", "clutch_ramp_rate"),
    ("P_TLAUNCH", "N·m", "clutch_launch_torque"), ("P_TCLAMP", "s", "clutch_clamp_time"),
    ("P_TBLEND", "s", "torque_blend_time"), ("P_TBRAKE", "N·m", "brake_torque"),
    ("P_TBREL", "s", "brake_release"), ("P_ASR_SLIP", "1", "traction_slip"),
    ("P_ASR_GAIN", "N·m·s/m", "traction_gain"),
)

_TIME = Range(1e-3, 10.0, "s", "a driver's or a TCU's time scale; 0 divides by zero")


@dataclass(frozen=True)
class DriverParams:
    """Default launch strategy (see :mod:`dctval.model.control`).

    Attributes
    ----------
    launch_delay
        Pedal onset after the start of the simulation [s].
    pedal
        Launch pedal position [1].
    pedal_rise
        Time of the pedal ramp 0 → ``pedal`` [s].
    pedal_after_lockup
        Pedal the driver settles to after clutch lock-up [1].
    pedal_settle
        Time of that change [s].
    launch_speed
        Engine speed the speed controller holds while the clutch slips [rad/s].
    speed_time_constant
        Time constant of the engine-speed target idle → launch speed [s].
    clutch_kiss_torque
        Clutch-1 torque at pedal onset [N·m].
    clutch_ramp_rate
        Clutch-1 torque ramp [N·m/s].
    clutch_launch_torque
        Clutch-1 torque at the end of the ramp, held until lock-up [N·m].
    clutch_clamp_time
        Time to full clamp after lock-up [s].
    torque_blend_time
        Engine torque blend from speed control to pedal demand after lock-up [s].
    brake_torque
        Holding brake torque per wheel before launch [N·m].
    brake_release
        Brake release ramp from pedal onset [s].
    traction_slip
        Traction control (ASR): driven-wheel slip over the non-driven wheels' speed above
        which it cuts the engine torque [1] (plus :data:`~dctval.model.control.ASR_MARGIN`).
    traction_gain
        Engine torque cut per m/s of driven-wheel speed above that threshold [N·m·s/m];
        0 switches traction control off.
    """

    launch_delay: float
    pedal: float
    pedal_rise: float
    pedal_after_lockup: float
    pedal_settle: float
    launch_speed: float
    speed_time_constant: float
    clutch_kiss_torque: float
    clutch_ramp_rate: float
    clutch_launch_torque: float
    clutch_clamp_time: float
    torque_blend_time: float
    brake_torque: float
    brake_release: float
    traction_slip: float
    traction_gain: float

    _signed: ClassVar[tuple[str, ...]] = ()


#: The physical range of every key of ``[driver]`` (:mod:`dctval.model.param_ranges`).
RANGES: dict[str, Range | tuple[Range, ...]] = {
    "driver.launch_delay": Range(0.0, 60.0, "s", "pedal onset within the run"),
    "driver.pedal": Range(0.0, 1.0, "1", "a pedal position"),
    "driver.pedal_rise": _TIME,
    "driver.pedal_after_lockup": Range(0.0, 1.0, "1", "a pedal position"),
    "driver.pedal_settle": Range(1e-3, 30.0, "s", "0 divides by zero"),
    "driver.launch_speed": Range(30.0, 1000.0, "rad/s", "300–9500 rpm"),
    "driver.speed_time_constant": _TIME,
    "driver.clutch_kiss_torque": Range(0.0, 5000.0, "N·m", "a clutch torque"),
    "driver.clutch_ramp_rate": Range(1.0, 1e5, "N·m/s", "0 never closes the clutch"),
    "driver.clutch_launch_torque": Range(0.0, 5000.0, "N·m", "a clutch torque"),
    "driver.clutch_clamp_time": _TIME,
    "driver.torque_blend_time": _TIME,
    "driver.brake_torque": Range(0.0, 20000.0, "N·m", "per wheel"),
    "driver.brake_release": _TIME,
    "driver.traction_slip": Range(0.0, 1.0, "1", "a slip ratio"),
    "driver.traction_gain": Range(0.0, 1e4, "N·m·s/m", "0 switches traction control off"),
}


#: The launch strategy's declaration: driver, engine speed controller, replay, brakes.
SUBSYSTEM = Subsystem(
    "control", "launch strategy (driver, TCU launch, idle controller), replay, traction "
               "control and the four wheel brakes",
    states=(State("PI_STATE", "rad", "engine speed controller integral"),),
    params=(
        Param("P_T0", "s", None, "pedal onset (launch delay, or the replay's onset)"),
        *(Param(name, unit, f"driver.{field}") for name, unit, field in _DRIVER),
        Param("P_REPLAY", "1", None, "1: replayed inputs"),
        Param("P_RP_PEDAL", "1", None, "1: the pedal is replayed"),
        Param("P_RP_TE", "1", None, "1: the engine torque is replayed"),
        Param("P_RP_TC1", "1", None, "1: the clutch-1 torque is replayed"),
        Param("P_STATIC", "1", None, "1: engine torque and free forces off (static solve)"),
    ),
    outputs=(
        Output("A_PEDAL", "1", "accelerator pedal"),
        Output("A_WTARGET", "rad/s", "engine speed target"),
        Output("A_TC1CMD", "N·m", "clutch-1 torque command"),
        Output("A_BCAP", "N·m", "brake capacity (each wheel)"),
        Output("A_TB", "N·m", "brake torque per wheel", size=4),
        Output("A_TOTHER", "N·m", "torque on the wheel other than the brake", size=4),
    ),
    energy=(Energy("E_BRAKE", "brake", "dissipated", "brake slip work"),),
    arrays=(Array("AR_REPLAY", "replayed inputs over time (control.ReplayInputs.as_array)"),),
    elements=tuple(
        StickSlip(f"B{i}", f"W{i}", None, f"A_TOTHER[{i}]", "A_BCAP", "E_BRAKE", "P_I_W",
                  None, in_step=False) for i in range(4)),
    derive=_derive, signals=_signals,
    tables=(ParamTable("driver", DriverParams, RANGES),))
