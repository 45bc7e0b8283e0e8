"""Thresholds and windows of launch detection and launch KPIs, in one frozen dataclass.

Every number is SI. Pass a :class:`LaunchConfig` explicitly (no global configuration);
``dataclasses.replace(DEFAULT_CONFIG, lockup_slip=3.0)`` changes one field.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class LaunchConfig:
    """Settings of launch detection and launch KPIs.

    Attributes
    ----------
    pedal_threshold
        Accelerator pedal above which a launch starts [1, fraction 0…1].
    clutch_torque_threshold
        Launch-clutch torque above which a launch starts when no pedal is logged [N·m].
    standstill_speed
        Vehicle speed below which the car counts as standing [m/s].
    lockup_slip
        Clutch slip |master − slave| below which the clutch counts as closed [rad/s]
        (2 rad/s ≈ 19 rpm).
    lockup_hold
        How long the slip must stay below ``lockup_slip`` to count as lock-up [s].
    lockup_min_speed
        Slave speed the clutch must have reached for lock-up to count [rad/s]; keeps an
        engine stall (both speeds zero) from being taken as lock-up.
    max_launch_duration
        A launch that has not locked up after this long ends without lock-up [s].
    restop_hold
        How long the car must stand again (below ``standstill_speed``) before lock-up for the
        launch to end there without lock-up [s]; shorter dips under the standstill speed are
        part of the launch (hysteresis).
    launch_clutch
        Which clutch launches the car: 1 (odd gears, the usual) or 2.
    detect_rate
        Rate of the common time grid that detection resamples onto [Hz].
    jerk_cutoff
        Cut-off of the zero-phase low-pass applied to acceleration before differentiating
        [Hz]. The default 100 Hz keeps the engine's order-2 content at 50–60 Hz (1500–1800 rpm)
        within 2 % (4th-order Butterworth run forward and backward).
    jerk_filter_order
        Order of that Butterworth low-pass (the forward–backward response is its square).
    jerk_end_window
        Length of the window after lock-up in which the paper's "maximum jerk upon completion
        of starting" is taken (``max_jerk_x_end``, ``max_jerk_z_end``) [s].
    comfort_tail
        Time after lock-up that comfort values (ISO 2631-1) still include [s].
    engine_inertia
        Engine-side inertia up to the clutch master, for the clutch torque estimate
        T_c = T_e − J·dω/dt [kg·m²] (0.2 kg·m² after the MathWorks Simscape DCT example).
    speed_derivative_cutoff
        Low-pass before differentiating engine speed for that estimate [Hz].
    accel_rise_threshold
        Longitudinal acceleration rise above the standstill level that counts as the car's
        response to the pedal (response delay) [m/s²].
    kick_window
        Window after the response in which the initial kick (first acceleration peak) is
        sought [s].
    shuffle_band
        Band of the driveline shuffle (first torsional mode) [Hz].
    shuffle_tail
        Time after lock-up that the shuffle analysis still includes [s].
    shuffle_min_amplitude
        Smallest oscillation reported as shuffle [m/s²] (0.015 m/s²: the peak weighted
        vibration half of alert persons just perceive, ISO 2631-1:1997 Annex C.3).
    shuffle_settle
        Start of the shuffle window left out of its analysis [s]: the lock-up's own jerk step,
        smeared by the 24 Hz low-pass (±20 ms) and the lock-up detection (≈20 ms).
    tyre_radius
        Dynamic rolling radius, to turn wheel speed [m/s] into wheel rotation [Hz] [m].
    ratio_tolerance
        Relative band within which engine speed / driven-wheel speed counts as settled (lock-up
        without clutch speeds) [1]; 1.5 % of 160 rad/s is 2.4 rad/s of slip, close to
        ``lockup_slip``.
    ratio_hold
        How long that ratio must stay within the band [s].
    ratio_speed_change
        Least relative change of the wheel speed over the ``ratio_hold`` window for a settled
        ratio to count: a constant ratio proves a closed clutch only while the speeds change
        (a creep at constant speed and idle engine speed has one too) [1].
    ratio_min_speed
        Wheel speed below which the ratio is not formed (quantisation of a 0.01 km/h speed is
        0.3 % at 1 m/s) [m/s].
    ratio_smoothing
        Moving-average length of the ratio before the settling test [s].
    rollback_window
        A pedal onset still starts a launch when the car stood within this time before it and
        has only crept or rolled back since (an unsigned wheel speed reads a roll-back on a
        hill as forward speed) [s].
    rollback_speed
        The fastest such creep or roll-back [m/s].
    liftoff_hold
        Without any lock-up evidence a launch ends where the pedal is released, if it stays
        released this long (a driver lifting off and pressing again is one launch) [s].
    jerk_noise
        Largest RMS jerk that the quantisation of the jerk's source signal may contribute; the
        jerk's band limit is chosen so that it stays below [m/s³].
    jerk_min_band
        Lowest band limit chosen for the jerk, whatever the resolution [Hz].
    kickdown_pedal
        A downshift with the accelerator pedal at or above this fraction (within
        ``kickdown_window`` before it) is a kickdown [1].
    kickdown_window
        Look-back for the kickdown pedal [s].
    shift_ratio_tolerance
        Relative band around the old / new overall ratio for the duration of a shift [1].
    """

    pedal_threshold: float = 0.05
    clutch_torque_threshold: float = 5.0
    standstill_speed: float = 0.3
    lockup_slip: float = 2.0
    lockup_hold: float = 0.1
    lockup_min_speed: float = 10.0
    max_launch_duration: float = 10.0
    restop_hold: float = 0.5
    launch_clutch: int = 1
    detect_rate: float = 1000.0
    jerk_cutoff: float = 100.0
    jerk_filter_order: int = 4
    jerk_end_window: float = 0.5
    comfort_tail: float = 0.5
    engine_inertia: float = 0.2
    speed_derivative_cutoff: float = 20.0
    accel_rise_threshold: float = 0.2
    kick_window: float = 0.5
    shuffle_band: tuple[float, float] = (2.0, 8.0)
    shuffle_tail: float = 1.0
    shuffle_min_amplitude: float = 0.015
    shuffle_settle: float = 0.05
    tyre_radius: float = 0.312
    ratio_tolerance: float = 0.015
    ratio_hold: float = 0.3
    ratio_speed_change: float = 0.04
    ratio_min_speed: float = 0.5
    ratio_smoothing: float = 0.06
    rollback_window: float = 3.0
    rollback_speed: float = 1.5
    liftoff_hold: float = 1.0
    jerk_noise: float = 0.3
    jerk_min_band: float = 2.0
    kickdown_pedal: float = 0.8
    kickdown_window: float = 1.0
    shift_ratio_tolerance: float = 0.03

    def __post_init__(self) -> None:
        for name in ("lockup_slip", "lockup_hold", "max_launch_duration", "restop_hold",
                     "detect_rate", "jerk_cutoff", "jerk_end_window", "engine_inertia",
                     "tyre_radius", "ratio_tolerance", "ratio_hold", "jerk_noise",
                     "jerk_min_band", "shift_ratio_tolerance"):
            if not getattr(self, name) > 0:
                raise ValueError(f"LaunchConfig.{name} must be positive")
        if not (self.shuffle_min_amplitude >= 0 and 0 <= self.shuffle_settle < self.shuffle_tail):
            raise ValueError("LaunchConfig.shuffle_min_amplitude must be ≥ 0 and shuffle_settle "
                             "within [0, shuffle_tail)")
        if self.launch_clutch not in (1, 2):
            raise ValueError("LaunchConfig.launch_clutch must be 1 or 2")
        lo, hi = self.shuffle_band
        if not 0 < lo < hi:
            raise ValueError("LaunchConfig.shuffle_band must be (low, high) with 0 < low < high")


#: The defaults.
DEFAULT_CONFIG = LaunchConfig()
