"""ISO/TS 18571 (ed. 2, 2024) objective rating of a comparison signal against a reference.

The rating combines four scores, each in [0, 1]:

* **corridor** Z — inner corridor of half-width :math:`\\delta_i = a_0 \\max|T|`, outer corridor
  :math:`\\delta_o = b_0 \\max|T|` (:math:`a_0 = 0.05`, :math:`b_0 = 0.5`) around the reference T;
  each sample scores 1 inside the inner corridor, 0 outside the outer one and
  :math:`((\\delta_o - |C - T|)/(\\delta_o - \\delta_i))^{k_Z}` in between (:math:`k_Z = 2`);
  Z is the mean over all samples.
* **phase** E_P — the comparison C is shifted against T by up to :math:`\\varepsilon_P N`
  samples (:math:`\\varepsilon_P = 0.2`) in both directions, truncating the overlap; the shift
  :math:`n_\\varepsilon` with the largest Pearson correlation wins (the smallest shift on ties,
  left shifts first); :math:`E_P = ((\\varepsilon_P N - n_\\varepsilon)/(\\varepsilon_P N))^{k_P}`
  with :math:`k_P = 1`.
* **magnitude** E_M — the phase-aligned (truncated) curves are warped by dynamic time warping
  (squared-difference local cost, unit-weight symmetric steps, Sakoe–Chiba band of 10 % of the
  length); the relative error :math:`\\varepsilon_M = \\lVert C_w - T_w \\rVert_1 /
  \\lVert T_w \\rVert_1` along the warping path gives
  :math:`E_M = ((\\varepsilon_M^* - \\varepsilon_M)/\\varepsilon_M^*)^{k_M}`, zero at
  :math:`\\varepsilon_M^* = 0.5`, :math:`k_M = 1`.
* **slope** E_S — central-difference derivatives of the phase-aligned curves, smoothed with a
  9-point moving average (1, 3, 5, 7 points at the ends); the relative slope error
  :math:`\\varepsilon_S = \\lVert C' - T' \\rVert_1 / \\lVert T' \\rVert_1` gives
  :math:`E_S = (\\varepsilon_S^* - \\varepsilon_S)/\\varepsilon_S^*`, zero at
  :math:`\\varepsilon_S^* = 2`.

Overall :math:`R = 0.4 Z + 0.2 (E_P + E_M + E_S)`; grade excellent for R > 0.94, good for
R > 0.80, fair for R > 0.58, else poor.

References: ISO/TS 18571:2024 "Road vehicles — Objective rating metric for non-ambiguous
signals"; ISO/TR 16250:2013; the TU Graz / OpenVT description of the ISO 18571 metric.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from numba import njit

from dctval.core.kernel_cache import install as _install_kernel_cache

# the kernels below are cached in the user cache, not in the package (before any @njit)
_install_kernel_cache("validate", [Path(__file__)])

#: Default parameters of ISO/TS 18571.
A0 = 0.05  # inner corridor half-width [fraction of max|reference|]
B0 = 0.5  # outer corridor half-width [fraction of max|reference|]
K_Z = 2.0  # corridor exponent [1]
K_P = 1.0  # phase exponent [1]
K_M = 1.0  # magnitude exponent [1]
EPS_P = 0.2  # largest time shift [fraction of the length]
EPS_M = 0.5  # magnitude error where E_M reaches 0 [1]
EPS_S = 2.0  # slope error where E_S reaches 0 [1]
DTW_BAND = 0.1  # Sakoe–Chiba band [fraction of the length]
WEIGHTS = (0.4, 0.2, 0.2, 0.2)  # corridor, phase, magnitude, slope

#: Grade thresholds on the overall rating R (strictly greater than).
GRADES = (("excellent", 0.94), ("good", 0.80), ("fair", 0.58))


@dataclass(frozen=True)
class ISO18571Result:
    """The ISO/TS 18571 rating of one signal pair.

    Attributes
    ----------
    overall
        R = 0.4 Z + 0.2 (E_P + E_M + E_S) [1].
    corridor, phase, magnitude, slope
        The component scores Z, E_P, E_M, E_S [1], each in [0, 1].
    grade
        ``"excellent"``, ``"good"``, ``"fair"`` or ``"poor"``.
    shift
        Time shift n_ε·dt applied for phase alignment [s]; positive when the comparison lags
        the reference.
    correlation
        Pearson correlation at that shift [1].
    magnitude_error
        ε_M, the relative L1 error of the warped curves [1].
    slope_error
        ε_S, the relative L1 error of the smoothed derivatives [1].
    n
        Number of samples compared.
    """

    overall: float
    corridor: float
    phase: float
    magnitude: float
    slope: float
    grade: str
    shift: float
    correlation: float
    magnitude_error: float
    slope_error: float
    n: int

    def to_dict(self) -> dict[str, float | str | int]:
        """All fields as plain Python values."""
        return asdict(self)


def grade(overall: float) -> str:
    """The ISO/TS 18571 grade of an overall rating R [1]."""
    for name, threshold in GRADES:
        if overall > threshold:
            return name
    return "poor"


def corridor_score(reference: np.ndarray, comparison: np.ndarray, *, a0: float = A0,
                   b0: float = B0, k_z: float = K_Z) -> float:
    """Corridor score Z [1] of ``comparison`` against ``reference`` (same length, same units)."""
    ref = np.asarray(reference, dtype=np.float64)
    cmp_ = np.asarray(comparison, dtype=np.float64)
    norm = float(np.max(np.abs(ref))) if ref.size else 0.0
    diff = np.abs(cmp_ - ref)
    if norm == 0.0:
        return float(np.mean(diff == 0.0))
    inner, outer = a0 * norm, b0 * norm
    score = np.clip((outer - diff) / (outer - inner), 0.0, 1.0) ** k_z
    score[diff <= inner] = 1.0
    score[diff >= outer] = 0.0
    return float(np.mean(score))


@njit(cache=True)
def _pearson(x: np.ndarray, y: np.ndarray) -> float:
    n = x.shape[0]
    mx = 0.0
    my = 0.0
    for i in range(n):
        mx += x[i]
        my += y[i]
    mx /= n
    my /= n
    sxy = 0.0
    sxx = 0.0
    syy = 0.0
    for i in range(n):
        dx = x[i] - mx
        dy = y[i] - my
        sxy += dx * dy
        sxx += dx * dx
        syy += dy * dy
    if sxx == 0.0 or syy == 0.0:
        return 1.0 if (sxx == 0.0 and syy == 0.0) else 0.0
    return sxy / math.sqrt(sxx * syy)


@njit(cache=True)
def _best_shift(ref: np.ndarray, cmp_: np.ndarray, max_shift: int) -> tuple[int, float]:
    """Signed shift [samples] with the largest Pearson correlation; ties keep the smaller."""
    n = ref.shape[0]
    best = _pearson(ref, cmp_)
    best_k = 0
    for k in range(1, max_shift):
        if n - k < 2:
            break
        # comparison moved left: it lagged the reference by k samples; a gain below 1e-12
        # is rounding, not a better alignment (a periodic curve must keep the smaller shift)
        left = _pearson(ref[: n - k], cmp_[k:])
        if left > best + 1e-12:
            best = left
            best_k = k
        right = _pearson(ref[k:], cmp_[: n - k])
        if right > best + 1e-12:
            best = right
            best_k = -k
    return best_k, best


def phase_shift(reference: np.ndarray, comparison: np.ndarray, *,
                eps_p: float = EPS_P) -> tuple[int, float]:
    """The phase-alignment shift n_ε [samples] and its Pearson correlation [1].

    Positive when the comparison lags the reference (it is moved left to align). Shifts up
    to ``eps_p`` of the length are tried.
    """
    ref = np.ascontiguousarray(reference, dtype=np.float64)
    cmp_ = np.ascontiguousarray(comparison, dtype=np.float64)
    max_shift = int(math.floor(ref.shape[0] * eps_p)) + 1
    k, rho = _best_shift(ref, cmp_, max_shift)
    return int(k), float(rho)


def phase_score(shift: int, n: int, *, eps_p: float = EPS_P, k_p: float = K_P) -> float:
    """Phase score E_P [1] of a shift of ``shift`` samples in a signal of ``n`` samples."""
    limit = eps_p * n
    if shift == 0:
        return 1.0
    if abs(shift) >= limit:
        return 0.0
    return float(((limit - abs(shift)) / limit) ** k_p)


def _apply_shift(ref: np.ndarray, cmp_: np.ndarray, shift: int) -> tuple[np.ndarray, np.ndarray]:
    n = ref.shape[0]
    if shift > 0:
        return ref[: n - shift], cmp_[shift:]
    if shift < 0:
        return ref[-shift:], cmp_[: n + shift]
    return ref, cmp_


@njit(cache=True)
def _dtw_path(x: np.ndarray, y: np.ndarray, band: int) -> tuple[np.ndarray, np.ndarray]:
    """Warping path of x against y: squared cost, unit-weight steps, |i − j| < band."""
    n = x.shape[0]
    m = y.shape[0]
    width = 2 * band + 1
    inf = np.inf
    acc = np.full((n, width), inf)
    step = np.zeros((n, width), dtype=np.int8)  # 0 diagonal, 1 from (i-1, j), 2 from (i, j-1)
    for i in range(n):
        j_lo = max(0, i - band + 1)
        j_hi = min(m - 1, i + band - 1)
        for j in range(j_lo, j_hi + 1):
            c = (x[i] - y[j]) ** 2
            b = j - i + band
            if i == 0 and j == 0:
                acc[i, b] = c
                continue
            best = inf
            s = 0
            if i > 0 and j > 0:
                v = acc[i - 1, b]  # (i-1, j-1) has the same offset
                if v < best:
                    best = v
                    s = 0
            if i > 0 and b + 1 < width:
                v = acc[i - 1, b + 1]  # (i-1, j)
                if v < best:
                    best = v
                    s = 1
            if j > 0 and b - 1 >= 0:
                v = acc[i, b - 1]  # (i, j-1)
                if v < best:
                    best = v
                    s = 2
            acc[i, b] = c + best
            step[i, b] = s
    path_i = np.empty(n + m, dtype=np.int64)
    path_j = np.empty(n + m, dtype=np.int64)
    i = n - 1
    j = m - 1
    k = 0
    while True:
        path_i[k] = i
        path_j[k] = j
        k += 1
        if i == 0 and j == 0:
            break
        s = step[i, j - i + band]
        if s == 0:
            i -= 1
            j -= 1
        elif s == 1:
            i -= 1
        else:
            j -= 1
    return path_i[:k][::-1].copy(), path_j[:k][::-1].copy()


def dtw_warp(x: np.ndarray, y: np.ndarray, *, band: float = DTW_BAND
             ) -> tuple[np.ndarray, np.ndarray]:
    """Both curves sampled along their dynamic-time-warping path.

    Parameters
    ----------
    x, y
        Equal-length curves (same unit).
    band
        Sakoe–Chiba band as a fraction of the length: |i − j| < ceil(band·n).
    """
    xa = np.ascontiguousarray(x, dtype=np.float64)
    ya = np.ascontiguousarray(y, dtype=np.float64)
    if xa.shape != ya.shape:
        raise ValueError("dtw_warp needs curves of equal length")
    width = max(int(math.ceil(band * xa.shape[0])), 1)
    pi, pj = _dtw_path(xa, ya, width)
    return xa[pi], ya[pj]


def _relative_l1(c: np.ndarray, t: np.ndarray) -> float:
    num = float(np.sum(np.abs(c - t)))
    den = float(np.sum(np.abs(t)))
    if den == 0.0:
        return 0.0 if num == 0.0 else math.inf
    return num / den


def magnitude_error(reference: np.ndarray, comparison: np.ndarray, *,
                    band: float = DTW_BAND) -> float:
    """ε_M [1]: relative L1 error of the DTW-warped curves (already phase-aligned)."""
    c_w, t_w = dtw_warp(comparison, reference, band=band)
    return _relative_l1(c_w, t_w)


def magnitude_score(error: float, *, eps_m: float = EPS_M, k_m: float = K_M) -> float:
    """Magnitude score E_M [1] of a magnitude error ε_M."""
    if error <= 0.0:
        return 1.0
    if error >= eps_m:
        return 0.0
    return float(((eps_m - error) / eps_m) ** k_m)


def smoothed_derivative(x: np.ndarray, dt: float) -> np.ndarray:
    """Central-difference derivative [unit/s] smoothed by a 9-point moving average.

    The first and last four samples average the first/last 1, 3, 5, 7 derivative values.
    """
    d = np.gradient(np.asarray(x, dtype=np.float64), dt)
    n = d.shape[0]
    out = np.empty_like(d)
    if n >= 9:
        c = np.concatenate(([0.0], np.cumsum(d)))
        out[4 : n - 4] = (c[9:] - c[:-9]) / 9.0
    for idx, width in enumerate((1, 3, 5, 7)):
        if idx >= n:
            break
        out[idx] = d[: min(width, n)].mean()
        out[n - 1 - idx] = d[max(n - width, 0):].mean()
    return out


def slope_error(reference: np.ndarray, comparison: np.ndarray, dt: float) -> float:
    """ε_S [1]: relative L1 error of the smoothed derivatives (curves already aligned)."""
    return _relative_l1(smoothed_derivative(comparison, dt), smoothed_derivative(reference, dt))


def slope_score(error: float, *, eps_s: float = EPS_S) -> float:
    """Slope score E_S [1] of a slope error ε_S."""
    if error <= 0.0:
        return 1.0
    if error >= eps_s:
        return 0.0
    return float((eps_s - error) / eps_s)


def iso18571(reference: np.ndarray, comparison: np.ndarray, dt: float) -> ISO18571Result:
    """ISO/TS 18571 rating of ``comparison`` (e.g. simulation) against ``reference`` (test).

    Parameters
    ----------
    reference
        Reference curve on a uniform time base (any unit).
    comparison
        Comparison curve, same length and unit.
    dt
        Sample interval [s].

    Returns
    -------
    ISO18571Result
        Overall rating, the four component scores and the intermediate errors.
    """
    ref = np.ascontiguousarray(reference, dtype=np.float64)
    cmp_ = np.ascontiguousarray(comparison, dtype=np.float64)
    if ref.ndim != 1 or ref.shape != cmp_.shape:
        raise ValueError(f"iso18571 needs two 1-D curves of equal length, got {ref.shape} "
                         f"and {cmp_.shape}")
    if ref.shape[0] < 10:
        raise ValueError(f"iso18571 needs at least 10 samples, got {ref.shape[0]}")
    if not (np.all(np.isfinite(ref)) and np.all(np.isfinite(cmp_))):
        raise ValueError("iso18571 curves contain NaN or infinite values")
    if not dt > 0:
        raise ValueError("dt must be positive")
    n = ref.shape[0]
    z = corridor_score(ref, cmp_)
    shift, rho = phase_shift(ref, cmp_)
    e_p = phase_score(shift, n)
    ref_s, cmp_s = _apply_shift(ref, cmp_, shift)
    eps_m = magnitude_error(ref_s, cmp_s)
    e_m = magnitude_score(eps_m)
    eps_s = slope_error(ref_s, cmp_s, dt)
    e_s = slope_score(eps_s)
    w_z, w_p, w_m, w_s = WEIGHTS
    overall = w_z * z + w_p * e_p + w_m * e_m + w_s * e_s
    return ISO18571Result(
        overall=float(overall), corridor=z, phase=e_p, magnitude=e_m, slope=e_s,
        grade=grade(overall), shift=float(shift * dt), correlation=rho,
        magnitude_error=float(eps_m), slope_error=float(eps_s), n=int(n),
    )
