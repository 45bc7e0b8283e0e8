"""The *virtual test vehicle*: the coupled launch model as a real car on a real rig.

A test car is never the nominal parameter set, and a logger never records the model's exact
states. This module turns the nominal model into a plausible test vehicle:

1. **parameter scatter** — every parameter named in a tolerance table is multiplied by
   ``1 + u·tol`` with ``u`` uniform in [−1, 1] (a production tolerance band, not a standard
   deviation); one draw per key, in sorted key order from a seeded generator; all parameters
   a key's pattern matches (and every element of a tuple) share that key's factor, so
   ``"clutch.mu_*"`` keeps the static/kinetic ratio;
2. **idle before the launch** — the driver's pedal onset comes after ``idle`` seconds of
   standstill (the rig starts logging before the driver moves);
3. **sensor effects** — the body accelerometer at its own rate (1 kHz) with a constant bias
   per axis (uniform within ±``accel_bias``), white noise (``accel_noise``, 1 σ) and the
   quantisation of its ADC (``accel_step``); speed sensors with white noise; the brake as
   the ESP's brake light switch (pressed while the brakes apply more than ``brake_switch``
   of their holding torque), not the model's continuous brake application.

The bus effects (each ECU message at its cycle time with jitter, DBC quantisation) are added
when the recording is encoded (:func:`dctval.io.encode.encode_recording`).

The tolerances live in a TOML file (``logs_sample/virtual_vehicle.toml``)::

    [tolerances]            # relative half-width of the band, 0.03 = ±3 %
    "body.mass" = 0.03
    "mounts.k_*" = 0.10     # fnmatch pattern over the fields of one parameter group

    [sensors]
    accel_noise = 0.005     # [m/s²], 1 σ
    accel_bias = 0.03       # [m/s²], |bias| ≤ this
    accel_step = 0.0049     # [m/s²], ADC step
    accel_rate = 1000.0     # [Hz]
    speed_noise = 0.05      # [rad/s], 1 σ
    wheel_speed_noise = 0.01  # [m/s], 1 σ
    brake_switch = 0.02     # [1], application below which the brake light switch opens

    [test]
    idle = 1.0              # [s] of standstill before the pedal onset
"""

from __future__ import annotations

import dataclasses
import fnmatch
from collections.abc import Mapping
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from dctval.core.errors import InputError
from dctval.core.recording import Recording, Signal
from dctval.core.tomlfile import read_toml
from dctval.model.param_paths import get_path, scaled, set_path


@dataclass(frozen=True)
class SensorEffects:
    """What the rig's sensors do to the true signals.

    Attributes
    ----------
    accel_noise
        White noise of each accelerometer axis, 1 σ [m/s²].
    accel_bias
        Largest constant offset of an axis [m/s²]; each axis draws its own within ±this.
    accel_step
        ADC quantisation step [m/s²]; 0 for none.
    accel_rate
        Sample rate of the accelerometer [Hz].
    speed_noise
        White noise of the engine and clutch speed sensors, 1 σ [rad/s].
    wheel_speed_noise
        White noise of the ESP's wheel and vehicle speeds, 1 σ [m/s]; a standing wheel reads 0.
    brake_switch
        Brake application [1] (fraction of the holding torque) above which the brake light
        switch reads pressed. The switch closes within the pedal's free travel, so it opens
        only in the last few per cent of the release.
    """

    accel_noise: float = 0.005
    accel_bias: float = 0.03
    accel_step: float = 0.0049
    accel_rate: float = 1000.0
    speed_noise: float = 0.05
    wheel_speed_noise: float = 0.01
    brake_switch: float = 0.02


@dataclass(frozen=True)
class VirtualVehicle:
    """The recipe of a virtual test vehicle.

    Attributes
    ----------
    tolerances
        Parameter path (``"group.field"``, fnmatch patterns allowed in the field) → relative
        half-width of its tolerance band [1].
    sensors
        Sensor effects.
    idle
        Standstill before the pedal onset [s].
    jitter
        Standard deviation of the CAN frame timing jitter [s].
    source
        The TOML file this came from, if any.
    """

    tolerances: dict[str, float] = field(default_factory=dict)
    sensors: SensorEffects = field(default_factory=SensorEffects)
    idle: float = 1.0
    jitter: float = 1e-4
    source: str | None = None


