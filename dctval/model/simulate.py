"""Simulate a launch: :func:`simulate` → a :class:`~dctval.core.recording.Recording`.

The run starts from the static equilibrium of the car held by its brakes (clutch 1 open, engine
idling, 1st gear engaged, 2nd pre-selected), so nothing jumps at t = 0 — on a slope the tyres
and suspension already carry the grade force. The default launch strategy
(:mod:`dctval.model.control`) or replayed inputs then drive the coupled model
(:mod:`dctval.model.assembly`) through the compiled RK4 integrator
(:mod:`dctval.model.integrate`).

Signals carry the canonical quantity names of the ingestion layer in SI, with the semantics of
what the rig's ECUs and sensors report:

* ``engine_speed`` = clutch master speed, ``clutch1_speed``/``clutch2_speed`` = slave speeds;
* ``engine_torque`` = the ECU's mean ("actual") torque, without firing harmonics; the
  instantaneous crank torque (mean × harmonics + reciprocating inertia) is the model-only
  ``engine_torque_total``;
* ``clutch1_torque``/``clutch2_torque`` = the TCU's commanded torque *capacity* (the friction
  torque while slipping, above the transmitted torque when locked); the physically transmitted
  torque is the model-only ``clutch1_torque_transmitted``/``clutch2_torque_transmitted``;
* ``accel_x``/``accel_z`` = specific force at the sensor in body axes including gravity (+g on z
  at rest, +g·sin α on x standing on an uphill grade α), as a real accelerometer reads it;

plus model-only signals (jerk, slip power and work, mount, suspension and tyre forces, road
height under each axle …).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from dctval.core.errors import DctvalError, InputError
from dctval.core.recording import Recording, RecordingMetadata, Signal
from dctval.model.assembly import ModelData, pack, rhs
from dctval.model.control import ReplayInputs
from dctval.model.declare import RecordingView, recording_signals
from dctval.model.integrate import rk4_chunk, sample
from dctval.model.layout import (
    AR_REPLAY,
    F1,
    F2,
    FIXED,
    LAYOUT,
    M_DIR_B,
    M_DIR_C1,
    M_DIR_C2,
    M_LOCK_B,
    MS_FAIL,
    MS_TLOCK,
    NAUX,
    NMODE,
    NMS,
    NQ,
    NY,
    OM,
    P_A,
    P_E_IDLE,
    P_REPLAY,
    P_STATIC,
    P_T0,
    P_TBRAKE,
    PB,
    PRY,
    PZ,
    WX,
    WZ,
    ZB,
    Q,
    U,
    V,
)
from dctval.model.params import VehicleParams
from dctval.model.params_toml import load_params
from dctval.model.shift import initial_shift_states, shift_events

#: Simulated seconds per chunk between progress updates.
CHUNK = 0.25


def resolve(scenario, seed: int | None):
    """A :class:`~dctval.model.scenarios.Scenario` from an object, a name, names or a TOML path."""
    from dctval.model.scenarios import Scenario, load_scenario, resolve_scenario

    if isinstance(scenario, Scenario):
        return scenario if seed is None else replace(scenario, seed=int(seed))
    if isinstance(scenario, (str, Path)) and str(scenario).endswith(".toml"):
        sc = load_scenario(scenario)
        return sc if seed is None else replace(sc, seed=int(seed))
    if isinstance(scenario, Sequence) and not isinstance(scenario, str):
        names = [str(s) for s in scenario]
        if len(names) == 1 and names[0].endswith(".toml"):
            return resolve(names[0], seed)
        return resolve_scenario(names, seed=0 if seed is None else int(seed))
    return resolve_scenario(str(scenario), seed=0 if seed is None else int(seed))


def initial_mode(data: ModelData) -> tuple[np.ndarray, np.ndarray]:
    """Mode flags at t = 0: brakes locked while they hold, clutches slipping forward.

    The brakes hold at t = 0 when the pedal onset comes later, or, when the brake is replayed
    (a 5th replay row), when the replayed application is above zero at t = 0.
    """
    mode = np.zeros(NMODE, dtype=np.int64)
    replay = data.arrays[AR_REPLAY]
    if data.p[P_REPLAY] > 0.5 and replay.shape[0] > 4:
        held = replay[4, 0] > 0.0 and data.p[P_TBRAKE] > 0.0
    else:
        held = data.p[P_T0] > 0.0 and data.p[P_TBRAKE] > 0.0
    for i in range(4):
        mode[M_LOCK_B + i] = 1 if held else 0
        mode[M_DIR_B + i] = 0
    mode[M_DIR_C1] = 1
    mode[M_DIR_C2] = 1
    ms = np.zeros(NMS)
    ms[MS_TLOCK] = 1e9
    ms[MS_FAIL] = -1.0
    return mode, ms


def static_equilibrium(data: ModelData, road, engine_speed: float,
                       mode: np.ndarray, ms: np.ndarray) -> np.ndarray:
    """Initial state: the static equilibrium of the held car with the engine at ``engine_speed``.

    Solves for the planar positions (body, powertrain, wheels) and the tyre deflections so that
    every planar acceleration vanishes. Four braked wheels hold the car statically
    indeterminately; the solve takes the same transient slip u/σ at every tyre (each carries
    its share of the grade force in proportion to its normal load) and keeps the car where it
    stands (mean wheel x displacement 0). The engine torque and free forces are switched off
    for the solve.
    """
    p_static = data.p.copy()
    p_static[P_STATIC] = 1.0
    y = np.zeros(NY)
    initial_shift_states(y)
    y[OM + F1] = engine_speed
    y[OM + F2] = engine_speed
    ref = data.reference
    heights = road.height(ref[:, 0])
    for i in range(4):
        y[Q + WZ + i] = heights[i]
    L = -ref[2, 0]
    a = data.p[P_A]
    h_f = 0.5 * (heights[0] + heights[1])
    h_r = 0.5 * (heights[2] + heights[3])
    pitch = (h_r - h_f) / L
    zb = h_f + pitch * a
    y[Q + ZB] = zb
    y[Q + PB] = pitch
    y[Q + PZ] = zb
    y[Q + PRY] = pitch
    dy = np.empty(NY)
    aux = np.empty(NAUX)
    unknown = np.r_[np.arange(Q, Q + NQ), np.arange(U, U + 4)]

    def residual(x):
        yy = y.copy()
        yy[unknown] = x
        rhs(0.0, yy, dy, aux, mode, ms, p_static, data.arrays)
        acc = dy[V:V + NQ].copy()
        acc[PB] *= 0.1
        u = yy[U:U + 4]
        tyre = np.r_[u[1:] - u[0], np.mean(yy[Q + WX:Q + WX + 4])] * 1e3
        return np.r_[acc, tyre]

    y[unknown] = newton_solve(residual, y[unknown], scale=1e-3)
    return y


def newton_solve(residual, x0: np.ndarray, *, scale: float = 1.0, rtol: float = 1e-14,
                 max_iter: int = 60) -> np.ndarray:
    """Root of a square system ``residual(x) = 0`` by Newton's method with backtracking.

    The Jacobian is taken by forward differences (step ``1e-7 · scale`` per unknown, ``scale``
    the typical size of x); a step that does not lower ‖r‖ is halved up to 30 times, and a
    singular Jacobian falls back to its least-squares step. Stops when the step is below
    ``rtol · scale`` or ‖r‖ stops falling. Used for the static equilibrium instead of
    :func:`scipy.optimize.least_squares`: scipy.optimize alone costs 0.3–0.7 s of start-up
    (issue 13's speed target), and this square, smooth system converges in a few steps.
    """
    x = np.array(x0, dtype=np.float64)
    r = np.asarray(residual(x), dtype=np.float64)
    norm = float(np.linalg.norm(r))
    n = x.size
    eps = 1e-7 * scale
    jac = np.empty((r.size, n))
    for _ in range(max_iter):
        if norm == 0.0:
            break
        for j in range(n):
            xj = x.copy()
            xj[j] += eps
            jac[:, j] = (np.asarray(residual(xj)) - r) / eps
        try:
            dx = np.linalg.solve(jac, -r)
        except np.linalg.LinAlgError:
            dx = np.linalg.lstsq(jac, -r, rcond=None)[0]
        factor = 1.0
        for _halving in range(30):
            x_new = x + factor * dx
            r_new = np.asarray(residual(x_new), dtype=np.float64)
            norm_new = float(np.linalg.norm(r_new))
            if norm_new < norm:
                break
            factor *= 0.5
        else:
            break                         # no descent along the Newton direction: converged
        x, r, norm = x_new, r_new, norm_new
        if float(np.max(np.abs(factor * dx))) <= rtol * scale:
            break
    return x


@dataclass
class _Run:
    """Raw result of one integration: output times [s], states, auxiliary signals."""

    t: np.ndarray
    y: np.ndarray
    aux: np.ndarray
    data: ModelData
    step: float
    lockup_time: float | None
    wall_time: float
    first_chunk_time: float | None
    shifts: list


def _step_source(params: VehicleParams, step: float | None) -> tuple[str | None, str]:
    """Where the step came from, for an error: (file, position)."""
    if step is not None:
        return None, "step"
    return (params.source[-1] if params.source else None), "key numerics.step"


def _integrate(params: VehicleParams, sc, *, duration: float, inputs: ReplayInputs | None,
               rate: float, step: float | None, road, progress: bool | None,
               check_stability: bool = True) -> _Run:
    """Check the run's settings, set it up from static equilibrium and integrate it.

    The one integration path of :func:`simulate` and :func:`simulate_states`: the RK4 runs in
    chunks of ``CHUNK`` seconds so a progress bar can follow it on a terminal.

    Fails loudly: a step beyond RK4's stability limit on the model's stiffest mode
    (:mod:`dctval.model.stability`) is refused before the run (:class:`InputError`); a state
    that stops being finite during the run ends it with a :class:`DctvalError` naming the
    simulated time, the step and that mode. ``check_stability=False`` skips the first check
    (tests of the second).
    """
    from dctval.core.progress import Progress
    from dctval.model.stability import stability_limit

    if not (duration > 0 and np.isfinite(duration)):
        raise InputError(None, f"duration must be positive, got {duration}")
    if not rate > 0:
        raise InputError(None, f"output rate must be positive, got {rate}")
    h = float(step if step is not None else params.numerics.step)
    n_sub = int(round(1.0 / (rate * h)))
    if n_sub < 1 or abs(n_sub * h * rate - 1.0) > 1e-9:
        raise InputError(None, f"integrator step {h} s must divide the output period "
                         f"{1.0 / rate} s")
    length = max(100.0, 30.0 * duration + 30.0)
    if road is None:
        road = sc.road(length=length)
    data = pack(params, sc.surface_params, road, inputs)
    mode, ms = initial_mode(data)
    w0 = inputs.engine_speed0 if (inputs is not None and inputs.engine_speed0) else None
    y = static_equilibrium(data, road, w0 if w0 else data.p[P_E_IDLE], mode, ms)
    limit = stability_limit(data, y, mode, ms)
    if check_stability and h > limit.step_limit:
        path, position = _step_source(params, step)
        raise InputError(path, f"integrator step {h:g} s is beyond RK4's stability limit: "
                         f"{limit.describe()}", position)
    n_out = int(round(duration * rate))
    out_t = np.empty(n_out + 1)
    out_y = np.empty((n_out + 1, NY))
    out_aux = np.empty((n_out + 1, NAUX))
    t0_wall = time.perf_counter()
    t = 0.0
    done = 0
    per_chunk = max(1, int(round(CHUNK * rate)))
    compile_time = None
    with Progress(duration, label="simulate", enabled=progress) as bar:
        while done < n_out:
            k = min(per_chunk, n_out - done)
            c0 = time.perf_counter()
            t = rk4_chunk(t, y, h, k, n_sub, mode, ms, data.p, data.arrays, out_t, out_y,
                          out_aux, done)
            if ms[MS_FAIL] >= 0.0:
                raise DctvalError(
                    f"simulation diverged at t = {ms[MS_FAIL]:.4f} s (state not finite after "
                    f"the RK4 step from there, step {h:g} s); {limit.describe()}")
            if compile_time is None:
                compile_time = time.perf_counter() - c0
            done += k
            bar.update(k / rate)
    out_t[n_out] = t
    out_y[n_out] = y
    aux_last = np.empty(NAUX)
    sample(t, y, mode, ms, data.p, data.arrays, aux_last)
    out_aux[n_out] = aux_last
    t_lock = float(ms[MS_TLOCK])
    return _Run(out_t, out_y, out_aux, data, h, t_lock if t_lock < 1e8 else None,
                time.perf_counter() - t0_wall, compile_time, shift_events(ms))


def simulate(scenario="flat", params: VehicleParams | None = None, *, duration: float = 5.0,
             seed: int | None = None, inputs: ReplayInputs | None = None, rate: float = 1000.0,
             progress: bool | None = None, step: float | None = None) -> Recording:
    """Simulate a DCT launch in a driving environment.

    Parameters
    ----------
    scenario
        A :class:`~dctval.model.scenarios.Scenario`, a scenario name (``"road-B"``), several
        names to combine (``["road-B", "wet"]``) or a scenario TOML path.
    params
        Vehicle parameters (default: the bundled preset,
        :func:`~dctval.model.params_toml.load_params`).
    duration
        Simulated time [s] from t = 0 (standstill; pedal onset at ``driver.launch_delay``).
    seed
        Seed of the road roughness (overrides the scenario's).
    inputs
        Replay inputs (pedal, engine torque, clutch torque) instead of the default strategy.
    rate
        Output sample rate [Hz]; the integrator step must divide its period.
    progress
        Show a progress bar (default: on a terminal only).
    step
        Integrator step [s] (default ``params.numerics.step``).

    Returns
    -------
    Recording
        Canonical quantities in SI and model-only signals, t from 0 at ``rate``;
        ``metadata.extra`` holds the scenario, seed, parameter source and sha256, step, lock-up
        time, compile and run times.
    """
    from dctval import __version__

    params = params if params is not None else load_params()
    sc = resolve(scenario, seed)
    run = _integrate(params, sc, duration=duration, inputs=inputs, rate=rate, step=step,
                     road=None, progress=progress)
    rec = build_recording(run.t, run.y, run.aux, run.data, params)
    rec.metadata.extra.update({
        "scenario": sc.to_dict(),
        "seed": sc.seed,
        "params_source": list(params.source),
        "params_sha256": params.sha256,
        "dctval_version": __version__,
        "step": run.step,
        "duration": duration,
        "launch_delay": float(run.data.p[P_T0]),
        "lockup_time": run.lockup_time,
        "shift_events": run.shifts,
        "mode": "replay" if inputs is not None else "default launch strategy",
        "wall_time": run.wall_time,
        "first_chunk_time": run.first_chunk_time,
    })
    rec.log(f"dctval {__version__} simulate: scenario {sc.name}, seed {sc.seed}, "
            f"{duration} s, RK4 step {run.step} s, params {', '.join(params.source)}")
    return rec


def build_recording(t: np.ndarray, y: np.ndarray, aux: np.ndarray, data: ModelData,
                    params: VehicleParams) -> Recording:
    """The simulated signals as a :class:`~dctval.core.recording.Recording`.

    Every declared subsystem's ``signals`` (:func:`dctval.model.declare.recording_signals`,
    :data:`dctval.model.layout.SUBSYSTEMS`): the canonical quantities first, in the ingestion
    layer's order (:data:`dctval.core.channels.QUANTITIES`), then the model-only signals in
    declaration order. (The order is part of the output: the virtual vehicle draws its sensor
    noise signal by signal.)
    """
    from dctval.core.channels import QUANTITIES

    view = RecordingView(t, y, aux, data, params, LAYOUT, FIXED)
    rec = Recording(
        [Signal(name, t.copy(), np.asarray(v, dtype=np.float64), unit)
         for name, v, unit in recording_signals(LAYOUT, view, tuple(QUANTITIES))],
        metadata=RecordingMetadata(source_file=None, start_time=0.0),
    )
    return rec


def simulate_states(scenario="flat", params: VehicleParams | None = None, *,
                    duration: float = 5.0, seed: int | None = None,
                    inputs: ReplayInputs | None = None, rate: float = 1000.0,
                    step: float | None = None, road=None):
    """Like :func:`simulate` but return ``(t, y, aux, data, lockup_time)`` (raw arrays).

    For energy bookkeeping (:mod:`dctval.model.energy`) and the convergence study. ``road``
    (a :class:`~dctval.model.road.RoadProfile`) replaces the scenario's road, e.g. a car standing
    on a slope.
    """
    params = params if params is not None else load_params()
    run = _integrate(params, resolve(scenario, seed), duration=duration, inputs=inputs,
                     rate=rate, step=step, road=road, progress=False)
    return run.t, run.y, run.aux, run.data, run.lockup_time
