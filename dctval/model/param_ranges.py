"""The physical range of every vehicle parameter (issue 11 item 6).

:data:`RANGES` maps each key of a parameter TOML (``table.key``; the gear meshes as
``gears.*.key``) to the closed interval a real passenger car or light commercial vehicle can
have, its unit and why the limits are where they are. A value outside is an
:class:`~dctval.core.errors.InputError` naming the file and the key, raised when the file is
read (:mod:`dctval.model.params_toml`), before anything is simulated: a zero mass, inertia,
friction coefficient or step divides by zero; a zero stiffness leaves a body unsupported; a
step of 1e-12 s or 1e8 tyre elements runs for hours; a mass of 1e30 kg turns the energies
into NaN. The limits are generous (they reject what is impossible or absurd, not what is
unusual); a study that needs more can build :class:`~dctval.model.params.VehicleParams` in
code, which is not checked here.

Lists are checked element by element (``mounts.inertia[3]``); a :class:`Range` tuple gives
each element its own range. Tables this module does not know (a table added to the model
later) keep the reader's generic checks (type, finite, sign) until their ranges are added
here; ``tests/model/test_param_ranges.py`` fails until every parameter has one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, is_dataclass
from typing import Any

from dctval.core.errors import InputError

__all__ = ["RANGES", "Range", "check_table", "range_of", "unranged_keys"]


@dataclass(frozen=True)
class Range:
    """A closed interval ``lo ≤ value ≤ hi`` in the parameter's SI unit.

    Attributes
    ----------
    lo, hi
        The limits [unit].
    unit
        The SI unit, as in the parameter's docstring.
    why
        Where the limits come from, in a few words.
    """

    lo: float
    hi: float
    unit: str
    why: str

    def __contains__(self, value: float) -> bool:
        return self.lo <= value <= self.hi

    def text(self) -> str:
        """``"0.02 … 1 [1]"``."""
        return f"{self.lo:g} … {self.hi:g} [{self.unit}]"


_ANGLE = Range(-100.0, 100.0, "rad", "an angle; beyond ±100 rad it is a typo")
_INERTIA_SHAFT = Range(1e-4, 1.0, "kg·m²", "shafts and gears of a car transmission "
                       "(Simscape 0.0009–0.008); 0 divides by zero")
_TIME = Range(1e-3, 10.0, "s", "a driver's or a TCU's time scale; 0 divides by zero")

#: Every parameter's physical range. Keys of the gear meshes use ``*`` for the mesh name.
RANGES: dict[str, Range | tuple[Range, ...]] = {
    # engine
    "engine.inertia": Range(0.01, 2.0, "kg·m²", "crank trains 0.02–0.3 kg·m²; 0 divides by "
                            "zero"),
    "engine.idle_speed": Range(30.0, 200.0, "rad/s", "idle 300–1900 rpm"),
    "engine.map_speed": Range(0.0, 1500.0, "rad/s", "0 to 14 000 rpm"),
    "engine.full_load_torque": Range(0.0, 5000.0, "N·m", "car and van engines up to a few "
                                     "kN·m"),
    "engine.drag_torque": Range(-1000.0, 0.0, "N·m", "motored friction opposes rotation"),
    "engine.pedal_exponent": Range(0.1, 10.0, "1", "a part-load map shape"),
    "engine.harmonic_orders": Range(0.5, 24.0, "1", "half order to order 24 (12 cylinders)"),
    "engine.harmonic_amplitudes": Range(0.0, 10.0, "1", "gas torque harmonics relative to the "
                                        "mean (paper eq. 20: 1.3)"),
    "engine.harmonic_phases": _ANGLE,
    "engine.cylinders": Range(1, 16, "1", "1 to 16 cylinders"),
    "engine.reciprocating_mass": Range(0.0, 10.0, "kg", "piston, pin and rod small end per "
                                       "cylinder"),
    "engine.crank_radius": Range(0.005, 0.2, "m", "half the stroke of a car or van engine"),
    "engine.rod_ratio": Range(0.1, 0.5, "1", "λ = r/l of real crank trains 0.25–0.35"),
    "engine.installation_angle": Range(-math.pi / 2, math.pi / 2, "rad", "cylinder tilt "
                                       "within ±90°"),
    "engine.force_point": Range(-3.0, 3.0, "m", "within the powertrain"),
    "engine.speed_kp": Range(0.0, 100.0, "N·m·s/rad", "speed controller gain"),
    "engine.speed_ki": Range(0.0, 1000.0, "N·m/rad", "speed controller gain"),
    # dual-mass flywheel
    "dmf.primary_inertia": Range(0.01, 2.0, "kg·m²", "flywheel primary 0.05–0.3 kg·m²; 0 "
                                 "divides by zero"),
    "dmf.secondary_inertia": Range(0.005, 2.0, "kg·m²", "flywheel secondary with the clutch "
                                   "housing; 0 divides by zero"),
    "dmf.stiffness": Range(1.0, 1e6, "N·m/rad", "arc springs to the end stop; 0 leaves the "
                           "engine unconnected"),
    "dmf.stage_angles": Range(1e-3, math.pi, "rad", "within half a turn"),
    "dmf.damping": Range(0.0, 1000.0, "N·m·s/rad", "viscous equivalent of the arc springs' "
                         "friction"),
    # clutch
    "clutch.mu_kinetic": Range(0.02, 1.0, "1", "wet 0.05–0.14, dry 0.2–0.4 (FIELD_NOTES); 0 "
                               "has no capacity and divides by zero"),
    "clutch.mu_static": Range(0.02, 1.0, "1", "as mu_kinetic"),
    "clutch.outer_radius": Range(0.03, 0.3, "m", "car and van clutches 60–600 mm"),
    "clutch.inner_radius": Range(0.01, 0.3, "m", "below the outer radius"),
    "clutch.surfaces": Range(1, 30, "1", "dry single plate 2, wet multi-plate up to ~20"),
    "clutch.max_normal_force": Range(100.0, 1e5, "N", "clamp forces of car clutches"),
    "clutch.actuator_area": Range(1e-5, 0.1, "m²", "an actuator piston; 0 divides by zero"),
    "clutch.kiss_pressure": Range(0.0, 2e6, "Pa", "0–20 bar"),
    "clutch.disc_inertia": Range(1e-4, 0.5, "kg·m²", "clutch discs; 0 divides by zero"),
    # gears (every mesh)
    "gears.*.teeth_pinion": Range(5, 200, "1", "real pinions"),
    "gears.*.teeth_wheel": Range(5, 300, "1", "real gear wheels"),
    "gears.*.pinion_radius": Range(0.005, 0.3, "m", "base radii of car gears"),
    "gears.*.single_tooth_stiffness": Range(1e6, 1e10, "N/m", "mesh stiffness ~1e8 N/m "
                                            "(FIELD_NOTES); 0 disconnects the gear"),
    "gears.*.contact_ratio": Range(1.0, 2.0, "1", "spur and helical gears"),
    "gears.*.damping_ratio": Range(0.0, 1.0, "1", "mesh damping 0.03–0.17 (paper)"),
    "gears.*.harmonics": Range(1, 64, "1", "Fourier terms of eq. 3"),
    "gears.*.phase": _ANGLE,
    "gears.input_inertia": _INERTIA_SHAFT,
    "gears.output_inertia": _INERTIA_SHAFT,
    "gears.differential_inertia": Range(1e-3, 5.0, "kg·m²", "ring gear and case; 0 divides "
                                        "by zero"),
    # driveline
    "driveline.input_shaft_stiffness": Range(100.0, 1e7, "N·m/rad", "transmission shafts "
                                             "~1e4 N·m/rad; 0 disconnects them"),
    "driveline.input_shaft_damping": Range(0.0, 1e4, "N·m·s/rad", "structural damping"),
    "driveline.halfshaft_stiffness": Range(100.0, 1e6, "N·m/rad", "half-shafts 5–10 kN·m/rad "
                                           "(FIELD_NOTES); 0 disconnects the wheels"),
    "driveline.halfshaft_damping": Range(0.0, 1e4, "N·m·s/rad", "structural damping"),
    "driveline.wheel_inertia": Range(0.05, 50.0, "kg·m²", "car to light-truck wheels; 0 "
                                     "divides by zero"),
    # powertrain mounts
    "mounts.mass": Range(10.0, 2000.0, "kg", "powertrains 100–300 kg; 0 divides by zero"),
    "mounts.inertia": (
        *(Range(0.05, 500.0, "kg·m²", "principal moments of a powertrain (a few kg·m²); 0 "
                "divides by zero"),) * 3,
        *(Range(-500.0, 500.0, "kg·m²", "products of inertia"),) * 3),
    "mounts.cg": Range(-5.0, 5.0, "m", "within the car"),
    "mounts.positions": Range(-3.0, 3.0, "m", "within the powertrain's reach"),
    "mounts.stiffness": Range(100.0, 1e8, "N/m", "rubber mounts 16–400 kN/m per axis; 0 "
                              "leaves the powertrain unsupported"),
    "mounts.damping": Range(0.0, 1e6, "N·s/m", "mount damping"),
    # body
    "body.mass": Range(100.0, 20000.0, "kg", "sprung masses of cars and vans; 0 divides by "
                       "zero, 1e30 turns the energies into NaN"),
    "body.pitch_inertia": Range(10.0, 50000.0, "kg·m²", "pitch inertias of cars and vans; 0 "
                                "divides by zero"),
    "body.wheelbase": Range(1.0, 6.0, "m", "city cars to long vans"),
    "body.cg_to_front": Range(0.05, 6.0, "m", "within the wheelbase"),
    "body.cg_height": Range(0.1, 2.5, "m", "above the road"),
    "body.sensor": Range(-5.0, 5.0, "m", "within the car"),
    "body.drag_coefficient": Range(0.0, 2.0, "1", "cars 0.2–0.4"),
    "body.frontal_area": Range(0.5, 15.0, "m²", "cars to vans"),
    "body.air_density": Range(0.5, 1.5, "kg/m³", "sea level to 5000 m, -40 to +50 °C"),
    "body.rolling_resistance": Range(0.0, 0.1, "1", "tyres on roads 0.006–0.05"),
    # suspension
    "suspension.unsprung_mass": Range(2.0, 500.0, "kg", "per corner; 0 divides by zero"),
    "suspension.spring": Range(1e3, 1e6, "N/m", "corner springs 15–60 kN/m; 0 leaves the "
                               "body unsupported"),
    "suspension.damper": Range(0.0, 1e5, "N·s/m", "corner dampers"),
    "suspension.longitudinal_stiffness": Range(1e3, 1e8, "N/m", "suspension bushings; 0 "
                                               "leaves the wheel free fore and aft"),
    "suspension.longitudinal_damping": Range(0.0, 1e6, "N·s/m", "bushing damping"),
    # tyre
    "tyre.radius": Range(0.15, 1.0, "m", "car to light-truck tyres"),
    "tyre.elements": Range(4, 360, "1", "radial springs around the tyre (1° at most); each "
                           "costs time in every step"),
    "tyre.vertical_stiffness": Range(1e4, 5e6, "N/m", "car tyres ~200 kN/m (FIELD_NOTES)"),
    "tyre.vertical_damping": Range(0.0, 1e5, "N·s/m", "tyres damp little"),
    "tyre.nominal_load": Range(100.0, 1e5, "N", "wheel loads of cars and vans"),
    "tyre.relaxation_length": Range(0.01, 3.0, "m", "passenger tyres 0.3–0.5 m (Pacejka); 0 "
                                    "divides by zero"),
    "tyre.low_speed_damping": Range(0.0, 1e6, "N·s/m", "standstill damping"),
    # driver / launch strategy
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
    # nonlinearities (issue 13)
    "dmf.hysteresis_torque": Range(0.0, 200.0, "N·m", "arc-spring friction, a few to ~30 N·m "
                                   "(0: none)"),
    "dmf.hysteresis_speed": Range(1e-3, 100.0, "rad/s", "tanh width of the friction "
                                  "reversal; 0 divides by zero"),
    "clutch.friction_slip_gradient": Range(-0.5, 0.5, "1", "μ changes by a few % per "
                                           "reference slip; beyond ±50 % no lining"),
    "clutch.friction_reference_slip": Range(0.1, 1000.0, "rad/s", "the slip where "
                                            "mu_kinetic holds; 0 divides by zero"),
    "driveline.backlash": Range(0.0, 0.2, "rad", "a few mrad per side; 0.2 rad is a broken "
                                "spline"),
    "mounts.end_stop_gap": Range(1e-4, 0.1, "m", "snubber clearance, mm to a few cm"),
    "mounts.end_stop_stiffness": Range(0.0, 1e14, "N/m³", "cubic snubber coefficient "
                                       "(0: no end stop)"),
    # shift strategy (issue 13)
    "shift.max_gear": Range(1, 3, "1", "the model has gears 1 to 3"),
    "shift.schedule_pedal": Range(0.0, 1.0, "1", "pedal positions"),
    "shift.upshift_speed": Range(0.0, 80.0, "m/s", "vehicle speeds up to 288 km/h"),
    "shift.downshift_speed": Range(0.0, 80.0, "m/s", "vehicle speeds up to 288 km/h"),
    "shift.torque_phase_time": Range(0.01, 5.0, "s", "DCT torque phases take 0.1–0.3 s; 0 "
                                     "divides by zero"),
    "shift.inertia_phase_time": Range(0.01, 5.0, "s", "0.2–0.6 s; 0 divides by zero"),
    "shift.clamp_time": Range(0.01, 5.0, "s", "ramp to full clamp; 0 divides by zero"),
    "shift.torque_reserve": Range(1.0, 5.0, "1", "< 1 lets the off-going clutch slip (flare)"),
    "shift.torque_cut": Range(0.0, 1.0, "1", "a fraction of the demand"),
    "shift.speed_gain": Range(0.0, 100.0, "N·m·s/rad", "engine-speed control of the inertia "
                              "phase; far above it the loop rings at the step"),
    "shift.min_interval": Range(0.0, 60.0, "s", "least time between shifts"),
    "shift.synchro_torque": Range(0.1, 1000.0, "N·m", "synchroniser cone torque; 0 never "
                                  "pre-selects"),
    "shift.synchro_tolerance": Range(1e-3, 100.0, "rad/s", "dog engagement slip; 0 never "
                                     "engages"),
    # numerics
    "numerics.step": Range(1e-7, 1e-3, "s", "the paper's 1e-6 s is 20–50× finer than "
                           "accuracy needs (FIELD_NOTES); below 1e-7 s a launch takes hours, "
                           "0 divides by zero; above 1e-3 s RK4 is unstable on the gear "
                           "meshes (~2e4 1/s)"),
}


def range_of(key: str) -> Range | tuple[Range, ...] | None:
    """The range of ``table.key`` (``gears.first.phase`` finds ``gears.*.phase``), or
    ``None`` when the key has none."""
    if key in RANGES:
        return RANGES[key]
    parts = key.split(".")
    if len(parts) == 3:
        return RANGES.get(f"{parts[0]}.*.{parts[2]}")
    return None


def _check_value(key: str, value: Any, rng: Range | tuple[Range, ...],
                 path: str | None) -> None:
    if isinstance(value, tuple):
        for i, v in enumerate(value):
            element = rng[i] if isinstance(rng, tuple) and i < len(rng) else rng
            if isinstance(element, tuple):       # more values than per-element ranges
                element = element[-1]
            _check_value(f"{key}[{i}]", v, element, path)
        return
    if isinstance(rng, tuple):
        rng = rng[0]
    if not (isinstance(value, (int, float)) and value in rng):
        raise InputError(path, f"{value!r} is outside the physical range {rng.text()} "
                         f"({rng.why})", f"key {key}")


def check_table(obj: Any, prefix: str, path: str | None) -> None:
    """Raise an :class:`InputError` for the first field of the parameter dataclass ``obj``
    (read under ``prefix``, e.g. ``"body."``) outside its range.

    Generic over the dataclass's fields; nested parameter tables (the gear meshes) are
    checked where they are built. Fields without a range are left to the reader's checks.
    """
    for f in fields(obj):
        value = getattr(obj, f.name)
        if f.name in ("source", "sha256") or is_dataclass(value):
            continue
        rng = range_of(f"{prefix}{f.name}")
        if rng is not None:
            _check_value(f"{prefix}{f.name}", value, rng, path)


def unranged_keys(params: Any, prefix: str = "") -> list[str]:
    """Keys of ``params`` (a ``VehicleParams`` or one of its tables) without a range."""
    out = []
    for f in fields(params):
        if f.name in ("source", "sha256"):
            continue
        value = getattr(params, f.name)
        if is_dataclass(value):
            out.extend(unranged_keys(value, f"{prefix}{f.name}."))
        elif range_of(f"{prefix}{f.name}") is None:
            out.append(f"{prefix}{f.name}")
    return out
