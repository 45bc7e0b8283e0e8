"""Driver and transmission control: the default launch strategy and the replay mode.

Default launch strategy (:func:`launch_controls`), times from the pedal onset t₀ =
``driver.launch_delay``:

* **brakes** hold every wheel with ``brake_torque`` until t₀, then release over ``brake_release``;
* **pedal** ramps 0 → ``pedal`` over ``pedal_rise``; after clutch lock-up the driver settles to
  ``pedal_after_lockup`` over ``pedal_settle``;
* **engine**: a PI engine-speed controller (the TCU's launch speed control) tracks a target that
  rises from idle to ``launch_speed`` with time constant ``speed_time_constant``; its output plus
  the clutch-torque feed-forward is limited to the torque map between the motored curve and the
  pedal's part load. Before t₀ the same controller holds idle. After lock-up the engine torque
  blends over ``torque_blend_time`` to the driver's demand T_map(ω, pedal);
* **clutch 1** (1st gear engaged): torque command ramping from 0 at t₀ at ``clutch_ramp_rate`` to
  ``clutch_launch_torque``, held until lock-up, then raised at once by the reserve
  :data:`LOCK_RESERVE` and clamped
  to the actuator's maximum over ``clutch_clamp_time``. While slipping the command is also
  limited by the engine's speed rise (``clutch_kiss_torque`` at idle, the launch torque at
  ``launch_speed``), the anti-stall rule of DCT launch calibrations;
* **clutch 2** (2nd pre-selected): open during the launch; the shifts through it are
  :mod:`dctval.model.shift`'s;
* **traction control** (ASR, :func:`traction_control`): when the driven (front) wheels spin
  faster than the rear wheels by more than ``traction_slip`` (+ :data:`ASR_MARGIN`), the engine
  torque is cut in proportion (``traction_gain``), as an ESP does on low adhesion.

Replay mode (:class:`ReplayInputs`): measured pedal, engine torque and/or clutch-1 torque (or
the actuator pressure, converted through ``clutch.actuator_area``) replace the strategy's; what is
not given falls back to the strategy. The brake follows the replayed brake application
(:attr:`ReplayInputs.brake`, a fraction of ``brake_torque``) when the log has one; without it
the brake releases over ``brake_release`` from the first pedal rise of the replayed pedal (or
at t = 0 when none is given).

Why the brake is replayed: the car breaks away when the brakes' falling capacity drops below
the driveline's rising wind-up torque, and that moment sets how hard the powertrain rings on
its mounts (~10 Hz). It is sensitive at the millisecond level: on a simulated launch replayed
from its own 1 kHz inputs, releasing the brake 6 ms late raised the model's mount peak in
longitudinal jerk by 50 %, 15 ms late (the old rule: pedal above 5 %) by 150 %.
:func:`brake_application` therefore rebuilds the release from the logged brake signal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from dctval.core.errors import DctvalError, InputError
from dctval.model.engine import map_torques, pedal_torque
from dctval.model.layout import (
    P_CL_FMAX,
    P_CL_MUK,
    P_CL_REFF,
    P_CL_Z,
    P_E_IDLE,
    P_E_KI,
    P_E_KP,
    P_E_PEXP,
    P_PAFTER,
    P_PEDAL,
    P_PRISE,
    P_PSETTLE,
    P_REPLAY,
    P_RP_PEDAL,
    P_RP_TC1,
    P_RP_TE,
    P_T0,
    P_TAUW,
    P_TBLEND,
    P_TBRAKE,
    P_TBREL,
    P_TCLAMP,
    P_TKISS,
    P_TLAUNCH,
    P_TRATE,
    P_WLAUNCH,
)

#: Torque reserve the TCU adds at once on lock-up before ramping to full clamp [1].
LOCK_RESERVE = 1.25
#: Pedal the idle controller may use at most [1].
IDLE_PEDAL = 0.12
#: Driven-wheel speed excess over the reference that traction control always tolerates [m/s].
ASR_MARGIN = 0.5


@njit(cache=True)
def traction_control(t_em: float, v_driven: float, v_reference: float, t_drag: float,
                     slip: float, gain: float) -> float:
    """Engine torque [N·m] after the traction control's (ASR) cut (numba kernel).

    The driven wheels' circumferential speed ``v_driven`` [m/s] is compared with the
    non-driven wheels' ``v_reference`` [m/s] (the ESP's vehicle-speed reference); above
    v_ref (1 + ``slip``) + :data:`ASR_MARGIN` the requested torque ``t_em`` [N·m] is cut by
    ``gain`` [N·m·s/m] per m/s of excess, down to the motored torque ``t_drag`` [N·m] at most.
    """
    excess = v_driven - v_reference * (1.0 + slip) - ASR_MARGIN
    if gain <= 0.0 or excess <= 0.0 or t_em <= t_drag:
        return t_em
    return max(t_em - gain * excess, t_drag)


@njit(cache=True)
def _clip01(x: float) -> float:
    return min(max(x, 0.0), 1.0)


@njit(cache=True)
def launch_controls(t: float, omega_e: float, pi_state: float, t_lock: float, p: np.ndarray,
                    engmap: np.ndarray, replay: np.ndarray) -> tuple[float, float, float, float,
                                                                     float, float, float]:
    """Control inputs at time ``t`` [s] (numba kernel).

    Parameters
    ----------
    t
        Simulation time [s].
    omega_e
        Engine (crank) speed [rad/s].
    pi_state
        Integral of the engine-speed error [rad].
    t_lock
        Time of the first clutch-1 lock-up [s] (1e9 while not yet locked).
    p
        Parameter vector (:mod:`dctval.model.layout`).
    engmap
        Engine map rows: speed [rad/s], full-load torque [N·m], drag torque [N·m].
    replay
        Replay rows: time [s], pedal [1], engine torque [N·m], clutch-1 torque [N·m] and,
        when the brake is replayed, a 5th row: brake application [1] (fraction of
        ``brake_torque``).

    Returns
    -------
    pedal, t_em, tc1_cmd, fn1, brake_cap, pi_rate, w_target
        Pedal [1], mean engine torque [N·m], clutch-1 torque command [N·m], clutch-1 clamp force
        [N], brake capacity per wheel [N·m], d(pi_state)/dt [rad/s], engine speed target [rad/s].
    """
    t0 = p[P_T0]
    locked = t >= t_lock
    replaying = p[P_REPLAY] > 0.5
    # pedal
    if replaying and p[P_RP_PEDAL] > 0.5:
        pedal = np.interp(t, replay[0], replay[1])
    else:
        pedal = p[P_PEDAL] * _clip01((t - t0) / p[P_PRISE])
        if locked:
            w = _clip01((t - t_lock) / p[P_PSETTLE])
            pedal = pedal + (p[P_PAFTER] - pedal) * w
    # brakes: the replayed application (5th replay row) or released from the pedal onset
    if replaying and replay.shape[0] > 4:
        brake = p[P_TBRAKE] * _clip01(np.interp(t, replay[0], replay[4]))
    else:
        brake = p[P_TBRAKE] * (1.0 - _clip01((t - t0) / p[P_TBREL]))
    # clutch 1 torque command
    if replaying and p[P_RP_TC1] > 0.5:
        tc1 = max(np.interp(t, replay[0], replay[3]), 0.0)
    elif t < t0:
        tc1 = 0.0
    else:
        tc1 = min(p[P_TRATE] * (t - t0), p[P_TLAUNCH])
        if not locked:
            # anti-stall: the clutch takes torque only as far as the engine has revved up
            rise = (omega_e - p[P_E_IDLE]) / (p[P_WLAUNCH] - p[P_E_IDLE])
            tc1 = min(tc1, p[P_TKISS] + (p[P_TLAUNCH] - p[P_TKISS]) * max(rise, 0.0))
        else:
            tmax = p[P_CL_FMAX] * p[P_CL_MUK] * p[P_CL_REFF] * p[P_CL_Z]
            tc1 = min(LOCK_RESERVE * tc1, tmax)
            tc1 = tc1 + (tmax - tc1) * _clip01((t - t_lock) / p[P_TCLAMP])
    fn1 = min(tc1 / (p[P_CL_MUK] * p[P_CL_REFF] * p[P_CL_Z]), p[P_CL_FMAX])
    # engine: speed control during idle and slip, driver demand after lock-up
    idle = p[P_E_IDLE]
    if t < t0:
        w_target = idle
    else:
        w_target = idle + (p[P_WLAUNCH] - idle) * (1.0 - math.exp(-(t - t0) / p[P_TAUW]))
    err = w_target - omega_e
    t_full, t_drag = map_torques(omega_e, engmap)
    lo = pedal_torque(t_full, t_drag, 0.0, p[P_E_PEXP])
    hi = pedal_torque(t_full, t_drag, max(pedal, IDLE_PEDAL), p[P_E_PEXP])
    t_pi = tc1 + p[P_E_KP] * err + p[P_E_KI] * pi_state
    pi_rate = err
    if t_pi > hi:
        t_pi = hi
        if err > 0.0:
            pi_rate = 0.0
    elif t_pi < lo:
        t_pi = lo
        if err < 0.0:
            pi_rate = 0.0
    if replaying and p[P_RP_TE] > 0.5:
        t_em = np.interp(t, replay[0], replay[2])
        pi_rate = 0.0
    elif locked:
        pi_rate = 0.0
        demand = pedal_torque(t_full, t_drag, pedal, p[P_E_PEXP])
        w = _clip01((t - t_lock) / p[P_TBLEND])
        t_em = t_pi + (demand - t_pi) * w
    else:
        t_em = t_pi
    return pedal, t_em, tc1, fn1, brake, pi_rate, w_target


@dataclass(frozen=True)
class ReplayInputs:
    """Measured inputs that drive a simulation instead of the default strategy.

    Attributes
    ----------
    t
        Sample times [s] in simulation time (0 = start of the simulation), increasing.
    accelerator_pedal
        Pedal [1] at ``t``, or ``None`` to use the default strategy's pedal.
    engine_torque
        Mean engine torque [N·m] at ``t`` as an ECU reports it (the model adds the firing
        harmonics and the reciprocating inertia torque), or ``None`` to
        use the engine speed controller / driver demand.
    clutch1_torque
        Clutch-1 torque capacity [N·m] at ``t`` as a TCU reports it (its commanded torque:
        the friction torque while slipping; a locked clutch holds up to μ_s/μ_k of it), or
        ``None``.
    engine_speed0
        Engine speed at t = 0 [rad/s], or ``None`` for idle.
    clutch1_pressure
        Clutch-1 actuator pressure [Pa] at ``t``, used when ``clutch1_torque`` is ``None``
        (converted with the clutch's actuator area, kiss pressure and friction).
    brake
        Brake application [1] at ``t``: the fraction of the driver's holding torque
        ``driver.brake_torque`` the service brakes apply (1 held, 0 released), or ``None`` to
        release the brake from the pedal onset (:func:`brake_application` builds it from a
        logged brake signal).
    gear
        Engaged gear [1] at ``t`` as the TCU logs it, or ``None`` for the shift schedule
        (:mod:`dctval.model.shift` starts each shift its nominal duration before the logged
        gear changes).
    """

    t: np.ndarray
    accelerator_pedal: np.ndarray | None = None
    engine_torque: np.ndarray | None = None
    clutch1_torque: np.ndarray | None = None
    engine_speed0: float | None = None
    clutch1_pressure: np.ndarray | None = None
    brake: np.ndarray | None = None
    gear: np.ndarray | None = None

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=np.float64)
        if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
            raise InputError(None, "replay times must be an increasing 1-D array of ≥ 2 samples")
        object.__setattr__(self, "t", t)
        for name in ("accelerator_pedal", "engine_torque", "clutch1_torque", "clutch1_pressure",
                     "brake", "gear"):
            v = getattr(self, name)
            if v is not None:
                v = np.asarray(v, dtype=np.float64)
                if v.shape != t.shape:
                    raise InputError(None, f"replay {name} has {v.size} samples for {t.size} "
                                     "times")
                if not np.all(np.isfinite(v)):
                    raise InputError(None, f"replay {name} holds non-finite values")
                object.__setattr__(self, name, v)
        if self.brake is not None and (self.brake.min() < 0.0 or self.brake.max() > 1.0):
            raise InputError(None, "replay brake application must lie within 0…1, got "
                             f"{self.brake.min():g}…{self.brake.max():g}")
        if self.gear is not None and (self.gear.min() < 0.5 or self.gear.max() > 9.5):
            raise InputError(None, "replay gear must hold forward gears 1…9, got "
                             f"{self.gear.min():g}…{self.gear.max():g}")

    def pedal_onset(self, threshold: float = 0.05) -> float:
        """First time [s] the pedal exceeds ``threshold`` [1]; 0 without a pedal."""
        if self.accelerator_pedal is None:
            return 0.0
        above = np.nonzero(self.accelerator_pedal > threshold)[0]
        return float(self.t[above[0]]) if above.size else float(self.t[-1])

    def clutch_torque(self, clutch=None) -> np.ndarray | None:
        """Clutch-1 torque command [N·m]: given, or from the actuator pressure via ``clutch``.

        ``clutch`` is a :class:`~dctval.model.params.ClutchParams`; pressure p [Pa] gives
        T = μ_k (p − p_kiss) A R_eff z.
        """
        if self.clutch1_torque is not None:
            return self.clutch1_torque
        if self.clutch1_pressure is None or clutch is None:
            return None
        force = np.minimum(clutch.clamp_force(self.clutch1_pressure), clutch.max_normal_force)
        return clutch.mu_kinetic * force * clutch.effective_radius * clutch.surfaces

    def brake_held_at_start(self) -> bool | None:
        """Whether the replayed brake holds the car at t = 0 (``None``: no brake replayed)."""
        return None if self.brake is None else bool(self.brake[0] > 0.0)

    def as_array(self, clutch=None) -> np.ndarray:
        """The replay table for the kernel.

        Rows: t [s], pedal [1], engine torque [N·m], clutch-1 torque [N·m], and a 5th row, the
        brake application [1], only when the brake is replayed (4 rows: the kernel releases
        the brake from the pedal onset).
        """
        z = np.zeros_like(self.t)
        rows = [self.t] + [z if v is None else v for v in
                           (self.accelerator_pedal, self.engine_torque,
                            self.clutch_torque(clutch))]
        if self.brake is not None:
            rows.append(self.brake)
        return np.ascontiguousarray(np.vstack(rows))


def pedal_onset_time(t: np.ndarray, pedal: np.ndarray, level: float = 0.01) -> float | None:
    """When the pedal starts to rise [s], back-extrapolated from its first rising samples.

    The first sample above the standing value (``pedal[0]``) + ``level`` [1] and the next one
    give the tip-in's slope; the line through them is followed back to the standing value.
    On a CAN log at 10 ms with a 0.4 % pedal step this finds a 3 /s tip-in within ~1 ms,
    where the first sample above a threshold is up to a cycle (plus threshold / slope) late.

    Parameters
    ----------
    t
        Sample times [s], increasing.
    pedal
        Accelerator pedal [1].
    level
        Rise above the standing value that counts as the tip-in [1].

    Returns
    -------
    float or None
        The onset [s], within the interval between the last standing sample and the first
        rising one; ``None`` when the pedal never rises (or is already up at the first sample).
    """
    t = np.asarray(t, dtype=np.float64)
    p = np.asarray(pedal, dtype=np.float64)
    if p.size < 2:
        return None
    idle = p[0]
    above = np.flatnonzero(p > idle + level)
    if above.size == 0 or above[0] == 0:
        return None
    i = int(above[0])
    standing = np.flatnonzero(p[:i] <= idle + 1e-9)
    j = int(standing[-1]) if standing.size else i - 1
    k0, k1 = (i, i + 1) if i + 1 < p.size and p[i + 1] > p[i] else (j, i)
    slope = (p[k1] - p[k0]) / (t[k1] - t[k0])
    if not slope > 0:
        return float(t[j])
    return float(min(max(t[i] - (p[i] - idle) / slope, t[j]), t[i]))


def is_switch(values: np.ndarray) -> bool:
    """Whether a brake signal is a two-state switch (every sample 0 or 1)."""
    v = np.asarray(values, dtype=np.float64)
    return bool(v.size) and bool(np.all((v == 0.0) | (v == 1.0)))


def brake_application(t_brake: np.ndarray, brake: np.ndarray, t: np.ndarray, *,
                      brake_release: float = 0.2, pedal_onset: float | None = None
                      ) -> np.ndarray:
    """Brake application [1] at the times ``t`` [s] from a logged brake signal.

    * A **continuous** signal (an application fraction, e.g. brake pressure over the holding
      pressure) is interpolated linearly and clipped to 0…1.
    * A **brake light switch** (every sample 0 or 1) only says that the release was over (or
      under way) by the time it opened, to within its message cycle (20 ms for an ESP) —
      where in the release a switch opens depends on its adjustment. The release is rebuilt
      as the driver's linear ramp over ``brake_release`` [s]. When the switch opens within
      the release that starts at ``pedal_onset`` [s] (between the onset and onset +
      ``brake_release`` + one cycle), the driver moved the foot from the brake to the
      accelerator, and the ramp starts at the pedal onset, which the pedal's 10 ms samples
      time to ~1 ms. Otherwise (no pedal, or the brake was let go well before or after the
      tip-in) the ramp ends at the opening (the midpoint between the last pressed and the
      first released sample). Closings are applied at once (held).

    Parameters
    ----------
    t_brake, brake
        Logged sample times [s] and brake values [1].
    t
        Times [s] to return the application at.
    brake_release
        Duration of the driver's release [s].
    pedal_onset
        Onset of the tip-in [s] (:func:`pedal_onset_time`), if known.

    Returns
    -------
    ndarray
        Brake application [1] at ``t``.
    """
    tb = np.asarray(t_brake, dtype=np.float64)
    v = np.clip(np.asarray(brake, dtype=np.float64), 0.0, 1.0)
    t = np.asarray(t, dtype=np.float64)
    if not is_switch(v):
        return np.clip(np.interp(t, tb, v), 0.0, 1.0)
    idx = np.clip(np.searchsorted(tb, t, side="right") - 1, 0, v.size - 1)
    app = v[idx].copy()
    release = max(float(brake_release), 1e-6)
    for k in np.flatnonzero((v[:-1] == 1.0) & (v[1:] == 0.0)) + 1:
        lo, hi = tb[k - 1], tb[k]
        end = 0.5 * (lo + hi)
        if pedal_onset is not None and pedal_onset <= hi and lo <= pedal_onset + release + (
                hi - lo):
            end = pedal_onset + release
        # the ramp replaces the held switch state from its start until the later of its end
        # and the first released sample
        sel = (t >= end - release) & (t < max(hi, end))
        app[sel] = np.clip((end - t[sel]) / release, 0.0, 1.0)
    return app


def replay_inputs_from_recording(rec, t_start: float, t_end: float, *,
                                 brake_release: float = 0.2) -> ReplayInputs:
    """Replay inputs cut from a recording between ``t_start`` and ``t_end`` [s].

    Uses the canonical quantities ``accelerator_pedal``, ``engine_torque`` (the ECU's mean
    torque; the model adds the firing harmonics itself), ``clutch1_torque`` (the TCU's torque
    capacity, so a locked clutch stays locked while the capacity exceeds the torque it must
    carry) or else ``clutch1_pressure``, ``brake`` (rebuilt by :func:`brake_application`, the
    switch's release ramp lasting ``brake_release`` [s], e.g. ``params.driver.brake_release``)
    ``gear`` (held from sample to sample, not interpolated; samples below 1 — neutral or an
    invalid value — take the next valid gear) and ``engine_speed`` at ``t_start``, when the
    recording has them. Times are shifted so
    ``t_start`` ↦ 0 and resampled at 1 kHz (linear interpolation between the logged samples).
    """
    if not t_end > t_start:
        raise InputError(None, f"replay window must have t_end > t_start, got {t_start}…{t_end}")
    t_abs = t_start + np.arange(int(round((t_end - t_start) * 1000.0)) + 1) / 1000.0
    values: dict[str, np.ndarray | None] = {}
    for quantity in ("accelerator_pedal", "engine_torque", "clutch1_torque", "clutch1_pressure"):
        if rec.has_quantity(quantity):
            sig = rec.quantity(quantity)
            values[quantity] = np.interp(t_abs, sig.t, sig.values.astype(np.float64))
        else:
            values[quantity] = None
    if values["clutch1_torque"] is not None:
        values["clutch1_pressure"] = None      # the torque is the more direct input
    if all(v is None for v in values.values()):
        raise DctvalError("the recording has none of accelerator_pedal, engine_torque, "
                          "clutch1_torque, clutch1_pressure: nothing to replay")
    brake = None
    if rec.has_quantity("brake"):
        onset = None
        if rec.has_quantity("accelerator_pedal"):
            pedal = rec.quantity("accelerator_pedal")
            onset = pedal_onset_time(pedal.t, pedal.values)
        sig = rec.quantity("brake")
        brake = brake_application(sig.t, sig.values, t_abs, brake_release=brake_release,
                                  pedal_onset=onset)
    gear = None
    if rec.has_quantity("gear"):
        sig = rec.quantity("gear")
        g = np.round(sig.values.astype(np.float64))
        valid = np.isfinite(g) & (g >= 1) & (g <= 9)
        if valid.any():
            tg, g = sig.t[valid], g[valid]
            k = np.clip(np.searchsorted(tg, t_abs, side="right") - 1, 0, g.size - 1)
            gear = g[k]
    w0 = None
    if rec.has_quantity("engine_speed"):
        sig = rec.quantity("engine_speed")
        w0 = float(np.interp(t_start, sig.t, sig.values.astype(np.float64)))
    return ReplayInputs(t_abs - t_start, values["accelerator_pedal"], values["engine_torque"],
                        values["clutch1_torque"], w0, values["clutch1_pressure"], brake, gear)
