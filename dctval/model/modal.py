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
    LINEARISED,
    M_LOCK_B,
    M_LOCK_C1,
    MS_TLOCK,
    P_E_KI,
    P_E_KP,
    P_STATIC,
)
from dctval.model.linear import dominant_dof, jacobian


def linearise(params=None, *, surface: str = "dry-asphalt", eps: float = 1e-6):
    """Jacobian of the mechanical states about the locked-clutch operating point.

    Returns
    -------
    a, index, data
        The Jacobian (n × n), the state indices it covers, and the packed model data.
    """
    from dctval.model.assembly import pack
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
    # loaded operating point: the declared linearisation values (the driveline's lash closed,
    # the DMF's Coulomb friction sliding: neither has a linear part about the rest state)
    for slot, value in LINEARISED:
        p[slot] = value
    mode[M_LOCK_C1] = 1
    for i in range(4):
        mode[M_LOCK_B + i] = 0
    ms[MS_TLOCK] = 0.0
    t = 100.0           # long after launch: brakes released, clutch 1 fully clamped
    a, index = jacobian(data, y0, mode, ms, p, t, eps=eps)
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
    modes = []
    for k in range(lam.size):
        w = abs(lam[k])
        f = w / (2.0 * np.pi)
        if lam[k].imag <= 0.0 or not (min_frequency <= f <= max_frequency):
            continue
        zeta = -lam[k].real / w
        modes.append((float(f), float(zeta), dominant_dof(vec[:, k], data)))
    modes.sort()
    return modes


