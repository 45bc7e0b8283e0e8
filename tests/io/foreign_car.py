"""A production car's CAN log as it comes from a community DBC: free-text units, an ESP
acceleration that reads negative while the car speeds up, wheel speeds in rpm of the wheel,
value-table text in unit fields, and a message sent one byte short. Built here with cantools and
python-can (no files copied)."""

from __future__ import annotations

from pathlib import Path

import can
import cantools
import numpy as np

START = 1718185200.123456  # [s] POSIX time of the first frame

FOREIGN_DBC = '''VERSION ""

NS_ :

BS_:

BU_: EMS ESP TCU ABS

BO_ 201 EMS_1: 8 EMS
 SG_ EngineSpeed : 0|16@1+ (0.25,0) [0|16383.75] "RPM" TCU
 SG_ EngineTorque : 16|12@1+ (0.5,-100) [-100|1947.5] "Nm" TCU
 SG_ AccelPedal : 32|8@1+ (0.4,0) [0|100] "%" TCU
 SG_ CoolantTemp : 40|8@1+ (1,-40) [-40|215] "C" TCU
 SG_ EngineRunning : 48|1@1+ (1,0) [0|1] "flag" TCU
 SG_ IdleSpeedTarget : 49|12@1+ (1,0) [0|4095] "rpm" TCU

BO_ 209 ESP_2: 8 ESP
 SG_ LongAccel : 0|16@1- (0.01,0) [-20|20] "m/s/s" TCU
 SG_ VehSpeed : 16|16@1+ (0.01,0) [0|655.35] "kph" TCU
 SG_ BrakePressure : 32|16@1+ (0.1,0) [0|6553.5] "kpa" TCU
 SG_ BrakeSwitch : 48|1@1+ (1,0) [0|1] "ON/OFF" TCU

BO_ 211 WHL_1: 8 ESP
 SG_ WhlSpdFL : 0|16@1+ (0.1,0) [0|6553.5] "rpm" TCU
 SG_ WhlSpdFR : 16|16@1+ (0.1,0) [0|6553.5] "rpm" TCU
 SG_ VehSpeedAbs : 32|16@1+ (0.01,0) [0|655.35] "km/h" TCU

BO_ 501 TCU_1: 8 TCU
 SG_ GearEngaged : 0|4@1+ (1,0) [0|15] "gear" EMS
 SG_ SelectorPos : 4|4@1+ (1,0) [0|15] "8 - parking,7 - rear,6 - N,5 - D" EMS
 SG_ ModeSwitch : 8|2@1+ (1,0) [0|3] "M/D" EMS
 SG_ ClutchSlipping : 10|1@1+ (1,0) [0|1] "x" EMS
 SG_ ShiftState : 11|3@1+ (1,0) [0|7] "-" EMS

BO_ 520 ABS_208: 8 ABS
 SG_ ASC_GearHoldRequest : 0|3@1+ (1,0) [0|7] "1-TCL,3-ASC,4-Requested,5-Hold and L/U" TCU
 SG_ ASC_Counter : 56|4@1+ (1,0) [0|15] "" TCU
'''

#: The car's channel map: the ESP's acceleration flipped to dctval's x forward.
FOREIGN_MAP = '''[channels]
engine_speed = "EMS_1.EngineSpeed"
engine_torque = "EMS_1.EngineTorque"
accelerator_pedal = "EMS_1.AccelPedal"
accel_x = { signal = "ESP_2.LongAccel", scale = -1.0 }   # this ESP reads negative forward
vehicle_speed = "ESP_2.VehSpeed"
brake = "ESP_2.BrakeSwitch"
gear = "TCU_1.GearEngaged"
'''

#: Longitudinal acceleration of the launch [m/s²] (the ESP writes -ACCEL).
ACCEL = 1.5


def foreign_messages(duration: float = 2.0) -> list[can.Message]:
    """A gentle launch at constant acceleration, at production rates (50 Hz ESP, 100 Hz EMS)."""
    db = cantools.database.load_string(FOREIGN_DBC, "dbc")
    out: list[can.Message] = []

    def add(name: str, period: float, values, length: int | None = None) -> None:
        m = db.get_message_by_name(name)
        for k in range(int(round(duration / period))):
            t = k * period
            data = m.encode(values(t), strict=False)[: length or 8]
            out.append(can.Message(timestamp=START + t + 1e-6 * (m.frame_id % 7),
                                   arbitration_id=m.frame_id, is_extended_id=False,
                                   data=data, channel=0))

    add("EMS_1", 0.01, lambda t: {"EngineSpeed": 900 + 500 * t, "EngineTorque": 80.0,
                                  "AccelPedal": 30.0, "CoolantTemp": 90, "EngineRunning": 1,
                                  "IdleSpeedTarget": 800})
    add("ESP_2", 0.02, lambda t: {"LongAccel": -ACCEL, "VehSpeed": ACCEL * t * 3.6,
                                  "BrakePressure": 0.0, "BrakeSwitch": 0})
    add("WHL_1", 0.02, lambda t: {"WhlSpdFL": ACCEL * t / 0.3 * 60 / (2 * np.pi),
                                  "WhlSpdFR": ACCEL * t / 0.3 * 60 / (2 * np.pi),
                                  "VehSpeedAbs": ACCEL * t * 3.6})
    add("TCU_1", 0.05, lambda t: {"GearEngaged": 1, "SelectorPos": 5, "ModeSwitch": 0,
                                  "ClutchSlipping": int(t < 1.0), "ShiftState": 0})
    add("ABS_208", 0.1, lambda t: {"ASC_GearHoldRequest": 3, "ASC_Counter": 0}, length=7)
    out.sort(key=lambda m: m.timestamp)
    return out


def write_foreign_car(folder: Path, suffix: str = ".blf") -> tuple[Path, Path, Path]:
    """(log, DBC, map) of the foreign car in ``folder``."""
    dbc = folder / "foreign_car.dbc"
    dbc.write_text(FOREIGN_DBC, encoding="utf-8")
    cmap = folder / "foreign_car.map.toml"
    cmap.write_text(FOREIGN_MAP, encoding="utf-8")
    log = folder / f"foreign_car{suffix}"
    with can.Logger(str(log)) as writer:
        for m in foreign_messages():
            writer.on_message_received(m)
    return log, dbc, cmap
