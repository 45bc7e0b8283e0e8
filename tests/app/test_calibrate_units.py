"""The calibration's building blocks with analytic answers (no simulation)."""

from __future__ import annotations

import numpy as np
import pytest

from dctval.app.calibrate_fit import effective_samples, uncertainty
from dctval.app.calibrate_problem import (
    FreeParameter,
    apply_factors,
    parse_free,
    resolve_free,
)
from dctval.core.errors import InputError


def test_parse_free_bounds():
    assert parse_free("mounts.stiffness") == FreeParameter("mounts.stiffness", 0.5, 2.0)
    assert parse_free("clutch.mu_*=0.8:1.25") == FreeParameter("clutch.mu_*", 0.8, 1.25)
    for bad in ("mounts.stiffness=1.2:0.8", "mounts.stiffness=a:b", "x y", "m=0:2"):
        with pytest.raises(InputError):
            parse_free(bad)


def test_patterns_match_like_tolerance_keys_and_scale_everything_matched():
    from dctval.model.params_toml import load_params

    base = load_params()
    free = resolve_free(base, [parse_free("clutch.mu_*"), parse_free("mounts.stiffness")])
    assert free[0].paths == ("clutch.mu_kinetic", "clutch.mu_static")
    out = apply_factors(base, free, np.array([1.1, 0.8]))
    assert out.clutch.mu_kinetic == pytest.approx(1.1 * base.clutch.mu_kinetic)
    assert out.clutch.mu_static / out.clutch.mu_kinetic == pytest.approx(
        base.clutch.mu_static / base.clutch.mu_kinetic)          # ratio kept
    np.testing.assert_allclose(np.array(out.mounts.stiffness),
                               0.8 * np.array(base.mounts.stiffness))
    assert out.mounts.damping == base.mounts.damping
    # integer fields (tooth counts, surfaces) are never scaled
    assert resolve_free(base, [parse_free("gears.first.*")])[0].paths == (
        "gears.first.contact_ratio", "gears.first.damping_ratio", "gears.first.phase",
        "gears.first.pinion_radius", "gears.first.single_tooth_stiffness")
    with pytest.raises(InputError, match="matches no"):
        resolve_free(base, [parse_free("clutch.surfaces")])
    with pytest.raises(InputError, match="already scaled"):
        resolve_free(base, [parse_free("clutch.mu_*"), parse_free("clutch.mu_static")])


def test_standard_errors_of_a_linear_model_match_the_textbook_formula():
    """y = a·x + b + noise: least squares errors are s²(XᵀX)⁻¹ with s² = RSS/(m−2)."""
    rng = np.random.default_rng(1)
    x = np.linspace(0.0, 1.0, 400)
    jac = np.column_stack([x, np.ones_like(x)])
    r = rng.normal(0.0, 0.3, x.size)
    u = uncertainty(jac, r, ["a", "b"])
    s2 = float(r @ r) / (x.size - 2)
    cov = s2 * np.linalg.inv(jac.T @ jac)
    # white residuals: the correlation time is close to 1, so the errors are the textbook ones
    assert u.correlation_time < 1.3
    np.testing.assert_allclose(u.std_errors, np.sqrt(np.diag(cov)) * np.sqrt(
        u.correlation_time), rtol=1e-9)
    assert u.correlation[0, 1] == pytest.approx(cov[0, 1] / np.sqrt(cov[0, 0] * cov[1, 1]))
    assert u.correlation[0, 1] < -0.8        # slope and intercept of x in [0, 1] anticorrelate
    assert u.unidentifiable == {}


def test_unidentifiable_columns_are_named():
    rng = np.random.default_rng(2)
    m = 500
    a = rng.normal(size=m)
    jac = np.column_stack([a, a * 2.0 + 1e-3 * rng.normal(size=m), np.zeros(m),
                           rng.normal(size=m)])
    u = uncertainty(jac, 0.01 * rng.normal(size=m), ["k1", "k2", "dead", "ok"])
    assert set(u.unidentifiable) == {"k1", "k2", "dead"}
    assert "correlation" in u.unidentifiable["k1"] and "k2" in u.unidentifiable["k1"]
    assert "near-zero sensitivity" in u.unidentifiable["dead"]
    assert np.isinf(u.std_errors[2])
    assert np.isfinite(u.std_errors[3])


