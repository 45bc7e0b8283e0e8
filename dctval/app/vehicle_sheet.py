"""A vehicle params file from data-sheet values (``dctval vehicle datasheet.toml -o car.toml``).

A data sheet gives a handful of numbers in its own units (kg, mm, rpm, L, N·m/°); the model
needs ~150 SI values. What the sheet gives is converted (units only at this edge); everything
else is the bundled preset's value scaled by one of the rules below, and the written file says
for every key which it was. The sheet (TOML)::

    [vehicle]
    mass_kg = 1520               # test mass: kerb + driver + logger
    wheelbase_mm = 2680
    cg_height_mm = 560
    tyre = "225/45 R17"
    front_axle_load = 0.61       # optional: fraction of the static load on the front axle
    powertrain_mass_kg = 210     # optional
    drag_coefficient = 0.29      # optional
    frontal_area_m2 = 2.2        # optional

    [engine]
    cylinders = 4
    displacement_l = 2.0
    idle_speed_rpm = 780
    full_load_speed_rpm = [1000, 1750, 3000, 4500, 5000]
    full_load_torque_nm = [200, 340, 340, 250, 180]
    stroke_mm = 95.5             # optional

    [transmission]
    gear_ratios = [3.5, 2.087, 1.343, 0.933, 0.974, 0.778, 0.653]
    final_drives = [4.8, 3.429]  # final drive of output shaft 1 (and 2)
    clutch_capacity_nm = 450     # optional

    [dmf]                        # optional
    stage_stiffness_nm_per_deg = [3.5, 12.0]   # arc-spring stages 1 and 2 (end stop scaled)

Scaling rules (ratios to the preset's 1.5 L, 250 N·m, 193 kg powertrain, 1537 kg car):

* **powertrain mass** (if not given) ∝ displacement^(2/3) (a scaled engine's mass grows with
  its surface, wall thickness kept); its **linear size** s ∝ displacement^(1/3);
* **mounts**: stiffness and damping ∝ powertrain mass, mount positions ∝ s, inertia tensor
  ∝ mass·s²: every rigid-body mode of the powertrain on its mounts keeps its frequency
  (k/m and k·s²/(m·s²) unchanged) and damping ratio (c/√(km) unchanged); checked with
  :func:`dctval.model.modal.modal_analysis` and written into the file's header;
* **engine**: crank-train inertia, drag torque ∝ displacement; reciprocating mass ∝ displacement
  per cylinder, crank radius ∝ its cube root (unless the stroke is given); firing-order
  harmonics at cylinders/2 × (1, 2, 3); speed-controller gains ∝ engine-side inertia (same
  bandwidth);
* **DMF**: inertias, stiffnesses (unless given) and damping ∝ peak torque (the arc springs
  are sized so the twist at full load stays; ζ kept); **clutch** clamp force ∝ peak torque
  (the capacity / engine torque ratio kept), or from the given capacity;
* **gears**: tooth counts whose ratio is nearest the sheet's (pinion teeth of the preset ±6);
* **body**: mass = car − powertrain − wheels; pitch inertia ∝ body mass · wheelbase²; CG from
  the axle load (the powertrain keeps its place relative to the front axle), else ∝ wheelbase;
  **suspension** springs and dampers ∝ sprung mass (ride frequency and ζ kept);
* **tyre**: unloaded radius from the size (rim/2 + width × aspect); nominal load from the front
  axle load; vertical stiffness ∝ nominal load (same static deflection); wheel inertia
  ∝ radius² · width;
* **driver**: launch clutch torques and brake torque ∝ mass · radius / overall 1st-gear ratio
  (same launch acceleration).
"""

from __future__ import annotations

import dataclasses
import math
import re
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from dctval.core.errors import InputError
from dctval.core.tomlfile import read_toml
from dctval.model.param_paths import scaled

#: The preset's engine displacement [m³] (1.5 L EA211 class) and test mass basis.
PRESET_DISPLACEMENT = 1.5e-3
RPM = 2.0 * math.pi / 60.0
DEG = math.pi / 180.0
G = 9.81
#: Mesh fields of the gear train in gear order (whatever of these the model has).
ORDINALS = ("first", "second", "third", "fourth", "fifth", "sixth", "seventh")

