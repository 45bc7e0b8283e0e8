"""Packing parameters, surface, road and replay inputs into the arrays of the compiled RHS.

:func:`pack` derives what the right-hand side (:mod:`dctval.model.assembly`) needs from the
frozen parameter dataclasses: inertias, the static preloads of springs and mounts (so the
reference geometry is the car at rest on a level road), the radial-spring tyre's element
stiffness and damping from its vertical stiffness, the mesh stiffness coefficients and damping
(eqs. 3–5), the engine map and harmonics, and the road arrays.
"""

from __future__ import annotations

import numpy as np

from dctval.model.gears import mesh_damping, mesh_stiffness_coefficients
from dctval.model.layout import (
    DF,
    G1,
    G2,
    N_INTERNAL,
    NP,
    O1,
    O2,
    P_A,
    P_ASR_GAIN,
    P_ASR_SLIP,
    P_C1,
    P_C2,
    P_C3,
    P_CDA,
    P_CGX,
    P_CGY,
    P_CGZ,
    P_CL_FMAX,
    P_CL_GAMMA,
    P_CL_MUK,
    P_CL_MUS,
    P_CL_REFF,
    P_CL_SREF,
    P_CL_Z,
    P_CR,
    P_CS1,
    P_CS2,
    P_CX_F,
    P_CX_R,
    P_CZ_F,
    P_CZ_R,
    P_DMF_C,
    P_DMF_K1,
    P_DMF_K2,
    P_DMF_K3,
    P_DMF_PHI1,
    P_DMF_PHI2,
    P_DMF_TH,
    P_DMF_WH,
    P_E_FPX,
    P_E_FPY,
    P_E_FPZ,
    P_E_IDLE,
    P_E_INST,
    P_E_KI,
    P_E_KP,
    P_E_LAM,
    P_E_MREC,
    P_E_NCYL,
    P_E_PEXP,
    P_E_R,
    P_F0_F,
    P_F0_R,
    P_FR,
    P_G,
    P_HCG,
    P_HS_C,
    P_HS_K,
    P_HS_LASH,
    P_HUBZ_F,
    P_HUBZ_R,
    P_I_C1,
    P_I_C2,
    P_I_DF,
    P_I_F1,
    P_I_F2,
    P_I_G1,
    P_I_G2,
    P_I_O1,
    P_I_O2,
    P_I_W,
    P_IB,
    P_KR,
    P_KS1,
    P_KS2,
    P_KX_F,
    P_KX_R,
    P_KZ_F,
    P_KZ_R,
    P_L,
    P_MB,
    P_MF0,
    P_MF1,
    P_MF2,
    P_MP,
    P_MS_GAP,
    P_MS_K,
    P_MW_F,
    P_MW_R,
    P_NT,
    P_PAFTER,
    P_PEDAL,
    P_PRISE,
    P_PSETTLE,
    P_R,
    P_REPLAY,
    P_ROAD_DX,
    P_ROAD_X0,
    P_RP_GEAR,
    P_RP_PEDAL,
    P_RP_TC1,
    P_RP_TE,
    P_SH_CUT,
    P_SH_KP,
    P_SH_MAX,
    P_SH_MINT,
    P_SH_RES,
    P_SH_STOL,
    P_SH_SYNC,
    P_SH_TCL,
    P_SH_TIP,
    P_SH_TTP,
    P_SIGMA,
    P_STATIC,
    P_SX,
    P_SZ,
    P_T0,
    P_TAU_D,
    P_TAUW,
    P_TBLEND,
    P_TBRAKE,
    P_TBREL,
    P_TCLAMP,
    P_TKISS,
    P_TLAUNCH,
    P_TRATE,
    P_WLAUNCH,
    P_ZW_F,
    P_ZW_R,
)
from dctval.model.mounts import inertia_tensor, mount_preloads
from dctval.model.resistance import GRAVITY
from dctval.model.tire import (
    radial_damping_from_vertical,
    radial_stiffness_from_vertical,
    static_deflection,
)

#: (pinion, wheel) inertias of the mesh rows: 1st, 2nd, final drive 1, final drive 2, 3rd
MESH_PAIRS = ((G1, O1), (G2, O2), (O1, DF), (O2, DF), (G1, O1))


class ModelData:
    """Everything the compiled right-hand side needs, packed from parameters and scenario.

    Attributes
    ----------
    p
        Parameter vector (:mod:`dctval.model.layout` ``P_*``).
    arrays
        Tuple of 2-D float64 arrays (``AR_*``).
    inertia
        Inertias [kg·m²] of the 11 rotational DOFs.
    masses
        Masses of the planar DOFs (body x, z, pitch inertia, powertrain 6 …).
    reference
        Reference wheel-centre positions (x [m], z [m]) per wheel.
    """

    def __init__(self, p: np.ndarray, arrays: tuple, inertia: np.ndarray,
                 reference: np.ndarray, pt_inertia: np.ndarray) -> None:
        self.p = p
        self.arrays = arrays
        self.inertia = inertia
        self.reference = reference
        self.pt_inertia = pt_inertia


