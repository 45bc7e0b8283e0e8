"""Vehicle parameters of the coupled DCT launch model: frozen dataclasses per subsystem.

Every value is SI ([kg], [kg·m²], [m], [N/m], [N·s/m], [N·m/rad], [rad/s] …). The bundled
preset ``presets/compact_dct.toml`` describes a 1.5 L turbo compact car with a 7-speed dry DCT
(the paper's test car; its Table 1 is not public, so each value's source is given in the TOML).
A user TOML overrides any subset of it::

    [clutch]
    mu_kinetic = 0.28

:func:`load_params` raises :class:`~dctval.core.errors.InputError` naming the key for an unknown
table or key, a wrong type, a negative stiffness/mass/damping, or a missing table in the preset.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from dctval.core.resources import preset_dir

PRESET_DIR = preset_dir()
DEFAULT_PRESET = PRESET_DIR / "compact_dct.toml"


@dataclass(frozen=True)
class EngineParams:
    """Engine (paper eq. 1): mean torque map, firing harmonics, crank-slider inertia.

    Attributes
    ----------
    inertia
        Crank train inertia (crankshaft, rods' rotating part, pulley) [kg·m²].
    idle_speed
        Idle speed [rad/s].
    map_speed
        Speeds of the torque map [rad/s], increasing.
    full_load_torque
        Full-load mean torque at ``map_speed`` [N·m].
    drag_torque
        Motored (zero-pedal) mean torque at ``map_speed`` [N·m], ≤ 0.
    pedal_exponent
        Shape of the part-load map: T = T_drag + (T_full − T_drag)·pedal^exponent [1].
    harmonic_orders
        Orders n of the gas-torque harmonics (2 = firing order of a 4-cylinder 4-stroke) [1].
    harmonic_amplitudes
        A_n relative to the mean torque [1].
    harmonic_phases
        φ_n [rad].
    cylinders
        Number of cylinders (inline, 4-stroke).
    reciprocating_mass
        Oscillating mass per cylinder (piston, pin, rod small end) m₂ [kg].
    crank_radius
        Crank radius r [m].
    rod_ratio
        λ = r / l [1].
    installation_angle
        Tilt of the cylinder axis from vertical in the x–z plane [rad] (θ of eq. 20).
    force_point
        Where the free reciprocating forces act, relative to the powertrain CG (x, y, z) [m]
        (centre between cylinders 2 and 3; A of eq. 20 is its lateral offset).
    speed_kp
        Engine speed controller proportional gain [N·m·s/rad].
    speed_ki
        Integral gain [N·m/rad].
    """

    inertia: float
    idle_speed: float
    map_speed: tuple[float, ...]
    full_load_torque: tuple[float, ...]
    drag_torque: tuple[float, ...]
    pedal_exponent: float
    harmonic_orders: tuple[float, ...]
    harmonic_amplitudes: tuple[float, ...]
    harmonic_phases: tuple[float, ...]
    cylinders: int
    reciprocating_mass: float
    crank_radius: float
    rod_ratio: float
    installation_angle: float
    force_point: tuple[float, ...]
    speed_kp: float
    speed_ki: float

    _signed: ClassVar[tuple[str, ...]] = ("drag_torque", "harmonic_phases", "installation_angle",
                                          "force_point")


@dataclass(frozen=True)
class DMFParams:
    """Dual-mass flywheel (paper eq. 2, Fig. 1): three-stage stiffness with an end stop.

    Attributes
    ----------
    primary_inertia
        I_f1 [kg·m²] (engine side, with the starter ring).
    secondary_inertia
        I_f2 [kg·m²] (with the dual-clutch housing: the clutch master side).
    stiffness
        Stage stiffnesses K₂ = (k₁, k₂, k_stop) [N·m/rad].
    stage_angles
        Twist where stage 2 and the end stop begin (φ₁, φ₂) [rad].
    damping
        C₂ [N·m·s/rad].
    hysteresis_torque
        Friction torque of the arc springs in their guides [N·m]: the hysteresis of the DMF's
        torque–twist curve (:func:`~dctval.model.dmf.dmf_hysteresis_torque`).
    hysteresis_speed
        Twist rate over which that friction reverses (tanh width) [rad/s].
    """

    primary_inertia: float
    secondary_inertia: float
    stiffness: tuple[float, ...]
    stage_angles: tuple[float, ...]
    damping: float
    hysteresis_torque: float
    hysteresis_speed: float

    _signed: ClassVar[tuple[str, ...]] = ()


@dataclass(frozen=True)
class ClutchParams:
    """The two dry clutches (odd = clutch 1, even = clutch 2).

    Attributes
    ----------
    mu_kinetic, mu_static
        Friction coefficients while slipping / the static limit when locked [1].
    outer_radius, inner_radius
        Friction lining radii [m]; effective radius 2/3·(r_o³ − r_i³)/(r_o² − r_i²).
    surfaces
        Friction surfaces per clutch [1].
    max_normal_force
        Largest clamp force the actuator can apply [N].
    actuator_area
        Effective area of the hydraulic actuator including its lever ratio [m²]: the clamp
        force is (p − p_kiss)·area for an actuator pressure p [Pa].
    kiss_pressure
        Pressure that just overcomes the release springs [Pa].
    disc_inertia
        (clutch 1, clutch 2) disc (slave) inertias [kg·m²].
    friction_slip_gradient
        Relative change of the kinetic friction coefficient per ``friction_reference_slip``
        of slip speed [1] (:func:`~dctval.model.clutch.friction_coefficient`; < 0 is the root
        of judder).
    friction_reference_slip
        Slip speed at which ``mu_kinetic`` holds [rad/s].
    """

    mu_kinetic: float
    mu_static: float
    outer_radius: float
    inner_radius: float
    surfaces: int
    max_normal_force: float
    actuator_area: float
    kiss_pressure: float
    disc_inertia: tuple[float, ...]
    friction_slip_gradient: float
    friction_reference_slip: float

    _signed: ClassVar[tuple[str, ...]] = ("friction_slip_gradient",)

    @property
    def effective_radius(self) -> float:
        """Effective friction radius [m] (uniform pressure)."""
        ro, ri = self.outer_radius, self.inner_radius
        return 2.0 / 3.0 * (ro**3 - ri**3) / (ro**2 - ri**2)

    def clamp_force(self, pressure):
        """Clamp force [N] for actuator pressure(s) [Pa] (0 below the kiss pressure)."""
        import numpy as np

        return np.maximum(np.asarray(pressure, dtype=float) - self.kiss_pressure, 0.0) * (
            self.actuator_area)

    def pressure(self, normal_force):
        """Actuator pressure [Pa] that gives the clamp force(s) [N] (0 for an open clutch)."""
        import numpy as np

        f = np.asarray(normal_force, dtype=float)
        return np.where(f > 0.0, f / self.actuator_area + self.kiss_pressure, 0.0)

    def capacity(self, normal_force: float, static: bool = False) -> float:
        """Friction torque capacity μ·F·R_eff·z [N·m] for a clamp force [N]."""
        mu = self.mu_static if static else self.mu_kinetic
        return mu * normal_force * self.effective_radius * self.surfaces


@dataclass(frozen=True)
class MeshParams:
    """One gear mesh (paper eqs. 3–5).

    Attributes
    ----------
    teeth_pinion, teeth_wheel
        Z₁, Z₂ [1]; the ratio is Z₂/Z₁.
    pinion_radius
        Base radius of the pinion [m]; the wheel's is pinion_radius·Z₂/Z₁.
    single_tooth_stiffness
        k_s [N/m].
    contact_ratio
        Transverse contact ratio ε_α (1 < ε_α < 2) [1].
    damping_ratio
        ζ of eq. 5 [1].
    harmonics
        Number of Fourier terms of the stiffness [1].
    phase
        γ₁₂ [rad].
    """

    teeth_pinion: int
    teeth_wheel: int
    pinion_radius: float
    single_tooth_stiffness: float
    contact_ratio: float
    damping_ratio: float
    harmonics: int
    phase: float

    _signed: ClassVar[tuple[str, ...]] = ("phase",)

    @property
    def ratio(self) -> float:
        """Speed ratio Z₂/Z₁ [1]."""
        return self.teeth_wheel / self.teeth_pinion

    @property
    def wheel_radius(self) -> float:
        """Base radius of the wheel [m]."""
        return self.pinion_radius * self.ratio


@dataclass(frozen=True)
class GearParams:
    """The gear train of Fig. 6: 1st on clutch 1, 2nd pre-selected on clutch 2, two final drives.

    Attributes
    ----------
    first, second
        The engaged 1st and pre-selected 2nd gear meshes (input shaft → output shaft).
    third
        3rd gear on input shaft 1 → output shaft 1 (selected by the synchroniser when the
        shift strategy pre-selects it, :mod:`dctval.model.shift`).
    final1, final2
        Final-drive meshes of output shafts 1 and 2 onto the differential ring gear.
    input_inertia
        (input shaft 1, input shaft 2) with their pinions [kg·m²].
    output_inertia
        (output shaft 1, output shaft 2) with their gear wheels [kg·m²].
    differential_inertia
        Ring gear and differential [kg·m²].
    """

    first: MeshParams
    second: MeshParams
    third: MeshParams
    final1: MeshParams
    final2: MeshParams
    input_inertia: tuple[float, ...]
    output_inertia: tuple[float, ...]
    differential_inertia: float

    _signed: ClassVar[tuple[str, ...]] = ()


@dataclass(frozen=True)
class DrivelineParams:
    """Input shafts, half shafts and wheels (eq. 24).

    Attributes
    ----------
    input_shaft_stiffness
        Torsional stiffness k₄, k₅ of input shafts 1 and 2 between disc and pinion [N·m/rad].
    input_shaft_damping
        Their damping [N·m·s/rad].
    halfshaft_stiffness
        Torsional stiffness k₉ of each half shaft [N·m/rad].
    halfshaft_damping
        c₁₀ of each half shaft [N·m·s/rad].
    wheel_inertia
        Spin inertia of one wheel with tyre [kg·m²].
    backlash
        Total lash of the driveline between the gearbox and each wheel, lumped in the half
        shaft [rad] (:func:`~dctval.model.wheel.backlash_twist`).
    """

    input_shaft_stiffness: tuple[float, ...]
    input_shaft_damping: tuple[float, ...]
    halfshaft_stiffness: float
    halfshaft_damping: float
    wheel_inertia: float
    backlash: float

    _signed: ClassVar[tuple[str, ...]] = ()


@dataclass(frozen=True)
class MountParams:
    """The powertrain as a 6-DOF rigid body on three mounts (eqs. 6–12, 19–23).

    Attributes
    ----------
    mass
        Powertrain mass m_p (engine + DCT) [kg].
    inertia
        Inertia tensor about its CG (Ixx, Iyy, Izz, Ixy, Iyz, Izx) [kg·m²].
    cg
        Powertrain CG relative to the body CG (x forward, y left, z up) [m].
    positions
        Mount points relative to the powertrain CG, one (x, y, z) per mount [m].
    stiffness
        Per-axis stiffness (k_u, k_v, k_w) per mount [N/m].
    damping
        Per-axis damping (c_u, c_v, c_w) per mount [N·s/m].
    end_stop_gap
        Deflection at which each mount's end stop (snubber) starts [m].
    end_stop_stiffness
        Cubic coefficient of the progressive end stop, F = k_e (|Δ| − gap)³ [N/m³].
    """

    mass: float
    inertia: tuple[float, ...]
    cg: tuple[float, ...]
    positions: tuple[tuple[float, ...], ...]
    stiffness: tuple[tuple[float, ...], ...]
    damping: tuple[tuple[float, ...], ...]
    end_stop_gap: float
    end_stop_stiffness: float

    _signed: ClassVar[tuple[str, ...]] = ("inertia", "cg", "positions")


@dataclass(frozen=True)
class BodyParams:
    """Vehicle body (sprung mass without the powertrain), eqs. 26, 29–32.

    Attributes
    ----------
    mass
        Body mass m_b (with driver, without powertrain and wheels) [kg].
    pitch_inertia
        I_b about the body CG [kg·m²].
    wheelbase
        a + b [m].
    cg_to_front
        a: horizontal distance body CG → front axle [m].
    cg_height
        Body CG height above the road at rest [m].
    sensor
        Accelerometer position relative to the body CG (x, z) [m].
    drag_coefficient, frontal_area, air_density
        Aerodynamic drag C_d [1], A [m²], ρ [kg/m³].
    rolling_resistance
        f_r [1].
    """

    mass: float
    pitch_inertia: float
    wheelbase: float
    cg_to_front: float
    cg_height: float
    sensor: tuple[float, ...]
    drag_coefficient: float
    frontal_area: float
    air_density: float
    rolling_resistance: float

    _signed: ClassVar[tuple[str, ...]] = ("sensor",)


@dataclass(frozen=True)
class SuspensionParams:
    """Four wheels on springs/dampers with longitudinal compliance (eqs. 25, 27, 28).

    Attributes
    ----------
    unsprung_mass
        (front, rear) mass per wheel [kg].
    spring
        (front, rear) vertical wheel rate k_z [N/m].
    damper
        (front, rear) vertical damping c_z [N·s/m].
    longitudinal_stiffness
        (front, rear) fore-aft compliance k_x [N/m].
    longitudinal_damping
        (front, rear) c_x [N·s/m].
    """

    unsprung_mass: tuple[float, ...]
    spring: tuple[float, ...]
    damper: tuple[float, ...]
    longitudinal_stiffness: tuple[float, ...]
    longitudinal_damping: tuple[float, ...]

    _signed: ClassVar[tuple[str, ...]] = ()


@dataclass(frozen=True)
class TyreParams:
    """Radial-spring tyre (eqs. 13–14) and transient longitudinal slip.

    Attributes
    ----------
    radius
        Unloaded radius R [m].
    elements
        N_t radial elements over the lower half circle [1].
    vertical_stiffness
        Secant vertical stiffness at the nominal load [N/m] (sets k_R).
    vertical_damping
        Vertical damping [N·s/m] (sets c_R).
    nominal_load
        Load at which ``vertical_stiffness`` holds [N].
    relaxation_length
        σ of the transient slip [m].
    low_speed_damping
        Damping of the tyre's longitudinal deflection at standstill [N·s/m].
    """

    radius: float
    elements: int
    vertical_stiffness: float
    vertical_damping: float
    nominal_load: float
    relaxation_length: float
    low_speed_damping: float

    _signed: ClassVar[tuple[str, ...]] = ()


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


@dataclass(frozen=True)
class ShiftParams:
    """The TCU's shift strategy (:mod:`dctval.model.shift`): schedule, phases, synchronisers.

    Attributes
    ----------
    max_gear
        Highest gear the schedule uses (1: a first-gear-only launch, the paper's runs; 2 or 3).
    schedule_pedal
        Pedal positions [1] of the schedule's columns (increasing).
    upshift_speed
        Rows 1→2, 2→3: vehicle speed [m/s] above which the TCU upshifts, over pedal.
    downshift_speed
        Rows 2→1, 3→2: vehicle speed [m/s] below which it downshifts (kickdown at high pedal).
    torque_phase_time
        Duration of the torque phase [s]: the off-going clutch's capacity ramps down while the
        on-coming's ramps up.
    inertia_phase_time
        Target duration of the inertia phase [s]: the on-coming clutch slips the engine to the
        new gear's speed.
    clamp_time
        Ramp of the on-coming clutch to full clamp (and of the engine torque back) [s].
    torque_reserve
        Off-going clutch capacity over the engine torque during the torque phase [1] (> 1:
        the off-going clutch stays locked until it hands over: no flare).
    torque_cut
        Engine torque intervention during an upshift's inertia phase: fraction of the demand
        taken away [1].
    speed_gain
        Gain of the clutch torque on the engine-speed error in the inertia phase [N·m·s/rad].
    min_interval
        Least time between the end of one shift and the start of the next [s].
    synchro_torque
        Friction torque of a synchroniser cone pre-selecting a gear on the idle shaft [N·m].
    synchro_tolerance
        Slip speed under which the synchroniser's dog engages [rad/s].
    """

    max_gear: int
    schedule_pedal: tuple[float, ...]
    upshift_speed: tuple[tuple[float, ...], ...]
    downshift_speed: tuple[tuple[float, ...], ...]
    torque_phase_time: float
    inertia_phase_time: float
    clamp_time: float
    torque_reserve: float
    torque_cut: float
    speed_gain: float
    min_interval: float
    synchro_torque: float
    synchro_tolerance: float

    _signed: ClassVar[tuple[str, ...]] = ()


@dataclass(frozen=True)
class NumericsParams:
    """Integration settings.

    Attributes
    ----------
    step
        Fixed RK4 step [s] (chosen by the convergence test, see tests/model).
    """

    step: float

    _signed: ClassVar[tuple[str, ...]] = ()


@dataclass(frozen=True)
class VehicleParams:
    """All parameters of the coupled model, one frozen dataclass per subsystem.

    Attributes
    ----------
    source
        Files the parameters were read from (preset first).
    sha256
        SHA-256 over the bytes of those files.
    """

    engine: EngineParams
    dmf: DMFParams
    clutch: ClutchParams
    gears: GearParams
    driveline: DrivelineParams
    mounts: MountParams
    body: BodyParams
    suspension: SuspensionParams
    tyre: TyreParams
    driver: DriverParams
    shift: ShiftParams
    numerics: NumericsParams
    source: tuple[str, ...] = ()
    sha256: str = ""

    @property
    def total_mass(self) -> float:
        """Body + powertrain + four wheels [kg]."""
        s = self.suspension.unsprung_mass
        return self.body.mass + self.mounts.mass + 2.0 * (s[0] + s[1])