_TYRE = re.compile(r"^\s*(\d{3})\s*/\s*(\d{2,3})\s*Z?R[F]?\s*(\d{2}(?:\.\d)?)\b", re.IGNORECASE)
_KEYS = {
    "vehicle": {"name", "mass_kg", "wheelbase_mm", "cg_height_mm", "tyre", "front_axle_load",
                "powertrain_mass_kg", "drag_coefficient", "frontal_area_m2"},
    "engine": {"cylinders", "displacement_l", "idle_speed_rpm", "full_load_speed_rpm",
               "full_load_torque_nm", "stroke_mm"},
    "transmission": {"gear_ratios", "final_drives", "clutch_capacity_nm"},
    "dmf": {"stage_stiffness_nm_per_deg", "end_stop_nm_per_deg"},
}
_REQUIRED = {"vehicle": ("mass_kg", "wheelbase_mm", "tyre"),
             "engine": ("displacement_l", "full_load_speed_rpm", "full_load_torque_nm"),
             "transmission": ("gear_ratios", "final_drives")}


def tyre_radius(size: str) -> tuple[float, float]:
    """Unloaded radius [m] and section width [m] of an ISO metric tyre size (``225/45 R17``).

    R = rim diameter/2 + width × aspect ratio (225/45 R17: 0.2159 + 0.10125 = 0.31715 m).

    Raises
    ------
    InputError
        Not of the form ``WWW/AA R DD``.
    """
    m = _TYRE.match(str(size))
    if not m:
        raise InputError(None, f"tyre size {size!r} not understood; expected e.g. 225/45 R17")
    width = int(m.group(1)) * 1e-3
    aspect = int(m.group(2)) / 100.0
    rim = float(m.group(3)) * 0.0254
    return rim / 2.0 + width * aspect, width


def tooth_counts(ratio: float, pinion: int) -> tuple[int, int]:
    """``(pinion, wheel)`` teeth within ``pinion ± 6`` whose ratio is nearest ``ratio``."""
    best = None
    for z1 in range(max(pinion - 6, 9), pinion + 7):
        z2 = max(int(round(ratio * z1)), 1)
        err = abs(z2 / z1 - ratio)
        if best is None or err < best[0] - 1e-12:
            best = (err, z1, z2)
    assert best is not None
    return best[1], best[2]


def resample_curve(x: list[float], y: list[float], n: int) -> tuple[list[float], list[float]]:
    """The piecewise-linear curve ``(x, y)`` on exactly ``n`` points: the widest interval is
    halved while there are too few (the curve is unchanged), the interior point whose removal
    changes the curve least is dropped while there are too many."""
    x, y = list(x), list(y)
    while len(x) < n:
        i = int(np.argmax(np.diff(x)))
        x.insert(i + 1, 0.5 * (x[i] + x[i + 1]))
        y.insert(i + 1, 0.5 * (y[i] + y[i + 1]))
    while len(x) > n:
        errors = [abs(y[i] - (y[i - 1] + (y[i + 1] - y[i - 1]) * (x[i] - x[i - 1])
                              / (x[i + 1] - x[i - 1]))) for i in range(1, len(x) - 1)]
        i = 1 + int(np.argmin(errors))
        del x[i], y[i]
    return x, y


class _Sheet:
    """The sheet's values with checks that name the key."""

    def __init__(self, data: dict[str, Any], path: Path):
        self.data, self.path = data, path
        for table, value in data.items():
            if table not in _KEYS:
                raise InputError(path, f"unknown table [{table}]; known: {', '.join(_KEYS)}",
                                 f"key {table}")
            if not isinstance(value, dict):
                raise InputError(path, "expected a table", f"key {table}")
            for key in value:
                if key not in _KEYS[table]:
                    raise InputError(path, "unknown key; known: "
                                     + ", ".join(sorted(_KEYS[table])), f"key {table}.{key}")
        for table, keys in _REQUIRED.items():
            for key in keys:
                if key not in data.get(table, {}):
                    raise InputError(path, "missing key (required)", f"key {table}.{key}")

    def has(self, table: str, key: str) -> bool:
        return key in self.data.get(table, {})

    def number(self, table: str, key: str, default: float | None = None) -> float:
        value = self.data.get(table, {}).get(key, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                math.isfinite(value) and value > 0):
            raise InputError(self.path, f"expected a positive number, got {value!r}",
                             f"key {table}.{key}")
        return float(value)

    def numbers(self, table: str, key: str) -> list[float]:
        value = self.data.get(table, {}).get(key)
        if not isinstance(value, list) or not value or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and v >= 0
                for v in value):
            raise InputError(self.path, f"expected a list of non-negative numbers, got "
                             f"{value!r}", f"key {table}.{key}")
        return [float(v) for v in value]


