"""Modal analysis of the linearised coupled model about a locked-clutch operating point.

The operating point is the car at rest on a level smooth road, brakes released, clutch 1
locked in 1st gear and clamped, engine torque and free forces off (the static equilibrium of
:func:`~dctval.model.simulate.static_equilibrium`). The right-hand side is linearised by
central differences in every mechanical state (angles, speeds, planar positions and velocities,
tyre deflections); the eigenvalues λ of that Jacobian give the natural frequency |λ|/2π [Hz] and
the damping ratio −Re λ/|λ| of each oscillatory mode. The dominant DOF is the one holding the
largest share of the mode's kinetic energy (mass- or inertia-weighted squared amplitude).

The mesh stiffness is taken at the gear angles of the operating point (the time-varying
stiffness is frozen there); rigid-body and constraint modes (|λ| below ``min_frequency``) are
dropped.
"""

from __future__ import annotations

import numpy as np

from dctval.model.layout import (
    M_LOCK_B,
    M_LOCK_C1,
    MS_TLOCK,
    NAUX,
    NQ,
    NR,
    NY,
    P_E_KI,
    P_E_KP,
    P_STATIC,
    Q_NAMES,
    ROT_NAMES,
    Q,
    U,
)


def _dof_masses(data) -> np.ndarray:
    from dctval.model.layout import P_IB, P_MB, P_MP, P_MW_F, P_MW_R

    p = data.p
    planar = [p[P_MB], p[P_MB], p[P_IB], p[P_MP], p[P_MP], p[P_MP],
              data.pt_inertia[0, 0], data.pt_inertia[1, 1], data.pt_inertia[2, 2]]
    planar += [p[P_MW_F], p[P_MW_F], p[P_MW_R], p[P_MW_R]] * 2
    return np.r_[data.inertia, planar]


def linearise(params=None, *, surface: str = "dry-asphalt", eps: float = 1e-6):
    """Jacobian of the mechanical states about the locked-clutch operating point.

    Returns
    -------
    a, index, data
        The Jacobian (n × n), the state indices it covers, and the packed model data.
    """
    from dctval.model.assembly import pack, rhs
    from dctval.model.params_toml import load_params
    from dctval.model.road import make_road
    from dctval.model.simulate import initial_mode, static_equilibrium
    from dctval.model.surfaces import SURFACES

    params = params if params is not None else load_params()
    road = make_road("I", 60.0)
    data = pack(params, SURFACES[surface], road, static=True)
    mode, ms = initial_mode(data)
    y0 = static_equilibrium(data, road, 0.0, mode, ms)
    p = data.p.copy()
    p[P_STATIC] = 1.0
    p[P_E_KP] = 0.0
    p[P_E_KI] = 0.0
    mode[M_LOCK_C1] = 1
    for i in range(4):
        mode[M_LOCK_B + i] = 0
    ms[MS_TLOCK] = 0.0
    t = 100.0           # long after launch: brakes released, clutch 1 fully clamped
    index = np.r_[np.arange(0, 2 * NR), np.arange(Q, Q + 2 * NQ), np.arange(U, U + 4)]
    n = index.size
    a = np.empty((n, n))
    dy_p = np.empty(NY)
    dy_m = np.empty(NY)
    aux = np.empty(NAUX)
    for k, j in enumerate(index):
        h = eps * max(1.0, abs(y0[j]))
        yp = y0.copy()
        ym = y0.copy()
        yp[j] += h
        ym[j] -= h
        rhs(t, yp, dy_p, aux, mode, ms, p, data.arrays)
        rhs(t, ym, dy_m, aux, mode, ms, p, data.arrays)
        a[:, k] = (dy_p[index] - dy_m[index]) / (2.0 * h)
    return a, index, data


def modal_analysis(params=None, *, min_frequency: float = 0.3,
                   max_frequency: float = 5000.0) -> list[tuple[float, float, str]]:
    """Modes of the linearised model: ``[(frequency [Hz], damping ratio [1], dominant DOF), …]``.

    Parameters
    ----------
    params
        :class:`~dctval.model.params.VehicleParams` (default: the bundled preset).
    min_frequency, max_frequency
        Keep oscillatory modes with natural frequency in this band [Hz].

    Returns
    -------
    list of (float, float, str)
        Sorted by frequency. DOF names: the rotational inertias (``crank``, ``clutch_master``,
        ``clutch1_slave`` …, ``wheel_fl``), the planar ones (``body_z``, ``body_pitch``,
        ``powertrain_pitch``, ``wheel_fl_z`` …) and ``tyre_fl_deflection`` ….
    """
    a, index, data = linearise(params)
    lam, vec = np.linalg.eig(a)
    n_dof = NR + NQ
    masses = _dof_masses(data)
    names = list(ROT_NAMES) + list(Q_NAMES)
    # positions of the DOFs inside the reduced vector: angles 0..NR-1, planar 2NR..2NR+NQ-1;
    # velocity components hold the kinetic energy
    vel_rows = np.r_[np.arange(NR, 2 * NR), np.arange(2 * NR + NQ, 2 * NR + 2 * NQ)]
    assert vel_rows.size == n_dof
    modes = []
    for k in range(lam.size):
        w = abs(lam[k])
        f = w / (2.0 * np.pi)
        if lam[k].imag <= 0.0 or not (min_frequency <= f <= max_frequency):
            continue
        zeta = -lam[k].real / w
        energy = masses * np.abs(vec[vel_rows, k]) ** 2
        modes.append((float(f), float(zeta), names[int(np.argmax(energy))]))
    modes.sort()
    return modes


