"""Linearisation of the coupled model: the Jacobian in the mechanical states and mode shapes.

Shared by the modal analysis (:mod:`dctval.model.modal`) and RK4's stability check
(:mod:`dctval.model.stability`). The right-hand side is differentiated by central differences
in every mechanical state (angles, speeds, planar positions and velocities, tyre deflections);
a mode's dominant DOF is the one holding the largest share of its kinetic energy.
"""

from __future__ import annotations

import numpy as np

from dctval.model.layout import NAUX, NQ, NR, NY, Q_NAMES, ROT_NAMES, Q, U


def _dof_masses(data) -> np.ndarray:
    from dctval.model.layout import P_IB, P_MB, P_MP, P_MW_F, P_MW_R

    p = data.p
    planar = [p[P_MB], p[P_MB], p[P_IB], p[P_MP], p[P_MP], p[P_MP],
              data.pt_inertia[0, 0], data.pt_inertia[1, 1], data.pt_inertia[2, 2]]
    planar += [p[P_MW_F], p[P_MW_F], p[P_MW_R], p[P_MW_R]] * 2
    return np.r_[data.inertia, planar]


def mechanical_index() -> np.ndarray:
    """Indices of the mechanical states in ``y`` (angles, speeds, planar, tyre deflections)."""
    return np.r_[np.arange(0, 2 * NR), np.arange(Q, Q + 2 * NQ), np.arange(U, U + 4)]


def jacobian(data, y0: np.ndarray, mode: np.ndarray, ms: np.ndarray, p: np.ndarray, t: float,
             *, eps: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """Central-difference Jacobian of the right-hand side in the mechanical states at ``y0``.

    Returns ``(a, index)``: the n × n Jacobian [1/s, and the units of dv/dq] and the state
    indices it covers (:func:`mechanical_index`). ``mode`` and ``ms`` are used, not modified.
    """
    from dctval.model.assembly import rhs

    index = mechanical_index()
    n = index.size
    a = np.empty((n, n))
    dy_p = np.empty(NY)
    dy_m = np.empty(NY)
    aux = np.empty(NAUX)
    mode = mode.copy()
    ms = ms.copy()
    for k, j in enumerate(index):
        h = eps * max(1.0, abs(y0[j]))
        yp = y0.copy()
        ym = y0.copy()
        yp[j] += h
        ym[j] -= h
        rhs(t, yp, dy_p, aux, mode, ms, p, data.arrays)
        rhs(t, ym, dy_m, aux, mode, ms, p, data.arrays)
        a[:, k] = (dy_p[index] - dy_m[index]) / (2.0 * h)
    return a, index


def dominant_dof(vector: np.ndarray, data) -> str:
    """Name of the DOF holding the largest share of a mode's kinetic energy.

    ``vector`` is an eigenvector over :func:`mechanical_index`; the velocity components weighted
    by the DOF's mass or inertia give the kinetic energy shares.
    """
    masses = _dof_masses(data)
    names = list(ROT_NAMES) + list(Q_NAMES)
    vel_rows = np.r_[np.arange(NR, 2 * NR), np.arange(2 * NR + NQ, 2 * NR + 2 * NQ)]
    energy = masses * np.abs(vector[vel_rows]) ** 2
    return names[int(np.argmax(energy))]
