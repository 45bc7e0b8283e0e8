"""Energy bookkeeping of a simulated launch: work in = kinetic + potential + dissipated.

The integrator carries the work of every non-conservative element as extra states
(:mod:`dctval.model.layout` ``E_*``): engine work ∫T_e ω dt, clutch slip work, damper losses
(DMF, meshes, half shafts, mounts, suspension), the tyres' radial-spring contact and
longitudinal slip, rolling resistance, aerodynamic drag, brake slip and the synchronisers'
friction (with the kinetic energy of the residual speed their dogs remove on engagement).
Three terms are inputs besides the engine: the work of the time-varying mesh stiffness
(½ k̇ δ², parametric excitation), of the free reciprocating force on the powertrain, and of
the driveline's reaction torque on the moving housing (the driveline angles are relative to
the housing, so its pitching does work that the internal inertias do not see).

Kinetic and potential energies are computed independently from the states — from masses,
inertias and the spring laws, each subsystem declaring its own terms next to its equations
(``kinetic``/``potential`` of :class:`~dctval.model.declare.Subsystem`) — so a closing balance
checks that every force in the right-hand side has its reaction and that the integration is
accurate.
"""

from __future__ import annotations

import numpy as np

from dctval.model.declare import RecordingView, stored_energy
from dctval.model.layout import E_ENGINE, FIXED, LAYOUT

#: the declared energy integrals by kind (:class:`~dctval.model.declare.Energy`)
DISSIPATED = tuple(LAYOUT[e.name] for e in LAYOUT.energies() if e.kind == "dissipated")
INPUTS = tuple(LAYOUT[e.name] for e in LAYOUT.energies() if e.kind == "input")


def _view(y: np.ndarray, data) -> RecordingView:
    return RecordingView(None, np.atleast_2d(y), None, data, None, LAYOUT, FIXED)


def kinetic_energy(y: np.ndarray, data) -> np.ndarray:
    """Kinetic energy [J] of every inertia and mass for states ``y`` (n × NY): the sum of the
    subsystems' declared ``kinetic`` terms."""
    return stored_energy(LAYOUT, _view(y, data), "kinetic")


def potential_energy(y: np.ndarray, data) -> np.ndarray:
    """Potential energy [J]: gravity, DMF, meshes, shafts, suspension, mounts — the sum of the
    subsystems' declared ``potential`` terms."""
    return stored_energy(LAYOUT, _view(y, data), "potential")


def energy_balance(y: np.ndarray, data) -> dict[str, np.ndarray]:
    """Energy terms [J] over a run, relative to the first state.

    Returns
    -------
    dict
        ``input`` (engine + parametric + free force + housing reaction work), ``kinetic``,
        ``potential`` (changes since the start), ``dissipated``, ``residual`` = input −
        (kinetic + potential + dissipated), and ``engine``.
    """
    y = np.atleast_2d(y)
    ke = kinetic_energy(y, data)
    pe = potential_energy(y, data)
    work_in = y[:, list(INPUTS)].sum(axis=1)
    diss = y[:, list(DISSIPATED)].sum(axis=1)
    work_in = work_in - work_in[0]
    diss = diss - diss[0]
    d_ke = ke - ke[0]
    d_pe = pe - pe[0]
    return {
        "input": work_in,
        "engine": y[:, E_ENGINE] - y[0, E_ENGINE],
        "kinetic": d_ke,
        "potential": d_pe,
        "dissipated": diss,
        "residual": work_in - (d_ke + d_pe + diss),
    }
