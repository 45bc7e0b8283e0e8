"""Scenarios: registry, combination and conflicts, slope-<N>, TOML files, the CLI listing."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dctval.cli import main
from dctval.core.errors import InputError
from dctval.model.road import ROAD_CLASSES
from dctval.model.scenarios import (
    SCENARIOS,
    Scenario,
    describe_scenarios,
    example_scenario_files,
    load_scenario,
    resolve_scenario,
)
from dctval.model.surfaces import SURFACES

REQUIRED = ["flat", *[f"road-{c}" for c in "ABCDEFGH"], "dry-asphalt", "wet", "gravel", "snow",
            "ice", "slope-3", "slope-8", "slope-10", "slope-15"]


def test_registry_holds_every_named_scenario():
    for name in REQUIRED:
        assert name in SCENARIOS, name
        assert SCENARIOS[name].name == name and SCENARIOS[name].description
    flat = SCENARIOS["flat"]
    assert (flat.road_class, flat.surface, flat.grade) == ("I", "dry-asphalt", 0.0)
    for c in "ABCDEFGH":
        assert SCENARIOS[f"road-{c}"].road_class == c
    for surface in SURFACES:
        assert SCENARIOS[surface].surface == surface
    assert SCENARIOS["slope-10"].grade == pytest.approx(0.10)
    assert SCENARIOS["slope-15"].grade == pytest.approx(0.15)


def test_any_slope_and_road_class_by_pattern():
    assert resolve_scenario("slope-12.5").grade == pytest.approx(0.125)
    assert resolve_scenario("slope--4").grade == pytest.approx(-0.04)
    assert resolve_scenario("slope-0").grade == 0.0
    assert resolve_scenario("road-b").road_class == "B"
    assert resolve_scenario("road-I").road_class == "I"
    with pytest.raises(InputError, match="100"):
        resolve_scenario("slope-150")


def test_combination_takes_each_setting_from_its_name():
    s = resolve_scenario(["road-B", "wet"], seed=3)
    assert (s.road_class, s.surface, s.grade, s.seed) == ("B", "wet", 0.0, 3)
    assert s.name == "road-B+wet"
    assert "class-B" in s.description and "wet" in s.description
    s = resolve_scenario(["road-C", "slope-10", "snow"])
    assert (s.road_class, s.surface, s.grade) == ("C", "snow", pytest.approx(0.1))
    # flat combines with a surface (the paper's wet-road run is on a flat road)
    assert resolve_scenario(["flat", "wet"]).surface == "wet"
    # the same setting twice is not a conflict
    assert resolve_scenario(["slope-10", "slope-10"]).grade == pytest.approx(0.1)


@pytest.mark.parametrize("names, key", [
    (["road-B", "road-C"], "road_class"),
    (["wet", "ice"], "surface"),
    (["flat", "slope-8"], "grade"),
    (["flat", "road-A"], "road_class"),
])
def test_conflicting_settings_are_an_input_error(names, key):
    with pytest.raises(InputError, match=key) as info:
        resolve_scenario(names)
    assert names[0] in str(info.value) and names[1] in str(info.value)


def test_unknown_name_lists_the_known():
    with pytest.raises(InputError, match="unknown scenario 'mud'.*road-B.*slope-<N>"):
        resolve_scenario("mud")
    with pytest.raises(InputError):
        resolve_scenario([])


def test_scenario_validates_its_fields():
    with pytest.raises(InputError, match="road_class"):
        Scenario(name="x", road_class="Q")
    with pytest.raises(InputError, match="surface"):
        Scenario(name="x", surface="lava")
    with pytest.raises(InputError, match="grade"):
        Scenario(name="x", grade=10.0)  # 10 means 1000 %: a percent/fraction mix-up
    with pytest.raises(InputError, match="seed"):
        Scenario(name="x", seed=-1)


def test_scenario_road_uses_its_settings_and_seed():
    s = resolve_scenario(["road-C", "slope-8"], seed=5)
    road = s.road(length=40.0)
    again = resolve_scenario(["road-C", "slope-8"], seed=5).road(length=40.0)
    other = resolve_scenario(["road-C", "slope-8"], seed=6).road(length=40.0)
    assert np.array_equal(road.z, again.z) and not np.array_equal(road.z, other.z)
    assert road.slope(30.0) == pytest.approx(0.08)
    assert np.std(road.roughness(road.x)) > 0
    assert s.surface_params is SURFACES["dry-asphalt"]
    assert s.to_dict()["road_class"] == "C"


def test_load_scenario_table_and_names_with_overrides(tmp_path):
    p = tmp_path / "track.toml"
    p.write_text('[scenario]\nnames = ["road-B", "wet"]\nseed = 7\ngrade = 0.05\n'
                 'description = "test track"\n')
    s = load_scenario(p)
    assert (s.road_class, s.surface, s.grade, s.seed) == ("B", "wet", 0.05, 7)
    assert s.name == "track" and s.description == "test track"
    # an explicit key overrides what a name sets
    p.write_text('[scenario]\nnames = ["road-B"]\nroad_class = "C"\n')
    assert load_scenario(p).road_class == "C"
    # keys at top level work too; integers are accepted for floats
    p.write_text('name = "hill"\ngrade = 0\nsurface = "gravel"\n')
    s = load_scenario(p)
    assert (s.name, s.grade, s.surface) == ("hill", 0.0, "gravel")
    assert isinstance(s.grade, float)


def test_scenario_file_combines_with_names(tmp_path):
    p = tmp_path / "surface.toml"
    p.write_text('[scenario]\nsurface = "snow"\nseed = 9\n')
    s = resolve_scenario(["road-D", str(p)], seed=1)
    assert (s.road_class, s.surface, s.seed) == ("D", "snow", 9)
    with pytest.raises(InputError, match="surface"):
        resolve_scenario(["wet", str(p)])


@pytest.mark.parametrize("text, problem, position", [
    ('[scenario]\nroad_class = "B"\nmu = 0.3\n', "unknown key 'mu'", "key scenario.mu (line 3)"),
    ('[scenario]\ngrade = "steep"\n', "grade must be a number", "key scenario.grade (line 2)"),
    ('[scenario]\nroad_class = "X"\n', "road_class must be one of", "line 2"),
    ('[scenario]\nnames = ["road-B", "road-C"]\n', "conflict", "key scenario.names (line 2)"),
    ('[scenario]\nnames = ["bogus"]\n', "unknown scenario", "line 2"),
    ('[scenario]\ngrade = 0.1\n[other]\nx = 1\n', "unknown top-level key", "key other"),
    ('[scenario]\ngrade = = 0.1\n', "TOML syntax error", "line 2"),
    ('[scenario]\nseed = 1.5\n', "seed must be a non-negative integer", "line 2"),
])
def test_bad_scenario_files_name_file_key_and_line(tmp_path, text, problem, position):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(InputError) as info:
        load_scenario(p)
    message = str(info.value)
    assert message.startswith(str(p)), message
    assert problem in message and position in message, message


def test_missing_file_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="cannot read"):
        load_scenario(tmp_path / "absent.toml")


def test_bundled_example_files_load():
    files = {p.name: p for p in example_scenario_files()}
    assert {"paper_b_road.toml", "paper_slope_10.toml", "wet_b_road.toml"} <= set(files)
    slope = load_scenario(files["paper_slope_10.toml"])
    assert (slope.grade, slope.road_class, slope.ramp_start) == (0.10, "I", 0.10)
    wet = load_scenario(files["wet_b_road.toml"])
    assert (wet.road_class, wet.surface, wet.seed, wet.name) == ("B", "wet", 2, "wet_b_road")


def test_describe_lists_every_scenario_once():
    rows = describe_scenarios()
    names = [n for n, _ in rows]
    assert len(names) == len(set(names))
    for name in REQUIRED:
        assert name in names
    assert "slope-<N>" in names
    assert all(desc and "\n" not in desc for _, desc in rows)
    assert dict(rows)["road-B"].endswith(f"{ROAD_CLASSES['B'] * 1e6:g}e-6 m^3")


def test_cli_lists_scenarios_one_line_each(capsys):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out.splitlines()
    for name in REQUIRED:
        line = next(line for line in out if line.split() and line.split()[0] == name)
        assert len(line.split()) > 1


def test_cli_shows_a_combination_as_json(capsys):
    assert main(["scenarios", "road-B", "wet", "--seed", "4", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["road_class"] == "B" and info["surface"] == "wet" and info["seed"] == 4
    assert info["mu_peak"] == 0.55 and info["gq_n0"] == pytest.approx(64e-6)


def test_cli_conflict_is_one_line_error(capsys):
    assert main(["scenarios", "road-B", "road-C"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and "road_class" in err[0]


KNOWN = ("known: flat, road-A, road-B, road-C, road-D, road-E, road-F, road-G, road-H, "
         "dry-asphalt, wet, gravel, snow, ice, slope-3, slope-8, slope-10, slope-15, "
         "slope-<N> (any grade in %) or a .toml scenario file")


@pytest.mark.parametrize("names, line", [
    (["bogus"], f"error: scenario 'bogus': unknown scenario 'bogus'; {KNOWN}"),
    (["road-B", "bogus"], f"error: scenario 'bogus': unknown scenario 'bogus'; {KNOWN}"),
    (["slope-200"], "error: scenario 'slope-200': grade 200 % is beyond ±100 %"),
    (["road-B", "road-C"],
     "error: scenarios 'road-B' and 'road-C' conflict: both set road_class ('B' vs 'C')"),
])
def test_cli_bad_name_is_labelled_as_given_positionally(capsys, names, line):
    """Golden lines: names given as positional NAMEs are not labelled ``--scenario``."""
    assert main(["scenarios", *names]) == 2
    captured = capsys.readouterr()
    assert captured.err.strip().splitlines() == [line]
    assert "--scenario" not in captured.err and captured.out == ""


def test_cli_scenario_file_error_keeps_file_and_line(tmp_path, capsys):
    path = tmp_path / "track.toml"
    path.write_text('[scenario]\nnames = ["bogus"]\n', encoding="utf-8")
    assert main(["scenarios", "wet", str(path)]) == 2
    line = capsys.readouterr().err.strip()
    assert line.startswith(f"error: {path}:") and "line 2" in line and "unknown scenario" in line
