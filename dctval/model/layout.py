"""Index layout of the coupled model's state, parameter, mode and output vectors — generated.

The slot numbers are **generated** (:func:`dctval.model.declare.generate`) from the ordered
declarations :data:`SUBSYSTEMS` — one :class:`~dctval.model.declare.Subsystem` per subsystem
module, each naming its states, parameter slots, outputs, energy integrals, arrays and
stick–slip elements — and put into this module's globals at import, so the compiled kernels see
them as compile-time integers (``P_CL_MUK``, ``A_TC1``, ``D_GEAR`` …). ``NP``, ``NAUX``,
``NY``, ``NMODE`` are the generated counts. Nothing here is numbered by hand except the model's
topology (the generalised coordinates below, which every subsystem shares), the integrator's
float mode state ``MS_*`` and the mesh rows of the gears.

State vector ``y``
------------------
* rotational angles [rad] ``y[TH + k]`` and speeds [rad/s] ``y[OM + k]`` of the 13 inertias
  ``k`` = F1 (crank + DMF primary), F2 (DMF secondary + dual-clutch housing = clutch master),
  C1, C2 (clutch discs = slaves), G1, G2 (input shafts 1/2 with their pinions, joined to the
  discs by the shafts' torsional stiffness k₄, k₅), O1, O2 (output shafts), DF (ring gear +
  differential), W0 … W3 (wheels FL, FR, RL, RR), all in the drive sense (positive forward);
  the angles of F1 … DF are relative to the powertrain housing;
* planar positions ``y[Q + j]`` and velocities ``y[V + j]``: body x, z, pitch; powertrain x, y,
  z, θx, θy, θz; wheel x (4), wheel z (4) — displacements from the reference geometry [m, rad];
* then the continuous states of the subsystems (tyre deflections ``U`` …), the energy integrals
  [J] ``E0`` … used by :mod:`dctval.model.energy`, and the discrete states ``D0`` … ``NY``
  (zero derivative, changed between steps only, so stored with every output row).
"""

from __future__ import annotations

from dctval.model import (
    body,
    clutch,
    control_decl,
    dmf,
    engine,
    gears,
    mounts,
    resistance,
    road,
    shift_decl,
    surfaces,
    tire,
    wheel,
)
from dctval.model.declare import Energy, State, Subsystem, generate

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

# planar generalised coordinates (offsets inside the Q block)
XB, ZB, PB, PX, PY, PZ, PRX, PRY, PRZ = range(9)
WX = 9    # wheel x: WX + i
WZ = 13   # wheel z: WZ + i
NQ = 17
Q_NAMES = ("body_x", "body_z", "body_pitch", "powertrain_x", "powertrain_y", "powertrain_z",
           "powertrain_roll", "powertrain_pitch", "powertrain_yaw",
           "wheel_fl_x", "wheel_fr_x", "wheel_rl_x", "wheel_rr_x",
           "wheel_fl_z", "wheel_fr_z", "wheel_rl_z", "wheel_rr_z")


#: The model's generalised coordinates (shared by every subsystem) and the dampers' work.
TOPOLOGY = Subsystem(
    "topology", "rotational inertias and planar coordinates of the coupled model",
    states=(State("TH", "rad", "angles of the rotational inertias (ROT_NAMES)", size=NR),
            State("OM", "rad/s", "speeds of the rotational inertias", size=NR),
            State("Q", "m, rad", "planar positions (Q_NAMES)", size=NQ),
            State("V", "m/s, rad/s", "planar velocities", size=NQ)),
    energy=(Energy("E_DAMPERS", "dampers", "dissipated",
                   "damper losses: DMF, shafts, meshes, half shafts, mounts, suspension"),),
    kinetic=lambda v: 0.5 * (v.block("OM", 0, NR) ** 2 * v.data.inertia).sum(axis=1))

#: The ordered declarations the layout is generated from: adding a subsystem adds its
#: declaration here (its slots are numbered after the ones before it).
SUBSYSTEMS = (
    TOPOLOGY,
    engine.SUBSYSTEM,
    dmf.SUBSYSTEM,
    clutch.SUBSYSTEM,
    gears.SUBSYSTEM,
    wheel.SUBSYSTEM,
    tire.SUBSYSTEM,
    road.SUBSYSTEM,
    surfaces.SUBSYSTEM,
    body.BODY,
    body.SUSPENSION,
    mounts.SUBSYSTEM,
    resistance.SUBSYSTEM,
    control_decl.SUBSYSTEM,
    shift_decl.SUBSYSTEM,
)
#: topology constants the declarations may name (inertias F1 … W3, planar offsets XB …)
FIXED = {**{name: k for k, name in enumerate(
    ("F1", "F2", "C1", "C2", "G1", "G2", "O1", "O2", "DF", "W0", "W1", "W2", "W3"))},
    "XB": XB, "ZB": ZB, "PB": PB, "PX": PX, "PY": PY, "PZ": PZ, "PRX": PRX, "PRY": PRY,
    "PRZ": PRZ, "WX": WX, "WZ": WZ}
LAYOUT = generate(SUBSYSTEMS, FIXED)
# every generated index becomes a module global (P_CL_MUK, A_TC1, D_GEAR, NP …): the names a
# kernel imports from here; their numbers are listed by ``LAYOUT.constants``
globals().update(LAYOUT.constants)
#: first brake's lock and direction flags (brake i: + i)
M_LOCK_B = LAYOUT["M_LOCK_B0"]
M_DIR_B = LAYOUT["M_DIR_B0"]
#: the stick–slip table (rows: :data:`dctval.model.declare.EL_MASTER` … columns)
ELEMENTS = LAYOUT.elements
ENERGY_NAMES = tuple(e.label for e in LAYOUT.energies())
#: (slot, value) of every parameter the Jacobian takes at another value (Param.linearised)
LINEARISED = tuple((LAYOUT[q.name], q.linearised) for _, q in LAYOUT.params()
                   if q.linearised is not None)

# float mode state
MS_TLOCK = 0        # time of the first clutch-1 lock-up [s] (1e9 before)
MS_FAIL = 1         # start [s] of the step after which the state was not finite (−1: none)
MS_NEV = 2          # number of shift events recorded
MS_EV = 3           # + 3k: shift k's (from gear · 10 + to gear, torque-phase start [s],
#                     inertia-phase end [s])
MAX_SHIFTS = 16
NMS = MS_EV + 3 * MAX_SHIFTS


# AR_SCHED rows: schedule pedal [1], upshift 1→2, 2→3, downshift 2→1, 3→2 [m/s];
# AR_GEAR rows: replayed gear's times [s] and gears [1] (one row of (0, 1) when not replayed)
# rows and columns of AR_MESH: declared with the meshes (dctval.model.gears)
MESH_ROW_OF_GEAR = gears.MESH_ROW_OF_GEAR
MESH_RP, MESH_RW, MESH_Z, MESH_GAMMA, MESH_K, MESH_C = (gears.MESH_RP, gears.MESH_RW,
                                                        gears.MESH_Z, gears.MESH_GAMMA,
                                                        gears.MESH_K, gears.MESH_C)
