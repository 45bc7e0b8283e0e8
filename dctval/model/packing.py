"""Packing parameters, surface, road and replay inputs into the arrays of the compiled RHS.

:func:`pack` loops over the declared subsystems (:data:`dctval.model.layout.SUBSYSTEMS`,
:func:`dctval.model.declare.pack_parameters`): every parameter slot declared with a source is
read from the frozen parameter dataclasses; the derived ones — inertias, the static preloads of
springs and mounts (so the reference geometry is the car at rest on a level road), the
radial-spring tyre's element stiffness and damping from its vertical stiffness, the mesh
stiffness coefficients and damping (eqs. 3–5), the engine map and harmonics, the road and replay
arrays — come from each subsystem's ``derive`` function, next to its equations.
"""

from __future__ import annotations

import numpy as np

from dctval.model.declare import array_tuple, pack_parameters
from dctval.model.gears import MESH_PAIRS as _MESH_PAIR_NAMES
from dctval.model.layout import FIXED, LAYOUT

#: (pinion, wheel) inertias of the mesh rows: 1st, 2nd, final drive 1, final drive 2, 3rd
MESH_PAIRS = tuple((FIXED[a], FIXED[b]) for a, b in _MESH_PAIR_NAMES)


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
    ctx = pack_parameters(LAYOUT, FIXED, params, surface, road, replay, static=static)
    return ModelData(ctx.p, array_tuple(LAYOUT, ctx), ctx.extra["inertia"],
                     ctx.extra["reference"], ctx.extra["pt_inertia"])
