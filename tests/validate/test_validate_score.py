"""Scoring one aligned launch: ratings, KPI criteria, spectral features, verdicts."""

from __future__ import annotations

import math

import numpy as np
import pytest
from validate_synthetic import KPI_MEASURED, KPI_SIMULATED, synthetic_aligned

from dctval.validate.iso18571 import iso18571
from dctval.validate.score import judge, score_launch
from dctval.validate.spectra import band_mean_square, band_peak, spectral_features
from dctval.validate.tolerances import default_tolerances


@pytest.fixture
def aligned():
    return synthetic_aligned()


def test_score_launch_rates_every_history_and_judges_every_criterion(aligned):
    tol = default_tolerances()
    scores = score_launch(0, aligned, KPI_MEASURED, KPI_SIMULATED, tol)
    assert set(scores.iso) == {"engine_speed", "clutch1_speed", "jerk_x", "jerk_z"}
    # the ratings are exactly the library's on the same arrays
    ref = iso18571(aligned.measured["jerk_x"], aligned.simulated["jerk_x"], aligned.dt)
    assert scores.iso["jerk_x"] == ref
    # the model lags by 20 ms = 10 samples → the phase alignment finds it
    assert scores.iso["jerk_x"].shift == pytest.approx(0.02, abs=2 / aligned.rate)
    keys = [c.key for c in scores.criteria]
    assert len(keys) == len(set(keys)) == len(tol)
    by_key = {c.key: c for c in scores.criteria}
    # starting time: |1.62 − 1.50| = 0.12 s ≤ 0.25 → pass
    st = by_key["kpi.starting_time_abs"]
    assert st.value == pytest.approx(0.12)
    assert st.verdict == "pass"
    assert "vs allowed ≤ 0.25 s" in st.message
    # slip work: 4000/12000 = 0.333 → warn (pass 0.2, warn 0.4)
    sw = by_key["kpi.slip_work_rel"]
    assert sw.value == pytest.approx(1 / 3)
    assert sw.verdict == "warn"
    # NaN on the model side → skip, not pass
    assert by_key["kpi.max_jerk_z_end_rel"].verdict == "skip"


def test_spectral_features_find_mount_and_order2_peaks(aligned):
    omega = aligned.measured["engine_speed"]
    feats = spectral_features(aligned.measured["jerk_x"], aligned.rate, omega)
    assert feats["mount_peak_frequency"] == pytest.approx(10.0, abs=0.5)
    # order 2 of 1500 → 1800 rpm sweeps 50 → 60 Hz (the speed carries 1 rad/s noise)
    assert feats["order2_band_low"] == pytest.approx(50.0, abs=1.0)
    assert feats["order2_band_high"] == pytest.approx(60.0, abs=1.0)
    # tracked along the crank angle, the 0.4 m/s³ order-2 component reads 0.4 in full
    assert feats["order2_peak_amplitude"] == pytest.approx(0.4, rel=0.1)
    assert 50.0 <= feats["order2_peak_frequency"] <= 60.0
    # the spectrum's largest bin in the swept band lies in the band
    assert 50.0 <= feats["order2_band_peak_frequency"] <= 60.0
    # and the frequency belongs to the time of the peak: 2·n(t)/60
    n_at = 1500 + 150 * feats["order2_peak_time"]
    assert feats["order2_peak_frequency"] == pytest.approx(2 * n_at / 60, abs=1.0)


def test_order2_is_tracked_not_smeared_by_the_sweep():
    # a pure order-2 tone of 1 m/s³ while the engine sweeps 800 → 2400 rpm: one FFT over the
    # span spreads it over 27–80 Hz, the tracked amplitude stays 1
    from dctval.validate.spectra import amplitude_spectrum, order2_peak

    fs = 500.0
    t = np.arange(int(2.0 * fs)) / fs
    omega = (800 + 800 * t) * 2 * math.pi / 60
    theta = np.concatenate([[0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) / fs)])
    x = np.sin(2 * theta)
    peak = order2_peak(x, fs, omega)
    assert peak["amplitude"] == pytest.approx(1.0, rel=0.03)
    assert peak["frequency"] == pytest.approx(2 * (800 + 800 * peak["time"]) / 60, rel=0.02)
    assert peak["present"] == 1.0 and peak["snr"] > 10
    _, a = amplitude_spectrum(x, fs)
    assert a.max() < 0.5
    # a constant speed and a span shorter than one frame
    const = order2_peak(np.sin(2 * 150.0 * t), fs, 150.0)
    assert const["amplitude"] == pytest.approx(1.0, rel=0.03)
    assert const["frequency"] == pytest.approx(2 * 150.0 / (2 * math.pi))
    assert all(math.isnan(v) for v in order2_peak(x[:50], fs, omega[:50]).values())
    # white noise alone: a track maximum exists, but order 2 is not there
    noise = order2_peak(np.random.default_rng(5).normal(0, 1.0, t.size), fs, omega)
    assert noise["present"] == 0.0 and noise["snr"] < 2


def test_order2_is_not_the_mount_transient():
    # a launch's 10 Hz mount oscillation of 40 m/s³ beside a 0.2 m/s³ order 2 from 800 rpm:
    # without the high-pass its leakage into the 0.25 s frames would read as order 2
    from dctval.validate.spectra import order2_peak

    fs = 500.0
    t = np.arange(int(2.0 * fs)) / fs
    omega = (800 + 600 * t) * 2 * math.pi / 60
    theta = np.concatenate([[0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) / fs)])
    x = 40.0 * np.exp(-2 * t) * np.sin(2 * math.pi * 10.0 * t) + 0.2 * np.sin(2 * theta)
    assert order2_peak(x, fs, omega)["amplitude"] == pytest.approx(0.2, rel=0.1)


