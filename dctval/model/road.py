"""The road: ISO 8608 / GB 7031 random roughness plus a ramp, as a profile in space.

Coordinates
-----------
Distance along the road x [m]; x = 0 is the FRONT axle's contact point at t = 0, the rear axle
starts at x = −wheelbase. Elevation z [m] is positive up. The profile is sampled on a uniform
grid x0 + i·dx and linearly interpolated (:meth:`RoadProfile.height`, and the numba kernels
:func:`road_height` / :func:`road_height_slope` that the model's compiled right-hand side calls
with the arrays ``x0, dx, z``). Each wheel evaluates the profile at its own position, so the rear
wheels see what the front wheels saw one wheelbase earlier *in distance* (not in time: a launch
starts at v = 0). Outside the sampled range the profile holds its end values.

The model is a pitch-plane (half-car) model, so the left and right tracks are the same profile;
no left/right coherence model is needed or implemented.

Roughness (paper eq. 15)
------------------------
The displacement PSD of ISO 8608 / GB 7031 with waviness w = 2:

.. math:: G_q(n) = G_q(n_0) (n / n_0)^{-2}, \\qquad n_0 = 0.1\\ \\mathrm{m^{-1}},

on 0.011 ≤ n ≤ 2.83 m⁻¹. :data:`ROAD_CLASSES` holds the geometric mean of each class
(A 16e-6 m³ … H 262144e-6 m³; each class spans ÷2…×2 of its mean; *not* the class upper
bounds, which double the PSD). The profile is generated in space by harmonic superposition
with deterministic amplitudes and uniform random phases,

.. math:: q(x) = \\sum_k \\sqrt{2 G_q(n_k) \\Delta n} \\cos(2 \\pi n_k x + \\varphi_k),

evaluated with one inverse real FFT over a periodic length of at least
:data:`GENERATION_POINTS` samples (Δn = 1/(N dx) ≈ 0.00076 m⁻¹ at dx = 1 cm, fine enough for the
0.011 m⁻¹ band edge even on a short road). The phases come from
``numpy.random.default_rng(seed)``: the same seed and dx give the same road bit for bit,
whatever the requested length (up to N·dx ≈ 1.3 km at dx = 1 cm), and the classes differ only by
the factor √(Gq ratio) — a class-B road is exactly twice the class-A road of the same seed.
The roughness is shifted so that q(0) = 0: the front contact point at t = 0 is the datum.
Class ``"I"`` is a smooth road (q ≡ 0).

Ramp
----
Flat up to ``ramp_start``, then a parabolic vertical curve of length ``ramp_transition`` on which
the slope rises linearly from 0 to the grade g, then the constant grade:

.. math::

    z_r(x) = \\begin{cases} 0 & x < x_s \\\\
             g (x - x_s)^2 / (2 L_t) & x_s \\le x < x_s + L_t \\\\
             g (x - x_s - L_t / 2) & x \\ge x_s + L_t \\end{cases}

Elevation and slope are continuous. The ``grade`` array holds the macro slope dz_r/dx of this
ramp alone (no roughness); grade resistance and the direction of traction use it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from dctval.core.errors import InputError
from dctval.model.declare import Array, Output, Param, Subsystem

#: Reference spatial frequency n0 [1/m] of ISO 8608 / GB 7031.
N0 = 0.1
#: Waviness exponent w [1] of the PSD.
WAVINESS = 2.0
#: Spatial-frequency band [1/m] over which the roughness is generated.
N_MIN, N_MAX = 0.011, 2.83
#: Minimum number of samples of the periodic generation grid (a power of two).
GENERATION_POINTS = 2**17

#: Gq(n0) [m³] per class: geometric means of ISO 8608 / GB 7031 (FIELD_NOTES); "I" is smooth.
ROAD_CLASSES: dict[str, float] = {
    "A": 16e-6,
    "B": 64e-6,
    "C": 256e-6,
    "D": 1024e-6,
    "E": 4096e-6,
    "F": 16384e-6,
    "G": 65536e-6,
    "H": 262144e-6,
    "I": 0.0,
}


@njit(cache=True)
def road_height(x: float, x0: float, dx: float, z: np.ndarray) -> float:
    """Elevation [m] at distance ``x`` [m] of a profile sampled at ``x0 + i·dx`` (numba kernel).

    Linear interpolation; constant beyond the ends. Passing the ``grade`` array instead of ``z``
    interpolates the macro slope [1].
    """
    u = (x - x0) / dx
    n = z.shape[0]
    if u <= 0.0:
        return z[0]
    if u >= n - 1:
        return z[n - 1]
    i = int(u)
    f = u - i
    return z[i] + f * (z[i + 1] - z[i])


@njit(cache=True)
def road_height_slope(x: float, x0: float, dx: float, z: np.ndarray) -> tuple[float, float]:
    """Elevation [m] and local slope dz/dx [1] of the piecewise-linear profile (numba kernel).

    The slope is that of the grid segment holding ``x`` (0 beyond the ends).
    """
    u = (x - x0) / dx
    n = z.shape[0]
    if u <= 0.0:
        return z[0], 0.0
    if u >= n - 1:
        return z[n - 1], 0.0
    i = int(u)
    f = u - i
    dz = z[i + 1] - z[i]
    return z[i] + f * dz, dz / dx


@njit(cache=True, inline="always")
def road_height_pair(x: float, x0: float, dx: float, z: np.ndarray,
                     grade: np.ndarray) -> tuple[float, float]:
    """:func:`road_height` of ``z`` and of ``grade`` at the same ``x`` in one pass (kernel)."""
    u = (x - x0) / dx
    n = z.shape[0]
    if u <= 0.0:
        return z[0], grade[0]
    if u >= n - 1:
        return z[n - 1], grade[n - 1]
    i = int(u)
    f = u - i
    return z[i] + f * (z[i + 1] - z[i]), grade[i] + f * (grade[i + 1] - grade[i])


@dataclass(frozen=True)
class RoadProfile:
    """A road sampled in space.

    Attributes
    ----------
    x0
        Distance of the first sample [m] (negative: the profile starts behind the rear axle).
    dx
        Sample spacing [m].
    z
        Total elevation [m] (roughness + ramp) at ``x0 + i·dx``; float64, contiguous.
    grade
        Macro slope dz/dx [1] of the ramp alone at the same points.
    """

    x0: float
    dx: float
    z: np.ndarray
    grade: np.ndarray

    @property
    def x(self) -> np.ndarray:
        """Sample positions [m]."""
        return self.x0 + self.dx * np.arange(self.z.size)

    @property
    def length(self) -> float:
        """Length covered by the samples [m]."""
        return self.dx * (self.z.size - 1)

    def height(self, x: np.ndarray | float) -> np.ndarray:
        """Total elevation [m] at ``x`` [m] (linear interpolation, held beyond the ends)."""
        return np.interp(x, self.x, self.z)

    def slope(self, x: np.ndarray | float) -> np.ndarray:
        """Macro slope (grade) dz/dx [1] of the ramp at ``x`` [m], without roughness."""
        return np.interp(x, self.x, self.grade)

    def local_slope(self, x: np.ndarray | float) -> np.ndarray:
        """Slope dz/dx [1] of the total profile (roughness included) at ``x`` [m]."""
        seg = np.diff(self.z) / self.dx
        u = (np.asarray(x, dtype=np.float64) - self.x0) / self.dx
        i = np.clip(np.floor(u).astype(np.int64), 0, seg.size - 1)
        inside = (u >= 0.0) & (u < self.z.size - 1)
        return np.where(inside, seg[i], 0.0)

    def ramp_height(self, x: np.ndarray | float) -> np.ndarray:
        """Elevation [m] of the ramp alone (integral of ``grade``, trapezoidal: exact here)."""
        zr = np.concatenate(([0.0], np.cumsum(0.5 * (self.grade[1:] + self.grade[:-1]))
                             * self.dx))
        zr -= np.interp(0.0, self.x, zr)
        return np.interp(x, self.x, zr)

    def roughness(self, x: np.ndarray | float) -> np.ndarray:
        """Elevation [m] of the random roughness alone at ``x`` [m]."""
        return self.height(x) - self.ramp_height(x)


def roughness_psd(n: np.ndarray | float, road_class: str) -> np.ndarray:
    """Displacement PSD Gq(n) [m³] of ``road_class`` at spatial frequency ``n`` [1/m] (eq. 15).

    Zero outside 0.011 ≤ n ≤ 2.83 m⁻¹ and for the smooth road ``"I"``.
    """
    gq0 = _class_gq0(road_class)
    n = np.asarray(n, dtype=np.float64)
    inside = (n >= N_MIN) & (n <= N_MAX)
    with np.errstate(divide="ignore"):
        g = gq0 * (np.where(n > 0, n, 1.0) / N0) ** (-WAVINESS)
    return np.where(inside, g, 0.0)


def _class_gq0(road_class: str) -> float:
    key = str(road_class).upper()
    if key not in ROAD_CLASSES:
        raise InputError(None, f"unknown road class {road_class!r}; known: "
                         f"{', '.join(ROAD_CLASSES)}")
    return ROAD_CLASSES[key]


def roughness_profile(road_class: str, n_points: int, dx: float, seed: int) -> np.ndarray:
    """Random roughness [m] of ``road_class`` at ``i·dx``, i < ``n_points``.

    Harmonic superposition with deterministic amplitudes √(2 Gq(n_k) Δn) and phases uniform on
    [0, 2π) from ``numpy.random.default_rng(seed)``; one inverse FFT on a periodic grid of
    max(:data:`GENERATION_POINTS`, next power of two ≥ ``n_points``) samples.
    """
    gq0 = _class_gq0(road_class)
    if gq0 == 0.0:
        return np.zeros(n_points)
    n_gen = GENERATION_POINTS
    while n_gen < n_points:
        n_gen *= 2
    k = np.arange(n_gen // 2 + 1)
    dn = 1.0 / (n_gen * dx)
    n = k * dn
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0.0, 2.0 * np.pi, size=k.size)
    amplitude = np.sqrt(2.0 * roughness_psd(n, road_class) * dn)
    spectrum = 0.5 * n_gen * amplitude * np.exp(1j * phase)
    spectrum[0] = 0.0
    q = np.fft.irfft(spectrum, n=n_gen)
    return q[:n_points]


def ramp_profile(x: np.ndarray, grade: float, ramp_start: float,
                 ramp_transition: float) -> tuple[np.ndarray, np.ndarray]:
    """Elevation [m] and macro slope [1] of the ramp at ``x`` [m].

    Flat before ``ramp_start`` [m], a parabolic vertical curve of length ``ramp_transition`` [m]
    (slope rising linearly from 0 to ``grade``), then the constant ``grade`` [1].
    """
    x = np.asarray(x, dtype=np.float64)
    s = x - ramp_start
    if ramp_transition > 0.0:
        frac = np.clip(s / ramp_transition, 0.0, 1.0)
        slope = grade * frac
        z = np.where(s < ramp_transition, 0.5 * grade * np.clip(s, 0.0, None) ** 2
                     / ramp_transition, grade * (s - 0.5 * ramp_transition))
    else:
        slope = np.where(s >= 0.0, grade, 0.0)
        z = grade * np.clip(s, 0.0, None)
    return z, slope


def make_road(
    road_class: str = "I",
    length: float = 100.0,
    *,
    grade: float = 0.0,
    ramp_start: float = 0.45,
    ramp_transition: float = 0.5,
    dx: float = 0.01,
    seed: int = 0,
    x0: float = -10.0,
) -> RoadProfile:
    """Generate a road: ISO 8608 roughness of ``road_class`` plus a ramp of ``grade``.

    Parameters
    ----------
    road_class
        ``"A"`` … ``"H"`` (ISO 8608 / GB 7031 class) or ``"I"`` (smooth).
    length
        Length of the profile [m] from ``x0``; the profile holds its end value beyond.
    grade
        Ramp grade [1] (rise/run; 0.10 = 10 %), negative downhill, |grade| ≤ 1.
    ramp_start
        Distance [m] at which the vertical curve onto the ramp begins (front axle at 0).
    ramp_transition
        Length [m] of the parabolic vertical curve; 0 gives a kink.
    dx
        Sample spacing [m]; 1 cm resolves the 2.83 m⁻¹ band edge 35 times over.
    seed
        Seed of the random phases (same seed → same road, bit for bit).
    x0
        Distance of the first sample [m]; must lie behind the rear axle (≤ −wheelbase − radius).

    Returns
    -------
    RoadProfile
    """
    if not (dx > 0.0 and np.isfinite(dx)):
        raise InputError(None, f"road sample spacing dx must be positive, got {dx}")
    if not (length > dx and np.isfinite(length)):
        raise InputError(None, f"road length must exceed dx = {dx} m, got {length}")
    if not (np.isfinite(grade) and abs(grade) <= 1.0):
        raise InputError(None, f"grade must be within -1…1 (rise/run), got {grade}")
    if not (ramp_transition >= 0.0 and np.isfinite(ramp_transition)):
        raise InputError(None, f"ramp_transition must be ≥ 0 m, got {ramp_transition}")
    if not np.isfinite(ramp_start):
        raise InputError(None, f"ramp_start must be finite, got {ramp_start}")
    n_points = int(round(length / dx)) + 1
    x = x0 + dx * np.arange(n_points)
    q = roughness_profile(road_class, n_points, dx, int(seed))
    if q.any():
        q = q - np.interp(0.0, x, q)
    zr, slope = ramp_profile(x, float(grade), float(ramp_start), float(ramp_transition))
    z = np.ascontiguousarray(q + zr, dtype=np.float64)
    return RoadProfile(float(x0), float(dx), z, np.ascontiguousarray(slope, dtype=np.float64))


def _derive(ctx) -> dict:
    road = ctx.road
    return {"P_ROAD_X0": road.x0, "P_ROAD_DX": road.dx,
            "AR_ROAD": [road.z, road.grade]}


def _signals(v) -> list:
    return [("road_height_f", v.aux("A_ROAD"), "m"), ("road_height_r", v.aux("A_ROAD", 2), "m"),
            ("road_grade_f", v.aux("A_GRADE"), "1")]


#: The road's declaration (:mod:`dctval.model.declare`): the profile under the wheels.
SUBSYSTEM = Subsystem(
    "road", "road profile and macro grade on a uniform grid",
    params=(Param("P_ROAD_X0", "m", None, "start of the road grid"),
            Param("P_ROAD_DX", "m", None, "road grid spacing")),
    outputs=(Output("A_ROAD", "m", "road height under each wheel centre", size=4),
             Output("A_GRADE", "1", "macro grade under the front axle")),
    arrays=(Array("AR_ROAD", "road height [m] and macro grade [1] on the grid"),),
    derive=_derive, signals=_signals)