def _replace(obj: Any, **changes: Any) -> Any:
    return dataclasses.replace(obj, **changes)


def vehicle_from_sheet(path: str | PathLike[str]) -> tuple[Any, dict[str, str], list[str]]:
    """Build the vehicle parameters of a data sheet.

    Returns
    -------
    params, comments, notes
        :class:`~dctval.model.params.VehicleParams`; ``"table.key"`` → where the value came
        from (data sheet / scaled ×f by a rule / preset); notes for the file's header.

    Raises
    ------
    InputError
        Missing file, unknown or missing key, bad value (the message names the key).
    """
    from dctval.model.params_toml import load_params

    path = Path(path)
    sheet = _Sheet(read_toml(path, "data sheet"), path)
    p = load_params()
    c: dict[str, str] = {}
    notes: list[str] = []

    def note(keys: str, text: str, table: str) -> None:
        for key in keys.split():
            c[f"{table}.{key}"] = text

    # -- engine -------------------------------------------------------------------------------
    e = p.engine
    disp = sheet.number("engine", "displacement_l") * 1e-3
    r_d = disp / PRESET_DISPLACEMENT
    speeds = [v * RPM for v in sheet.numbers("engine", "full_load_speed_rpm")]
    torque = sheet.numbers("engine", "full_load_torque_nm")
    if len(speeds) != len(torque) or len(speeds) < 2:
        raise InputError(path, "full_load_speed_rpm and full_load_torque_nm need the same "
                         "length ≥ 2", "key engine.full_load_torque_nm")
    if any(b <= a for a, b in zip(speeds, speeds[1:])):
        raise InputError(path, "full_load_speed_rpm must increase", "key "
                         "engine.full_load_speed_rpm")
    if speeds[0] > 0.0:
        speeds, torque = [0.0] + speeds, [0.0] + torque
        notes.append("full-load curve: 0 N·m at 0 rpm added (the model's map starts at 0)")
    if torque[-1] > 0.0:
        speeds, torque = speeds + [speeds[-1] + 500.0 * RPM], torque + [0.0]
        notes.append(f"full-load curve: 0 N·m at {speeds[-1] / RPM:.0f} rpm added (rev "
                     "limit 500 rpm above the sheet's last point)")
    n_map = len(e.map_speed)
    if len(speeds) != n_map:
        speeds, torque = resample_curve(speeds, torque, n_map)
        notes.append(f"full-load curve resampled to the model's {n_map} map points (a "
                     "--params file keeps the preset's table lengths)")
    peak = max(torque)
    r_t = peak / max(e.full_load_torque)
    cyl = int(sheet.number("engine", "cylinders", e.cylinders))
    r_cyl = (disp / cyl) / (PRESET_DISPLACEMENT / e.cylinders)
    drag = [float(v) * r_d for v in np.interp(speeds, e.map_speed, e.drag_torque)]
    crank_radius = (sheet.number("engine", "stroke_mm") * 0.5e-3 if sheet.has("engine",
                    "stroke_mm") else e.crank_radius * r_cyl ** (1 / 3))
    firing = cyl / 2.0
    m_pt = (sheet.number("vehicle", "powertrain_mass_kg") if sheet.has("vehicle",
            "powertrain_mass_kg") else p.mounts.mass * r_d ** (2 / 3))
    r_m = m_pt / p.mounts.mass
    size = r_d ** (1 / 3)
    engine = _replace(
        e, idle_speed=sheet.number("engine", "idle_speed_rpm", e.idle_speed / RPM) * RPM,
        map_speed=tuple(speeds), full_load_torque=tuple(torque), drag_torque=tuple(drag),
        inertia=e.inertia * r_d, cylinders=cyl,
        harmonic_orders=tuple(firing * k for k in (1.0, 2.0, 3.0))[:len(e.harmonic_orders)],
        reciprocating_mass=e.reciprocating_mass * r_cyl, crank_radius=crank_radius,
        force_point=scaled(e.force_point, size))
    note("map_speed full_load_torque", "data sheet (rpm → rad/s)", "engine")
    note("idle_speed", "data sheet" if sheet.has("engine", "idle_speed_rpm") else "preset",
         "engine")
    note("cylinders", "data sheet" if sheet.has("engine", "cylinders") else "preset", "engine")
    note("harmonic_orders", f"firing order {firing:g} of a {cyl}-cylinder 4-stroke and its "
         "2nd/3rd harmonics", "engine")
    note("inertia drag_torque", f"preset ×{r_d:.3f} (∝ displacement)", "engine")
    note("reciprocating_mass", f"preset ×{r_cyl:.3f} (∝ displacement per cylinder)", "engine")
    note("crank_radius", "data sheet stroke / 2" if sheet.has("engine", "stroke_mm") else
         f"preset ×{r_cyl ** (1 / 3):.3f} (∝ cube root of the displacement per cylinder)",
         "engine")
    note("force_point", f"preset ×{size:.3f} (∝ powertrain size, displacement^(1/3))", "engine")

    # -- DMF, clutch ----------------------------------------------------------------------------
    d = p.dmf
    k = list(scaled(d.stiffness, r_t))
    if sheet.has("dmf", "stage_stiffness_nm_per_deg"):
        stages = sheet.numbers("dmf", "stage_stiffness_nm_per_deg")
        if len(stages) != 2:
            raise InputError(path, "expected the 2 arc-spring stage stiffnesses",
                             "key dmf.stage_stiffness_nm_per_deg")
        k[0], k[1] = stages[0] / DEG, stages[1] / DEG
    if sheet.has("dmf", "end_stop_nm_per_deg"):
        k[2] = sheet.number("dmf", "end_stop_nm_per_deg") / DEG
    dmf = _replace(d, stiffness=tuple(k), primary_inertia=d.primary_inertia * r_t,
                   secondary_inertia=d.secondary_inertia * r_t, damping=d.damping * r_t)
    note("primary_inertia secondary_inertia damping",
         f"preset ×{r_t:.3f} (∝ peak torque: DMF sized for the torque, ζ kept)", "dmf")
    note("stiffness", ("data sheet stages (N·m/° → N·m/rad)" if sheet.has(
        "dmf", "stage_stiffness_nm_per_deg") else f"preset ×{r_t:.3f} (∝ peak torque: same "
        "twist at full load)"), "dmf")
    engine = _replace(engine, speed_kp=e.speed_kp * _engine_inertia(engine, dmf) /
                      _engine_inertia(e, d),
                      speed_ki=e.speed_ki * _engine_inertia(engine, dmf) / _engine_inertia(e, d))
    r_i = _engine_inertia(engine, dmf) / _engine_inertia(e, d)
    note("speed_kp speed_ki", f"preset ×{r_i:.3f} (∝ engine-side inertia: same bandwidth)",
         "engine")
    cl = p.clutch
    if sheet.has("transmission", "clutch_capacity_nm"):
        cap = sheet.number("transmission", "clutch_capacity_nm")
        force = cap / (cl.mu_kinetic * cl.effective_radius * cl.surfaces)
        note("max_normal_force", f"data sheet capacity {cap:g} N·m / (μ R_eff z)", "clutch")
    else:
        force = cl.max_normal_force * r_t
        note("max_normal_force", f"preset ×{r_t:.3f} (∝ peak torque: capacity/torque kept)",
             "clutch")
    clutch = _replace(cl, max_normal_force=force)

    # -- gears ----------------------------------------------------------------------------------
    gears = p.gears
    ratios = sheet.numbers("transmission", "gear_ratios")
    finals = sheet.numbers("transmission", "final_drives")
    changes = {}
    mesh_names = [f.name for f in dataclasses.fields(gears)
                  if dataclasses.is_dataclass(getattr(gears, f.name))]
    for name in mesh_names:
        target = None
        if name in ORDINALS and ORDINALS.index(name) < len(ratios):
            target = ratios[ORDINALS.index(name)]
        elif name.startswith("final") and name[5:].isdigit():
            i = int(name[5:]) - 1
            target = finals[min(i, len(finals) - 1)] if finals else None
        if target is None or target <= 0:
            continue
        mesh = getattr(gears, name)
        z1, z2 = tooth_counts(target, mesh.teeth_pinion)
        changes[name] = _replace(mesh, teeth_pinion=z1, teeth_wheel=z2)
        note(f"{name}.teeth_pinion {name}.teeth_wheel", f"{z2}/{z1} = {z2 / z1:.4f} for the "
             f"data sheet's {target:g} ({100 * (z2 / z1 / target - 1):+.2f} %)", "gears")
    gears = _replace(gears, **changes)
    first = changes.get("first", gears.first)
    final1 = changes.get("final1", gears.final1)
    i_overall = first.ratio * final1.ratio
    i_overall0 = p.gears.first.ratio * p.gears.final1.ratio

    # -- mounts, body, suspension, tyre ----------------------------------------------------------
    mo = p.mounts
    mounts = _replace(mo, mass=m_pt, inertia=scaled(mo.inertia, r_m * size ** 2),
                      positions=scaled(mo.positions, size), stiffness=scaled(mo.stiffness, r_m),
                      damping=scaled(mo.damping, r_m))
    note("mass", "data sheet" if sheet.has("vehicle", "powertrain_mass_kg") else
         f"preset ×{r_m:.3f} (∝ displacement^(2/3))", "mounts")
    note("stiffness damping", f"preset ×{r_m:.3f} (∝ powertrain mass: mount mode frequencies "
         "and ζ kept)", "mounts")
    note("positions", f"preset ×{size:.3f} (∝ powertrain size)", "mounts")
    note("inertia", f"preset ×{r_m * size ** 2:.3f} (∝ mass × size²)", "mounts")

    r_tyre, width = tyre_radius(sheet.data["vehicle"]["tyre"])
    t = p.tyre
    su = p.suspension
    b = p.body
    mass = sheet.number("vehicle", "mass_kg")
    unsprung = 2.0 * (su.unsprung_mass[0] + su.unsprung_mass[1])
    body_mass = mass - m_pt - unsprung
    if body_mass <= 0.2 * mass:
        raise InputError(path, f"the test mass {mass:g} kg leaves {body_mass:.0f} kg for the "
                         "body after the powertrain and wheels", "key vehicle.mass_kg")
    wheelbase = sheet.number("vehicle", "wheelbase_mm") * 1e-3
    r_b = body_mass / b.mass
    r_l = wheelbase / b.wheelbase
    pt_ahead = mo.cg[0] - b.cg_to_front          # powertrain CG ahead of the front axle [m]
    if sheet.has("vehicle", "front_axle_load"):
        f = sheet.number("vehicle", "front_axle_load")
        if not f < 1.0:
            raise InputError(path, "front_axle_load is a fraction below 1",
                             "key vehicle.front_axle_load")
        # moments about the front axle (the powertrain sits pt_ahead in front of it):
        # M·a_tot = m_b·a_b − m_pt·pt_ahead + m_rear_wheels·L
        a_tot = (1.0 - f) * wheelbase
        m_rear = 2.0 * su.unsprung_mass[1]
        a_b = (mass * a_tot + m_pt * pt_ahead - m_rear * wheelbase) / body_mass
        if not 0.05 * wheelbase < a_b < 0.95 * wheelbase:
            raise InputError(path, f"front_axle_load {f:g} puts the body CG outside the "
                             "wheelbase", "key vehicle.front_axle_load")
        cg_note = f"from the data sheet's front axle load {f:g}"
        front_load = f * mass * G / 2.0
    else:
        a_b = b.cg_to_front * r_l
        cg_note = f"preset ×{r_l:.3f} (∝ wheelbase)"
        front_load = t.nominal_load * mass / p.total_mass
    body = _replace(
        b, mass=body_mass, wheelbase=wheelbase, cg_to_front=a_b,
        pitch_inertia=b.pitch_inertia * r_b * r_l ** 2,
        cg_height=sheet.number("vehicle", "cg_height_mm", b.cg_height * 1e3) * 1e-3,
        drag_coefficient=sheet.number("vehicle", "drag_coefficient", b.drag_coefficient),
        frontal_area=sheet.number("vehicle", "frontal_area_m2", b.frontal_area))
    mounts = _replace(mounts, cg=(a_b + pt_ahead, *mo.cg[1:]))
    note("mass", f"test mass {mass:g} kg − powertrain − 4 wheels", "body")
    note("wheelbase", "data sheet", "body")
    note("cg_to_front", cg_note, "body")
    note("pitch_inertia", f"preset ×{r_b * r_l ** 2:.3f} (∝ body mass × wheelbase²)", "body")
    note("cg_height", "data sheet (the car's CG height, taken for the body's)" if sheet.has(
        "vehicle", "cg_height_mm") else "preset", "body")
    for key, sk in (("drag_coefficient", "drag_coefficient"), ("frontal_area", "frontal_area_m2")):
        note(key, "data sheet" if sheet.has("vehicle", sk) else "preset", "body")
    note("cg", f"x: powertrain kept {pt_ahead:.3f} m ahead of the front axle", "mounts")
    r_s = (body_mass + m_pt) / (b.mass + mo.mass)
    suspension = _replace(su, spring=scaled(su.spring, r_s), damper=scaled(su.damper, r_s))
    note("spring damper", f"preset ×{r_s:.3f} (∝ sprung mass: ride frequency and ζ kept)",
         "suspension")
    r_load = front_load / t.nominal_load
    tyre = _replace(t, radius=r_tyre, nominal_load=front_load,
                    vertical_stiffness=t.vertical_stiffness * r_load)
    loaded = r_tyre - front_load / tyre.vertical_stiffness
    note("radius", f"{sheet.data['vehicle']['tyre']}: unloaded radius (loaded ≈ "
         f"{loaded:.4f} m at the nominal load)", "tyre")
    note("nominal_load", "front wheel static load", "tyre")
    note("vertical_stiffness", f"preset ×{r_load:.3f} (∝ nominal load: same static "
         "deflection)", "tyre")
    width0 = 0.205
    r_w = (r_tyre / t.radius) ** 2 * (width / width0)
    driveline = _replace(p.driveline, wheel_inertia=p.driveline.wheel_inertia * r_w)
    note("wheel_inertia", f"preset ×{r_w:.3f} (∝ radius² × width, preset 205/55 R16)",
         "driveline")
    r_launch = (mass / p.total_mass) * (r_tyre / t.radius) * (i_overall0 / i_overall)
    dr = p.driver
    driver = _replace(dr, clutch_launch_torque=dr.clutch_launch_torque * r_launch,
                      clutch_kiss_torque=dr.clutch_kiss_torque * r_launch,
                      brake_torque=dr.brake_torque * (mass / p.total_mass) * (r_tyre / t.radius))
    note("clutch_launch_torque clutch_kiss_torque", f"preset ×{r_launch:.3f} (∝ mass × radius "
         "/ overall 1st-gear ratio: same launch acceleration)", "driver")
    note("brake_torque", "preset ∝ mass × radius (holds the same slope)", "driver")
    params = dataclasses.replace(p, engine=engine, dmf=dmf, clutch=clutch, gears=gears,
                                 mounts=mounts, body=body, suspension=suspension, tyre=tyre,
                                 driveline=driveline, driver=driver)
    return params, c, notes


