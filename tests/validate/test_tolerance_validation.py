"""Tolerance and scenario files that make no sense are refused naming the file and the key
(issue 11 item 7): NaN limits (which passed the ``v < 0`` check and then failed every
criterion "≤ nan"), ISO/TS 18571 limits outside 0 … 1, empty files."""

from __future__ import annotations

import math

import pytest

from dctval.core.errors import InputError
from dctval.model.scenarios import load_scenario
from dctval.validate.tolerances import Tolerance, load_tolerances


@pytest.mark.parametrize("text, key, problem", [
    ("[kpi]\nstarting_time_abs = { pass = nan, warn = 0.5 }\n", "key kpi.starting_time_abs.pass",
     "finite non-negative"),
    ("[kpi]\nstarting_time_abs = { pass = 0.25, warn = inf }\n",
     "key kpi.starting_time_abs.warn", "finite non-negative"),
    ("[kpi]\nslip_work_rel = { pass = -0.1, warn = 0.4 }\n", "key kpi.slip_work_rel.pass",
     "finite non-negative"),
    ("[iso18571]\nengine_speed = { pass = 5, warn = 0.58 }\n", "key iso18571.engine_speed.pass",
     "ratings lie within 0 … 1"),
    ("[iso18571]\njerk_x = { pass = 0.5, warn = nan }\n", "key iso18571.jerk_x.warn",
     "finite non-negative"),
    ("[iso18571]\njerk_x = { pass = 1.2 }\n", "key iso18571.jerk_x.pass", "0 … 1"),
    ("[spectra]\njerk_x_band_energy_rel = { pass = true, warn = 1.0 }\n",
     "key spectra.jerk_x_band_energy_rel.pass", "finite non-negative"),
    ("[kpi]\nstarting_time_abs = { pass = \"0.25\" }\n", "key kpi.starting_time_abs.pass",
     "finite non-negative"),
])
def test_nonsense_limits_are_refused_with_file_and_key(tmp_path, text, key, problem):
    path = tmp_path / "tol.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as err:
        load_tolerances(path)
    assert err.value.path == str(path) and err.value.position == key
    assert problem in err.value.problem


@pytest.mark.parametrize("text", ["", "# only a comment\n", "[kpi]\n", "[kpi]\n[spectra]\n"])
def test_a_tolerance_file_setting_nothing_is_refused(tmp_path, text):
    path = tmp_path / "tol.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError, match="sets no criterion") as err:
        load_tolerances(path)
    assert err.value.path == str(path)


def test_limits_at_the_ends_of_the_rating_scale_are_accepted(tmp_path):
    path = tmp_path / "tol.toml"
    path.write_text("[iso18571]\nengine_speed = { pass = 1.0, warn = 0.0 }\n", encoding="utf-8")
    tol = load_tolerances(path)["iso18571.engine_speed"]
    assert (tol.pass_limit, tol.warn_limit) == (1.0, 0.0)
    # R = 1 passes, anything below warns, nothing fails
    assert tol.verdict(1.0) == "pass" and tol.verdict(0.999) == "warn"
    assert tol.verdict(0.0) == "warn"


def test_why_nan_had_to_go():
    # the defect: a NaN limit makes every value fail, silently
    tol = Tolerance("kpi.starting_time_abs", "abs", math.nan, math.nan)
    assert tol.verdict(0.0) == "fail"


@pytest.mark.parametrize("text, position, problem", [
    ("", None, "sets nothing"),
    ("# comment only\n", None, "sets nothing"),
    ("[scenario]\n", "key scenario", "sets nothing"),
    ("[scenario]\nnames = []\n", "key scenario.names (line 2)", "sets no scenario"),
    ('[scenario]\nname = "x"\ndescription = "no settings"\n', "key scenario.names",
     "sets no scenario"),
    ('[scenario]\nname = ""\nnames = ["flat"]\n', "key scenario.name (line 2)", "empty"),
    ("[scenario]\ngrade = nan\n", "key scenario.grade (line 2)", "within -1…1"),
    ("[scenario]\nramp_start = nan\n", "key scenario.ramp_start (line 2)", "≥ −9 m"),
    ("[scenario]\nramp_start = -20.0\n", "key scenario.ramp_start (line 2)", "≥ −9 m"),
    ("[scenario]\nseed = -1\n", "key scenario.seed (line 2)", "non-negative integer"),
])
def test_nonsense_scenario_files_are_refused(tmp_path, text, position, problem):
    path = tmp_path / "run1.scenario.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as err:
        load_scenario(path)
    assert err.value.path == str(path) and err.value.position == position
    assert problem in err.value.problem


def test_a_minimal_scenario_file_still_loads(tmp_path):
    path = tmp_path / "run1.scenario.toml"
    path.write_text('names = ["road-B"]\n', encoding="utf-8")
    sc = load_scenario(path)
    assert sc.road_class == "B" and sc.name == "run1.scenario"
