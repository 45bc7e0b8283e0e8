"""Index layout of the coupled model's state, parameter, mode and output vectors.

Plain module constants so that the compiled right-hand side (:mod:`dctval.model.assembly`)
sees them as compile-time integers.

State vector ``y``
------------------
* rotational angles [rad] ``y[TH + k]`` and speeds [rad/s] ``y[OM + k]`` of the 11 inertias
  ``k`` = F1 (crank + DMF primary), F2 (DMF secondary + dual-clutch housing = clutch master),
  C1, C2 (clutch discs = slaves), G1, G2 (input shafts 1/2 with their pinions, joined to the
  discs by the shafts' torsional stiffness k₄, k₅), O1, O2 (output shafts), DF (ring gear +
  differential), W0 … W3 (wheels FL, FR, RL, RR), all in the drive sense (positive forward);
  the angles of F1 … DF are relative to the powertrain housing;
* planar positions ``y[Q + j]`` and velocities ``y[V + j]``: body x, z, pitch; powertrain x, y,
  z, θx, θy, θz; wheel x (4), wheel z (4) — displacements from the reference geometry [m, rad];
* tyre deflections u [m] (4), the engine speed controller's integral, and the energy integrals
  [J] used by :mod:`dctval.model.energy`.
"""

from __future__ import annotations

# rotational inertias
F1, F2, C1, C2, G1, G2, O1, O2, DF, W0, W1, W2, W3 = range(13)
NR = 13
#: inertias inside the powertrain housing (F1 … DF)
N_INTERNAL = 9
#: physical sense of each internal inertia about +y (external meshes reverse rotation)
ROTATION_SIGN = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0, -1.0, -1.0, 1.0)
ROT_NAMES = ("crank", "clutch_master", "clutch1_slave", "clutch2_slave", "input_shaft1",
             "input_shaft2", "output_shaft1", "output_shaft2", "differential", "wheel_fl",
             "wheel_fr", "wheel_rl", "wheel_rr")

TH = 0
OM = NR
# planar generalised coordinates (offsets inside the Q block)
XB, ZB, PB, PX, PY, PZ, PRX, PRY, PRZ = range(9)
WX = 9    # wheel x: WX + i
WZ = 13   # wheel z: WZ + i
NQ = 17
Q = 2 * NR
V = Q + NQ
Q_NAMES = ("body_x", "body_z", "body_pitch", "powertrain_x", "powertrain_y", "powertrain_z",
           "powertrain_roll", "powertrain_pitch", "powertrain_yaw",
           "wheel_fl_x", "wheel_fr_x", "wheel_rl_x", "wheel_rr_x",
           "wheel_fl_z", "wheel_fr_z", "wheel_rl_z", "wheel_rr_z")
U = V + NQ          # tyre deflections (4)
PI_STATE = U + 4    # engine speed controller integral [rad]
E0 = PI_STATE + 1   # energy integrals
(E_ENGINE, E_CLUTCH1, E_CLUTCH2, E_DAMPERS, E_TYRE_Z, E_TYRE_X, E_ROLLING, E_AERO, E_BRAKE,
 E_MESH_PARAM, E_FREE_FORCE, E_REACTION, E_SYNC) = range(E0, E0 + 13)
ENERGY_NAMES = ("engine", "clutch1_slip", "clutch2_slip", "dampers", "tyre_vertical",
                "tyre_longitudinal", "rolling", "aero", "brake", "mesh_parametric",
                "free_force", "housing_reaction", "synchroniser")
# discrete shift states (dctval.model.shift): zero derivative, changed between steps only, so
# they are stored with every output row
D0 = E0 + 13
(D_GEAR,       # engaged gear (its clutch carries the torque) [1]
 D_TARGET,     # target gear of the shift under way (0: none) [1]
 D_PHASE,      # shift phase (dctval.model.shift PH_*) [1]
 D_TPHASE,     # start of the current phase [s]
 D_SEL1,       # gear selected on input shaft 1 (odd gears; 0: synchronising) [1]
 D_SEL2,       # gear selected on input shaft 2 (even gears; 0: synchronising) [1]
 D_SYNC1,      # gear the synchroniser of shaft 1 is bringing in (0: none) [1]
 D_SYNC2,      # the same on shaft 2 [1]
 D_OFF1,       # mesh deflection offset of the gear engaged on shaft 1 [m]
 D_OFF2,       # the same on shaft 2 [m]
 D_WSTART,     # engine speed at the start of the inertia phase [rad/s]
 D_TON,        # on-coming clutch torque at the end of its slipping phase [N·m]
 D_TEND,       # end of the last shift [s] (−1e9 before)
 D_NSHIFT,     # number of shifts completed [1]
 D_AENG,       # the TCU's engine-speed gradient estimate (20 ms low-pass) [rad/s²]
 D_WPREV,      # engine speed at the previous step [rad/s]
 D_TPREV,      # time of the previous step [s]
 D_VREF) = range(D0, D0 + 18)     # the TCU's vehicle speed: output speed, 50 ms low-pass [m/s]
NY = D0 + 18

# mode flags (int array): lock states and slip directions
M_LOCK_C1, M_LOCK_C2 = 0, 1
M_LOCK_B = 2        # + wheel index
M_DIR_C1, M_DIR_C2 = 6, 7
M_DIR_B = 8         # + wheel index
NMODE = 12
# float mode state
MS_TLOCK = 0        # time of the first clutch-1 lock-up [s] (1e9 before)
MS_FAIL = 1         # start [s] of the step after which the state was not finite (−1: none)
MS_NEV = 2          # number of shift events recorded
MS_EV = 3           # + 3k: shift k's (from gear · 10 + to gear, torque-phase start [s],
#                     inertia-phase end [s])
MAX_SHIFTS = 16
NMS = MS_EV + 3 * MAX_SHIFTS