def _c(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(np.atleast_2d(np.asarray(a, dtype=np.float64)))


def pack(params, surface, road, replay=None, *, static: bool = False) -> ModelData:
    """Pack :class:`~dctval.model.params.VehicleParams`, a surface, a road and replay inputs.

    Parameters
    ----------
    params
        Vehicle parameters.
    surface
        :class:`~dctval.model.surfaces.Surface` (Burckhardt coefficients).
    road
        :class:`~dctval.model.road.RoadProfile`.
    replay
        :class:`~dctval.model.control.ReplayInputs` or ``None``.
    static
        Switch off the engine torque and free forces (static equilibrium, modal analysis).
    """
    e, d, cl, g, dl = params.engine, params.dmf, params.clutch, params.gears, params.driveline
    mo, b, s, ty, dr = params.mounts, params.body, params.suspension, params.tyre, params.driver
    p = np.zeros(NP)
    inertia = np.array([e.inertia + d.primary_inertia, d.secondary_inertia, cl.disc_inertia[0],
                        cl.disc_inertia[1], g.input_inertia[0], g.input_inertia[1],
                        g.output_inertia[0], g.output_inertia[1],
                        g.differential_inertia] + [dl.wheel_inertia] * 4)
    (p[P_I_F1], p[P_I_F2], p[P_I_C1], p[P_I_C2], p[P_I_G1], p[P_I_G2], p[P_I_O1], p[P_I_O2],
     p[P_I_DF]) = inertia[:N_INTERNAL]
    p[P_KS1], p[P_KS2] = dl.input_shaft_stiffness
    p[P_CS1], p[P_CS2] = dl.input_shaft_damping
    p[P_I_W] = dl.wheel_inertia
    p[P_DMF_K1], p[P_DMF_K2], p[P_DMF_K3] = d.stiffness
    p[P_DMF_PHI1], p[P_DMF_PHI2] = d.stage_angles
    p[P_DMF_C] = d.damping
    p[P_DMF_TH], p[P_DMF_WH] = d.hysteresis_torque, d.hysteresis_speed
    p[P_CL_GAMMA], p[P_CL_SREF] = cl.friction_slip_gradient, cl.friction_reference_slip
    p[P_HS_LASH] = dl.backlash
    p[P_MS_GAP], p[P_MS_K] = mo.end_stop_gap, mo.end_stop_stiffness
    p[P_CL_MUK], p[P_CL_MUS] = cl.mu_kinetic, cl.mu_static
    p[P_CL_REFF], p[P_CL_Z] = cl.effective_radius, cl.surfaces
    p[P_CL_FMAX] = cl.max_normal_force
    p[P_HS_K], p[P_HS_C] = dl.halfshaft_stiffness, dl.halfshaft_damping
    p[P_E_PEXP], p[P_E_MREC], p[P_E_R], p[P_E_LAM] = (e.pedal_exponent, e.reciprocating_mass,
                                                      e.crank_radius, e.rod_ratio)
    p[P_E_NCYL], p[P_E_INST] = e.cylinders, e.installation_angle
    p[P_E_FPX], p[P_E_FPY], p[P_E_FPZ] = e.force_point
    p[P_E_KP], p[P_E_KI], p[P_E_IDLE] = e.speed_kp, e.speed_ki, e.idle_speed
    L = b.wheelbase
    a = b.cg_to_front
    p[P_MB], p[P_IB], p[P_A], p[P_L], p[P_HCG] = b.mass, b.pitch_inertia, a, L, b.cg_height
    p[P_SX], p[P_SZ] = b.sensor
    p[P_CDA] = 0.5 * b.air_density * b.drag_coefficient * b.frontal_area
    p[P_FR] = b.rolling_resistance
    p[P_MP] = mo.mass
    p[P_CGX], p[P_CGY], p[P_CGZ] = mo.cg
    p[P_MW_F], p[P_MW_R] = s.unsprung_mass
    p[P_KZ_F], p[P_KZ_R] = s.spring
    p[P_CZ_F], p[P_CZ_R] = s.damper
    p[P_KX_F], p[P_KX_R] = s.longitudinal_stiffness
    p[P_CX_F], p[P_CX_R] = s.longitudinal_damping
    grav = GRAVITY
    p[P_G] = grav
    # static corner loads on a level road: body and powertrain over the axles
    d_pt = a - mo.cg[0]                     # powertrain CG behind the front axle [m]
    front_sprung = b.mass * grav * (L - a) / L + mo.mass * grav * (L - d_pt) / L
    rear_sprung = b.mass * grav * a / L + mo.mass * grav * d_pt / L
    p[P_F0_F], p[P_F0_R] = front_sprung / 2.0, rear_sprung / 2.0
    load_f = p[P_F0_F] + s.unsprung_mass[0] * grav
    load_r = p[P_F0_R] + s.unsprung_mass[1] * grav
    nt = ty.elements
    k_r = radial_stiffness_from_vertical(ty.vertical_stiffness, ty.nominal_load, ty.radius, nt)
    c_r = radial_damping_from_vertical(ty.vertical_damping,
                                       ty.nominal_load / ty.vertical_stiffness, ty.radius, nt)
    zw_f = ty.radius - static_deflection(load_f, ty.radius, nt, k_r)
    zw_r = ty.radius - static_deflection(load_r, ty.radius, nt, k_r)
    p[P_ZW_F], p[P_ZW_R] = zw_f, zw_r
    p[P_HUBZ_F], p[P_HUBZ_R] = zw_f - b.cg_height, zw_r - b.cg_height
    p[P_R], p[P_NT], p[P_KR], p[P_CR] = ty.radius, nt, k_r, c_r
    p[P_SIGMA] = ty.relaxation_length
    c1, c2, c3 = surface.coefficients
    p[P_C1], p[P_C2], p[P_C3] = c1, c2, c3
    slope0 = max(c1 * c2 - c3, 1e-6)          # μ'(0) of the adhesion curve
    p[P_TAU_D] = ty.low_speed_damping * ty.relaxation_length / (ty.nominal_load * slope0)
    p[P_T0], p[P_PEDAL], p[P_PRISE] = dr.launch_delay, dr.pedal, dr.pedal_rise
    p[P_PAFTER], p[P_PSETTLE] = dr.pedal_after_lockup, dr.pedal_settle
    p[P_WLAUNCH], p[P_TAUW] = dr.launch_speed, dr.speed_time_constant
    p[P_TKISS], p[P_TRATE], p[P_TLAUNCH] = (dr.clutch_kiss_torque, dr.clutch_ramp_rate,
                                            dr.clutch_launch_torque)
    p[P_TCLAMP], p[P_TBLEND] = dr.clutch_clamp_time, dr.torque_blend_time
    p[P_TBRAKE], p[P_TBREL] = dr.brake_torque, dr.brake_release
    p[P_ASR_SLIP], p[P_ASR_GAIN] = dr.traction_slip, dr.traction_gain
    sh = params.shift
    p[P_SH_MAX], p[P_SH_TTP], p[P_SH_TIP] = (sh.max_gear, sh.torque_phase_time,
                                             sh.inertia_phase_time)
    p[P_SH_TCL], p[P_SH_RES], p[P_SH_CUT] = sh.clamp_time, sh.torque_reserve, sh.torque_cut
    p[P_SH_KP], p[P_SH_MINT] = sh.speed_gain, sh.min_interval
    p[P_SH_SYNC], p[P_SH_STOL] = sh.synchro_torque, sh.synchro_tolerance
    sched = np.vstack([sh.schedule_pedal, *sh.upshift_speed, *sh.downshift_speed])
    gear_arr = np.array([[0.0], [1.0]])
    positions = np.asarray(mo.positions, dtype=np.float64)
    preload = mount_preloads(positions, mo.mass * grav)
    p[P_MF0], p[P_MF1], p[P_MF2] = preload
    p[P_ROAD_X0], p[P_ROAD_DX] = road.x0, road.dx
    p[P_STATIC] = 1.0 if static else 0.0
    if replay is not None:
        p[P_REPLAY] = 1.0
        p[P_RP_PEDAL] = float(replay.accelerator_pedal is not None)
        p[P_RP_TE] = float(replay.engine_torque is not None)
        p[P_RP_TC1] = float(replay.clutch_torque(cl) is not None)
        p[P_T0] = replay.pedal_onset()
        replay_arr = replay.as_array(cl)
        if replay.gear is not None:
            p[P_RP_GEAR] = 1.0
            gear_arr = np.vstack([replay.t, replay.gear])
    else:
        replay_arr = np.zeros((4, 2))
        replay_arr[0] = (0.0, 1.0)
    # meshes
    meshes = (g.first, g.second, g.final1, g.final2, g.third)
    n_h = max(m.harmonics for m in meshes)
    mesh = np.zeros((len(meshes), 6))
    coef = np.zeros((len(meshes), n_h))
    for j, (m, (ip, iw)) in enumerate(zip(meshes, MESH_PAIRS)):
        k_mean, a_l = mesh_stiffness_coefficients(m.single_tooth_stiffness, m.contact_ratio,
                                                  m.harmonics)
        rp, rw = m.pinion_radius, m.wheel_radius
        m1 = inertia[ip] / rp**2
        m2 = inertia[iw] / rw**2
        mesh[j] = (rp, rw, m.teeth_pinion, m.phase, k_mean,
                   mesh_damping(k_mean, m1, m2, m.damping_ratio))
        coef[j, :m.harmonics] = a_l
    pt_i = inertia_tensor(*mo.inertia)
    arrays = (
        _c([e.map_speed, e.full_load_torque, e.drag_torque]),
        _c([e.harmonic_orders, e.harmonic_amplitudes, e.harmonic_phases]),
        _c(mesh),
        _c(coef),
        _c(positions),
        _c(mo.stiffness),
        _c(mo.damping),
        _c(np.linalg.inv(pt_i)),
        _c([road.z, road.grade]),
        _c(replay_arr),
        _c(sched),
        _c(gear_arr),
    )
    reference = np.array([[0.0, zw_f], [0.0, zw_f], [-L, zw_r], [-L, zw_r]])
    return ModelData(p, arrays, inertia, reference, pt_i)


