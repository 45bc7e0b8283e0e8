"""Burckhardt adhesion curves: peaks, the analytic optimum, antisymmetry, kernel vs numpy."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from dctval.core.errors import InputError
from dctval.model.surfaces import (
    BURCKHARDT_SETS,
    SURFACES,
    adhesion_coefficient,
    adhesion_curve,
    get_surface,
    peak_adhesion,
    peak_slip,
    scale_to_peak,
)

SLIP = np.linspace(0.0, 1.0, 200001)


@pytest.mark.parametrize("name, mu", [("dry-asphalt", 0.85), ("snow", 0.2)])
def test_paper_peak_values(name, mu):
    surface = SURFACES[name]
    assert surface.mu_peak == mu
    assert surface.mu(SLIP).max() == pytest.approx(mu, rel=1e-6)


def test_peak_ranges_of_other_surfaces():
    assert 0.5 <= SURFACES["wet"].mu_peak <= 0.6
    assert 0.55 <= SURFACES["gravel"].mu_peak <= 0.6
    assert 0.08 <= SURFACES["ice"].mu_peak <= 0.1
    order = ["dry-asphalt", "gravel", "wet", "snow", "ice"]
    peaks = [SURFACES[n].mu_peak for n in order]
    assert peaks == sorted(peaks, reverse=True)


@pytest.mark.parametrize("name", ["dry-asphalt", "wet", "gravel", "snow"])
def test_slip_at_peak_is_the_analytic_optimum(name):
    s = SURFACES[name]
    analytic = math.log(s.c1 * s.c2 / s.c3) / s.c2
    assert s.slip_at_peak == pytest.approx(analytic, rel=1e-12)
    numeric = SLIP[np.argmax(s.mu(SLIP))]
    assert numeric == pytest.approx(analytic, abs=2e-5)
    # and a scalar optimiser agrees
    res = minimize_scalar(lambda x: -s.mu(x), bounds=(0.0, 1.0), method="bounded",
                          options={"xatol": 1e-10})
    assert res.x == pytest.approx(analytic, abs=1e-6)
    assert -res.fun == pytest.approx(s.mu_peak, rel=1e-9)


def test_published_shape_peaks():
    # the unscaled Burckhardt dry-asphalt set peaks at mu ~ 1.17 near 17 % slip
    c1, c2, c3 = BURCKHARDT_SETS["asphalt-dry"]
    assert peak_slip(c1, c2, c3) == pytest.approx(0.170, abs=1e-3)
    assert peak_adhesion(c1, c2, c3) == pytest.approx(1.170, abs=2e-3)


def test_scaling_keeps_the_slip_of_the_peak():
    for shape, (c1, c2, c3) in BURCKHARDT_SETS.items():
        k1, k2, k3 = scale_to_peak(c1, c2, c3, 0.42)
        assert k2 == c2
        assert peak_slip(k1, k2, k3) == pytest.approx(peak_slip(c1, c2, c3), rel=1e-12), shape
        assert peak_adhesion(k1, k2, k3) == pytest.approx(0.42, rel=1e-12)


def test_ice_has_no_interior_peak():
    ice = SURFACES["ice"]
    assert ice.c3 == 0.0 and ice.slip_at_peak == 1.0
    mu = ice.mu(SLIP)
    assert np.all(np.diff(mu) >= 0.0)
    assert mu[-1] == pytest.approx(ice.mu_peak)


def test_braking_slip_is_antisymmetric_and_clipped():
    s = SURFACES["wet"]
    x = np.linspace(-1.5, 1.5, 301)
    mu = s.mu(x)
    assert np.allclose(mu, -s.mu(-x))
    assert s.mu(1.5) == s.mu(1.0) and s.mu(-2.0) == -s.mu(1.0)
    assert s.mu(0.0) == 0.0
    # the initial slope is c1 c2 - c3 (slip stiffness per unit load)
    eps = 1e-7
    assert (s.mu(eps) / eps) == pytest.approx(s.c1 * s.c2 - s.c3, rel=1e-5)


def test_numba_kernel_matches_the_numpy_curve():
    rng = np.random.default_rng(1)
    x = rng.uniform(-1.2, 1.2, 1000)
    for s in SURFACES.values():
        kernel = np.array([adhesion_coefficient(v, s.c1, s.c2, s.c3) for v in x])
        assert np.allclose(kernel, adhesion_curve(x, s.c1, s.c2, s.c3), rtol=0, atol=1e-15)


def test_unknown_surface_lists_the_known():
    with pytest.raises(InputError, match="dry-asphalt"):
        get_surface("mud")
    with pytest.raises(InputError):
        scale_to_peak(1.0, 10.0, 0.1, -0.5)