def load_virtual_vehicle(path: str | PathLike[str]) -> VirtualVehicle:
    """Read a virtual test vehicle from TOML (``[tolerances]``, ``[sensors]``, ``[test]``).

    Raises
    ------
    InputError
        Missing file, TOML syntax error, unknown key, or a negative value; the message names
        the key.
    """
    path = Path(path)
    data = read_toml(path, "virtual vehicle")
    unknown = set(data) - {"tolerances", "sensors", "test"}
    if unknown:
        raise InputError(path, "unknown table; known: tolerances, sensors, test",
                         f"key {sorted(unknown)[0]}")
    tolerances = {}
    for key, value in data.get("tolerances", {}).items():
        tolerances[key] = _number(path, f"tolerances.{key}", value)
        if tolerances[key] >= 1.0:
            raise InputError(path, "a relative tolerance must be below 1 (0.03 = ±3 %)",
                             f"key tolerances.{key}")
    sensor_fields = {f.name for f in dataclasses.fields(SensorEffects)}
    sensors = {}
    for key, value in data.get("sensors", {}).items():
        if key not in sensor_fields:
            known = ", ".join(sorted(sensor_fields))
            raise InputError(path, f"unknown sensor setting; known: {known}",
                             f"key sensors.{key}")
        sensors[key] = _number(path, f"sensors.{key}", value)
    test = dict(data.get("test", {}))
    for key in test:
        if key not in ("idle", "jitter"):
            raise InputError(path, "unknown test setting; known: idle, jitter", f"key test.{key}")
    return VirtualVehicle(
        tolerances=tolerances,
        sensors=SensorEffects(**sensors),
        idle=_number(path, "test.idle", test.get("idle", 1.0)),
        jitter=_number(path, "test.jitter", test.get("jitter", 1e-4)),
        source=str(path),
    )


