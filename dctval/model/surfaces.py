"""Road surfaces: the tyre–road adhesion coefficient μ(s) of the Burckhardt model.

The adhesion coefficient as a function of longitudinal wheel slip ``s`` follows
Burckhardt's exponential model

.. math::

    \\mu(s) = c_1 \\left(1 - e^{-c_2 s}\\right) - c_3 s, \\qquad s \\ge 0,

extended antisymmetrically to braking slip, :math:`\\mu(-s) = -\\mu(s)`. Its maximum over
:math:`s \\in [0, 1]` lies at

.. math::

    s^* = \\frac{1}{c_2} \\ln\\frac{c_1 c_2}{c_3}, \\qquad
    \\mu^* = c_1 - \\frac{c_3}{c_2} - c_3 s^*,

(clipped to :math:`s^* = 1` when :math:`c_3 = 0` or the optimum lies beyond full slip).

Each named :class:`Surface` takes the *shape* of one published Burckhardt coefficient set and
scales :math:`c_1` and :math:`c_3` by the same factor so that the peak equals the surface's
``mu_peak`` (scaling both leaves :math:`s^*` unchanged). The shape sets are Burckhardt's
(M. Burckhardt, *Fahrwerktechnik: Radschlupf-Regelsysteme*, Vogel, 1993), as tabulated in
U. Kiencke and L. Nielsen, *Automotive Control Systems*, Springer, 2nd ed. 2005, sec. 7.1:

============== ======== ======== ========
set            c1       c2       c3
============== ======== ======== ========
asphalt dry    1.2801   23.99    0.52
asphalt wet    0.857    33.822   0.347
cobblestone dry 1.3713  6.4565   0.6691
snow           0.1946   94.129   0.0646
ice            0.05     306.39   0
============== ======== ======== ========

The peak values come from the paper (dry asphalt ≈ 0.85, compacted snow ≈ 0.2) and the usual
ranges (wet asphalt 0.5–0.6, gravel 0.55–0.6, ice 0.08–0.1). Gravel has no Burckhardt set of
its own; it borrows the cobblestone shape, whose broad peak at large slip (s* ≈ 0.4) is what a
loose surface does.

:func:`adhesion_coefficient` is a numba kernel for the model's compiled right-hand side;
:func:`adhesion_curve` is its vectorised numpy twin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from dctval.core.errors import InputError
from dctval.model.declare import Param, Subsystem


@njit(cache=True)
def adhesion_coefficient(slip: float, c1: float, c2: float, c3: float) -> float:
    """Burckhardt adhesion coefficient μ(s) [1] for one slip value (numba kernel).

    Parameters
    ----------
    slip
        Longitudinal slip [1]: positive when driving (wheel faster than the ground), negative
        when braking. Values beyond ±1 are clipped to ±1.
    c1, c2, c3
        Burckhardt coefficients [1] (already scaled to the surface's peak).

    Returns
    -------
    float
        μ [1], with the sign of ``slip`` (antisymmetric: μ(−s) = −μ(s)).
    """
    s = abs(slip)
    if s > 1.0:
        s = 1.0
    mu = c1 * (1.0 - math.exp(-c2 * s)) - c3 * s
    if mu < 0.0:
        mu = 0.0
    return mu if slip >= 0.0 else -mu


def adhesion_curve(slip: np.ndarray | float, c1: float, c2: float, c3: float) -> np.ndarray:
    """Vectorised Burckhardt adhesion coefficient μ(s) [1] (numpy twin of the kernel).

    Parameters
    ----------
    slip
        Longitudinal slip [1], any shape; clipped to [−1, 1], antisymmetric in sign.
    c1, c2, c3
        Burckhardt coefficients [1].

    Returns
    -------
    numpy.ndarray
        μ [1], same shape as ``slip``.
    """
    slip = np.asarray(slip, dtype=np.float64)
    s = np.minimum(np.abs(slip), 1.0)
    mu = np.maximum(c1 * (1.0 - np.exp(-c2 * s)) - c3 * s, 0.0)
    return np.where(slip >= 0.0, mu, -mu)


def peak_slip(c1: float, c2: float, c3: float) -> float:
    """Slip s* [1] at which the Burckhardt curve peaks on [0, 1].

    .. math:: s^* = \\ln(c_1 c_2 / c_3) / c_2

    clipped to 1 when :math:`c_3 = 0` (monotonic curve, e.g. ice) or the optimum lies beyond.
    """
    if c3 <= 0.0:
        return 1.0
    return float(min(max(math.log(c1 * c2 / c3) / c2, 0.0), 1.0))


def peak_adhesion(c1: float, c2: float, c3: float) -> float:
    """Maximum adhesion coefficient μ* [1] of the Burckhardt curve on slip [0, 1]."""
    s = peak_slip(c1, c2, c3)
    return float(c1 * (1.0 - math.exp(-c2 * s)) - c3 * s)


def scale_to_peak(c1: float, c2: float, c3: float, mu_peak: float) -> tuple[float, float, float]:
    """Scale a Burckhardt set so that its peak equals ``mu_peak`` [1].

    Multiplies :math:`c_1` and :math:`c_3` by :math:`\\mu_{peak} / \\mu^*`, which keeps the slip
    of the peak (it depends on :math:`c_1/c_3` and :math:`c_2` only) and the curve's shape.
    """
    if not mu_peak > 0.0:
        raise InputError(None, f"peak adhesion coefficient must be positive, got {mu_peak}")
    factor = mu_peak / peak_adhesion(c1, c2, c3)
    return c1 * factor, c2, c3 * factor


@dataclass(frozen=True)
class Surface:
    """A named road surface with its adhesion curve.

    Attributes
    ----------
    name
        Registry name (``"dry-asphalt"``, ``"wet"``, ``"gravel"``, ``"snow"``, ``"ice"``).
    mu_peak
        Peak adhesion coefficient [1].
    c1, c2, c3
        Burckhardt coefficients [1], scaled so that the peak of μ(s) equals ``mu_peak``.
    description
        One line for listings, with the source of the shape and the peak.
    """

    name: str
    mu_peak: float
    c1: float
    c2: float
    c3: float
    description: str = ""

    @property
    def slip_at_peak(self) -> float:
        """Slip s* [1] of the peak adhesion."""
        return peak_slip(self.c1, self.c2, self.c3)

    @property
    def coefficients(self) -> tuple[float, float, float]:
        """(c1, c2, c3) [1], ready to pass to :func:`adhesion_coefficient`."""
        return self.c1, self.c2, self.c3

    def mu(self, slip: np.ndarray | float) -> np.ndarray:
        """Adhesion coefficient μ [1] at ``slip`` [1] (vectorised)."""
        return adhesion_curve(slip, self.c1, self.c2, self.c3)


#: Published Burckhardt shape sets (c1, c2, c3), Kiencke & Nielsen (2005), sec. 7.1.
BURCKHARDT_SETS: dict[str, tuple[float, float, float]] = {
    "asphalt-dry": (1.2801, 23.99, 0.52),
    "asphalt-wet": (0.857, 33.822, 0.347),
    "cobblestone-dry": (1.3713, 6.4565, 0.6691),
    "snow": (0.1946, 94.129, 0.0646),
    "ice": (0.05, 306.39, 0.0),
}


def make_surface(name: str, shape: str, mu_peak: float, description: str = "") -> Surface:
    """A :class:`Surface` from a Burckhardt shape set scaled to ``mu_peak`` [1].

    Parameters
    ----------
    name
        Name of the new surface.
    shape
        Key of :data:`BURCKHARDT_SETS`.
    mu_peak
        Peak adhesion coefficient [1], > 0.
    description
        One line for listings.
    """
    if shape not in BURCKHARDT_SETS:
        raise InputError(None, f"unknown Burckhardt set {shape!r}; known: "
                         f"{', '.join(BURCKHARDT_SETS)}")
    c1, c2, c3 = scale_to_peak(*BURCKHARDT_SETS[shape], mu_peak)
    return Surface(name, float(mu_peak), c1, c2, c3, description)


SURFACES: dict[str, Surface] = {
    s.name: s
    for s in (
        make_surface("dry-asphalt", "asphalt-dry", 0.85,
                     "dry asphalt, peak mu 0.85 (paper), Burckhardt dry-asphalt shape"),
        make_surface("wet", "asphalt-wet", 0.55,
                     "wet asphalt, peak mu 0.55, Burckhardt wet-asphalt shape"),
        make_surface("gravel", "cobblestone-dry", 0.60,
                     "gravel, peak mu 0.6 at large slip, Burckhardt cobblestone shape"),
        make_surface("snow", "snow", 0.20,
                     "compacted snow, peak mu 0.2 (paper), Burckhardt snow shape"),
        make_surface("ice", "ice", 0.08,
                     "ice, mu 0.08 (no peak: saturates), Burckhardt ice shape"),
    )
}


def get_surface(name: str) -> Surface:
    """The registered surface ``name``; an ``InputError`` lists the known."""
    try:
        return SURFACES[name]
    except KeyError:
        raise InputError(None, f"unknown surface {name!r}; known: {', '.join(SURFACES)}") from None


def _derive(ctx) -> dict:
    c1, c2, c3 = ctx.surface.coefficients
    return {"P_C1": c1, "P_C2": c2, "P_C3": c3}


#: The surface's declaration (:mod:`dctval.model.declare`): the scenario's adhesion curve.
SUBSYSTEM = Subsystem(
    "surface", "Burckhardt adhesion curve of the scenario's surface",
    params=(Param("P_C1", "1", None, "Burckhardt c₁"), Param("P_C2", "1", None, "Burckhardt c₂"),
            Param("P_C3", "1", None, "Burckhardt c₃")),
    derive=_derive)