def test_band_peak_and_parseval_on_a_tone():
    fs, n = 1000.0, 4000
    t = np.arange(n) / fs
    x = 2.0 * np.sin(2 * np.pi * 12.5 * t) + 0.5 * np.sin(2 * np.pi * 80 * t)
    from dctval.validate.spectra import amplitude_spectrum

    f, a = amplitude_spectrum(x, fs)
    freq, amp = band_peak(f, a, 8, 14)
    assert freq == pytest.approx(12.5, abs=0.05)
    assert amp == pytest.approx(2.0, rel=0.02)
    # mean square of the 12.5 Hz tone alone: A²/2 = 2; the whole signal: 2 + 0.125
    assert band_mean_square(x, fs, 0, 40) == pytest.approx(2.0, rel=1e-3)
    assert band_mean_square(x, fs, 0, fs / 2) == pytest.approx(np.var(x), rel=1e-9)


def test_judge_min_mode_message_and_fail():
    tol = default_tolerances()["iso18571.engine_speed"]
    c = judge(2, tol, math.nan, math.nan, "1", rating=0.5)
    assert c.verdict == "fail"
    assert c.message == "measured R = 0.5 vs allowed ≥ 0.8"
    assert c.launch == 2


def test_band_peak_on_a_slope_stays_in_the_band():
    # a strong 5 Hz tone leaks into the 8–14 Hz band: the largest in-band bin is its edge,
    # not a peak; it must not be "refined" to somewhere outside the band
    fs, n = 500.0, 950
    t = np.arange(n) / fs
    x = 10 * np.sin(2 * np.pi * 5.0 * t)
    from dctval.validate.spectra import amplitude_spectrum

    f, a = amplitude_spectrum(x, fs)
    freq, _ = band_peak(f, a, 8.0, 14.0)
    assert 8.0 - (f[1] - f[0]) <= freq <= 14.0


def test_order2_frequency_is_reported_but_not_judged(aligned):
    # order 2 lies at 2·n/60 by definition: where along the sweep its amplitude peaks is
    # information (in the spectra), not a criterion; the tracked amplitude is judged
    scores = score_launch(0, aligned, KPI_MEASURED, KPI_SIMULATED, default_tolerances())
    keys = {c.key for c in scores.criteria}
    assert not any("order2_peak_frequency" in k for k in keys)
    for jq in ("jerk_x", "jerk_z"):
        assert f"spectra.{jq}_order2_peak_amplitude_rel" in keys
        f_m = scores.spectra_measured[jq]["order2_peak_frequency"]
        lo, hi = (scores.spectra_measured[jq][k] for k in ("order2_band_low", "order2_band_high"))
        assert lo - 1.0 <= f_m <= hi + 1.0


def test_a_tolerance_file_naming_the_retired_order2_frequency_says_so(tmp_path):
    from dctval.core.errors import InputError
    from dctval.validate.tolerances import load_tolerances

    path = tmp_path / "tol.toml"
    path.write_text("[spectra]\njerk_x_order2_peak_frequency_abs = { pass = 3.0, warn = 6.0 }\n")
    with pytest.raises(InputError, match="retired.*information only"):
        load_tolerances(path)


def test_message_never_shows_the_limit_for_a_value_that_misses_it():
    tol = default_tolerances()["iso18571.engine_speed"]
    c = judge(0, tol, math.nan, math.nan, "1", rating=0.79996)
    assert c.verdict == "warn"
    assert "R = 0.8 " not in c.message and "0.79996" in c.message


def test_mount_peak_reads_a_resonance_not_one_scattered_bin():
    # a decaying 10 Hz ring (ζ = 0.12) keeps its smoothed peak near its true spectral peak,
    # while a narrow 9.5 Hz beat added on one bin moves the raw maximum by tens of per cent
    from dctval.validate.spectra import (
        MOUNT_SMOOTHING,
        amplitude_spectrum,
        smoothed_amplitude,
    )

    fs, n = 500.0, 1000
    t = np.arange(n) / fs
    wn, zeta = 2 * np.pi * 10.0, 0.12
    ring = 10 * np.exp(-zeta * wn * t) * np.sin(wn * np.sqrt(1 - zeta**2) * t)
    f, a = amplitude_spectrum(ring, fs)
    smooth = smoothed_amplitude(f, a, MOUNT_SMOOTHING)
    _, raw_peak = band_peak(f, a, 8, 14)
    _, smooth_peak = band_peak(f, smooth, 8, 14)
    # the resonance (2.4 Hz wide at half power) loses little: measured −11 %
    assert smooth_peak == pytest.approx(raw_peak, rel=0.15)
    # power is conserved by the moving average (away from the edges)
    inner = slice(10, -10)
    assert np.sum(smooth[inner] ** 2) == pytest.approx(np.sum(a[inner] ** 2), rel=0.02)
    # a steady tone is no resonance: over a 2 s span (3 bins) its Hann lines 1, ½, ½ average
    # to a power of ½ — the same factor on test and model, so the relative criterion holds
    tone = np.sin(2 * np.pi * 10.0 * np.arange(1000) / fs)
    f2, a2 = amplitude_spectrum(tone, fs)
    assert band_peak(f2, smoothed_amplitude(f2, a2, MOUNT_SMOOTHING), 8, 14)[1] == \
        pytest.approx(np.sqrt(0.5), rel=1e-6)
    # no smoothing below one bin
    np.testing.assert_array_equal(smoothed_amplitude(f, a, 0.1), a)