def _number(path: Path | None, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(path, f"must be a number, got {value!r}", f"key {key}")
    if value < 0:
        raise InputError(path, f"must not be negative, got {value!r}", f"key {key}")
    return float(value)


# -- parameter scatter ------------------------------------------------------------------------
def _matching_paths(params: Any, key: str) -> list[str]:
    """Paths ``group.field`` (or deeper) of ``params`` that the pattern ``key`` names."""
    parts = key.split(".")
    paths = [("", params)]
    for part in parts:
        nxt = []
        for prefix, obj in paths:
            if not dataclasses.is_dataclass(obj):
                continue
            for f in dataclasses.fields(obj):
                if fnmatch.fnmatchcase(f.name, part):
                    nxt.append((f"{prefix}.{f.name}" if prefix else f.name,
                                getattr(obj, f.name)))
        paths = nxt
        if not paths:
            break
    return sorted(p for p, value in paths if _scalable(value))


def _scalable(value: Any) -> bool:
    if isinstance(value, bool):
        return False
    if isinstance(value, (int, float)):
        return True
    if isinstance(value, tuple):
        return len(value) > 0 and all(_scalable(v) for v in value)
    return isinstance(value, np.ndarray) and value.dtype.kind == "f"


def perturb_params(params: Any, tolerances: Mapping[str, float], seed: int,
                   source: str | None = None) -> tuple[Any, dict[str, float]]:
    """Scatter parameters within their tolerance bands.

    Parameters
    ----------
    params
        Frozen (nested) dataclasses, e.g. :class:`dctval.model.params.VehicleParams`.
    tolerances
        Path or pattern → relative half-width [1]; see :class:`VirtualVehicle`.
    seed
        Seed of the draws; the same seed gives the same vehicle.
    source
        File named in errors.

    Returns
    -------
    params, factors
        The perturbed parameters and the factor applied to each parameter path.

    Raises
    ------
    InputError
        A key matches no numeric parameter.
    """
    rng = np.random.default_rng([seed, 0x7E51C1E])
    factors: dict[str, float] = {}
    for key in sorted(tolerances):
        paths = _matching_paths(params, key)
        if not paths:
            raise InputError(source, "matches no numeric parameter of the model",
                             f"key tolerances.{key}")
        factor = 1.0 + float(tolerances[key]) * float(rng.uniform(-1.0, 1.0))
        for path in paths:
            params = set_path(params, path, scaled(get_path(params, path), factor))
            factors[path] = factor
    return params, factors


def with_idle(params: Any, idle: float) -> Any:
    """``params`` with the driver's pedal onset after ``idle`` seconds [s] of standstill."""
    driver = getattr(params, "driver", None)
    if driver is None or not hasattr(driver, "launch_delay"):
        raise InputError(None, "the model parameters have no driver.launch_delay to set the idle "
                         "stretch with")
    return set_path(params, "driver.launch_delay", float(idle))


# -- sensors ----------------------------------------------------------------------------------
_ACCEL = ("accel_x", "accel_y", "accel_z")
_SPEEDS = ("engine_speed", "clutch1_speed", "clutch2_speed", "crank_speed")
_WHEEL_SPEEDS = ("vehicle_speed", "wheel_speed_fl", "wheel_speed_fr", "wheel_speed_rl",
                 "wheel_speed_rr")


def accelerometer(t: np.ndarray, accel: np.ndarray, sensors: SensorEffects, bias: float,
                  rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """One accelerometer axis as the rig sensor records it.

    Parameters
    ----------
    t
        Times of the true signal [s].
    accel
        True acceleration [m/s²].
    sensors
        Noise, step and rate.
    bias
        This axis's offset [m/s²].
    rng
        Seeded generator of the noise.

    Returns
    -------
    t_s, a_s
        Sample times at ``sensors.accel_rate`` [s] and measured acceleration [m/s²].
    """
    dt = 1.0 / sensors.accel_rate
    n = int(np.floor((t[-1] - t[0]) / dt + 1e-9)) + 1
    t_s = t[0] + dt * np.arange(n)
    a = np.interp(t_s, t, accel) + bias + rng.normal(0.0, sensors.accel_noise, n)
    if sensors.accel_step > 0:
        a = np.round(a / sensors.accel_step) * sensors.accel_step
    return t_s, a


def apply_sensor_effects(rec: Recording, sensors: SensorEffects, seed: int) -> Recording:
    """A copy of ``rec`` whose measured quantities carry the rig's sensor effects.

    The accelerometer axes (``accel_y`` is added as pure sensor noise when the model has no
    lateral dynamics) are resampled, biased, noised and quantised; speeds get white noise
    (a standing wheel reads 0); ``brake`` becomes the brake light switch (1 while the
    application exceeds ``sensors.brake_switch``, else 0); everything else — model-only
    signals included — is kept as it is.
    """
    rng = np.random.default_rng([seed, 0xACC])
    out = Recording(metadata=dataclasses.replace(rec.metadata, extra=dict(rec.metadata.extra)),
                    provenance=list(rec.provenance), channel_map=rec.channel_map)
    biases = {axis: float(rng.uniform(-sensors.accel_bias, sensors.accel_bias)) for axis in _ACCEL}
    t_ref = None
    for sig in rec:
        if t_ref is None and len(sig) > 1:
            t_ref = sig.t
        if sig.name in _ACCEL:
            t_s, a = accelerometer(sig.t, sig.values.astype(np.float64), sensors,
                                   biases[sig.name], rng)
            out.add(Signal(sig.name, t_s, a, sig.unit))
        elif sig.name in _SPEEDS + _WHEEL_SPEEDS:
            sd = sensors.speed_noise if sig.name in _SPEEDS else sensors.wheel_speed_noise
            noisy = sig.values + rng.normal(0.0, sd, len(sig))
            out.add(dataclasses.replace(sig, values=np.where(sig.values > 0, np.abs(noisy), 0.0)))
        elif sig.name == "brake":
            pressed = sig.values.astype(np.float64) > sensors.brake_switch
            out.add(dataclasses.replace(sig, values=pressed.astype(np.float64)))
        else:
            out.add(sig)
    if "accel_y" not in rec.names and t_ref is not None:
        t_s, a = accelerometer(t_ref, np.zeros_like(t_ref), sensors, biases["accel_y"], rng)
        out.add(Signal("accel_y", t_s, a, "m/s²"))
    out.metadata.extra["sensor_bias"] = biases
    out.metadata.extra["sensors"] = dataclasses.asdict(sensors)
    out.log(f"virtual vehicle sensors: accelerometer {sensors.accel_rate:g} Hz, noise "
            f"{sensors.accel_noise:g} m/s², step {sensors.accel_step:g} m/s², bias per axis "
            + ", ".join(f"{k} {v:+.4f} m/s²" for k, v in biases.items())
            + f"; speed noise {sensors.speed_noise:g}; seed {seed}")
    return out


def virtual_test_drive(scenario: Any, vehicle: VirtualVehicle, *, seed: int,
                       duration: float = 5.0, params: Any = None,
                       progress: bool | None = None) -> Recording:
    """One launch of the virtual test vehicle: scattered model, idle stretch, sensors.

    Parameters
    ----------
    scenario
        What :func:`dctval.model.simulate.simulate` accepts (a Scenario, a name, names).
    vehicle
        Tolerances, sensor effects and idle.
    seed
        Seed of the parameter scatter and the sensor noise (the road keeps its own seed).
    duration
        Simulated time after the idle stretch [s]; the recording spans ``idle + duration``.
    params
        Nominal parameters (default: the bundled preset).
    progress
        Progress bar of the simulation on a terminal.
    """
    from dctval.model.params_toml import load_params
    from dctval.model.simulate import simulate

    nominal = params if params is not None else load_params()
    perturbed, factors = perturb_params(nominal, vehicle.tolerances, seed, vehicle.source)
    perturbed = with_idle(perturbed, vehicle.idle)
    rec = simulate(scenario, perturbed, duration=vehicle.idle + duration, progress=progress)
    rec.log("virtual test vehicle: parameters scattered within tolerances "
            f"({vehicle.source or 'given table'}), seed {seed}: "
            + ", ".join(f"{k} ×{v:.4f}" for k, v in factors.items()))
    out = apply_sensor_effects(rec, vehicle.sensors, seed)
    out.metadata.extra["virtual_vehicle"] = {
        "seed": seed, "factors": factors, "idle": vehicle.idle,
        "tolerances": dict(vehicle.tolerances), "source": vehicle.source,
    }
    return out