def _engine_inertia(engine: Any, dmf: Any) -> float:
    """Crank + DMF inertia seen by the idle-speed controller [kg·m²]."""
    return engine.inertia + dmf.primary_inertia + dmf.secondary_inertia


def mount_modes(params: Any) -> list[tuple[float, float, str]]:
    """The powertrain-on-mounts modes ``(f [Hz], ζ [1], DOF)`` of the linearised model."""
    from dctval.model.modal import modal_analysis

    return [m for m in modal_analysis(params) if m[2].startswith("powertrain_")]


def write_vehicle(sheet: str | PathLike[str], output: str | PathLike[str], *,
                  command: str = "", check_modes: bool = True) -> dict[str, Any]:
    """Write the params file of a data sheet (atomically) and check it loads.

    Returns ``{"path", "params", "mount_modes": [(f_preset, f_car, dof)], "max_mode_change",
    "notes"}``; the largest relative change of a mount mode frequency [1] is also in the
    file's header.
    """
    from dctval import __version__
    from dctval.app.compare import sha256_file
    from dctval.app.params_writer import params_toml_text, write_text_atomic
    from dctval.model.params_toml import load_params

    params, comments, notes = vehicle_from_sheet(sheet)
    modes, worst = [], math.nan
    if check_modes:
        before, after = mount_modes(load_params()), mount_modes(params)
        modes = [(fa, fb, da) for (fa, _, da), (fb, _, _) in zip(before, after)]
        worst = max((abs(fb / fa - 1.0) for fa, fb, _ in modes), default=math.nan)
    header = [f"dctval vehicle: parameters from the data sheet {sheet} (sha256 "
              f"{sha256_file(sheet)}), dctval {__version__}",
              f"command: {command}" if command else "",
              "Every key says where its value came from: the data sheet, or the bundled "
              "preset (compact_dct.toml) scaled by a documented rule (dctval.app.vehicle_sheet); "
              "keys without a comment are the preset's values."]
    header += notes
    if modes:
        header.append("mount modes (dctval.model.modal), preset → this car: " + ", ".join(
            f"{d} {fa:.2f} → {fb:.2f} Hz" for fa, fb, d in modes)
            + f"; largest change {100 * worst:.1f} %")
    out = write_text_atomic(output, params_toml_text(params, header=[h for h in header if h],
                                                     comments=comments))
    load_params(out)                       # the file must read back as a params file
    return {"path": str(out), "params": params, "mount_modes": modes,
            "max_mode_change": worst, "notes": notes}