def test_effective_samples_of_white_and_ar1_noise():
    rng = np.random.default_rng(3)
    n = 20000
    white = rng.normal(size=n)
    assert effective_samples(white) == pytest.approx(n, rel=0.1)
    phi = 0.9
    e = rng.normal(size=n)
    ar = np.empty(n)
    ar[0] = e[0]
    for i in range(1, n):
        ar[i] = phi * ar[i - 1] + e[i]
    # integrated autocorrelation time of AR(1): (1 + φ)/(1 − φ) = 19
    assert effective_samples(ar) == pytest.approx(n / 19.0, rel=0.25)


def test_params_file_round_trip_bit_for_bit(tmp_path):
    from dataclasses import replace

    from dctval.app.params_writer import params_toml_text, write_text_atomic
    from dctval.model.params_toml import load_params

    base = load_params()
    path = write_text_atomic(tmp_path / "all.toml", params_toml_text(base, header=["x"]))
    back = load_params(path)
    assert replace(back, source=(), sha256="") == replace(base, source=(), sha256="")
    changed = replace(base, body=replace(base.body, mass=1234.5))
    text = params_toml_text(changed, reference=base, comments={"body.mass": "new"})
    assert text.strip().splitlines() == ["[body]", "mass = 1234.5  # new"]


class _Quadratic:
    """A picklable stand-in for a CalibrationProblem: r(k) = (k − target) · w."""

    cases = [None]

    def residuals(self, factors):
        k = np.asarray(factors, float)
        return np.concatenate([(k - np.array([1.3, 0.7])) * w for w in (1.0, 2.0, 3.0)])


@pytest.mark.parametrize("mode", ["serial", "processes", "dask"])
def test_evaluator_modes_agree_and_fit_finds_the_minimum(mode):
    from dctval.app.calibrate_fit import Evaluator, fit

    points = [np.array([1.0, 1.0]), np.array([1.2, 0.9]), np.array([0.6, 1.9])]
    expected = [_Quadratic().residuals(p) for p in points]
    cluster = None
    kwargs = {"jobs": 1}
    if mode == "processes":
        kwargs = {"jobs": 2}
    elif mode == "dask":
        distributed = pytest.importorskip("distributed")
        cluster = distributed.LocalCluster(n_workers=1, processes=False, dashboard_address=None)
        kwargs = {"scheduler": cluster.scheduler_address}
    try:
        with Evaluator(_Quadratic(), **kwargs) as ev:
            got = ev.map(points)
            for a, b in zip(got, expected):
                np.testing.assert_allclose(a, b)
            out = fit(ev, np.array([0.5, 0.5]), np.array([2.0, 2.0]), max_iterations=10)
    finally:
        if cluster is not None:
            cluster.close()
    np.testing.assert_allclose(out.factors, [1.3, 0.7], atol=1e-6)
    assert out.cost < 1e-10 < out.cost_initial
    assert out.history[0]["factors"] == [1.0, 1.0]


def test_mount_peak_residual_measures_the_frequency_difference():
    """Jerk tones at 9 and 10 Hz: the spectral residual is weight × Δf / scale."""
    from dctval.app.calibrate_problem import (
        MOUNT_PEAK_SCALE,
        MOUNT_PEAK_WEIGHT,
        CalibrationProblem,
        LaunchCase,
    )
    from dctval.validate.align import AlignedLaunch

    rate = 500.0
    t = np.arange(0, 4.0, 1 / rate)
    speed = np.full(t.size, 150.0)
    aligned = AlignedLaunch(t=t, rate=rate,
                            measured={"jerk_x": np.sin(2 * np.pi * 9.0 * t),
                                      "engine_speed": speed},
                            simulated={"jerk_x": np.sin(2 * np.pi * 10.0 * t),
                                       "engine_speed": speed})
    problem = CalibrationProblem(None, [], [], spectral=True, band=None)
    case = LaunchCase("x", "x", None, None, None, 0.0, 4.0, 4.0)
    r = problem.case_residuals(case, aligned)
    # engine speeds agree (0), jerk differs; the last residual is the mount peak
    assert r.size == 2 * t.size + 1
    assert r[-1] == pytest.approx(MOUNT_PEAK_WEIGHT * 1.0 / MOUNT_PEAK_SCALE, rel=0.05)
    aligned.simulated["jerk_x"] = aligned.measured["jerk_x"]
    assert problem.case_residuals(case, aligned)[-1] == 0.0