# auxiliary outputs of the right-hand side
(A_TE, A_TEM, A_TC1, A_TC2, A_CAP1, A_CAP2, A_TB) = range(7)          # A_TB + wheel (4)
A_BCAP = 10
A_PEDAL, A_AX, A_AZ, A_MOUNT_FX, A_MOUNT_FZ = range(11, 16)
A_SUSP = 16         # + wheel: upward suspension force on the body [N]
A_LOAD = 20         # + wheel: tyre normal load [N]
A_SLIP = 24         # + wheel: transient slip [1]
A_ROAD = 28         # + wheel: road height under the wheel centre [m]
A_TRAC = 32         # + wheel: traction force [N]
A_THS = 36          # + 0/1: half-shaft torques left/right [N·m]
A_MESH1 = 38        # mesh force of 1st gear [N]
A_PT_MY = 39        # reaction torque on the housing about y [N·m]
A_WTARGET = 40      # engine speed target [rad/s]
A_TC1CMD = 41       # clutch-1 torque command [N·m]
A_FREE = 42         # free reciprocating force [N]
A_TOTHER = 43       # + wheel: torque on the wheel other than the brake [N·m]
A_GRADE = 47        # macro grade under the front axle [1]
A_FN1 = 48          # clutch-1 clamp force [N]
A_TC2CMD = 49       # clutch-2 torque command [N·m]
A_FN2 = 50          # clutch-2 clamp force [N]
A_SYNC1 = 51        # + shaft: synchroniser torque on input shafts 1/2 [N·m]
A_VREF = 53         # vehicle speed the shift schedule uses [m/s]
NAUX = 54

# parameter vector P
(P_I_F1, P_I_F2, P_I_C1, P_I_C2, P_I_O1, P_I_O2, P_I_DF, P_I_W,
 P_DMF_K1, P_DMF_K2, P_DMF_K3, P_DMF_PHI1, P_DMF_PHI2, P_DMF_C,
 P_CL_MUK, P_CL_MUS, P_CL_REFF, P_CL_Z, P_CL_FMAX,
 P_HS_K, P_HS_C,
 P_E_PEXP, P_E_MREC, P_E_R, P_E_LAM, P_E_NCYL, P_E_INST, P_E_FPX, P_E_FPY, P_E_FPZ,
 P_E_KP, P_E_KI, P_E_IDLE,
 P_MB, P_IB, P_A, P_L, P_HCG, P_SX, P_SZ, P_CDA, P_FR,
 P_MP, P_CGX, P_CGY, P_CGZ,
 P_MW_F, P_MW_R, P_KZ_F, P_KZ_R, P_CZ_F, P_CZ_R, P_KX_F, P_KX_R, P_CX_F, P_CX_R,
 P_F0_F, P_F0_R, P_HUBZ_F, P_HUBZ_R, P_ZW_F, P_ZW_R,
 P_R, P_NT, P_KR, P_CR, P_SIGMA, P_TAU_D,
 P_C1, P_C2, P_C3,
 P_T0, P_PEDAL, P_PRISE, P_PAFTER, P_PSETTLE, P_WLAUNCH, P_TAUW, P_TKISS, P_TRATE, P_TLAUNCH,
 P_TCLAMP, P_TBLEND, P_TBRAKE, P_TBREL,
 P_MF0, P_MF1, P_MF2,
 P_G, P_ROAD_X0, P_ROAD_DX,
 P_REPLAY, P_RP_PEDAL, P_RP_TE, P_RP_TC1, P_STATIC,
 P_I_G1, P_I_G2, P_KS1, P_KS2, P_CS1, P_CS2,
 P_ASR_SLIP, P_ASR_GAIN,
 P_SH_MAX, P_SH_TTP, P_SH_TIP, P_SH_TCL, P_SH_RES, P_SH_CUT, P_SH_KP, P_SH_MINT, P_SH_SYNC,
 P_SH_STOL, P_RP_GEAR,
 P_DMF_TH, P_DMF_WH, P_CL_GAMMA, P_CL_SREF, P_HS_LASH, P_MS_GAP, P_MS_K) = range(122)
NP = 122

# the tuple of 2-D arrays handed to the right-hand side
(AR_ENGMAP, AR_HARM, AR_MESH, AR_MESHCOEF, AR_MPOS, AR_MK, AR_MC, AR_PTINV, AR_ROAD, AR_REPLAY,
 AR_SCHED, AR_GEAR) = range(12)
# AR_SCHED rows: schedule pedal [1], upshift 1→2, 2→3, downshift 2→1, 3→2 [m/s];
# AR_GEAR rows: replayed gear's times [s] and gears [1] (one row of (0, 1) when not replayed)
# rows of AR_MESH: 0 first, 1 second, 2 final 1, 3 final 2, 4 third (MESH_ROW_OF_GEAR)
MESH_ROW_OF_GEAR = (0, 0, 1, 4)   # index: gear 1 … 3 (entry 0 unused)
# columns of AR_MESH rows
MESH_RP, MESH_RW, MESH_Z, MESH_GAMMA, MESH_K, MESH_C = range(6)
