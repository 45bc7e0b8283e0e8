"""Tolerances: bundled defaults, user overrides, verdicts and errors naming the key."""

from __future__ import annotations

import math

import pytest

from dctval.core.errors import InputError
from dctval.validate.tolerances import Tolerance, default_tolerances, load_tolerances


def test_defaults_cover_every_group_with_consistent_modes():
    tol = default_tolerances()
    assert tol["iso18571.engine_speed"].mode == "min"
    assert tol["kpi.starting_time_abs"].mode == "abs"
    assert tol["kpi.slip_work_rel"].mode == "rel"
    for key in ("iso18571.clutch1_speed", "iso18571.jerk_x", "iso18571.jerk_z",
                "kpi.speed_at_lockup_abs", "spectra.jerk_x_band_energy_rel",
                "spectra.jerk_z_mount_peak_frequency_abs"):
        assert key in tol


def test_verdicts_for_min_and_abs_modes():
    rating = Tolerance("iso18571.x", "min", 0.8, 0.58)
    assert rating.verdict(0.9) == "pass"
    assert rating.verdict(0.8) == "pass"
    assert rating.verdict(0.7) == "warn"
    assert rating.verdict(0.5) == "fail"
    diff = Tolerance("kpi.t_abs", "abs", 0.25, 0.5)
    assert diff.verdict(0.1) == "pass"
    assert diff.verdict(0.3) == "warn"
    assert diff.verdict(0.6) == "fail"
    assert diff.verdict(math.nan) == "skip"
    assert rating.allowed() == "≥ 0.8"
    assert diff.allowed() == "≤ 0.25"


def test_override_subset_keeps_the_rest(tmp_path):
    path = tmp_path / "tol.toml"
    path.write_text("[kpi]\nstarting_time_abs = { pass = 0.1 }\n", encoding="utf-8")
    tol = load_tolerances(path)
    assert tol["kpi.starting_time_abs"].pass_limit == 0.1
    assert tol["kpi.starting_time_abs"].warn_limit == default_tolerances()[
        "kpi.starting_time_abs"].warn_limit
    assert tol["kpi.slip_work_rel"] == default_tolerances()["kpi.slip_work_rel"]


@pytest.mark.parametrize("text, position", [
    ("[kpi]\nstarting_tme_abs = { pass = 0.1 }\n", "key kpi.starting_tme_abs"),
    ("[kpi]\nstarting_time_abs = { pas = 0.1 }\n", "key kpi.starting_time_abs.pas"),
    ("[kpi]\nstarting_time_abs = { pass = -1.0 }\n", "key kpi.starting_time_abs.pass"),
    ("[iso18571]\nengine_speed = { pass = 0.5, warn = 0.7 }\n", "key iso18571.engine_speed"),
])
def test_bad_files_name_the_key(tmp_path, text, position):
    path = tmp_path / "tol.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_tolerances(path)
    assert info.value.position == position
    assert str(path) in str(info.value)


def test_syntax_error_and_missing_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[kpi\n", encoding="utf-8")
    with pytest.raises(InputError, match="TOML syntax"):
        load_tolerances(bad)
    with pytest.raises(InputError, match="not found"):
        load_tolerances(tmp_path / "nope.toml")
